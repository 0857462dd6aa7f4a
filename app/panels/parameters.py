"""The Parameters tab (left): safety zone, geometry method, shaping, comfort
thresholds and weights. Every accepted change recomputes everything at once.

A value that cannot be accepted is refused with one message naming the control,
and the control goes back to the last accepted value; the session keeps the
values it had. Weights, thresholds (TTC, d_safe, τ), shaping and footprint are text fields: they
take any value at full precision, in decimal or scientific notation ("0.05",
"1e12"), never rounded to a step. A text field may hold what is not (yet) an
acceptable value while it is typed ("1e", "0" on the way to "0.5"): it is
refused only if it is still there ``REJECT_AFTER`` s later.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import trajeval_viz as tv

from .. import plots
from ..controls import FOLDERS, PARAMETERS, SHAPING, Parameter
from ..events import CompareStale, ParamsChanged
from ..fmt import as_typed
from . import Panel

REJECT_AFTER = 1.0  # s a text field may hold an unacceptable value before it is refused


@dataclass(frozen=True)
class Control:
    """One parameter's control: its row of :data:`~trajeval_viz_app.controls.PARAMETERS`
    and the viser handle; a text field holds the value as text."""

    param: Parameter
    handle: Any

    @property
    def key(self) -> str:
        """The parameter ("ttc_th", "beta.M")."""
        return self.param.key

    @property
    def name(self) -> str:
        """What messages call it."""
        return self.param.name

    @property
    def text(self) -> bool:
        return self.param.kind == "text"

    @property
    def optional(self) -> bool:
        """0 or empty means None (as recorded)."""
        return self.param.optional

    def read(self) -> Any:
        """The control's value as a parameter (ValueError if it is not a number)."""
        v = self.handle.value
        if not self.text:
            return v
        text = str(v).strip().replace("−", "-")
        if self.optional and text in ("", "0"):
            return None
        try:
            number = float(text)
        except ValueError:
            raise ValueError(f"not a number: {text!r}") from None
        return None if self.optional and number == 0 else number

    def show(self, value: Any) -> Any:
        """A parameter value as the control holds it."""
        return _shown(self.param, value)

    def out_of_range(self, value: Any) -> str | None:
        """Why a slider cannot take ``value`` (it spans min..max), or None."""
        lo, hi = getattr(self.handle, "min", None), getattr(self.handle, "max", None)
        if self.text or lo is None or lo <= value <= hi:
            return None
        return f"{as_typed(value)} is outside this slider's {as_typed(lo)}–{as_typed(hi)}"


class ParametersPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        controls = {}
        for folder in FOLDERS:
            with self.gui.add_folder(folder, expand_by_default=folder != SHAPING):
                for p in (p for p in PARAMETERS if p.folder == folder):
                    controls[p.key] = Control(p, self._add(p))
                    setattr(self, p.handle_name, controls[p.key].handle)
                    if p.key == "beta.alpha":  # β(x) drawn below its three parameters
                        self._add_beta_plot()
        self.controls = tuple(controls[p.key] for p in PARAMETERS)
        self._held: dict[str, threading.Timer] = {}  # key: the pending refusal of a text
        for c in self.controls:
            c.handle.on_update(app.guarded(lambda event, c=c: self._on_change(c, event)))

    def _add(self, p: Parameter):
        """The control of ``p``, at its default value (the session's comes by sync)."""
        value = _shown(p, _get(tv.Params(), p.key))
        gui, hint = self.gui, {"hint": p.hint} if p.hint else {}
        if p.kind == "text":
            return gui.add_text(p.label, value, **hint)
        if p.kind == "slider":
            return gui.add_slider(p.label, *p.span, value, **hint)
        if p.kind == "dropdown":
            return gui.add_dropdown(p.label, p.options, initial_value=value, **hint)
        return gui.add_checkbox(p.label, value, **hint)

    def _add_beta_plot(self) -> None:
        self.beta_plot = self.gui.add_uplot(**plots.beta_plot(self.s.evaluation), height=150)
        self.beta_legend = self.gui.add_html(
            '<div class="tv-plot-legend">'
            + plots.swatch((37, 99, 235), "β(x) = C_safe for max Int x")
            + ' <span class="tv-key">● the current max Int</span></div>'
        )

    @property
    def held(self) -> set[str]:
        """The parameters (keys) whose control holds a value awaiting its refusal."""
        return set(self._held)

    def stop(self) -> None:
        for timer in self._held.values():
            timer.cancel()

    def sync(self) -> None:
        """Every control from the session's parameters (a text field keeps its text
        when it reads as the same value: "1e3" stays "1e3")."""
        p = self.s.params
        for c in self.controls:
            value = _get(p, c.key)
            try:
                same = c.read() == value
            except ValueError:
                same = False
            if not same:
                c.handle.value = c.show(value)

    def refresh(self) -> None:
        plots.apply(self.beta_plot, plots.beta_plot(self.s.evaluation))

    def changes(self) -> dict:
        """The parameter overrides the controls state: the session's, with every
        control's last accepted value."""
        p = self.s.params
        out = dict(self.s.changes)
        for c in self.controls:
            _put(out, c.key, _get(p, c.key))
        return out

    def _on_change(self, c: Control, event) -> None:
        """Accept ``c``'s new value (recompute, re-optimize) or refuse it."""
        client = getattr(event, "client", None)
        try:
            value = c.read()
            changes = self.changes()
            _put(changes, c.key, value)
            self.s.scenario.params.updated(c.name, **changes)  # validates
            why = c.out_of_range(value)
            if why is not None:
                raise ValueError(why)
        except ValueError as err:
            why = err.problem if isinstance(err, tv.ScenarioError) else str(err)
            if c.text:  # perhaps typed half: refused if it is still there in a while
                self._hold(c, why, client)
            else:
                self._refuse(c, c.handle.value, why, client)
            return
        self._release(c)
        before, self.s.changes = self.s.params, changes
        if self.app.shared.auto:  # the round's first best redraws everything (~60 ms)
            self.s.recompute()
        else:
            self.app.recompute()
        self.app.events.publish(CompareStale())  # the Compare tab follows in the background
        self.app.events.publish(ParamsChanged(frozenset(self.s.changed_params(since=before))))

    def _hold(self, c: Control, why: str, client) -> None:
        self._release(c)
        timer = threading.Timer(REJECT_AFTER, self._refuse, (c, c.handle.value, why, client))
        timer.daemon = True
        self._held[c.key] = timer
        timer.start()

    def _release(self, c: Control) -> None:
        timer = self._held.pop(c.key, None)
        if timer is not None:
            timer.cancel()

    def _refuse(self, c: Control, refused: Any, why: str, client) -> None:
        """One message naming the control; the control back to the accepted value
        (unless it holds something else by now)."""
        if c.handle.value != refused:
            return
        self._held.pop(c.key, None)
        kept = c.show(_get(self.s.params, c.key))
        with self.app.muted():
            c.handle.value = kept
        back = "as recorded" if c.optional and kept == "0" else as_typed(kept)
        self.app.notify("Value refused", f"{c.name}: {why} (kept {back})", "red", client)


def _shown(p: Parameter, value: Any) -> Any:
    """A parameter value as its control holds it (a text field: as typed, "0" for
    None)."""
    if p.kind != "text":
        return value
    return "0" if value is None else as_typed(value)


def _get(p: tv.Params, key: str) -> Any:
    """The parameter ``key`` ("w1", "beta.M") of ``p``."""
    head, _, sub = key.partition(".")
    v = getattr(p, head)
    return getattr(v, sub) if sub else v


def _put(changes: dict, key: str, value: Any) -> None:
    """Set ``key`` ("w1", "beta.M") in a dict of overrides."""
    head, _, sub = key.partition(".")
    if sub:
        changes[head] = {**(changes.get(head) or {}), sub: value}
    else:
        changes[head] = value

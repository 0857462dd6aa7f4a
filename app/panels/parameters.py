"""The Parameters tab (left): safety zone, geometry method, shaping, comfort
thresholds and weights. Every accepted change recomputes everything at once.

A value that cannot be accepted is refused with one message naming the control,
and the control goes back to the last accepted value; the session keeps the
values it had. Weights, thresholds, shaping and footprint are text fields: they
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
from ..fmt import PARAM_NAMES, as_typed
from . import Panel

REJECT_AFTER = 1.0  # s a text field may hold an unacceptable value before it is refused


@dataclass(frozen=True)
class Control:
    """One parameter's control: ``key`` is the parameter (dotted inside beta and
    psi: "beta.M"); a ``text`` field holds the value as text; ``optional``: 0 or
    empty means None (as recorded)."""

    key: str
    handle: Any
    text: bool = False
    optional: bool = False

    @property
    def name(self) -> str:
        """What messages call it."""
        return PARAM_NAMES[self.key]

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
        if not self.text:
            return value
        return "0" if value is None else as_typed(value)

    def out_of_range(self, value: Any) -> str | None:
        """Why a slider cannot take ``value`` (it spans min..max), or None."""
        lo, hi = getattr(self.handle, "min", None), getattr(self.handle, "max", None)
        if self.text or lo is None or lo <= value <= hi:
            return None
        return f"{as_typed(value)} is outside this slider's {as_typed(lo)}–{as_typed(hi)}"


class ParametersPanel(Panel):
    def __init__(self, app):
        super().__init__(app)
        gui = self.gui
        hint = "any value >= 0, e.g. 0.05 or 1e3"
        with gui.add_folder("Weights and comfort"):
            self.w1 = gui.add_text("w1 (time)", "1", hint=f"weight of T_global in Q: {hint}")
            self.w2 = gui.add_text("w2 (safety)", "1", hint=f"weight of C_safe in Q: {hint}")
            self.tau_long = gui.add_text("τ_long (m/s³)", "0.9", hint=hint)
            self.tau_lat = gui.add_text("τ_lat (m/s³)", "0.9", hint=hint)
        with gui.add_folder("Safety zone and geometry"):
            self.ttc = gui.add_slider("TTC threshold (s)", 0.0, 5.0, 0.01, 1.5)
            self.d_safe = gui.add_slider("d_safe (m)", 0.0, 3.0, 0.01, 0.5)
            self.length = gui.add_text(
                "Length (m, 0: as recorded)", "0", hint="every agent's length, > 0"
            )
            self.width = gui.add_text(
                "Width (m, 0: as recorded)", "0", hint="every agent's width, > 0"
            )
            self.samples = gui.add_slider("Samples N", 8, 512, 8, 64)
            self.method = gui.add_dropdown("Method", tv.METHODS, initial_value="paper")
            self.continuous = gui.add_checkbox(
                "Check between samples",
                False,
                hint="exact contact and sup Int between the time samples (docs/metrics.md)",
            )
        with gui.add_folder("Shaping β and ψ", expand_by_default=False):
            self.beta_m = gui.add_text("β M", "1", hint="> 0")
            self.beta_p = gui.add_text("β p", "5", hint="> 0")
            self.beta_alpha = gui.add_text("β α", "0.5", hint="> 0")
            self.beta_plot = gui.add_uplot(**plots.beta_plot(self.s.evaluation), height=150)
            self.beta_legend = gui.add_html(
                '<div class="tv-plot-legend">'
                + plots.swatch((37, 99, 235), "β(x) = C_safe for max Int x")
                + ' <span class="tv-key">● the current max Int</span></div>'
            )
            self.psi_m = gui.add_text("ψ M", "1", hint="> 0")
            self.psi_p = gui.add_text("ψ p", "5", hint="> 0")
        self.controls = (
            Control("ttc_th", self.ttc),
            Control("d_safe", self.d_safe),
            Control("length", self.length, text=True, optional=True),
            Control("width", self.width, text=True, optional=True),
            Control("samples", self.samples),
            Control("method", self.method),
            Control("continuous", self.continuous),
            Control("w1", self.w1, text=True),
            Control("w2", self.w2, text=True),
            Control("tau_long", self.tau_long, text=True),
            Control("tau_lat", self.tau_lat, text=True),
            Control("beta.M", self.beta_m, text=True),
            Control("beta.p", self.beta_p, text=True),
            Control("beta.alpha", self.beta_alpha, text=True),
            Control("psi.M", self.psi_m, text=True),
            Control("psi.p", self.psi_p, text=True),
        )
        self._held: dict[str, threading.Timer] = {}  # key: the pending refusal of a text
        for c in self.controls:
            c.handle.on_update(app.guarded(lambda event, c=c: self._on_change(c, event)))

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
            if same:
                continue
            if not c.text and isinstance(value, float):  # a slider grows to a value beyond it
                c.handle.max = max(c.handle.max, value)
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
        if self.app.live.auto.value:  # the round's first best redraws everything (~60 ms)
            self.s.recompute()
        else:
            self.app.recompute()
        self.app.compare.worker.request()  # the Compare tab follows in the background
        self.app.live.changed(set(self.s.changed_params(since=before)))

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

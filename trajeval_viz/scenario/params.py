"""Evaluation and planning parameters, with their documented defaults."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..limits import MAX_PLANNING_STEPS, MAX_SAMPLES, PARAM_BOUNDS, SHAPE_BOUNDS
from ..safety.interaction import METHODS
from .errors import ScenarioError

if TYPE_CHECKING:
    from .model import Agent

SMOOTHING = ("none", "savgol")


class ParamError(ScenarioError):
    """A parameter value refused. ``parameter``: its dotted name (``"ttc_th"``,
    ``"beta.M"``); ``problem``: what is wrong (``"must be >= 0, got -3.0"``);
    ``file``: where the value was read from, or ``""`` for a value given
    directly (a keyword of the API, a control of the app): then ``str(err)``
    names the parameter and no file, ``"params.ttc_th: must be >= 0, got -3.0"``."""

    def __init__(self, file: str | None, parameter: str, message: str, prefix: str = "params"):
        super().__init__(file or "", f"{prefix}.{parameter}", message)
        self.parameter = parameter


@dataclass(frozen=True)
class ShapeParams:
    """Parameters M, p (and alpha for beta) of a shaping function."""

    M: float = 1.0
    p: float = 5.0
    alpha: float | None = None


@dataclass(frozen=True)
class Params:
    """Every tunable of an evaluation. Units SI. Defaults are the documented ones.

    ttc_th (s) and d_safe (m): safety-zone growth and margin (eq. 1). samples:
    boundary samples N of the paper method. method: paper | paper-literal |
    exact. length, width (m): override every agent's footprint (None: keep).
    beta {M, p, alpha}: safety shaping. psi {M, p}: constraint penalty.
    tau_long, tau_lat (m/s^3): comfort thresholds. w1 (1/s), w2: weights of
    T_global and C_safe in Q. a_min, a_max (m/s^2), v_max (m/s): planning box.
    horizon (s), dt (s): planning horizon and step. smoothing: none | savgol,
    applied to speed and course before differentiation; savgol_window
    (samples, odd), savgol_order. continuous: also compute, per pair, the exact
    Int between the samples (sup Int, first contact, missed contacts; see
    docs/metrics.md, "Between the samples"); ``--set continuous=true``.
    measures: compute the surrogate safety measures of every pair (TTC, DRAC,
    PET, headway; :mod:`trajeval_viz.measures`); ``--set measures=false`` skips
    them (batch scans that need only Int).
    """

    ttc_th: float = 1.5
    d_safe: float = 0.5
    samples: int = 64
    method: str = "paper"
    length: float | None = None
    width: float | None = None
    beta: ShapeParams = field(default_factory=lambda: ShapeParams(1.0, 5.0, 0.5))
    psi: ShapeParams = field(default_factory=ShapeParams)
    tau_long: float = 0.9
    tau_lat: float = 0.9
    w1: float = 1.0
    w2: float = 1.0
    a_min: float = -3.0
    a_max: float = 2.0
    v_max: float = 15.0
    horizon: float = 20.0
    dt: float = 0.1
    smoothing: str = "none"
    savgol_window: int = 15
    savgol_order: int = 3
    continuous: bool = False
    measures: bool = True

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, file: str | None = None) -> None:
        """Raise :class:`ParamError` (naming ``file`` if the values came from one)
        for the first value out of its range."""

        def bad(name: str, why: str) -> ParamError:
            return ParamError(file, name, why)

        for name in ("continuous", "measures"):
            if not isinstance(getattr(self, name), bool):
                raise bad(name, f"must be true or false, got {getattr(self, name)!r}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                raise bad(f.name, f"must be finite, got {v}")
        for name in ("ttc_th", "d_safe", "tau_long", "tau_lat", "w1", "w2"):
            if getattr(self, name) < 0:
                raise bad(name, f"must be >= 0, got {getattr(self, name)}")
        for name in ("v_max", "horizon", "dt", "length", "width"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise bad(name, f"must be > 0, got {v}")
        for name, (most, unit, why) in PARAM_BOUNDS.items():
            v = getattr(self, name)
            if v is not None and abs(v) > most:
                limit = f"at least {-most:g}" if v < 0 else f"at most {most:g}"
                raise bad(name, f"must be {limit}{f' {unit}' if unit else ''} ({why}), got {v:g}")
        if self.horizon < 2 * self.dt - 1e-9:
            raise bad(
                "horizon",
                f"must be at least 2 dt = {2 * self.dt:g} s (three planning steps for the "
                f"jerk's second differences), got {self.horizon:g}",
            )
        if self.planning_steps > MAX_PLANNING_STEPS:
            raise bad(
                "horizon",
                f"horizon / dt = {_count(self.planning_steps)} planning steps, above the bound of "
                f"{MAX_PLANNING_STEPS:,} (time and memory grow with them)",
            )
        if not self.a_min < 0 < self.a_max:
            raise bad("a_min", f"need a_min < 0 < a_max, got {self.a_min}, {self.a_max}")
        if not 3 <= self.samples <= MAX_SAMPLES:
            raise bad(
                "samples",
                f"must be in 3..{MAX_SAMPLES} (time and memory grow with N), got {self.samples}",
            )
        if self.method not in METHODS:
            raise bad("method", f"must be one of {', '.join(METHODS)}, got {self.method!r}")
        if self.smoothing not in SMOOTHING:
            raise bad("smoothing", f"must be one of {', '.join(SMOOTHING)}, got {self.smoothing!r}")
        if self.savgol_window < 3 or self.savgol_window % 2 == 0:
            raise bad("savgol_window", f"must be an odd integer >= 3, got {self.savgol_window}")
        if not 0 <= self.savgol_order < self.savgol_window:
            raise bad("savgol_order", f"must be in [0, savgol_window), got {self.savgol_order}")
        for name, shape in (("beta", self.beta), ("psi", self.psi)):
            for key in ("M", "p") + (("alpha",) if name == "beta" else ()):
                v = getattr(shape, key)
                if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                    raise bad(f"{name}.{key}", f"must be a finite number > 0, got {v!r}")
                low, high = SHAPE_BOUNDS
                if not low <= v <= high:
                    raise bad(
                        f"{name}.{key}",
                        f"must be in [{low:g}, {high:g}] (six orders of magnitude of the "
                        f"paper's 1 and 5 either way; Q must stay a float), got {v:g}",
                    )

    def footprint(self, agent: Agent, sizes: tuple[Any, Any] | None = None) -> tuple[Any, Any]:
        """The length and width (m) the metrics give ``agent``: the override of
        these parameters where set, else ``sizes`` (its sizes at some times) when
        given, else its own."""
        length, width = (agent.length, agent.width) if sizes is None else sizes
        return (
            self.length if self.length is not None else length,
            self.width if self.width is not None else width,
        )

    @property
    def planning_steps(self) -> int:
        """Steps of the optimizer's planning grid, 0..horizon every dt."""
        return int(math.floor(self.horizon / self.dt + 1e-9)) + 1

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["psi"].pop("alpha")
        if not self.continuous:  # off: the documented JSON stays as it was
            out.pop("continuous")
        if self.measures:  # on, the default: likewise
            out.pop("measures")
        return out

    def changes_from(self, base: Params) -> dict[str, tuple[Any, Any]]:
        """The parameters that differ from ``base``, as {dotted name: (base's, ours)}
        (nested ones as ``beta.M``)."""
        then, now = _flat(base.to_dict()), _flat(self.to_dict())
        return {k: (then.get(k), v) for k, v in now.items() if then.get(k) != v}

    def updated(self, file: str | None = None, **changes: Any) -> Params:
        """A copy with ``changes`` applied; nested beta/psi take partial dicts.
        file: where the changes were read from (``"--set"``, a session file),
        named in a :class:`ParamError`; None (default) for values given
        directly, e.g. typed by the user: the error then names only the parameter."""
        return params_from_dict({**self.to_dict(), **_merge_nested(self, changes)}, file)


_NESTED = {"beta": ("M", "p", "alpha"), "psi": ("M", "p")}
_TYPES: dict[str, tuple[type, ...]] = {
    "samples": (int,),
    "savgol_window": (int,),
    "savgol_order": (int,),
    "method": (str,),
    "smoothing": (str,),
}


def _flat(d: dict, prefix: str = "") -> dict[str, Any]:
    """{"beta": {"M": 1}} -> {"beta.M": 1}."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _merge_nested(base: Params, changes: dict[str, Any]) -> dict[str, Any]:
    out = dict(changes)
    for name in _NESTED:
        if name in out and isinstance(out[name], dict):
            out[name] = {**base.to_dict()[name], **out[name]}
    return out


def params_from_dict(data: Any, file: str | None, prefix: str = "params") -> Params:
    """Params from a JSON-like dict; unknown keys and wrong types are errors
    (:class:`ParamError`, naming ``file``, or no file when None: see
    :meth:`Params.updated`)."""
    if not isinstance(data, dict):
        raise ScenarioError(file or "", prefix, f"expected an object, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(Params)}
    kwargs: dict[str, Any] = {}

    def bad(name: str, why: str) -> ParamError:
        return ParamError(file, name, why, prefix)

    for key, value in data.items():
        if key not in names:
            raise bad(key, f"unknown parameter (known: {', '.join(sorted(names))})")
        if key in _NESTED:
            if not isinstance(value, dict):
                raise bad(key, f"expected an object, got {type(value).__name__}")
            for sub, v in value.items():
                if sub not in _NESTED[key]:
                    raise bad(
                        f"{key}.{sub}", f"unknown parameter (known: {', '.join(_NESTED[key])})"
                    )
                _check_number(v, bad, f"{key}.{sub}")
            defaults = dataclasses.asdict(getattr(Params(), key))
            kwargs[key] = ShapeParams(**{**defaults, **{k: float(v) for k, v in value.items()}})
        elif key in _TYPES:
            want = _TYPES[key]
            if isinstance(value, bool) or not isinstance(value, want):
                raise bad(key, f"expected {want[0].__name__}, got {type(value).__name__} {value!r}")
            kwargs[key] = value
        elif key in ("continuous", "measures"):
            kwargs[key] = _boolean(value, bad, key)
        elif value is None and key in ("length", "width"):
            kwargs[key] = None
        else:
            _check_number(value, bad, key)
            kwargs[key] = float(value)
    try:
        return Params(**kwargs)
    except ParamError as err:  # re-issued with the file it came from
        raise bad(err.parameter, err.problem) from None


def _count(n: float) -> str:
    """A count with thousands separators, or in powers of ten when it is huge."""
    return f"{n:,.0f}" if n < 1e9 else f"{n:.3g}"


def _boolean(value: Any, bad: Callable[[str, str], ParamError], name: str) -> bool:
    """A JSON boolean, or ``true``/``false`` as ``--set`` gives it (any case)."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return value.lower() == "true"
    raise bad(name, f"expected true or false, got {type(value).__name__} {value!r}")


def _check_number(value: Any, bad: Callable[[str, str], ParamError], name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise bad(name, f"expected a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise bad(name, f"must be finite, got {value}")


def parse_assignments(items: list[str], file: str = "--set") -> dict[str, Any]:
    """``["ttc_th=2", "beta.M=3", "method=exact"]`` -> a dict for :meth:`Params.updated`."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ScenarioError(file, item, "expected key=value")
        value = _parse_value(text)
        head, dot, sub = key.partition(".")
        if dot:
            out.setdefault(head, {})[sub] = value
        else:
            out[key] = value
    return out


def _parse_value(text: str) -> Any:
    if text.lower() in ("none", "null"):
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text

"""The parameters the Params tab controls, one row each: what the controls, the
messages, the state line and the plots call a parameter, and the kind of control
that holds it. The Params tab builds, syncs and reads its controls from
:data:`PARAMETERS`; the bounds a value may take are the core's
(:class:`trajeval_viz.Params` and :data:`trajeval_viz.limits.PARAM_BOUNDS`).
"""

from __future__ import annotations

from dataclasses import dataclass

import trajeval_viz as tv
from trajeval_viz.limits import PARAM_BOUNDS

_ANY = "any value >= 0, e.g. 0.05 or 1e3"


def _up_to(key: str, example: str) -> str:
    """A text field's hint for a value from 0 to its bound in PARAM_BOUNDS."""
    most, unit, _ = PARAM_BOUNDS[key]
    return f"any value from 0 to {most:g} {unit}, e.g. {example}"


@dataclass(frozen=True)
class Parameter:
    """One parameter's row. ``key``: its name in :class:`trajeval_viz.Params`
    (dotted inside beta and psi: "beta.M"); ``name``: what messages and the state
    line call it; ``detail``: what its control's label adds in parentheses (a
    unit, a role); ``kind``: "text" (a text field taking any number as typed),
    "slider" (``span``: min, max, step), "dropdown" (``options``) or "checkbox";
    ``optional``: 0 or empty means None (as recorded); ``folder``: the Params
    tab's folder it sits in; ``attr``: the panel's attribute holding the control
    (the key with "_" for ".", lower case, if empty)."""

    key: str
    name: str
    kind: str
    folder: str
    detail: str = ""
    hint: str | None = None
    span: tuple[float, float, float] | None = None
    options: tuple[str, ...] = ()
    optional: bool = False
    attr: str = ""

    @property
    def label(self) -> str:
        """The control's label: "TTC threshold (s)", "w1 (time)", "Method"."""
        return f"{self.name} ({self.detail})" if self.detail else self.name

    @property
    def handle_name(self) -> str:
        """The Params panel's attribute holding the control ("ttc", "beta_m")."""
        return self.attr or self.key.replace(".", "_").lower()


WEIGHTS, ZONE, SHAPING = "Weights and comfort", "Safety zone and geometry", "Shaping β and ψ"
FOLDERS = (WEIGHTS, ZONE, SHAPING)  # in the tab's order; the shaping folder starts closed

PARAMETERS: tuple[Parameter, ...] = (
    Parameter(
        "ttc_th", "TTC threshold", "text", ZONE, "s", hint=_up_to("ttc_th", "2.5"), attr="ttc"
    ),
    Parameter("d_safe", "d_safe", "text", ZONE, "m", hint=_up_to("d_safe", "0.25 or 1e-1")),
    Parameter(
        "length",
        "Length",
        "text",
        ZONE,
        "m, 0: as recorded",
        hint="every agent's length, > 0",
        optional=True,
    ),
    Parameter(
        "width",
        "Width",
        "text",
        ZONE,
        "m, 0: as recorded",
        hint="every agent's width, > 0",
        optional=True,
    ),
    Parameter("samples", "Samples N", "slider", ZONE, span=(8, 512, 8)),
    Parameter("method", "Method", "dropdown", ZONE, options=tuple(tv.METHODS)),
    Parameter(
        "continuous",
        "Check between samples",
        "checkbox",
        ZONE,
        hint="exact contact and sup Int between the time samples (docs/metrics.md)",
    ),
    Parameter("w1", "w1", "text", WEIGHTS, "time", hint=f"weight of T_global in Q: {_ANY}"),
    Parameter("w2", "w2", "text", WEIGHTS, "safety", hint=f"weight of C_safe in Q: {_ANY}"),
    Parameter("tau_long", "τ_long", "text", WEIGHTS, "m/s³", hint=_ANY),
    Parameter("tau_lat", "τ_lat", "text", WEIGHTS, "m/s³", hint=_ANY),
    Parameter("beta.M", "β M", "text", SHAPING, hint="> 0"),
    Parameter("beta.p", "β p", "text", SHAPING, hint="> 0"),
    Parameter("beta.alpha", "β α", "text", SHAPING, hint="> 0"),
    Parameter("psi.M", "ψ M", "text", SHAPING, hint="> 0"),
    Parameter("psi.p", "ψ p", "text", SHAPING, hint="> 0"),
)
PARAM_NAMES = {p.key: p.name for p in PARAMETERS}  # "ttc_th": "TTC threshold"
PARAM_LABELS = {p.key: p.label for p in PARAMETERS}  # "ttc_th": "TTC threshold (s)"

"""trajeval-viz: multi-criteria trajectory evaluation (safety, comfort, efficiency).

The layout follows the method: :mod:`trajeval_viz.safety` (zones, Int(t),
C_safe), :mod:`trajeval_viz.comfort` (jerks), :mod:`trajeval_viz.efficiency`
(T_global), :mod:`trajeval_viz.objective` (Q).

The public names load on first use, so ``import trajeval_viz`` (and the
command line's start-up) does not pay for numpy and scipy until they are needed.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

_EXPORTS = {
    "METHODS": ".safety",
    "Ellipse": ".safety",
    "Evaluation": ".evaluation",
    "Interaction": ".safety",
    "Objective": ".objective",
    "OptimizationResult": ".optimization",
    "PairResult": ".evaluation",
    "Params": ".scenario",
    "Replay": ".closed_loop",
    "Scenario": ".scenario",
    "ScenarioError": ".scenario",
    "beta": ".safety",
    "c_safe": ".safety",
    "drac": ".safety.surrogate",
    "comfort_constraints": ".comfort",
    "evaluate": ".evaluation",
    "interaction": ".safety",
    "jerks": ".comfort",
    "load_scenario": ".scenario",
    "objective": ".objective",
    "optimize": ".optimization",
    "psi": ".objective",
    "replay": ".closed_loop",
    "safety_zone": ".safety",
    "travel_time": ".efficiency",
    "ttc": ".safety.surrogate",
}

__all__ = sorted([*_EXPORTS, "__version__"])


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("trajeval-viz")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0+unknown"


class _Namespace(types.ModuleType):
    """The package module: resolves the public names lazily."""

    def __getattr__(self, name: str) -> Any:
        if name == "__version__":
            value: Any = _version()
        elif name in _EXPORTS:
            value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
        else:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        super().__setattr__(name, value)
        return value

    def __setattr__(self, name: str, value: Any) -> None:
        # importing the submodule trajeval_viz.objective must not hide the function objective()
        if name in _EXPORTS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(__all__))


sys.modules[__name__].__class__ = _Namespace

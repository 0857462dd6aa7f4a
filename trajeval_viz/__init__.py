"""trajeval-viz: multi-criteria trajectory evaluation (safety, comfort, efficiency).

The layout follows the method: :mod:`trajeval_viz.safety` (zones, Int(t),
C_safe), :mod:`trajeval_viz.comfort` (jerks), :mod:`trajeval_viz.efficiency`
(T_global), :mod:`trajeval_viz.objective` (Q).
"""

from importlib.metadata import PackageNotFoundError, version

from .comfort import comfort_constraints, jerks
from .efficiency import travel_time
from .evaluation import Evaluation, PairResult, evaluate
from .objective import Objective, objective, psi
from .optimization import OptimizationResult, optimize
from .safety import METHODS, Ellipse, Interaction, beta, c_safe, interaction, safety_zone
from .scenario import Params, Scenario, ScenarioError, load_scenario

try:
    __version__ = version("trajeval-viz")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "METHODS",
    "Ellipse",
    "Evaluation",
    "Interaction",
    "Objective",
    "OptimizationResult",
    "PairResult",
    "Params",
    "Scenario",
    "ScenarioError",
    "__version__",
    "beta",
    "c_safe",
    "comfort_constraints",
    "evaluate",
    "interaction",
    "jerks",
    "load_scenario",
    "objective",
    "optimize",
    "psi",
    "safety_zone",
    "travel_time",
]

"""trajeval-viz: multi-criteria trajectory evaluation (safety, comfort, efficiency).

The layout follows the method: :mod:`trajeval_viz.safety` (zones, Int(t),
C_safe), :mod:`trajeval_viz.comfort` (jerks), :mod:`trajeval_viz.efficiency`
(T_global), :mod:`trajeval_viz.objective` (Q).
"""

from importlib.metadata import PackageNotFoundError, version

from .comfort import comfort_constraints, jerks
from .efficiency import travel_time
from .objective import Objective, objective, psi
from .safety import METHODS, Ellipse, Interaction, beta, c_safe, interaction, safety_zone

try:
    __version__ = version("trajeval-viz")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "METHODS",
    "Ellipse",
    "Interaction",
    "Objective",
    "__version__",
    "beta",
    "c_safe",
    "comfort_constraints",
    "interaction",
    "jerks",
    "objective",
    "psi",
    "safety_zone",
    "travel_time",
]

"""Safety: elliptical safety zones, the interaction indicator Int(t) and C_safe."""

from .interaction import METHODS, Interaction, interaction
from .shaping import beta, c_safe
from .zone import Ellipse, safety_zone

__all__ = ["METHODS", "Ellipse", "Interaction", "beta", "c_safe", "interaction", "safety_zone"]

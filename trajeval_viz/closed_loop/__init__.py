"""The closed loop: the planner replanning tick by tick against its predictions
of the opponents, which replay their logs (:func:`replay`)."""

from .predict import PREDICTIONS, PredictionError, predict, prediction_error
from .replay import Replay, Tick, replay

__all__ = [
    "PREDICTIONS",
    "PredictionError",
    "Replay",
    "Tick",
    "predict",
    "prediction_error",
    "replay",
]

"""The closed loop: the planner replanning tick by tick against its predictions
of the opponents, which replay their logs (:func:`replay`)."""

from .loop import Replay, Tick, replay
from .predict import PREDICTIONS, PredictionError, predict, prediction_error

__all__ = [
    "PREDICTIONS",
    "PredictionError",
    "Replay",
    "Tick",
    "predict",
    "prediction_error",
    "replay",
]

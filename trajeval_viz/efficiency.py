"""Efficiency: the total travel time T_global."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .safety.zone import Array


def travel_time(
    t: ArrayLike,
    progress: ArrayLike | None = None,
    goal: float | None = None,
    v_max: float | None = None,
) -> Array:
    """T_global in s.

    Without ``progress``: the duration of the track, ``t[-1] - t[0]``.
    With ``progress`` (arc length along the path, m, shape (..., T)) and
    ``goal`` (m): the time from ``t[0]`` until the goal is first reached
    (linear interpolation between samples). A track that does not reach it
    gets the continuous penalty ``t[-1] - t[0] + (goal - progress[-1]) / v_max``.
    """
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size < 1:
        raise ValueError(f"travel_time: t must be a non-empty 1-D array, got shape {t.shape}")
    duration = t[-1] - t[0]
    if progress is None:
        return np.asarray(duration)
    if goal is None or v_max is None or not v_max > 0:
        raise ValueError("travel_time: progress needs goal and v_max > 0")
    s = np.asarray(progress, dtype=np.float64)
    if s.shape[-1:] != t.shape:
        raise ValueError(f"travel_time: progress has {s.shape[-1:]} samples, t has {t.size}")
    reached = s >= goal
    k = np.argmax(reached, axis=-1)
    any_reached = reached.any(axis=-1)
    k0 = np.maximum(k - 1, 0)
    s0 = np.take_along_axis(s, k0[..., None], -1)[..., 0]
    s1 = np.take_along_axis(s, k[..., None], -1)[..., 0]
    ds = np.where(s1 > s0, s1 - s0, 1.0)
    frac = np.where(k > 0, np.clip((goal - s0) / ds, 0.0, 1.0), 0.0)
    t_hit = t[k0] + frac * (t[k] - t[k0]) - t[0]
    penalty = duration + (goal - s[..., -1]) / v_max
    return np.where(any_reached, t_hit, penalty)

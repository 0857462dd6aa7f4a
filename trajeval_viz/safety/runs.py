"""Reductions over the runs of a flat batch (pairs one after the other, points'
candidate segments, ...): each run's extreme and where it is first reached."""

from __future__ import annotations

import numpy as np


def run_starts(group: np.ndarray) -> np.ndarray:
    """Where each run of equal consecutive values of ``group`` (n,) begins."""
    edge = np.empty(group.size, dtype=bool)
    edge[:1] = True
    np.not_equal(group[1:], group[:-1], out=edge[1:])
    return np.flatnonzero(edge)


def first_extreme(
    value: np.ndarray, starts: np.ndarray, ufunc: np.ufunc = np.minimum
) -> tuple[np.ndarray, np.ndarray]:
    """Each run's extreme (``ufunc``: np.minimum, np.maximum, or np.fmin to skip
    NaN) of ``value`` (n,), the runs beginning at ``starts`` (ascending, the first
    0), and the index of the first value equal to it per run; a run whose extreme
    is NaN has no index (the second array is then shorter)."""
    ext = ufunc.reduceat(value, starts)
    run = np.repeat(np.arange(starts.size), np.diff(np.append(starts, value.size)))
    hit = np.flatnonzero(value == ext[run])
    return ext, hit[run_starts(run[hit])]

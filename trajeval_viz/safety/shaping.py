"""The safety shaping function beta and the safety criterion C_safe."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..limits import MAX_EXPONENT  # exp() saturates there: a huge overlap, a finite cost
from .zone import Array


def check_shape_params(M: float, p: float, alpha: float | None = None) -> None:
    """A ValueError unless the shaping parameters M, p (and alpha, when given) are > 0."""
    if not M > 0:
        raise ValueError(f"beta/psi parameter M must be > 0, got {M}")
    if not p > 0:
        raise ValueError(f"beta/psi parameter p must be > 0, got {p}")
    if alpha is not None and not alpha > 0:
        raise ValueError(f"beta parameter alpha must be > 0, got {alpha}")


def reject_nan(name: str, x: Array) -> None:
    """A ValueError naming ``name`` and the first index where x is NaN (inf is allowed:
    an infinite gap or overlap has a defined limit)."""
    bad = np.isnan(x)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} is NaN at index {index}")


def beta(x: ArrayLike, M: float = 1.0, p: float = 5.0, alpha: float = 0.5) -> Array:
    """Shaping of the interaction value x (m^2 if > 0, -m if <= 0), dimensionless.

    ``M * (1 - p x / (M alpha))^(-alpha)`` for x <= 0 (decays to 0 as the gap
    grows), ``M * exp(p x / M)`` for x > 0. Continuous with value M and slope p
    at 0 from both sides.
    """
    check_shape_params(M, p, alpha)
    x = np.asarray(x, dtype=np.float64)
    reject_nan("beta: x", x)
    neg = np.minimum(x, 0.0)
    pos = np.maximum(x, 0.0)
    gap_part = M * (1.0 - p * neg / (M * alpha)) ** (-alpha)
    overlap_part = M * np.exp(np.minimum(p * pos / M, MAX_EXPONENT))
    return np.where(x <= 0, gap_part, overlap_part)


def c_safe(
    int_values: ArrayLike, M: float = 1.0, p: float = 5.0, alpha: float = 0.5, axis: int = -1
) -> Array:
    """C_safe = beta(max_t Int(t)) over ``axis`` (time), keeping the other axes."""
    values = np.asarray(int_values, dtype=np.float64)
    if values.ndim == 0:  # one value: C_safe = beta(Int)
        values = values[None]
    if values.size == 0 or values.shape[axis] == 0:
        raise ValueError("c_safe needs at least one Int(t) value")
    if not np.isfinite(values).all():
        raise ValueError("c_safe: Int(t) contains NaN or inf")
    return beta(values.max(axis=axis), M, p, alpha)

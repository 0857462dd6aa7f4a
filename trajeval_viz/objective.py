"""The penalized objective Q = w1*T_global + w2*C_safe + psi(C_longi) + psi(C_lat)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .safety.shaping import _MAX_EXPONENT, _check_shape_params, reject_nan
from .safety.zone import Array


def psi(x: ArrayLike, M: float = 1.0, p: float = 5.0) -> Array:
    """Exterior penalty of a constraint value x (<= 0 satisfied): 0 for x < 0,
    ``(exp(M p x) - 1) / M`` for x >= 0 (slope p at 0+)."""
    _check_shape_params(M, p)
    x = np.asarray(x, dtype=np.float64)
    reject_nan("psi: x", x)
    grown = np.expm1(np.minimum(M * p * np.maximum(x, 0.0), _MAX_EXPONENT)) / M
    return np.where(x < 0, 0.0, grown)


@dataclass(frozen=True)
class Objective:
    """Q and its four terms (arrays of the broadcast input shape)."""

    q: Array
    time_term: Array  # w1 * T_global
    safety_term: Array  # w2 * C_safe
    longi_penalty: Array  # psi(C_longi)
    lat_penalty: Array  # psi(C_lat)

    def components(self) -> dict[str, Array]:
        return {
            "time": self.time_term,
            "safety": self.safety_term,
            "comfort_long": self.longi_penalty,
            "comfort_lat": self.lat_penalty,
        }


def objective(
    t_global: ArrayLike,
    c_safe: ArrayLike,
    c_longi: ArrayLike,
    c_lat: ArrayLike,
    w1: float = 1.0,
    w2: float = 1.0,
    psi_M: float = 1.0,
    psi_p: float = 5.0,
) -> Objective:
    """Q = w1*T_global + w2*C_safe + psi(C_longi) + psi(C_lat), with every term."""
    if w1 < 0 or w2 < 0:
        raise ValueError(f"weights must be >= 0, got w1={w1}, w2={w2}")
    inputs = {"t_global": t_global, "c_safe": c_safe, "c_longi": c_longi, "c_lat": c_lat}
    for name, value in inputs.items():
        reject_nan(f"objective: {name}", np.asarray(value, dtype=np.float64))
    time_term = w1 * np.asarray(t_global, dtype=np.float64)
    safety_term = w2 * np.asarray(c_safe, dtype=np.float64)
    longi, lat = psi(c_longi, psi_M, psi_p), psi(c_lat, psi_M, psi_p)
    return Objective(time_term + safety_term + longi + lat, time_term, safety_term, longi, lat)

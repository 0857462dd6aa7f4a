"""The penalized objective Q = w1*T_global + w2*C_safe + psi(C_longi) + psi(C_lat)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .limits import MAX_EXPONENT
from .safety.shaping import check_shape_params, reject_nan
from .safety.zone import Array


def psi(x: ArrayLike, M: float = 1.0, p: float = 5.0) -> Array:
    """Exterior penalty of a constraint value x (<= 0 satisfied): 0 for x < 0,
    ``(exp(M p x) - 1) / M`` for x >= 0 (slope p at 0+)."""
    check_shape_params(M, p)
    x = np.asarray(x, dtype=np.float64)
    reject_nan("psi: x", x)
    grown = np.expm1(np.minimum(M * p * np.maximum(x, 0.0), MAX_EXPONENT)) / M
    return np.where(x < 0, 0.0, grown)


@dataclass(frozen=True)
class Term:
    """One of Q's four terms, as every view names it (its colour:
    ``palette.TERM_COLORS[key]``).

    key: its key (``Objective.components``, recording paths, colours); field:
    the :class:`Objective` field that holds it; name: what it weighs, in words;
    symbol: its formula; short: the formula in a sum (``Q = w1·T + ...``).
    """

    key: str
    field: str
    name: str
    symbol: str
    short: str

    def of(self, objective: Objective) -> Array:
        """This term's values in ``objective``."""
        return getattr(objective, self.field)

    @property
    def title(self) -> str:
        """Name and formula, e.g. ``Safety (w2·C_safe)``; a formula that ends in its
        own parenthesis is not put in another, ``Lateral comfort ψ(C_lat)``."""
        formula = self.symbol if self.symbol.endswith(")") else f"({self.symbol})"
        return f"{self.name} {formula}"

    @property
    def ascii(self) -> str:
        """``short`` in ASCII, as the command line prints it: ``w1*T``, ``psi(C_lat)``."""
        return self.short.replace("·", "*").replace("ψ", "psi")


TERMS = (
    Term("time", "time_term", "Travel time", "w1·T_global", "w1·T"),
    Term("safety", "safety_term", "Safety", "w2·C_safe", "w2·C_safe"),
    Term("comfort_long", "longi_penalty", "Longitudinal comfort", "ψ(C_longi)", "ψ(C_longi)"),
    Term("comfort_lat", "lat_penalty", "Lateral comfort", "ψ(C_lat)", "ψ(C_lat)"),
)
TERM_BY_KEY = {t.key: t for t in TERMS}


@dataclass(frozen=True)
class Objective:
    """Q and its four terms (arrays of the broadcast input shape)."""

    q: Array
    time_term: Array  # w1 * T_global
    safety_term: Array  # w2 * C_safe
    longi_penalty: Array  # psi(C_longi)
    lat_penalty: Array  # psi(C_lat)

    def components(self) -> dict[str, Array]:
        """The four terms by key (``TERMS``)."""
        return {t.key: t.of(self) for t in TERMS}

    def term_texts(self, form: Callable[[float], str], plain: bool = False) -> list[str]:
        """Each term of a scalar Q as ``short value`` (``w1·T 13.25``; ASCII when
        ``plain``), the value formatted by ``form``."""
        return [f"{t.ascii if plain else t.short} {form(float(t.of(self)))}" for t in TERMS]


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

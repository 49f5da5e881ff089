"""Whether a path function has a zero level set at all (internal; a scenario's path must have one).

A desired path is the zero set φ⁻¹(0); ``"1"`` or ``"x**2 + y**2 + 1"`` have none, and a field built on
them has no path to converge to. :func:`zero_set_problem` refuses such a φ only on evidence: φ has one
strict sign at every sample point (the origin and 16 + 2n directions at the radii 0.5 … 10⁹)
*and* Newton descents of ±φ (:func:`~gvfield.geometry.level_surfaces.newton_descent`, towards the other
sign) from the origin and ±eⱼ, ±5eⱼ all stop at critical points (∇φ = 0, or a local minimum of ±φ
that a Newton step would not leave) where φ keeps that sign. A descent that reaches the other sign, or
stops elsewhere, leaves φ accepted.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import GvfieldError
from ..geometry.level_surfaces import Signed, directions, newton_descent
from ..model.implicit import nonfinite_allowed

__all__ = ["zero_set_problem"]

_RADII = (
    0.5,
    2.0,
    10.0,
    100.0,
    1e3,
    1e4,
    1e6,
    1e9,
)  # far out too: a flat φ (a huge ellipse) changes sign there


def _samples(n: int) -> np.ndarray:
    """The origin and ``directions(n, 16)`` at each of :data:`_RADII`: ``(1 + 8(16 + 2n), n)``."""
    rays = directions(n, 16)
    return np.vstack([np.zeros((1, n)), *(r * rays for r in _RADII)])


def _critical(phi: Any, x: np.ndarray) -> bool:
    """Whether x is a critical point of φ: ∇φ = 0 (‖∇φ‖ ≤ 10⁻⁹), or a local minimum that Newton's step
    would not leave (the Hessian positive definite, ‖H⁻¹∇φ‖ ≤ 10⁻⁶ (1 + ‖x‖))."""
    g = np.asarray(phi.gradient(x, 0.0), dtype=float)
    if not np.all(np.isfinite(g)):
        return False
    if float(np.linalg.norm(g)) <= 1e-9:
        return True
    try:
        factor = np.linalg.cholesky(np.asarray(phi.hessian(x, 0.0), dtype=float))
    except np.linalg.LinAlgError:
        return False
    step = np.linalg.solve(factor.T, np.linalg.solve(factor, g))
    return bool(np.all(np.isfinite(step)) and np.linalg.norm(step) <= 1e-6 * (1.0 + np.linalg.norm(x)))


def zero_set_problem(phi: Any) -> str | None:
    """Why φ has no zero level set (one line), or None when φ = 0 was found or could not be ruled out
    (also when φ cannot be evaluated: that is reported where φ is used)."""
    try:
        return _problem(phi)
    except (GvfieldError, ArithmeticError, ValueError):
        return None


def _problem(phi: Any) -> str | None:
    n = phi.dim
    with nonfinite_allowed(), np.errstate(all="ignore"):
        values = np.asarray(phi.value(_samples(n), 0.0), dtype=float)
        finite = values[np.isfinite(values)]
        if not finite.size or (finite.min() <= 0.0 <= finite.max()):
            return None
        sign = 1.0 if finite.min() > 0.0 else -1.0
        signed = Signed(phi, sign)
        seeds = [np.zeros(n), *(s * np.eye(n)[k] for s in (1.0, -1.0, 5.0, -5.0) for k in range(n))]
        lowest = None
        for seed in seeds:
            x, f = newton_descent(signed, seed)
            if not np.isfinite(f) or f <= 0.0:
                return None
            if not _critical(signed, x):
                return None
            if lowest is None or f < lowest[1]:
                lowest = (x, f)
    x, f = lowest
    point = ", ".join(f"{c:.4g}" for c in x)
    word, extreme = ("positive", "lowest") if sign > 0 else ("negative", "highest")
    return (
        f"must have a zero level set (the desired path is φ = 0), but φ is {word} at every point tried: at "
        f"{len(values)} sample points out to radius {_RADII[-1]:g}, and descents from {len(seeds)} starts "
        f"stop at critical points of φ (the {extreme} value found is {sign * f:.6g} at ({point}))"
    )

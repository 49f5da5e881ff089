"""Predictor–corrector continuation of a curve {φ₁ = L₁, …, φₘ = Lₘ} in ℝⁿ, m = n − 1.

The curve is followed along its unit tangent τ = ⊗(∇φ₁, …, ∇φₘ)/‖⊗‖ (E∇φ/‖∇φ‖ in the plane, counter-
clockwise around {φ < L}): a step h along τ, then Gauss–Newton back onto the curve with the minimum-norm
update ξ ← ξ − Jᵀ(JJᵀ)⁻¹(φ(ξ) − L), J = [∇φᵢᵀ] (for one function ξ − (φ − L)∇φ/‖∇φ‖²), to round-off.
The step adapts so that τ turns by at most the given angle per step and the corrector stays close to
the prediction. Used by :mod:`gvfield.geometry.level_curves` (planar level curves) and
:mod:`gvfield.geometry.space_curves` (paths in ℝⁿ).

Of the package's curve types, two live here: :class:`CurveEquations`, the equations being continued (with
the tracing tolerances; not a curve's points), and :class:`Polyline`, what a traced curve offers. The
traced curves themselves are :class:`~gvfield.geometry.level_curves.LevelCurve` (planar) and
:class:`~gvfield.geometry.space_curves.SpaceCurve` (ℝⁿ); a path given as an intersection of
hypersurfaces, the model's object, is a :class:`~gvfield.model.curve_path.CurvePath`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.cross_product import cross
from ..model.implicit import ImplicitFunction, nonfinite_allowed
from .compiled_tracing_distance import segment_distances

__all__ = [
    "MAX_POINTS",
    "NEWTON_STEPS",
    "CurveEquations",
    "Polyline",
    "march",
    "polyline_distance",
    "polyline_segments",
    "project_onto",
]

#: The most vertices of one march (a longer curve is refused).
MAX_POINTS = 200_000
#: The most Gauss–Newton steps of the corrector.
NEWTON_STEPS = 12


@dataclass(frozen=True)
class CurveEquations:
    """The equations {φ₁ = L₁, …, φₘ = Lₘ} (at time t) of a curve being continued, how closely to follow
    it and where to stop.

    Attributes
    ----------
    functions, levels
        φ₁, …, φₘ and L ``(m,)``.
    t
        The time at which the functions are evaluated.
    max_step, cos_angle, tol
        The longest step; the cosine of the largest turn of the tangent per step; the largest residual
        ‖φ(ξ) − L‖∞ of a vertex.
    inside
        Whether a point ``(n,)`` lies in the search box (the continuation stops at the first outside).
    """

    functions: Sequence[ImplicitFunction]
    levels: np.ndarray
    t: float
    max_step: float
    cos_angle: float
    tol: float
    inside: Callable[[np.ndarray], bool]

    def residual(self, x: np.ndarray) -> np.ndarray:
        """φ(x) − L, ``(m,)``, at one point ``(n,)``."""
        return np.array([float(f.value(x, self.t)) for f in self.functions]) - self.levels

    def gradients(self, x: np.ndarray) -> np.ndarray:
        """J = [∇φᵢᵀ], ``(m, n)``, at one point ``(n,)``."""
        return np.stack([f.gradient(x, self.t) for f in self.functions])

    def tangent(self, x: np.ndarray) -> np.ndarray | None:
        """The unit tangent ⊗(∇φ₁, …)/‖⊗‖ at x, or None where the gradients are dependent."""
        w = cross(self.gradients(x))
        norm = float(np.linalg.norm(w))
        if not norm > 0.0 or not np.isfinite(norm):
            return None
        return w / norm


@nonfinite_allowed()
def project_onto(curve: CurveEquations, x: np.ndarray) -> np.ndarray | None:
    """Gauss–Newton (minimum-norm steps) from x to the curve; None if it fails to reach ``tol``."""
    y = np.array(x, dtype=float)
    for _ in range(NEWTON_STEPS):
        r = curve.residual(y)
        if np.max(np.abs(r)) <= curve.tol:
            return y
        j = curve.gradients(y)
        try:
            step = j.T @ np.linalg.solve(j @ j.T, r)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(step)):
            return None
        y = y - step
    return y if np.max(np.abs(curve.residual(y))) <= curve.tol else None


@nonfinite_allowed()
def march(
    curve: CurveEquations, start: np.ndarray, sign: float, critical: Callable[[np.ndarray], None]
) -> tuple:
    """Follow the curve from ``start`` along sign·τ until it closes or leaves ``inside``.

    Returns ``(points, closed)``: the list of vertices (the first outside point last for an open
    curve). ``critical(x)`` is called (and must raise) where the curve cannot be followed.
    """
    tau0 = curve.tangent(start)
    if tau0 is None:
        critical(start)
    tau0 = sign * tau0
    x, tau, h = start, tau0, curve.max_step / 4
    points, walked = [start], 0.0
    while len(points) < MAX_POINTS:
        ahead = start - x
        gap = float(np.linalg.norm(ahead))
        if walked > 2 * gap and gap <= h and ahead @ tau >= 0.8 * gap and tau @ tau0 > 0.5:
            return points, True
        step = _step(curve, x, tau, h, sign)
        if step is None:
            h /= 2
            if h < 1e-9 * curve.max_step:
                critical(x)
            continue
        y, tau = step
        if not curve.inside(y):
            points.append(y)
            return points, False
        if walked > 2 * h and _passes(start, x, y):
            return points, True
        walked += float(np.linalg.norm(y - x))
        points.append(y)
        x, h = y, min(1.5 * h, curve.max_step)
    raise ParameterError("levels", f"a curve of fewer than {MAX_POINTS} vertices", curve.levels.tolist())


def _passes(start: np.ndarray, x: np.ndarray, y: np.ndarray) -> bool:
    """Whether the segment x → y passes (within a tenth of its length) over ``start``."""
    d = y - x
    dd = float(d @ d)
    s = float((start - x) @ d) / dd
    return 0.0 <= s <= 1.0 and float(np.linalg.norm(start - x - s * d)) <= 0.1 * np.sqrt(dd)


def _step(curve: CurveEquations, x: np.ndarray, tau: np.ndarray, h: float, sign: float) -> tuple | None:
    """Predictor x + hτ, corrector onto the curve; None if it fails, lands far away or turns too much."""
    predicted = x + h * tau
    y = project_onto(curve, predicted)
    if y is None:
        return None
    new_tau = curve.tangent(y)
    if new_tau is None or float(np.linalg.norm(y - predicted)) > 0.3 * h:
        return None
    new_tau = sign * new_tau
    return (y, new_tau) if new_tau @ tau >= curve.cos_angle else None


def polyline_segments(points: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Start and end points of a polyline's segments, each ``(k, n)`` (the closing one included)."""
    end = np.roll(points, -1, axis=0) if closed else points[1:]
    return (points if closed else points[:-1]), end


def polyline_distance(
    points: np.ndarray, closed: bool, query: np.ndarray, *, backend: str = "compiled"
) -> np.ndarray:
    """Distance ``(...)`` from the points ``query`` ``(..., n)`` to a polyline with vertices ``(m, n)``.

    ``backend``: ``"compiled"`` (:func:`~gvfield.geometry.compiled_tracing_distance.segment_distances`)
    or ``"numpy"`` (the reference, vectorized in chunks of 256 points); the same distances to round-off.
    """
    validation.choice("backend", backend, ("compiled", "numpy"))
    flat = query.reshape(-1, query.shape[-1])
    a, b = polyline_segments(points, closed)
    if backend == "compiled" and len(a):
        return segment_distances(points, closed, flat).reshape(query.shape[:-1])
    d = b - a
    dd = np.maximum(np.sum(d * d, axis=-1), np.finfo(float).tiny)
    out = np.empty(len(flat))
    for start in range(0, len(flat), 256):
        q = flat[start : start + 256, None, :] - a
        s = np.clip(np.sum(q * d, axis=-1) / dd, 0.0, 1.0)
        out[start : start + 256] = np.min(np.linalg.norm(q - s[..., None] * d, axis=-1), axis=-1)
    return out.reshape(query.shape[:-1])


class Polyline:
    """What a traced curve with ``points`` ``(m, n)`` and ``closed`` offers: segments, length, distance.

    A mixin of :class:`~gvfield.geometry.level_curves.LevelCurve` and
    :class:`~gvfield.geometry.space_curves.SpaceCurve`.
    """

    points: np.ndarray
    closed: bool

    @property
    def segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and end points of the segments, each ``(k, n)`` (the closing one included)."""
        return polyline_segments(self.points, self.closed)

    @property
    def length(self) -> float:
        """The length of the polyline."""
        a, b = self.segments
        return float(np.sum(np.linalg.norm(b - a, axis=-1)))

    def distance(self, points: Any) -> np.ndarray:
        """Distance ``(...)`` from points ``(..., n)`` to the polyline."""
        return polyline_distance(self.points, self.closed, validation.points(points, self.points.shape[-1]))

"""The zeros of a function along a traced curve, and the intersections of a traced curve with a level.

A traced curve is a planar :class:`~gvfield.geometry.level_curves.LevelCurve` or a
:class:`~gvfield.geometry.space_curves.SpaceCurve` in ℝⁿ — anything with ``points`` ``(m, n)``,
``closed``, ``project``, and (for :func:`curve_intersections`) the ``functions``, ``levels`` and time ``t``
whose levels define it.

:func:`zeros_along` finds every zero of a function g along the curve: each sign change of g between
consecutive vertices, and each pair of zeros hidden between vertices of equal sign (a local minimum of
|g| over the vertices whose refined minimum along the curve has the other sign, e.g. a near-tangency),
each refined on the curve itself. :func:`curve_intersections` uses it for the points of
{f = L₁} ∩ {g = L₂}, refined by Newton's method on (f − L₁, g − L₂) = 0. Completeness holds when g has at
most one extremum per polyline segment along the curve (the tracers' ``max_step`` bounds the segments).

>>> from gvfield import circle, line
>>> from gvfield.geometry.level_curves import trace_level
>>> (curve,) = trace_level(circle((0, 0), 1), 0.0, [(-2, 2), (-2, 2)])
>>> np.round(curve_intersections(curve, line((0, 0), (1, 0))), 12) + 0.0
array([[ 1.,  0.],
       [-1.,  0.]])
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.implicit import ImplicitFunction, nonfinite_allowed

__all__ = ["bounded_minimum", "bracketed_root", "curve_intersections", "zeros_along"]

_NEWTON = 12  # steps of Newton's method refining an intersection


@nonfinite_allowed()
def zeros_along(curve: Any, function: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Every point of the curve where ``function`` (points ``(m, n)`` → ``(m,)``) vanishes, ``(k, n)``.

    ``curve`` is a traced curve, a :class:`~gvfield.geometry.level_curves.LevelCurve` or a
    :class:`~gvfield.geometry.space_curves.SpaceCurve` (anything with ``points``, ``closed`` and ``project``).

    Sign changes between consecutive vertices are refined by Brent's method along the curve (each
    trial point projected onto the level); at a local minimum of |g| over the vertices without a
    sign change, the minimum of sign(g)·g along the two neighbouring segments is found, and a
    crossing pair (or a touching point, where it is 0) is refined on either side. In curve order.
    """
    pts = curve.points
    m = len(pts)
    values = np.asarray(function(pts), dtype=float)
    if values.shape != (m,) or not np.all(np.isfinite(values)):
        raise ParameterError(
            "function", "finite values of shape (m,) at the curve's m vertices", values.shape
        )
    count = m if curve.closed else m - 1

    def at(j: int, u: float) -> np.ndarray:
        """The curve point at u ∈ [−1, 1] around vertex j (linear on the segments, then projected)."""
        k = (j + (1 if u >= 0 else -1)) % m
        return curve.project(pts[j] + abs(u) * (pts[k] - pts[j]))

    def g(j: int, u: float) -> float:
        return float(function(at(j, u)[None])[0])

    found: list[tuple[float, np.ndarray]] = []
    for j in range(count):
        k = (j + 1) % m
        if (values[j] > 0.0) != (values[k] > 0.0):
            u = bracketed_root(lambda u, j=j: g(j, u), 0.0, 1.0)
            found.append((j + u, at(j, u)))
    for j in range(m) if curve.closed else range(1, m - 1):
        found += _hidden_pair(j, values, m, at, g)
    return _ordered(found, curve, m)


def _hidden_pair(j: int, values: np.ndarray, m: int, at: Callable, g: Callable) -> list:
    before, here, after = values[(j - 1) % m], values[j], values[(j + 1) % m]
    sign = 1.0 if here > 0.0 else -1.0
    if sign * before <= 0 or sign * after <= 0 or not (abs(here) < abs(before) and abs(here) <= abs(after)):
        return []
    u0, lowest = bounded_minimum(lambda u: sign * g(j, u), -1.0, 1.0)
    touch = 1e-10 * max(abs(before), abs(after))
    if lowest > touch:
        return []
    if lowest >= -touch:
        return [(j + u0, at(j, u0))]
    roots = [bracketed_root(lambda u: g(j, u), a, b) for a, b in ((-1.0, u0), (u0, 1.0))]
    return [(j + u, at(j, u)) for u in roots]


def bracketed_root(g: Callable[[float], float], a: float, b: float, xtol: float = 1e-15) -> float:
    """A zero of ``g`` in [a, b], where g(a) and g(b) differ in sign (or one is 0), by the Illinois method.

    Regula falsi whose retained end's value is halved when the same end is retained twice in a row
    (superlinear, order ≈ 1.44, and the bracket always holds a sign change); it stops when g vanishes,
    the bracket is shorter than ``xtol`` + 4ε|x|, or after 200 steps (a secant point that falls outside the
    open bracket, by rounding, is replaced by the midpoint). Returns the end of the bracket with the
    smaller |g| (as scaled by the method).
    """
    fa, fb = g(a), g(b)
    if fa == 0.0 or fb == 0.0:
        return a if fa == 0.0 else b
    if (fa > 0.0) == (fb > 0.0):
        raise ParameterError("g", "values of opposite signs at the ends of the bracket", (fa, fb))
    side = 0
    for _ in range(200):
        if abs(b - a) <= xtol + 4e-16 * max(abs(a), abs(b)):
            break
        x = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < x < max(a, b)):
            x = 0.5 * (a + b)
        fx = g(x)
        if fx == 0.0:
            return x
        if (fx > 0.0) == (fb > 0.0):
            b, fb = x, fx
            fa = 0.5 * fa if side == -1 else fa
            side = -1
        else:
            a, fa = x, fx
            fb = 0.5 * fb if side == 1 else fb
            side = 1
    return a if abs(fa) < abs(fb) else b


def bounded_minimum(f: Callable[[float], float], a: float, b: float, xatol: float = 1e-12) -> tuple:
    """(u, f(u)): a local minimum of ``f`` on [a, b] by Brent's method (golden sections and parabolic
    interpolation, R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 5; the
    tolerance as scipy's ``minimize_scalar(method="bounded")``: √ε |u| + ``xatol``/3).

    Converges superlinearly on a smooth minimum and never slower than golden-section search; at most
    500 values of f.
    """
    golden = 0.5 * (3.0 - math.sqrt(5.0))
    sqrt_eps = math.sqrt(2.2e-16)
    x = w = v = a + golden * (b - a)
    fx = fw = fv = f(x)
    d = e = 0.0
    for _ in range(500):
        m = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(x) + xatol / 3.0
        tol2 = 2.0 * tol1
        if abs(x - m) <= tol2 - 0.5 * (b - a):
            break
        d, e = _brent_step(x, w, v, fx, fw, fv, a, b, m, d, e, tol1, golden)
        u = x + (d if abs(d) >= tol1 else math.copysign(tol1, d))
        fu = f(u)
        if fu <= fx:
            a, b = (a, x) if u < x else (x, b)
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            a, b = (u, b) if u < x else (a, u)
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v in (x, w):
                v, fv = u, fu
    return x, fx


def _brent_step(
    x: float, w: float, v: float, fx: float, fw: float, fv: float, a: float, b: float, m: float,
    d: float, e: float, tol1: float, golden: float,
) -> tuple[float, float]:  # fmt: skip
    """Brent's next step d (and the step before last, e): the parabola through (v, w, x) when it falls
    inside the bracket and shrinks faster than half the step before last, else a golden section."""
    if abs(e) > tol1:
        r = (x - w) * (fx - fv)
        q = (x - v) * (fx - fw)
        p = (x - v) * q - (x - w) * r
        q = 2.0 * (q - r)
        p, q = (-p, q) if q > 0.0 else (p, -q)
        if abs(p) < abs(0.5 * q * e) and q * (a - x) < p < q * (b - x):
            u = x + p / q
            if u - a < 2.0 * tol1 or b - u < 2.0 * tol1:
                return (tol1 if x < m else -tol1), d
            return p / q, d
    e = (b - x) if x < m else (a - x)
    return golden * e, e


def _ordered(found: list, curve: Any, m: int) -> np.ndarray:
    """Sort by position along the curve and merge duplicates (a zero exactly at a vertex)."""
    found.sort(key=lambda item: item[0] % m)
    scale = 1e-9 * max(1.0, float(np.max(np.abs(curve.points))))
    points: list[np.ndarray] = []
    for _, point in found:
        distinct = (
            not points or min(np.linalg.norm(point - points[-1]), np.linalg.norm(point - points[0])) > scale
        )
        if distinct:
            points.append(point)
    return np.array(points).reshape(-1, curve.points.shape[-1])


@nonfinite_allowed()
def curve_intersections(curve: Any, other: ImplicitFunction, level: float = 0.0) -> np.ndarray:
    """The points of the curve {f₁ = L₁, …} where ``other`` g = L, ``(k, n)``, in curve order.

    ``curve`` is a planar :class:`~gvfield.geometry.level_curves.LevelCurve` or a
    :class:`~gvfield.geometry.space_curves.SpaceCurve` in ℝⁿ.
    Each zero of g − L along the curve (:func:`zeros_along`) is refined by Newton's method on the
    square system F(ξ) = (f₁(ξ) − L₁, …, g(ξ) − L) = 0 with ∂F/∂ξ = [∇f₁ᵀ; …; ∇gᵀ] (kept unrefined if
    Newton does not improve it, e.g. at a tangency).
    """
    target = validation.finite_float("level", level)
    zeros = zeros_along(curve, lambda p: other.value(p, curve.t) - target)
    refined = [_newton_pair(curve, other, target, z) for z in zeros]
    return np.array(refined).reshape(-1, curve.points.shape[-1])


def _newton_pair(curve: Any, other: ImplicitFunction, target: float, x: np.ndarray) -> np.ndarray:
    functions, levels = (*curve.functions, other), np.append(curve.levels, target)

    def residual(y: np.ndarray) -> np.ndarray:
        return np.array([float(f.value(y, curve.t)) for f in functions]) - levels

    best, best_norm = x, float(np.max(np.abs(residual(x))))
    y = x
    for _ in range(_NEWTON):
        jac = np.stack([f.gradient(y, curve.t) for f in functions])
        try:
            y = y - np.linalg.solve(jac, residual(y))
        except np.linalg.LinAlgError:
            break
        norm = float(np.max(np.abs(residual(y))))
        if not np.all(np.isfinite(y)) or np.linalg.norm(y - x) > 1e-6 * (1.0 + np.linalg.norm(x)):
            break
        if norm < best_norm:
            best, best_norm = y, norm
        if norm == 0.0:
            break
    return best

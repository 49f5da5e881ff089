"""Level curves {φ = L} of a planar function as polylines, and the zeros of a function along them.

:func:`trace_level` finds every component of {ξ : φ(ξ) = L} in a search box: the sign changes of
φ − L on a grid seed the components, and each component is followed by predictor–corrector
continuation (:mod:`gvfield.geometry.continuation`) — a step h along the unit tangent τ = E∇φ/‖∇φ‖
(counter-clockwise around {φ < L}), then Newton's method back onto the level,
ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖², to round-off — with the step adapted so that τ turns by at most
``max_angle`` per step. A component that leaves the box is returned
open, clipped at the box.

:func:`zeros_along` finds every zero of a function g along a traced curve: each sign change of g
between consecutive vertices, and each pair of zeros hidden between vertices of equal sign (a local
minimum of |g| over the vertices whose refined minimum along the curve has the other sign, e.g. a
near-tangency), each refined on the curve itself. :func:`curve_intersections` uses it for the points
of {f = L₁} ∩ {g = L₂}, refined by Newton's method on (f − L₁, g − L₂) = 0.

Completeness holds when no component is smaller than a grid cell or closer than a quarter cell to
another, and g has at most one extremum per polyline segment along the curve (``max_step`` bounds
the segments).

>>> from gvfield import circle
>>> (curve,) = trace_level(circle((0, 0), 1), 0.0, (-2, 2, -2, 2))
>>> curve.closed, round(curve.area, 3)
(True, 3.141)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize, minimize_scalar

from .. import validation
from ..errors import ParameterError
from ..model.implicit import ImplicitFunction
from .continuation import Curve, Polyline, march

__all__ = [
    "LevelCurve",
    "closed_levels",
    "curve_intersections",
    "lowest_point",
    "project",
    "sublevel_box",
    "trace_level",
    "zeros_along",
]

_NEWTON = 12


@dataclass(frozen=True, eq=False)
class LevelCurve(Polyline):
    """One component of a level set {φ = level}: a polyline whose vertices lie on the level.

    Attributes
    ----------
    points
        The vertices, ``(m, 2)``, in the direction of E∇φ (counter-clockwise around {φ < level});
        a closed curve does not repeat its first vertex.
    level
        L.
    closed
        False if the component leaves the search box (then it ends at its first vertex outside).
    phi
        The function φ.
    t
        The time at which φ was traced.
    """

    points: np.ndarray
    level: float
    closed: bool
    phi: ImplicitFunction = field(repr=False)
    t: float = 0.0

    def __post_init__(self) -> None:
        points = np.array(self.points, dtype=float)
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    @property
    def functions(self) -> tuple[ImplicitFunction, ...]:
        """(φ,): the functions whose levels define the curve (see
        :class:`~gvfield.geometry.space_curves.SpaceCurve`)."""
        return (self.phi,)

    @property
    def levels(self) -> np.ndarray:
        """(L,)."""
        return np.array([self.level])

    @property
    def area(self) -> float:
        """The signed area enclosed (shoelace formula; > 0 counter-clockwise). 0 for an open curve."""
        if not self.closed:
            return 0.0
        x, y = self.points.T
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    def contains(self, points: Any) -> np.ndarray:
        """Mask ``(...)`` of the points ``(..., 2)`` inside the closed polyline (even–odd rule)."""
        p = validation.points(points, 2)
        a, b = self.segments
        px, py = p[..., None, 0], p[..., None, 1]
        straddles = (a[:, 1] > py) != (b[:, 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross_x = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        return np.sum(straddles & (px < cross_x), axis=-1) % 2 == 1

    def project(self, points: Any) -> np.ndarray:
        """Points ``(..., 2)`` moved onto the level along ∇φ (Newton's method, to round-off)."""
        return project(self.phi, points, self.level, self.t)


def project(phi: ImplicitFunction, points: Any, level: float, t: float = 0.0) -> np.ndarray:
    """Newton's method ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖² on points ``(..., 2)``; returns ``(..., 2)``."""
    x = np.array(points, dtype=float)
    for _ in range(_NEWTON):
        residual = phi.value(x, t) - level
        g = phi.gradient(x, t)
        with np.errstate(all="ignore"):
            step = (residual / np.sum(g * g, axis=-1))[..., None] * g
        x = np.where(np.isfinite(step), x - step, x)
        if np.all(np.abs(step) <= 1e-15 * (1.0 + np.abs(x))):
            break
    return x


def trace_level(
    phi: ImplicitFunction,
    level: float,
    box: Sequence[float],
    *,
    t: float = 0.0,
    resolution: int = 128,
    max_step: float | None = None,
    max_angle: float = 0.05,
    tol: float = 1e-12,
) -> tuple[LevelCurve, ...]:
    """Every component of {ξ : φ(ξ, t) = level} met in ``box = (x_min, x_max, y_min, y_max)``.

    Parameters
    ----------
    phi
        A planar implicit function.
    level
        L.
    box
        The search box.
    resolution
        Grid cells per side for seeding; a component smaller than a cell can be missed.
    max_step
        The longest polyline segment (default: the box's smaller side / 64).
    max_angle
        The largest turn of the tangent per segment (radians).
    tol
        |φ − L| at every vertex is at most ``tol``·(1 + |L|).

    Returns
    -------
    tuple of LevelCurve
        The components in the order found; an open one ends at its first vertices outside the box.

    Raises
    ------
    ParameterError
        For a bad argument, or where the curve cannot be followed because ∇φ vanishes on it (at a
        crossing of a critical level, such as a figure-eight, it may instead pass straight through).
    """
    spec = _Spec.make(phi, level, box, t, resolution, max_step, max_angle, tol)
    seeds = _seeds(spec)
    curves: list[LevelCurve] = []
    covered = np.zeros(len(seeds), dtype=bool)
    for index in range(len(seeds)):
        if covered[index]:
            continue
        curve = _trace_component(spec, seeds[index])
        curves.append(curve)
        covered |= curve.distance(seeds) <= 0.25 * spec.cell
    return tuple(curves)


@dataclass(frozen=True)
class _Spec:
    phi: ImplicitFunction
    level: float
    box: tuple[float, float, float, float]
    t: float
    resolution: int
    max_step: float
    cos_angle: float
    tol: float

    @property
    def cell(self) -> float:
        x0, x1, y0, y1 = self.box
        return min(x1 - x0, y1 - y0) / self.resolution

    @staticmethod
    def make(phi, level, box, t, resolution, max_step, max_angle, tol) -> _Spec:
        if not isinstance(phi, ImplicitFunction) or phi.dim != 2:
            raise ParameterError("phi", "a planar implicit function", phi)
        b = validation.vector("box", box, 4)
        if not (b[0] < b[1] and b[2] < b[3]):
            raise ParameterError("box", "(x_min, x_max, y_min, y_max) with x_min < x_max, y_min < y_max", box)
        if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 8:
            raise ParameterError("resolution", "an integer >= 8", resolution)
        angle = validation.positive_float("max_angle", max_angle)
        if angle > 0.5:
            raise ParameterError("max_angle", "at most 0.5 (radians)", max_angle)
        side = min(b[1] - b[0], b[3] - b[2])
        step = side / 64 if max_step is None else validation.positive_float("max_step", max_step)
        level = validation.finite_float("level", level)
        accuracy = validation.positive_float("tol", tol) * (1.0 + abs(level))
        return _Spec(
            phi, level, b, validation.finite_float("t", t), resolution, step, math.cos(angle), accuracy
        )

    def inside(self, x: np.ndarray) -> bool:
        return self.box[0] <= x[0] <= self.box[1] and self.box[2] <= x[1] <= self.box[3]


def _seeds(spec: _Spec) -> np.ndarray:
    """Points of the level near every sign change of φ − L along the grid's edges, ``(k, 2)``."""
    x0, x1, y0, y1 = spec.box
    n = spec.resolution + 1
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1)
    values = spec.phi.value(grid, spec.t) - spec.level
    if not np.all(np.isfinite(values)):
        raise ParameterError("phi", "finite on the search box", f"non-finite values in {spec.box}")
    above = values > 0.0
    found = []
    for axis in (0, 1):
        a = [slice(None), slice(None)]
        b = [slice(None), slice(None)]
        a[axis], b[axis] = slice(None, -1), slice(1, None)
        change = above[tuple(a)] != above[tuple(b)]
        va, vb = values[tuple(a)][change], values[tuple(b)][change]
        pa, pb = grid[tuple(a)][change], grid[tuple(b)][change]
        found.append(pa + (va / (va - vb))[:, None] * (pb - pa))
    seeds = np.concatenate(found)
    if len(seeds) == 0:
        return seeds
    moved = project(spec.phi, seeds, spec.level, spec.t)
    ok = np.abs(spec.phi.value(moved, spec.t) - spec.level) <= spec.tol
    ok &= np.hypot(*(moved - seeds).T) <= 2 * spec.cell
    ok &= np.array([spec.inside(m) for m in moved], dtype=bool)
    return moved[ok]


def _trace_component(spec: _Spec, seed: np.ndarray) -> LevelCurve:
    curve = Curve(
        (spec.phi,), np.array([spec.level]), spec.t, spec.max_step, spec.cos_angle, spec.tol, spec.inside
    )

    def critical(x: np.ndarray) -> None:
        _critical(spec, x)

    forward, closed = march(curve, seed, 1.0, critical)
    if closed:
        return LevelCurve(np.array(forward), spec.level, True, spec.phi, spec.t)
    backward, _ = march(curve, seed, -1.0, critical)
    points = np.array(backward[:0:-1] + forward)
    return LevelCurve(points, spec.level, False, spec.phi, spec.t)


def _critical(spec: _Spec, x: np.ndarray) -> None:
    raise ParameterError(
        "level",
        "a regular value of φ (the level curve cannot be followed near "
        f"{np.round(x, 6).tolist()}: ∇φ vanishes or the curve turns too fast there)",
        spec.level,
    )


def zeros_along(curve: Any, function: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Every point of the curve where ``function`` (points ``(m, n)`` → ``(m,)``) vanishes, ``(k, n)``.

    ``curve`` is a :class:`LevelCurve` or a :class:`~gvfield.geometry.space_curves.SpaceCurve` (anything with
    ``points``, ``closed`` and ``project``).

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
            u = brentq(lambda u, j=j: g(j, u), 0.0, 1.0, xtol=1e-15)
            found.append((j + u, at(j, u)))
    for j in range(m) if curve.closed else range(1, m - 1):
        found += _hidden_pair(j, values, m, at, g)
    return _ordered(found, curve, m)


def _hidden_pair(j: int, values: np.ndarray, m: int, at: Callable, g: Callable) -> list:
    before, here, after = values[(j - 1) % m], values[j], values[(j + 1) % m]
    sign = 1.0 if here > 0.0 else -1.0
    if sign * before <= 0 or sign * after <= 0 or not (abs(here) < abs(before) and abs(here) <= abs(after)):
        return []
    best = minimize_scalar(
        lambda u: sign * g(j, u), bounds=(-1.0, 1.0), method="bounded", options={"xatol": 1e-12}
    )
    u0, lowest = float(best.x), float(best.fun)
    touch = 1e-10 * max(abs(before), abs(after))
    if lowest > touch:
        return []
    if lowest >= -touch:
        return [(j + u0, at(j, u0))]
    roots = [brentq(lambda u: g(j, u), a, b, xtol=1e-15) for a, b in ((-1.0, u0), (u0, 1.0))]
    return [(j + u, at(j, u)) for u in roots]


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


def curve_intersections(curve: Any, other: ImplicitFunction, level: float = 0.0) -> np.ndarray:
    """The points of the curve {f₁ = L₁, …} where ``other`` g = L, ``(k, n)``, in curve order.

    ``curve`` is a planar :class:`LevelCurve` or a :class:`~gvfield.geometry.space_curves.SpaceCurve` in ℝⁿ.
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


def closed_levels(
    phi: ImplicitFunction, level: float, box: Sequence[float], *, t: float = 0.0, attempts: int = 6
) -> tuple[tuple[LevelCurve, ...], tuple[float, ...]]:
    """The components of {φ = level}, tracing in ``box`` grown twofold until none leaves it.

    Returns the (closed) curves and the box used; raises :class:`ParameterError` if a component is
    still open after ``attempts`` enlargements (an unbounded level set).
    """
    b = validation.vector("box", box, 4)
    for _ in range(attempts):
        curves = trace_level(phi, level, b, t=t)
        if all(c.closed for c in curves):
            return curves, b
        cx, cy, wx, wy = (b[0] + b[1]) / 2, (b[2] + b[3]) / 2, b[1] - b[0], b[3] - b[2]
        b = (cx - wx, cx + wx, cy - wy, cy + wy)
    raise ParameterError("level", f"a level whose set {{φ = level}} is bounded (traced up to {b})", level)


def lowest_point(phi: ImplicitFunction, *, t: float = 0.0) -> np.ndarray:
    """A local minimum of φ, the lowest reached from the origin and the points ±1, ±5 on the axes."""
    seeds = [np.zeros(2), *(s * np.eye(2)[k] for s in (1.0, -1.0, 5.0, -5.0) for k in (0, 1))]

    def value(x: np.ndarray) -> float:
        return float(phi.value(x, t))

    with np.errstate(all="ignore"):
        found = [minimize(value, s, jac=lambda x: phi.gradient(x, t)) for s in seeds]
    return min((r for r in found if np.isfinite(r.fun)), key=lambda r: r.fun).x


def sublevel_box(
    phi: ImplicitFunction, level: float = 0.0, *, t: float = 0.0, start: Any = None
) -> tuple[float, ...]:
    """A box ``(x_min, x_max, y_min, y_max)`` around the bounded component of {φ < level} at ``start``.

    From ``start`` (default :func:`lowest_point`), rays in 64 directions are followed out to their
    first point with φ ≥ level; the box of those points is enlarged by a quarter of its size on every
    side (:func:`closed_levels` grows it further if a component leaves it).
    """
    centre = lowest_point(phi, t=t) if start is None else np.asarray(start, dtype=float)
    if not float(phi.value(centre, t)) < level:
        raise ParameterError("phi", f"below {level} somewhere (no point with φ < {level} found)", phi)
    angles = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    radii = 1e-3 * 1.1 ** np.arange(170)
    rays = centre + radii[:, None, None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    above = phi.value(rays, t) >= level
    if not np.all(above.any(axis=0)):
        raise ParameterError("phi", f"above {level} far away (the set {{φ < {level}}} must be bounded)", phi)
    ends = rays[np.argmax(above, axis=0), np.arange(len(angles))]
    low, high = ends.min(axis=0), ends.max(axis=0)
    pad = 0.25 * np.max(high - low)
    return (low[0] - pad, high[0] + pad, low[1] - pad, high[1] + pad)

"""Level curves {φ = L} of a planar function, traced as polylines.

:func:`trace_level` finds every component of {ξ : φ(ξ) = L} in a search box ``bounds`` ``(2, 2)``: the
sign changes of φ − L on a grid seed the components, and each component is followed by predictor–corrector
continuation (:mod:`gvfield.geometry.continuation`) — a step h along the unit tangent τ = E∇φ/‖∇φ‖
(counter-clockwise around {φ < L}), then Newton's method back onto the level,
ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖², to round-off — with the step adapted so that τ turns by at most
``max_angle`` per step. A component that leaves the box is returned open, clipped at the box. The
continuation runs compiled, on φ's kernel part (:mod:`gvfield.geometry.compiled_tracing`), or in NumPy
(``backend="numpy"``, the reference): the same vertices to round-off. Within a :func:`shared_traces` block
(a whole :func:`gvfield.verify.checks.check`) each level set is traced once. :func:`closed_levels` grows
the box until no component leaves it, :func:`sublevel_bounds` finds a box around a bounded sublevel set.
The result, a :class:`LevelCurve`, is a traced curve (a polyline); the zeros of a function along it and its
intersections with another level are in :mod:`gvfield.geometry.curve_zeros`.

Completeness holds when no component is smaller than a grid cell or closer than a quarter cell to
another.

>>> from gvfield import circle
>>> (curve,) = trace_level(circle((0, 0), 1), 0.0, [(-2, 2), (-2, 2)])
>>> curve.closed, round(curve.area, 3)
(True, 3.141)
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.implicit import ImplicitFunction, nonfinite_allowed
from .compiled_tracing import CRITICAL, TOO_LONG, CompiledLevel, compiled_level, trace_component
from .continuation import MAX_POINTS, CurveEquations, Polyline, march
from .level_surfaces import lowest_point
from .points import checked_bounds

__all__ = [
    "BACKENDS",
    "LevelCurve",
    "closed_levels",
    "project",
    "shared_result",
    "shared_traces",
    "sublevel_bounds",
    "trace_level",
]

_NEWTON = 12  # steps of Newton's method onto the level
#: How :func:`trace_level` follows a component: compiled (:mod:`gvfield.geometry.compiled_tracing`, where
#: φ has a kernel part) or in NumPy (:func:`gvfield.geometry.continuation.march`, the reference).
BACKENDS = ("compiled", "numpy")
#: The results shared within the active :func:`shared_traces` block, by key (φ's identity, arguments).
_SHARED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("gvfield_shared_traces", default=None)


@dataclass(frozen=True, eq=False)
class LevelCurve(Polyline):
    """One component of a planar level set {φ = level}, traced: a polyline whose vertices lie on the level.

    The traced counterpart in the plane of :class:`~gvfield.geometry.space_curves.SpaceCurve` (a path
    curve in ℝⁿ); the equations followed while tracing are a
    :class:`~gvfield.geometry.continuation.CurveEquations`.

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


@nonfinite_allowed()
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


@nonfinite_allowed()
def trace_level(
    phi: ImplicitFunction,
    level: float,
    bounds: Any,
    *,
    t: float = 0.0,
    resolution: int = 128,
    max_step: float | None = None,
    max_angle: float = 0.05,
    tol: float = 1e-12,
    backend: str = "compiled",
) -> tuple[LevelCurve, ...]:
    """Every component of {ξ : φ(ξ, t) = level} met in the search box ``bounds``.

    Parameters
    ----------
    phi
        A planar implicit function.
    level
        L.
    bounds
        The search box ``(2, 2)``: ((x_min, x_max), (y_min, y_max))
        (:func:`~gvfield.geometry.points.checked_bounds`).
    resolution
        Grid cells per side for seeding; a component smaller than a cell can be missed.
    max_step
        The longest polyline segment (default: the box's smaller side / 64).
    max_angle
        The largest turn of the tangent per segment (radians).
    tol
        |φ − L| at every vertex is at most ``tol``·(1 + |L|).
    backend
        ``"compiled"`` (the continuation in numba on φ's kernel part,
        :mod:`~gvfield.geometry.compiled_tracing`; NumPy for a function without one) or ``"numpy"`` (the
        reference, :func:`~gvfield.geometry.continuation.march`): the same vertices to round-off.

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
    spec = _Spec.make(phi, level, bounds, t, resolution, max_step, max_angle, tol)
    validation.choice("backend", backend, BACKENDS)
    key = ("trace_level", id(phi), spec.level, spec.t, spec.bounds.tobytes(), resolution, spec.max_step)
    key += (max_angle, tol, backend)
    return shared_result(key, lambda: _trace(spec, backend), phi)


def _trace(spec: _Spec, backend: str) -> tuple[LevelCurve, ...]:
    compiled = compiled_level(spec.phi) if backend == "compiled" else None
    seeds = _seeds(spec)
    curves: list[LevelCurve] = []
    covered = np.zeros(len(seeds), dtype=bool)
    for index in range(len(seeds)):
        if covered[index]:
            continue
        curve = _trace_component(spec, seeds[index], compiled)
        curves.append(curve)
        covered |= curve.distance(seeds) <= 0.25 * spec.cell
    return tuple(curves)


@contextlib.contextmanager
def shared_traces() -> Iterator[None]:
    """Within the block, :func:`trace_level` (and so :func:`closed_levels`) traces each level set once: a
    second call with the same function (the same object), level, time, box and options returns the curves
    (or raises the error) of the first. Other work keyed so can share the block (:func:`shared_result`).

    The memo lives as long as the outermost block (nested blocks share it) and only in this thread or
    task; outside every block nothing is kept. :func:`gvfield.verify.check` runs in one, so that the
    boundaries its checks share are traced once per check.
    """
    if _SHARED.get() is not None:
        yield
        return
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)


def shared_result(key: tuple, compute: Callable[[], Any], *pinned: object) -> Any:
    """``compute()``; within a :func:`shared_traces` block, the result (or the :class:`ParameterError`) of
    its first call with this ``key``.

    ``key`` must identify the result; objects that it names by ``id`` are passed as ``pinned``: the block
    holds them, so their ids are not reused while it lasts.
    """
    memo = _SHARED.get()
    if memo is None:
        return compute()
    if key not in memo:
        try:
            memo[key] = (pinned, compute(), None)
        except ParameterError as error:
            memo[key] = (pinned, None, error)
    _, result, error = memo[key]
    if error is not None:
        raise error
    return result


@dataclass(frozen=True)
class _Spec:
    """The validated arguments of :func:`trace_level`."""

    phi: ImplicitFunction
    level: float
    bounds: np.ndarray
    t: float
    resolution: int
    max_step: float
    cos_angle: float
    tol: float

    @property
    def cell(self) -> float:
        (x0, x1), (y0, y1) = self.bounds
        return min(x1 - x0, y1 - y0) / self.resolution

    @staticmethod
    def make(phi, level, bounds, t, resolution, max_step, max_angle, tol) -> _Spec:
        if not isinstance(phi, ImplicitFunction) or phi.dim != 2:
            raise ParameterError("phi", "a planar implicit function", phi)
        b = checked_bounds(bounds, 2)
        if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 8:
            raise ParameterError("resolution", "an integer >= 8", resolution)
        angle = validation.positive_float("max_angle", max_angle)
        if angle > 0.5:
            raise ParameterError("max_angle", "at most 0.5 (radians)", max_angle)
        side = min(b[0, 1] - b[0, 0], b[1, 1] - b[1, 0])
        step = side / 64 if max_step is None else validation.positive_float("max_step", max_step)
        level = validation.finite_float("level", level)
        accuracy = validation.positive_float("tol", tol) * (1.0 + abs(level))
        return _Spec(
            phi, level, b, validation.finite_float("t", t), resolution, step, math.cos(angle), accuracy
        )

    def inside(self, x: np.ndarray) -> bool:
        """Whether the point ``(2,)`` lies in the closed box."""
        (x0, x1), (y0, y1) = self.bounds
        return bool(x0 <= x[0] <= x1 and y0 <= x[1] <= y1)


def _seeds(spec: _Spec) -> np.ndarray:
    """Points of the level near every sign change of φ − L along the grid's edges, ``(k, 2)``."""
    (x0, x1), (y0, y1) = spec.bounds
    n = spec.resolution + 1
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1)
    values = spec.phi.value(grid, spec.t) - spec.level
    if not np.all(np.isfinite(values)):
        raise ParameterError(
            "phi", "finite on the search box", f"non-finite values in {spec.bounds.tolist()}"
        )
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


def _trace_component(spec: _Spec, seed: np.ndarray, compiled: CompiledLevel | None) -> LevelCurve:
    if compiled is not None:
        options = (spec.max_step, spec.cos_angle, spec.tol)
        points, closed, status, where = trace_component(
            compiled, spec.level, spec.t, seed, spec.bounds, options
        )
        if status == CRITICAL:
            _critical(spec, where)
        if status == TOO_LONG:
            raise ParameterError("levels", f"a curve of fewer than {MAX_POINTS} vertices", [spec.level])
        return LevelCurve(points, spec.level, closed, spec.phi, spec.t)
    curve = CurveEquations(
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
        f"{validation.rounded(x)}: ∇φ vanishes or the curve turns too fast there)",
        spec.level,
    )


@nonfinite_allowed()
def closed_levels(
    phi: ImplicitFunction,
    level: float,
    bounds: Any,
    *,
    t: float = 0.0,
    attempts: int = 6,
    backend: str = "compiled",
) -> tuple[tuple[LevelCurve, ...], np.ndarray]:
    """The components of {φ = level}, tracing in the box ``bounds`` ``(2, 2)`` grown twofold (about its
    centre) until none leaves it.

    Returns the (closed) curves and the box used ``(2, 2)``; raises :class:`ParameterError` if a component
    is still open after ``attempts`` enlargements (an unbounded level set). ``backend``: as for
    :func:`trace_level`.
    """
    b = checked_bounds(bounds, 2)
    for _ in range(attempts):
        curves = trace_level(phi, level, b, t=t, backend=backend)
        if all(c.closed for c in curves):
            return curves, b
        centre, width = (b[:, 0] + b[:, 1]) / 2, b[:, 1] - b[:, 0]
        b = np.stack([centre - width, centre + width], axis=-1)
    raise ParameterError(
        "level", f"a level whose set {{φ = level}} is bounded (traced up to {b.tolist()})", level
    )


@nonfinite_allowed()
def sublevel_bounds(
    phi: ImplicitFunction, level: float = 0.0, *, t: float = 0.0, start: Any = None
) -> np.ndarray:
    """A box ``(2, 2)`` (``bounds``) around the bounded component of {φ < level} at ``start``.

    From ``start`` (default :func:`~gvfield.geometry.level_surfaces.lowest_point`), rays in 64 directions
    are followed out to their first point with φ ≥ level; the box of those points is enlarged by a quarter
    of its size on every side (:func:`closed_levels` grows it further if a component leaves it).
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
    return np.stack([low - pad, high + pad], axis=-1)

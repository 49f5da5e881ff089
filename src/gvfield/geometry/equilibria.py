"""Equilibria of guiding vector fields, their types, and Poincaré indices (the paper's Section IV analysis).

- :class:`Equilibrium`: a point, the eigenvalues of the field's Jacobian there and the type they give.
- :func:`find_equilibria`: every equilibrium of a composite field in its mixed areas — where, by the
  paper's argument, S = Z and χ̂_P = −χ̂_R, so on the level l₂c/(l₁+l₂) — found both by that structure
  (seeds where χ_P and χ_Rᵢ are nearly opposite on 𝓔ᵢ) and by a search that does not depend on it (a
  seeded grid with Newton's method on χ_c = 0 and the exact Jacobian, vectorized over the seeds); and the
  singular sets of χ_P and of every χ_Rᵢ (zeros of the raw fields: the critical points of φ and φᵢ in
  the plane), typed by the raw field's Jacobian. Deduplicated. :func:`mixed_equilibria`: the former only.
- :func:`poincare_index`: the winding number of a planar field along a closed curve, refined
  adaptively so that no turn is missed.

>>> from gvfield.paper import simulation2
>>> sorted(e.kind for e in find_equilibria(simulation2()) if e.region == "mixed")
['saddle', 'saddle', 'stable node']
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.composite import CompositeField, Region

__all__ = ["KINDS", "Equilibrium", "classify", "find_equilibria", "mixed_equilibria", "poincare_index"]

#: The types of an equilibrium, from the eigenvalues of the Jacobian.
KINDS = ("saddle", "stable node", "unstable node", "stable focus", "unstable focus", "center", "degenerate")
_REGIONS = {Region.OUTSIDE: "outside", Region.MIXED: "mixed", Region.REPULSIVE: "repulsive"}


def classify(eigenvalues: np.ndarray) -> str:
    """The type of an equilibrium from the eigenvalues of its Jacobian (any dimension).

    A zero real part (relative to the largest eigenvalue, 1e-9) is degenerate unless every real part is
    zero with non-zero imaginary parts (a center); real parts of both signs make a saddle; otherwise the
    common sign gives stable/unstable, and a complex pair makes it a focus, else a node.
    """
    eig = np.asarray(eigenvalues, dtype=complex)
    zero = 1e-9 * max(1.0, float(np.max(np.abs(eig))))
    real, imag = eig.real, eig.imag
    if np.all(np.abs(real) <= zero) and np.all(np.abs(imag) > zero):
        return "center"
    if np.any(np.abs(real) <= zero):
        return "degenerate"
    if np.any(real > 0) and np.any(real < 0):
        return "saddle"
    focus = np.any(np.abs(imag) > zero)
    return ("stable " if real[0] < 0 else "unstable ") + ("focus" if focus else "node")


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """An equilibrium (or a singular point) of a field, with its type.

    Attributes
    ----------
    point
        ``(n,)``.
    eigenvalues
        Of the Jacobian there (of the composite field; of the raw field χ_P or χ_Rᵢ at a singular point).
    kind
        One of :data:`KINDS`.
    obstacle
        The obstacle whose mixed area (or whose χ_Rᵢ singular set) holds it; None for the path's own
        singular points.
    region
        ``"mixed"``, ``"repulsive"`` or ``"outside"`` (where the point lies), or None if not known.
    singular
        True for a zero of a raw field χ_P or χ_Rᵢ (where the normalized field is undefined), False for a
        zero of the composite field.
    """

    point: np.ndarray
    eigenvalues: np.ndarray
    kind: str
    obstacle: int | None = None
    region: str | None = None
    singular: bool = False

    def __post_init__(self) -> None:
        for name in ("point", "eigenvalues"):
            array = np.array(getattr(self, name))
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def classify(cls, point: np.ndarray, jacobian: np.ndarray, **where: Any) -> Equilibrium:
        """The equilibrium at ``point`` typed by the eigenvalues of ``jacobian`` ``(n, n)``."""
        eig = np.linalg.eigvals(np.asarray(jacobian, dtype=float))
        return cls(np.array(point, dtype=float), eig, classify(eig), **where)

    def as_dict(self) -> dict:
        """JSON-ready: kind, point, eigenvalues (``[re, im]`` pairs), obstacle, region, singular."""
        return {
            "kind": self.kind,
            "point": self.point.tolist(),
            "eigenvalues": [
                [float(v.real), float(v.imag)] for v in np.asarray(self.eigenvalues, dtype=complex)
            ],
            "obstacle": self.obstacle,
            "region": self.region,
            "singular": self.singular,
        }

    @property
    def stable(self) -> bool:
        """Whether every eigenvalue has a negative real part (a stable node or focus)."""
        return self.kind in ("stable node", "stable focus")


# -- the search -------------------------------------------------------------------------------
def find_equilibria(
    field: CompositeField, bounds: Any = None, *, t: float = 0.0, resolution: int | None = None
) -> list[Equilibrium]:
    """All equilibria of the composite field in its mixed areas, and the singular points of χ_P and χ_Rᵢ.

    Parameters
    ----------
    field
        A :class:`~gvfield.model.composite.CompositeField` (any dimension; at time ``t`` if an obstacle
    moves). bounds
        The search box ``(n, 2)`` of (low, high) per coordinate; default: the obstacles' reactive areas
        enlarged by half their size (needed when there is no obstacle).
    resolution
        Seeds per side of the grid (default 64 in the plane, 20 in ℝ³, 10 beyond).

    Returns
    -------
    list of Equilibrium
        The mixed-area equilibria (``singular=False``, ``region="mixed"``), then the singular points
        (``singular=True``) inside ``bounds``, each a zero of its field to round-off.
    """
    if not isinstance(field, CompositeField):
        raise ParameterError("field", "a CompositeField", type(field).__name__)
    time = validation.finite_float("t", t)
    box = _bounds(field, bounds, time)
    size = float(np.max(box[:, 1] - box[:, 0]))
    n = field.dim
    count = resolution if resolution is not None else (64 if n == 2 else 20 if n == 3 else 10)
    if isinstance(count, bool) or not isinstance(count, int) or count < 4:
        raise ParameterError("resolution", "an integer ≥ 4", resolution)
    grid = _grid(box, count)
    found = _mixed_equilibria(field, grid, time, size)
    found += _singular_points(field, grid, time, size)
    return found


def mixed_equilibria(field: CompositeField) -> list[Equilibrium]:
    """The equilibria of χ_c in its mixed areas: :func:`find_equilibria` without the singular points of
    χ_P and χ_Rᵢ (Simulation II's two saddles and its stable node, as the demo's figures mark them).

    Parameters
    ----------
    field
        A :class:`~gvfield.model.composite.CompositeField` (searched at t = 0 in the default box).

    Returns
    -------
    list of Equilibrium
        The equilibria with ``singular=False``, in the order :func:`find_equilibria` gives them.
    """
    return [e for e in find_equilibria(field) if not e.singular]


def _bounds(field: CompositeField, bounds: Any, t: float) -> np.ndarray:
    n = field.dim
    if bounds is not None:
        try:
            box = np.asarray(bounds, dtype=float).reshape(n, 2)
        except (TypeError, ValueError):
            box = None
        if box is None or not np.all(np.isfinite(box)) or not np.all(box[:, 0] < box[:, 1]):
            raise ParameterError(
                "bounds", f"finite (low, high) pairs, low < high, for the {n} coordinates", bounds
            )
        return box
    if not field.obstacles:
        raise ParameterError(
            "bounds", "given for a field without obstacles (no reactive area to search)", None
        )
    from ..switching.spatial import lowest_point_nd, sample_level

    boxes = []
    for obstacle in field.obstacles:
        phi = AtTime(obstacle.reactive, t)
        points = sample_level(phi, 0.0, lowest_point_nd(phi), 200).points
        low, high = points.min(axis=0), points.max(axis=0)
        pad = 0.5 * (high - low)
        boxes.append(np.stack([low - pad, high + pad], axis=-1))
    stacked = np.stack(boxes)
    return np.stack([stacked[:, :, 0].min(axis=0), stacked[:, :, 1].max(axis=0)], axis=-1)


@dataclass(frozen=True)
class AtTime:
    """φ(·, t) as a function of the point only (the ray sampler; the Hessian conditions at a frozen t)."""

    phi: Any
    t: float

    @property
    def dim(self) -> int:
        return self.phi.dim

    def value(self, points: Any) -> np.ndarray:
        return self.phi.value(points, self.t)

    def gradient(self, points: Any) -> np.ndarray:
        return self.phi.gradient(points, self.t)

    def hessian(self, points: Any) -> np.ndarray:
        return self.phi.hessian(points, self.t)


def _grid(box: np.ndarray, count: int) -> np.ndarray:
    axes = [np.linspace(low, high, count) for low, high in box]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(box))


def _newton(function: Any, seeds: np.ndarray, reach: float, steps: int = 60) -> np.ndarray:
    """Newton's method on F = 0 from every seed at once; the converged points (‖F‖∞ ≤ 1e-12·(1 + ‖J‖))."""
    x = np.array(seeds, dtype=float)
    alive = np.ones(len(x), dtype=bool)
    for _ in range(steps):
        value, jac = function(x)
        with np.errstate(all="ignore"):
            ok = np.all(np.isfinite(value), axis=-1) & np.all(np.isfinite(jac), axis=(-2, -1))
            ok &= np.abs(np.linalg.det(jac)) > 1e-300
            step = np.zeros_like(x)
            if np.any(ok):
                step[ok] = np.linalg.solve(jac[ok], value[ok][..., None])[..., 0]
        alive &= ok & np.all(np.isfinite(step), axis=-1)
        x = np.where(alive[:, None], x - step, x)
        alive &= np.linalg.norm(x - seeds, axis=-1) <= reach
    value, jac = function(x)
    with np.errstate(all="ignore"):
        scale = 1.0 + np.max(np.abs(jac), axis=(-2, -1))
        converged = alive & (np.max(np.abs(value), axis=-1) <= 1e-12 * scale)
    return x[converged]


def _unique(points: np.ndarray, distance: float) -> list[np.ndarray]:
    kept: list[np.ndarray] = []
    for p in points:
        if all(np.linalg.norm(p - q) > distance for q in kept):
            kept.append(p)
    return kept


def _mixed_equilibria(field: CompositeField, grid: np.ndarray, t: float, size: float) -> list[Equilibrium]:
    """Zeros of χ_c in the mixed areas: Newton from the grid points in a mixed area and from the points of
    the grid closest to 𝓔ᵢ where χ_P and χ_Rᵢ are nearly opposite (the paper's structure)."""
    regions = field.regions(grid, t)
    mixed = regions.kind == Region.MIXED
    seeds = [grid[mixed], *(_on_equal_level(field, i, t) for i in range(len(field.obstacles)))]
    for i, obstacle in enumerate(field.obstacles):
        inside = grid[mixed & (regions.obstacle == i)]
        if len(inside):
            a = field.path_field(inside)
            b = obstacle.field(inside, t)
            with np.errstate(all="ignore"):
                cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
            seeds.append(inside[np.nan_to_num(cosine, nan=1.0) < -0.5])

    def composite(x: np.ndarray) -> tuple:
        return field.value_and_jacobian(x, t, on_singular="nan", backend="numpy")

    points = _newton(composite, np.concatenate(seeds), reach=0.25 * size)
    result = []
    for point in _unique(points, 1e-7 * size):
        where = field.regions(point[None], t)
        if where.kind[0] != Region.MIXED:
            continue
        jac = field.jacobian(point, t, backend="numpy")
        result.append(Equilibrium.classify(point, jac, obstacle=int(where.obstacle[0]), region="mixed"))
    return result


def _on_equal_level(field: CompositeField, i: int, t: float) -> np.ndarray:
    """Seeds on 𝓔ᵢ where χ_P and χ_Rᵢ are opposite: in the plane the zeros of χ_P × χ_Rᵢ along the traced
    level curves with χ_P·χ_Rᵢ < 0; in ℝⁿ the points of a ray sample of 𝓔ᵢ where cos(χ_P, χ_Rᵢ) < −0.9."""
    from ..switching.spatial import lowest_point_nd, sample_level
    from .level_curves import closed_levels, sublevel_box, zeros_along

    obstacle, level = field.obstacles[i], field.equal_levels[i]
    path, reactive = field.path_field, obstacle.field
    try:
        if field.dim == 2:
            phi = AtTime(obstacle.reactive, t) if obstacle.moving else obstacle.reactive
            curves, _ = closed_levels(
                obstacle.reactive, level, sublevel_box(obstacle.reactive, level, t=t), t=t
            )

            def cross(p: np.ndarray) -> np.ndarray:
                a, b = path(p), reactive(p, t)
                return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

            zeros = [z for c in curves for z in zeros_along(c, cross)]
            return np.array([z for z in zeros if path(z) @ reactive(z, t) < 0.0]).reshape(-1, 2)
        phi = AtTime(obstacle.reactive, t)
        surface = sample_level(phi, level, lowest_point_nd(obstacle.reactive), 2000).points
    except ParameterError:
        return np.zeros((0, field.dim))
    a, b = path(surface), reactive(surface, t)
    with np.errstate(all="ignore"):
        cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    return surface[np.nan_to_num(cosine, nan=1.0) < -0.9]


def _singular_points(field: CompositeField, grid: np.ndarray, t: float, size: float) -> list[Equilibrium]:
    """Zeros of the raw fields χ_P and χ_Rᵢ inside the box, typed by the raw field's Jacobian."""
    sources: list[tuple[Any, int | None]] = [(field.path_field, None)]
    sources += [(o.field, i) for i, o in enumerate(field.obstacles)]
    result = []
    low, high = grid.min(axis=0), grid.max(axis=0)
    for source, index in sources:

        def raw(x: np.ndarray, source: Any = source) -> tuple:
            vector, jac, _, _ = source.evaluate(x, t, jacobian=True)
            return vector, jac

        points = _newton(raw, grid, reach=0.25 * size)
        points = points[np.all((points >= low) & (points <= high), axis=-1)]
        for point in _unique(points, 1e-7 * size):
            _, jac = raw(point[None])
            where = field.regions(point[None], t)
            region = _REGIONS[Region(int(where.kind[0]))]
            result.append(Equilibrium.classify(point, jac[0], obstacle=index, region=region, singular=True))
    return result


# -- indices ---------------------------------------------------------------------------------
def poincare_index(field: Any, curve: Any, *, t: float = 0.0, max_turn: float = math.pi / 8) -> int:
    """The Poincaré index (winding number) of a planar field along a closed curve.

    Parameters
    ----------
    field
        A planar :class:`~gvfield.model.composite.CompositeField`, or a callable ``points (m, 2) → (m, 2)``.
    curve
        A closed polyline ``(m, 2)`` (the last vertex is joined to the first) or a closed
        :class:`~gvfield.geometry.level_curves.LevelCurve` (new vertices are then projected onto its level).
    max_turn
        Segments are split until the field turns by less than this between consecutive vertices.

    Returns
    -------
    int
        (1/2π) ∮ dθ, θ the angle of the field.

    Raises
    ------
    ParameterError
        If the curve passes through or next to an equilibrium (the field is tiny, or keeps turning fast
        after refinement, on it), or is not closed.
    """
    evaluate = _planar_field(field, t)
    points, project = _closed_polyline(curve)
    vectors = evaluate(points)
    scale = float(np.median(np.linalg.norm(vectors, axis=-1)))
    total = 0.0
    for a, b, va, vb in zip(
        points, np.roll(points, -1, axis=0), vectors, np.roll(vectors, -1, axis=0), strict=True
    ):
        total += _turn(evaluate, project, a, b, va, vb, max_turn, scale, 0)
    index = total / (2 * math.pi)
    if abs(index - round(index)) > 1e-6:
        raise ParameterError("curve", "a closed curve along which the field's turn can be resolved", index)
    return round(index)


def _planar_field(field: Any, t: float) -> Any:
    if isinstance(field, CompositeField):
        if field.dim != 2:
            raise ParameterError(
                "field", "a planar field (the Poincaré index is defined in the plane)", field.dim
            )
        return lambda p: field(p, t, on_singular="nan", backend="numpy")
    if callable(field):
        return lambda p: np.asarray(field(p), dtype=float)
    raise ParameterError(
        "field", "a planar CompositeField or a callable points → vectors", type(field).__name__
    )


def _closed_polyline(curve: Any) -> tuple[np.ndarray, Any]:
    if hasattr(curve, "points") and hasattr(curve, "project"):
        if not curve.closed:
            raise ParameterError("curve", "a closed level curve", "an open one")
        return np.asarray(curve.points, dtype=float), curve.project
    points = validation.points(curve, 2, "curve")
    if points.ndim != 2 or len(points) < 3:
        raise ParameterError("curve", "a closed polyline of at least 3 vertices, shape (m, 2)", points.shape)
    return points, lambda p: p


def _turn(evaluate, project, a, b, va, vb, max_turn, scale, depth) -> float:
    """The field's turn from a to b (wrapped to (−π, π]), splitting the segment while it turns too much."""
    for v, where in ((va, a), (vb, b)):
        if not np.all(np.isfinite(v)) or np.linalg.norm(v) <= 1e-9 * scale:
            raise ParameterError(
                "curve",
                "a curve that keeps clear of the equilibria (the field vanishes on it)",
                where.tolist(),
            )
    turn = math.atan2(va[0] * vb[1] - va[1] * vb[0], va[0] * vb[0] + va[1] * vb[1])
    if abs(turn) <= max_turn:
        return turn
    if depth >= 40:
        raise ParameterError(
            "curve", "a curve that keeps clear of the equilibria (the field turns ever faster)", a.tolist()
        )
    mid = np.asarray(project(0.5 * (a + b)), dtype=float)
    vm = evaluate(mid[None])[0]
    return _turn(evaluate, project, a, mid, va, vm, max_turn, scale, depth + 1) + _turn(
        evaluate, project, mid, b, vm, vb, max_turn, scale, depth + 1
    )

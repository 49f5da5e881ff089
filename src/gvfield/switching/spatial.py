"""The switching construction in ℝⁿ, n ≥ 3 (internal to :mod:`gvfield.switching.field`).

In the plane the level sets of φᵢ are curves, traced exactly (:mod:`gvfield.geometry.level_curves`). In ℝⁿ
they are hypersurfaces, represented here by a ray sample: from an interior point o of the obstacle (a minimum
of φᵢ), rays in many directions are followed to their first point with φᵢ = L (bisection to round-off).
The sample is valid for a surface that is star-shaped about o — each ray meets it once — which is
checked on a grid of radii along every ray. With it:

- 𝓡_δ = φᵢ⁻¹(δ) must be star-shaped about o (one closed surface around the reactive area, which lies
  inside it), with φⱼ > 0 on its sample and φᵢ > δ at the interior points of the other obstacles;
- J_int = 𝓡_δ ∩ 𝓟: the path curve is traced near the obstacle
  (:func:`gvfield.geometry.space_curves.trace_curve`, seeded by Gauss–Newton from points around the obstacle)
  and its crossings with φᵢ = δ are located exactly
  (:func:`gvfield.geometry.level_curves.curve_intersections`); J_int^o keeps those with χ̂_P·N_o > 0;
- the ε_o balls are checked on a dense sample of each ball (shells × directions): φᵢ above the band
  E^ε, φⱼ > 0 for the other obstacles, χ̂_P·N_o > 0, and the balls disjoint;
- the equilibria of χ_c on 𝓔ᵢ: Newton's method on χ_c = 0 from the points of a ray sample of 𝓔ᵢ where
  χ_P and χ_Rᵢ are nearly opposite (χ̂_P = −χ̂_Rᵢ at an equilibrium in the mixed area).

These are sampled checks (like the ε_o check in the plane): a feature smaller than the sample spacing
can be missed. The paper's convergence result for the switching field (Theorem thm2) is planar; in ℝⁿ
the construction is the same and its guarantees are not claimed (see docs/nd.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize

from ..errors import ParameterError
from ..geometry.continuation import Curve, project_onto
from ..geometry.level_curves import curve_intersections
from ..geometry.space_curves import SpaceCurve, trace_curve

__all__ = [
    "GeometryND",
    "LevelSurface",
    "ball_problem_nd",
    "directions",
    "equilibria_nd",
    "exits_nd",
    "first_radius_nd",
    "geometry_nd",
    "perturbed_nd",
    "sample_level",
]

_RADII = 1e-3 * 1.08 ** np.arange(200)  # the grid of radii along each ray (1e-3 … ~4.5e3)
_EXIT_MARGIN = 1e-9


@dataclass(frozen=True, eq=False)
class LevelSurface:
    """A ray sample of a level surface {φ = level} about an interior point (n ≥ 3).

    ``points`` ``(k, n)`` lie on the surface (one per ray, in the order of ``directions``); ``star``
    says whether every ray crosses the level once on the grid of radii.
    """

    points: np.ndarray = field(repr=False)
    level: float
    origin: np.ndarray = field(repr=False)
    star: bool

    def distance(self, points: Any) -> np.ndarray:
        """Distance ``(...)`` from points ``(..., n)`` to the nearest sample point (an upper bound)."""
        p = np.asarray(points, dtype=float)
        d = np.linalg.norm(p[..., None, :] - self.points, axis=-1)
        return d.min(axis=-1)


def directions(n: int, count: int) -> np.ndarray:
    """``count`` unit vectors spread over the sphere Sⁿ⁻¹ (Fibonacci in ℝ³), plus ±eⱼ."""
    if n == 3:
        k = np.arange(count) + 0.5
        z = 1.0 - 2.0 * k / count
        angle = math.pi * (1.0 + 5.0**0.5) * k
        r = np.sqrt(1.0 - z * z)
        spread = np.stack([r * np.cos(angle), r * np.sin(angle), z], axis=-1)
    else:
        raw = np.random.default_rng(12345).normal(size=(count, n))
        spread = raw / np.linalg.norm(raw, axis=-1, keepdims=True)
    return np.vstack([spread, np.eye(n), -np.eye(n)])


def sample_level(phi: Any, level: float, origin: np.ndarray, count: int) -> LevelSurface:
    """The ray sample of {φ = level} about ``origin`` (where φ < level), ``count`` rays."""
    d = directions(len(origin), count)
    rays = origin + _RADII[:, None, None] * d  # (radii, rays, n)
    above = phi.value(rays) >= level
    if not np.all(above.any(axis=0)):
        raise ParameterError("phi", f"above {level} far away along every ray (a bounded level surface)", phi)
    first = np.argmax(above, axis=0)
    beyond = np.arange(len(_RADII))[:, None] >= first[None, :]
    star = bool(np.all(above | ~beyond))  # on the grid: once above the level, a ray stays above
    low = np.where(first > 0, _RADII[np.maximum(first - 1, 0)], 0.0)
    high = _RADII[first]
    for _ in range(60):
        mid = 0.5 * (low + high)
        up = phi.value(origin + mid[:, None] * d) >= level
        low, high = np.where(up, low, mid), np.where(up, mid, high)
    return LevelSurface(origin + high[:, None] * d, level, np.array(origin, dtype=float), star)


def lowest_point_nd(phi: Any) -> np.ndarray:
    """A local minimum of φ (the lowest from the origin and ±1, ±5 along the axes)."""
    n = phi.dim
    seeds = [np.zeros(n), *(s * np.eye(n)[k] for s in (1.0, -1.0, 5.0, -5.0) for k in range(n))]
    with np.errstate(all="ignore"):
        found = [minimize(lambda x: float(phi.value(x)), s, jac=phi.gradient) for s in seeds]
    return min((r for r in found if np.isfinite(r.fun)), key=lambda r: r.fun).x


@dataclass(frozen=True, eq=False)
class GeometryND:
    """An obstacle in ℝⁿ: its interior point, reactive-surface sample, and the path curves near it."""

    lowest: np.ndarray
    reactive: LevelSurface
    paths: tuple[SpaceCurve, ...]


def geometry_nd(composite: Any, i: int, count: int = 400) -> GeometryND:
    """Sample obstacle i's reactive surface and trace the path's components that pass near it."""
    phi = composite.obstacles[i].reactive
    lowest = lowest_point_nd(phi)
    reactive = sample_level(phi, 0.0, lowest, count)
    if not reactive.star:
        raise ParameterError(
            f"obstacles[{i}]",
            "a reactive surface star-shaped about its lowest point (the switching construction in ℝⁿ "
            "samples level surfaces along rays from it)",
            phi,
        )
    return GeometryND(lowest, reactive, _path_curves(composite.path_field, lowest, reactive))


def _path_curves(path: Any, centre: np.ndarray, reactive: LevelSurface) -> tuple[SpaceCurve, ...]:
    """The components of the path curve met by Gauss–Newton from points around the obstacle."""
    size = float(np.max(np.linalg.norm(reactive.points - centre, axis=-1)))
    box = np.stack([centre - 8 * size, centre + 8 * size], axis=-1)
    curve = Curve(tuple(path.surfaces), np.zeros(len(path.surfaces)), 0.0, 1.0, 0.5, 1e-12, lambda x: True)
    seeds = [centre + s * (p - centre) for s in (1.0, 2.0, 4.0) for p in reactive.points[::8]]
    found: list[SpaceCurve] = []
    for seed in seeds:
        point = project_onto(curve, seed)
        if point is None or np.any(point < box[:, 0]) or np.any(point > box[:, 1]):
            continue
        if any(c.distance(point) <= 1e-3 * size for c in found):
            continue
        try:
            found.append(trace_curve(path, point, box=box, max_step=size / 16))
        except ParameterError:
            continue
    return tuple(found)


def perturbed_nd(composite: Any, geometry: tuple, i: int, delta: float) -> tuple:
    """(𝓡_δ sample, "") if φᵢ = δ is one star-shaped surface clear of the others, or (None, why)."""
    phi, own = composite.obstacles[i].reactive, geometry[i]
    try:
        surface = sample_level(phi, delta, own.lowest, len(own.reactive.points) - 2 * phi.dim)
    except ParameterError as error:
        return None, f"a bounded level surface ({error.rule})"
    if not surface.star:
        return None, "a single closed surface around the reactive area (star-shaped about its lowest point)"
    for j, other in enumerate(composite.obstacles):
        if j == i:
            continue
        if (
            np.any(other.reactive.value(surface.points) <= 0.0)
            or float(phi.value(geometry[j].lowest)) <= delta
        ):
            return None, f"clear of the reactive area of obstacle {j}"
    return surface, ""


def exits_nd(composite: Any, i: int, geometry: Any, delta: float) -> tuple:
    """J_int = 𝓡_δ ∩ 𝓟, J_int^o = {q ∈ J_int : χ̂_P(q)·N_o(q) > 0} and N_o there, each ``(k, n)``."""
    phi, n = composite.obstacles[i].reactive, composite.dim
    found = [curve_intersections(c, phi, delta) for c in geometry.paths]
    crossings = _unique(np.vstack([np.zeros((0, n)), *found]))
    if not len(crossings):
        return crossings, crossings, crossings
    grad = phi.gradient(crossings)
    normals = grad / np.linalg.norm(grad, axis=-1, keepdims=True)
    chi = composite.path_field(crossings)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(chi * normals, axis=-1) / np.linalg.norm(chi, axis=-1)
    outward = np.nan_to_num(cosine) > _EXIT_MARGIN
    return crossings, crossings[outward], normals[outward]


def _unique(points: np.ndarray) -> np.ndarray:
    kept: list[np.ndarray] = []
    for p in points:
        if all(np.linalg.norm(p - q) > 1e-9 * (1.0 + np.linalg.norm(p)) for q in kept):
            kept.append(p)
    return np.array(kept).reshape(-1, points.shape[-1])


def ball_sample(radius: float, n: int) -> np.ndarray:
    """Offsets of a dense sample of the closed n-ball of ``radius``: its centre and shells × directions."""
    d = directions(n, 256 if n == 3 else 128 * (n - 2))
    shells = radius * np.arange(1, 9) / 8
    return np.vstack([np.zeros((1, n)), (shells[:, None, None] * d).reshape(-1, n)])


def ball_problem_nd(composite: Any, i: int, exits, normals, above: float, radius: float) -> str:
    """Which condition a radius breaks on the sampled balls ("" if none): disjoint, above the band
    (φᵢ > ℓ + ε), out of the other reactive areas, χ̂_P·N_o > 0."""
    phi, n = composite.obstacles[i].reactive, composite.dim
    for k, a in enumerate(exits):
        for b in exits[k + 1 :]:
            if radius >= 0.5 * np.linalg.norm(a - b):
                gap = np.linalg.norm(a - b)
                return f"below half the distance {gap:.6g} between points of J_int^o (disjoint balls)"
    for q, normal in zip(exits, normals, strict=True):
        sample = q + ball_sample(radius, n)
        at = np.round(q, 6).tolist()
        if np.min(phi.value(sample)) <= above:
            return f"small enough that the ball around {at} stays out of the band E^ε"
        for j, other in enumerate(composite.obstacles):
            if j != i and np.min(other.reactive.value(sample)) <= 0.0:
                return (
                    f"small enough that the ball around {at} stays out of the reactive area of obstacle {j}"
                )
        chi = composite.path_field(sample)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine = np.nan_to_num((chi @ normal) / np.linalg.norm(chi, axis=-1))
        if np.min(cosine) <= 0.0:
            return f"small enough that χ̂_P·N_o > 0 on the ball around {at}"
    return ""


def first_radius_nd(composite: Any, i: int, exits: np.ndarray, above: float) -> float:
    """A first trial radius: 0.9 × min(half the gaps, the first-order distances to the band)."""
    phi = composite.obstacles[i].reactive
    reach = (phi.value(exits) - above) / np.linalg.norm(phi.gradient(exits), axis=-1)
    gaps = [np.linalg.norm(a - b) for k, a in enumerate(exits) for b in exits[k + 1 :]]
    return 0.9 * float(min([*reach, *(0.5 * g for g in gaps)]))


def equilibria_nd(composite: Any, i: int, geometry: GeometryND, classify: Any) -> tuple:
    """Equilibria of χ_c on 𝓔ᵢ: Newton on χ_c = 0 from the sampled points where χ_P·χ_Rᵢ is most negative."""
    obstacle, level = composite.obstacles[i], composite.equal_levels[i]
    surface = sample_level(obstacle.reactive, level, geometry.lowest, 2000)
    a, b = composite.path_field(surface.points), obstacle.field(surface.points)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    seeds = surface.points[np.nan_to_num(cosine, nan=1.0) < -0.9]
    size = float(np.max(np.linalg.norm(surface.points - geometry.lowest, axis=-1)))
    found: list[np.ndarray] = []
    for seed in seeds:
        point = _newton(composite, seed, 0.25 * size)
        if point is None or any(np.linalg.norm(point - q) <= 1e-7 * size for q in found):
            continue
        value = float(obstacle.reactive.value(point))
        if obstacle.c < value < 0.0:
            found.append(point)
    return tuple(classify(p, composite.jacobian(p, backend="numpy")) for p in found)


def _newton(composite: Any, start: np.ndarray, reach: float) -> np.ndarray | None:
    """Newton's method on χ_c = 0 from ``start`` (None if it does not converge within ``reach``)."""
    x = np.array(start, dtype=float)
    for _ in range(30):
        value, jac = composite.value_and_jacobian(x, backend="numpy", on_singular="nan")
        if not np.all(np.isfinite(value)):
            return None
        if np.max(np.abs(value)) <= 1e-13:
            return x
        try:
            x = x - np.linalg.solve(jac, value)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(x)) or np.linalg.norm(x - start) > reach:
            return None
    return None

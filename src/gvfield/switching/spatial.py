"""The switching construction's geometry in ℝⁿ, n ≥ 3 (used by :mod:`gvfield.switching.setup`).

In the plane the level sets of φᵢ are curves, traced exactly (:mod:`gvfield.switching.planar`). In ℝⁿ
they are hypersurfaces, represented by ray samples about an interior point o of the obstacle (a minimum of
φᵢ; :mod:`gvfield.geometry.level_surfaces`), valid for a surface star-shaped about o. With them, the same
functions as in the plane:

- :func:`obstacle_geometry`: the sample of the reactive surface (star-shaped about o) and the path's
  components near the obstacle (:func:`gvfield.geometry.space_curves.trace_curve`, seeded by Gauss–Newton
  from points around the obstacle);
- :func:`perturbed_boundary`: 𝓡_δ = φᵢ⁻¹(δ) must be star-shaped about o (one closed surface around the
  reactive area, which lies inside it), with φⱼ > 0 on its sample and φᵢ > δ at the interior points of the
  other obstacles;
- :func:`find_exits`: J_int = 𝓡_δ ∩ 𝓟, the path curves' crossings with φᵢ = δ located exactly
  (:func:`gvfield.geometry.curve_zeros.curve_intersections`); J_int^o keeps those with χ̂_P·N_o > 0;
- :func:`exit_radius`: the ε_o balls checked on a dense sample of each ball (shells × directions): φᵢ
  above the band E^ε, φⱼ > 0 for the other obstacles, χ̂_P·N_o > 0, and the balls disjoint;
- :func:`equal_level_equilibria`: Newton's method on χ_c = 0 from the points of a ray sample of 𝓔ᵢ where
  χ_P and χ_Rᵢ are nearly opposite (χ̂_P = −χ̂_Rᵢ at an equilibrium in the mixed area).

These are sampled checks (like the ε_o check in the plane): a feature smaller than the sample spacing
can be missed. The paper's convergence result for the switching field (Theorem thm2) is planar; in ℝⁿ
the construction is the same and its guarantees are not claimed (see docs/nd.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.continuation import project_onto
from ..geometry.curve_zeros import curve_intersections
from ..geometry.equilibria import Equilibrium
from ..geometry.level_surfaces import LevelSurface, ball_sample, lowest_point, sample_level
from ..geometry.points import newton, unique
from ..geometry.space_curves import SpaceCurve, path_equations, trace_curve
from ..model.composite import CompositeField
from .planar import EXIT_MARGIN

__all__ = [
    "SpatialGeometry",
    "equal_level_equilibria",
    "exit_radius",
    "find_exits",
    "obstacle_geometry",
    "perturbed_boundary",
]


@dataclass(frozen=True, eq=False)
class SpatialGeometry:
    """An obstacle in ℝⁿ: its interior point, reactive-surface sample, and the path curves near it."""

    lowest: np.ndarray
    reactive: LevelSurface
    paths: tuple[SpaceCurve, ...]


def obstacle_geometry(composite: CompositeField, i: int, count: int = 400) -> SpatialGeometry:
    """Sample obstacle i's reactive surface and trace the path's components that pass near it."""
    phi = composite.obstacles[i].reactive
    lowest = lowest_point(phi)
    reactive = sample_level(phi, 0.0, lowest, count)
    if not reactive.star:
        raise ParameterError(
            f"obstacles[{i}]",
            "a reactive surface star-shaped about its lowest point (the switching construction in ℝⁿ "
            "samples level surfaces along rays from it)",
            phi,
        )
    return SpatialGeometry(lowest, reactive, _path_curves(composite.path_field, lowest, reactive))


def _path_curves(path: Any, centre: np.ndarray, reactive: LevelSurface) -> tuple[SpaceCurve, ...]:
    """The components of the path curve met by Gauss–Newton from points around the obstacle."""
    size = float(np.max(np.linalg.norm(reactive.points - centre, axis=-1)))
    box = np.stack([centre - 8 * size, centre + 8 * size], axis=-1)
    equations = path_equations(path)
    seeds = [centre + s * (p - centre) for s in (1.0, 2.0, 4.0) for p in reactive.points[::8]]
    found: list[SpaceCurve] = []
    for seed in seeds:
        point = project_onto(equations, seed)
        if point is None or np.any(point < box[:, 0]) or np.any(point > box[:, 1]):
            continue
        if any(c.distance(point) <= 1e-3 * size for c in found):
            continue
        try:
            found.append(trace_curve(path, point, bounds=box, max_step=size / 16))
        except ParameterError:
            continue
    return tuple(found)


def perturbed_boundary(composite: CompositeField, geometry: tuple, i: int, delta: float) -> tuple:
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


def find_exits(composite: CompositeField, geometry: tuple, i: int, surface: Any, delta: float) -> tuple:
    """J_int = 𝓡_δ ∩ 𝓟, J_int^o = {q ∈ J_int : χ̂_P(q)·N_o(q) > 0} and N_o there, each ``(k, n)``.

    ``surface`` (the sample of 𝓡_δ) is not needed: the crossings are located on the traced path curves.
    """
    phi, n = composite.obstacles[i].reactive, composite.dim
    found = [curve_intersections(c, phi, delta) for c in geometry[i].paths]
    stacked = np.vstack([np.zeros((0, n)), *found])
    crossings = unique(stacked, [1e-9 * (1.0 + np.linalg.norm(p)) for p in stacked])
    if not len(crossings):
        return crossings, crossings, crossings
    grad = phi.gradient(crossings)
    normals = grad / np.linalg.norm(grad, axis=-1, keepdims=True)
    chi = composite.path_field(crossings)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(chi * normals, axis=-1) / np.linalg.norm(chi, axis=-1)
    outward = np.nan_to_num(cosine) > EXIT_MARGIN
    return crossings, crossings[outward], normals[outward]


def exit_radius(
    composite: CompositeField,
    geometry: tuple,
    i: int,
    exits: np.ndarray,
    normals: np.ndarray,
    level: float,
    eps: float,
    radius: float | None,
) -> float:
    """ε_o: the given radius if it meets the conditions on the sampled balls; if None, the largest
    r₁·2⁻ᵏ that does, r₁ = 0.9 min(half the gaps between exits, the first-order distances to the band)."""
    above = level + eps
    if radius is not None:
        problem = _ball_problem(composite, i, exits, normals, above, radius)
        if problem:
            raise ParameterError(f"eps_o[{i}]", f"{problem} (obstacle {i})", radius)
        return radius
    trial = _first_radius(composite, i, exits, above)
    for _ in range(40):
        problem = _ball_problem(composite, i, exits, normals, above, trial)
        if not problem:
            return float(trial)
        trial /= 2
    raise ParameterError(
        f"eps_o[{i}]", f"a radius that can be met; the smallest tried: {problem} (obstacle {i})", trial
    )


def _ball_problem(composite: CompositeField, i: int, exits, normals, above: float, radius: float) -> str:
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
        at = validation.rounded(q)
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


def _first_radius(composite: CompositeField, i: int, exits: np.ndarray, above: float) -> float:
    """A first trial radius: 0.9 × min(half the gaps, the first-order distances to the band)."""
    phi = composite.obstacles[i].reactive
    reach = (phi.value(exits) - above) / np.linalg.norm(phi.gradient(exits), axis=-1)
    gaps = [np.linalg.norm(a - b) for k, a in enumerate(exits) for b in exits[k + 1 :]]
    return 0.9 * float(min([*reach, *(0.5 * g for g in gaps)]))


def equal_level_equilibria(
    composite: CompositeField, i: int, geometry: SpatialGeometry
) -> tuple[Equilibrium, ...] | None:
    """Equilibria of χ_c on 𝓔ᵢ: Newton on χ_c = 0 (:func:`gvfield.geometry.points.newton`) from the
    sampled points where cos(χ_P, χ_Rᵢ) < −0.9, kept in the mixed area cᵢ < φᵢ < 0 and deduplicated (None
    for an unnormalized composite field: not analysed)."""
    if not composite.normalized:
        return None
    obstacle, level = composite.obstacles[i], composite.equal_levels[i]
    surface = sample_level(obstacle.reactive, level, geometry.lowest, 2000)
    a, b = composite.path_field(surface.points), obstacle.field(surface.points)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(a * b, axis=-1) / (np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1))
    seeds = surface.points[np.nan_to_num(cosine, nan=1.0) < -0.9]
    size = float(np.max(np.linalg.norm(surface.points - geometry.lowest, axis=-1)))
    if not len(seeds):
        return ()

    def composite_zero(x: np.ndarray) -> tuple:
        return composite.value_and_jacobian(x, backend="numpy", on_singular="nan")

    points = newton(composite_zero, seeds, reach=0.25 * size)
    inside = np.array([p for p in points if obstacle.c < float(obstacle.reactive.value(p)) < 0.0])
    found = unique(inside.reshape(-1, composite.dim), 1e-7 * size)
    return tuple(
        Equilibrium.classify(p, composite.jacobian(p, backend="numpy"), obstacle=i, region="mixed")
        for p in found
    )

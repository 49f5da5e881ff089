"""The switching construction's geometry in the plane (used by :mod:`gvfield.switching.setup`).

The level sets of φᵢ are curves, traced exactly (:mod:`gvfield.geometry.level_curves`):

- the reactive boundary and a box around it (:func:`obstacle_geometry`);
- 𝓡_δ = φᵢ⁻¹(δ) must be one closed curve around the reactive area, clear of the other reactive areas
  (:func:`perturbed_boundary`);
- J_int = 𝓡_δ ∩ {φ = 0} and J_int^o, where χ̂_P·N_o > 0 (:func:`find_exits`);
- the radius ε_o of the exit balls: below the distance to the band E^ε and to the other reactive
  boundaries, below half the gaps between exits, and χ̂_P·N_o > 0 on a dense sample of each ball
  (:func:`exit_radius`);
- the equilibria of χ_c on 𝓔ᵢ: the zeros of χ_P × χ_Rᵢ along the traced level with χ_P·χ_Rᵢ < 0,
  refined by Newton's method (:func:`equal_level_equilibria`).

:mod:`gvfield.switching.spatial` offers the same functions in ℝⁿ. See :mod:`gvfield.switching.field` for
the maths.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.curve_zeros import curve_intersections, zeros_along
from ..geometry.equilibria import Equilibrium
from ..geometry.level_curves import LevelCurve, closed_levels, sublevel_bounds
from ..geometry.level_surfaces import lowest_point
from ..model.composite import CompositeField

__all__ = [
    "EXIT_MARGIN",
    "PlanarGeometry",
    "equal_level_equilibria",
    "exit_radius",
    "find_exits",
    "obstacle_geometry",
    "perturbed_boundary",
]

#: χ̂_P·N_o must exceed this at a point of J_int^o (tangencies are not exits).
EXIT_MARGIN = 1e-9
_RINGS, _SPOKES = 8, 64  # the dense sample of an ε_o ball: rings × spokes, and the centre


@dataclass(frozen=True)
class PlanarGeometry:
    """An obstacle in the plane: a box ``bounds`` ``(2, 2)`` holding its reactive boundary, that boundary's
    closed curves, and its interior point (the lowest point of φᵢ)."""

    bounds: np.ndarray
    reactive: tuple[LevelCurve, ...]
    lowest: np.ndarray


def _levels(phi: Any, level: float, bounds: np.ndarray, name: str, what: str) -> tuple[LevelCurve, ...]:
    """The closed curves of {φ = level}, an error naming ``name`` if they cannot be traced."""
    try:
        return closed_levels(phi, level, bounds)[0]
    except ParameterError as error:
        raise ParameterError(
            name, f"such that {what} φ = {level:.6g} is traced ({error.rule})", level
        ) from None


def obstacle_geometry(composite: CompositeField, i: int) -> PlanarGeometry:
    """Obstacle i's reactive boundary, traced closed, with the box it was traced in."""
    phi = composite.obstacles[i].reactive
    try:
        lowest = lowest_point(phi)
        curves, bounds = closed_levels(phi, 0.0, sublevel_bounds(phi, start=lowest))
    except ParameterError as error:
        raise ParameterError(
            f"obstacles[{i}]", f"a traceable reactive boundary ({error.rule})", phi
        ) from None
    return PlanarGeometry(bounds, curves, lowest)


def perturbed_boundary(composite: CompositeField, geometry: tuple, i: int, delta: float) -> tuple:
    """(𝓡_δ, "") if φᵢ = δ is a closed curve around the reactive area clear of the others, or (None, why)."""
    phi = composite.obstacles[i].reactive
    try:
        curves, _ = closed_levels(phi, delta, sublevel_bounds(phi, delta, start=geometry[i].lowest))
    except ParameterError as error:
        return None, f"a bounded regular level curve ({error.rule})"
    if len(curves) != 1:
        return None, f"a single closed curve (it has {len(curves)} components)"
    curve = curves[0]
    if curve.area <= 0.0 or not all(np.all(curve.contains(r.points)) for r in geometry[i].reactive):
        return None, "a closed curve around the reactive area"
    for j, other in enumerate(composite.obstacles):
        if j == i:
            continue
        values = other.reactive.value(curve.points)
        enclosed = any(np.any(curve.contains(r.points)) for r in geometry[j].reactive)
        if enclosed or np.any(values <= 0.0) or len(zeros_along(curve, other.reactive.value)):
            return None, f"clear of the reactive area of obstacle {j}"
    return curve, ""


def find_exits(composite: CompositeField, geometry: tuple, i: int, curve: LevelCurve, delta: float) -> tuple:
    """J_int = 𝓡_δ ∩ {φ = 0}, J_int^o = {q ∈ J_int : χ̂_P(q)·N_o(q) > 0} and N_o there, each ``(k, 2)``."""
    crossings = curve_intersections(curve, composite.path, 0.0)
    if not len(crossings):
        return crossings, crossings, crossings
    grad = composite.obstacles[i].reactive.gradient(crossings)
    normals = grad / np.hypot(*grad.T)[:, None]
    chi = composite.path_field(crossings)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(chi * normals, axis=-1) / np.hypot(*chi.T)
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
    """ε_o: the given radius if it meets the conditions of eq. eq_jintepsilon; if None, the largest
    0.9·bound·2⁻ᵏ that does (bound: the distance to the band edges φᵢ = ℓ ± ε and to the other obstacles'
    reactive boundaries, and half the gaps between exits)."""
    phi = composite.obstacles[i].reactive
    bounds = geometry[i].bounds
    band = [
        c
        for lv in (level - eps, level + eps)
        for c in _levels(phi, lv, bounds, f"epsilon[{i}]", "the band edge")
    ]
    # the balls also stay out of the other reactive areas (and so their bands)
    band += [curve for j, g in enumerate(geometry) if j != i for curve in g.reactive]
    if radius is not None:
        problem = _ball_problem(composite, exits, normals, band, radius)
        if problem:
            raise ParameterError(f"eps_o[{i}]", f"{problem} (obstacle {i})", radius)
        return radius
    gaps = [np.hypot(*(a - b)) for k, a in enumerate(exits) for b in exits[k + 1 :]]
    trial = 0.9 * min([min(c.distance(exits).min() for c in band), *(0.5 * g for g in gaps)])
    for _ in range(40):
        problem = _ball_problem(composite, exits, normals, band, trial)
        if not problem:
            return float(trial)
        trial /= 2
    raise ParameterError(
        f"eps_o[{i}]", f"a radius that can be met; the smallest tried: {problem} (obstacle {i})", trial
    )


def _ball_problem(composite, exits, normals, band, radius: float) -> str:
    """Which condition of eq. eq_jintepsilon a radius breaks ("" if none)."""
    for k, a in enumerate(exits):
        for b in exits[k + 1 :]:
            if radius >= 0.5 * np.hypot(*(a - b)):
                gap = np.hypot(*(a - b))
                return f"below half the distance {gap:.6g} between points of J_int^o (disjoint balls)"
    for q, n in zip(exits, normals, strict=True):
        reach = min(float(c.distance(q)) for c in band)
        if radius >= reach:
            return (
                f"below the distance {reach:.6g} from {validation.rounded(q)} to the band E^ε "
                "(or to another obstacle's reactive boundary)"
            )
        sample = q + _disc_sample(radius)
        chi = composite.path_field(sample)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine = np.nan_to_num((chi @ n) / np.hypot(*chi.T))
        if np.min(cosine) <= 0.0:
            where = validation.rounded(sample[np.argmin(cosine)])
            return (
                f"small enough that χ̂_P·N_o > 0 on the ball around {validation.rounded(q)} (not at {where})"
            )
    return ""


def _disc_sample(radius: float) -> np.ndarray:
    """Offsets of a dense sample of the closed disc of ``radius``: its centre and rings × spokes."""
    radii = radius * np.arange(1, _RINGS + 1) / _RINGS
    angles = np.linspace(0.0, 2 * np.pi, _SPOKES, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return np.vstack([np.zeros((1, 2)), (radii[:, None, None] * ring).reshape(-1, 2)])


def equal_level_equilibria(
    composite: CompositeField, i: int, geometry: PlanarGeometry
) -> tuple[Equilibrium, ...] | None:
    """Zeros of χ_c on 𝓔ᵢ: where χ_P × χ_Rᵢ changes sign with χ_P·χ_Rᵢ < 0, refined by Newton (None for
    an unnormalized composite field: not analysed)."""
    if not composite.normalized:
        return None
    obstacle = composite.obstacles[i]
    curves = _levels(obstacle.reactive, composite.equal_levels[i], geometry.bounds, f"obstacles[{i}]", "E:")
    path, reactive = composite.path_field, obstacle.field

    def cross(p: np.ndarray) -> np.ndarray:
        a, b = path(p), reactive(p)
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    zeros = [z for c in curves for z in zeros_along(c, cross) if path(z) @ reactive(z) < 0.0]
    return tuple(_refine(composite, i, z) for z in zeros)


def _refine(composite: CompositeField, i: int, start: np.ndarray) -> Equilibrium:
    """Newton's method on χ_c = 0 with the exact Jacobian (kept at ``start`` if it wanders off)."""
    x = start
    for _ in range(20):
        value, jac = composite.value_and_jacobian(x, backend="numpy")
        if np.max(np.abs(value)) <= 1e-14:
            break
        try:
            step = np.linalg.solve(jac, value)
        except np.linalg.LinAlgError:
            break
        if np.hypot(*(x - step - start)) > 1e-6:
            break
        x = x - step
    jac = composite.jacobian(x, backend="numpy")
    return Equilibrium.classify(x, jac, obstacle=i, region="mixed")

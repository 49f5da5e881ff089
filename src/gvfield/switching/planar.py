"""Construction of the switching field, per obstacle (internal to :mod:`gvfield.switching.field`).

The band E^ε, the perturbed boundary 𝓡_δ (with the δ search), J_int and J_int^o, the ε_o balls, the
equilibria of χ_c on 𝓔ᵢ, and the guards of the automaton. See :mod:`gvfield.switching.field` for the maths.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.equilibria import Equilibrium
from ..geometry.level_curves import (
    LevelCurve,
    closed_levels,
    curve_intersections,
    lowest_point,
    sublevel_box,
    zeros_along,
)
from ..model.composite import CompositeField
from ..model.hybrid import COMPOSITE, Guard, Mode
from .spatial import (
    GeometryND,
    ball_problem_nd,
    equilibria_nd,
    exits_nd,
    first_radius_nd,
    geometry_nd,
    perturbed_nd,
)

__all__ = [
    "Equilibrium",
    "ObstacleSwitching",
    "check_composite",
    "enter_guards",
    "geometry",
    "leave_guards",
    "obstacle_setup",
    "per_obstacle",
    "reactive_geometry",
]

_EXIT_MARGIN = 1e-9  # χ̂_P·N_o must exceed this at a point of J_int^o (tangencies are not exits)
_DELTA_GROWTH = 1.25
_DELTA_STEPS = 24
_RINGS, _SPOKES = 8, 64  # the dense sample of an ε_o ball: rings × spokes, and the centre


@dataclass(frozen=True, eq=False)
class ObstacleSwitching:
    """The switching construction of one obstacle (all points ``(k, 2)``).

    Attributes
    ----------
    index, level, epsilon
        The obstacle; the level l₂cᵢ/(l₁+l₂) of 𝓔ᵢ; the half-width ε of the band E^ε.
    delta, delta_requested, k_delta
        The δ used (≥ the one requested: raised until J_int^o ≠ ∅); the one requested; the gain k_δ.
    boundary
        𝓡_δ = φᵢ⁻¹(δ), a closed polyline.
    intersections, exits, normals
        J_int = 𝓡_δ ∩ {φ = 0}; J_int^o (where χ̂_P·N_o > 0); N_o at the points of J_int^o.
    eps_o
        The radius of the closed balls around the points of J_int^o (None when switching is off).
    equilibria
        The equilibria of χ_c on 𝓔ᵢ (None if not analysed: an unnormalized composite field).
    enabled, reason
        Whether switching is on for this obstacle, and why.
    """

    index: int
    level: float
    epsilon: float
    delta: float
    delta_requested: float
    k_delta: float
    boundary: LevelCurve = field(repr=False)
    intersections: np.ndarray
    exits: np.ndarray
    normals: np.ndarray
    eps_o: float | None
    equilibria: tuple[Equilibrium, ...] | None
    enabled: bool
    reason: str

    def __post_init__(self) -> None:
        _freeze(self, "intersections", "exits", "normals")


def _freeze(obj: Any, *names: str) -> None:
    for name in names:
        array = np.array(getattr(obj, name))
        array.setflags(write=False)
        object.__setattr__(obj, name, array)


# -- construction -----------------------------------------------------------------------------
def check_composite(composite: Any) -> CompositeField:
    if not isinstance(composite, CompositeField):
        raise ParameterError("composite", "a CompositeField", type(composite).__name__)
    moving = [i for i, o in enumerate(composite.obstacles) if o.reactive.time_varying]
    if moving:
        raise ParameterError(
            "composite",
            "a field of static obstacles (J_int and the ε_o balls are fixed)",
            f"obstacle {moving[0]} moves",
        )
    return composite


def per_obstacle(name: str, value: Any, m: int, optional: bool = False) -> tuple:
    """One positive value per obstacle from a number or a sequence of m numbers (or None if optional)."""
    if optional and value is None:
        return (None,) * m
    if isinstance(value, (str, bytes)) or (np.ndim(value) == 0 and not isinstance(value, Sequence)):
        return (validation.positive_float(name, value),) * m
    items = list(value)
    if len(items) != m:
        raise ParameterError(name, f"a number or a sequence of {m} numbers (one per obstacle)", value)
    return tuple(
        None if optional and v is None else validation.positive_float(f"{name}[{i}]", v)
        for i, v in enumerate(items)
    )


@dataclass(frozen=True)
class _Geometry:
    box: tuple[float, ...]
    reactive: tuple[LevelCurve, ...]
    lowest: np.ndarray


def _levels(phi: Any, level: float, box: tuple, name: str, what: str) -> tuple[LevelCurve, ...]:
    """The closed curves of {φ = level}, an error naming ``name`` if they cannot be traced."""
    try:
        return closed_levels(phi, level, box)[0]
    except ParameterError as error:
        raise ParameterError(
            name, f"such that {what} φ = {level:.6g} is traced ({error.rule})", level
        ) from None


def geometry(composite: CompositeField, i: int) -> _Geometry | GeometryND:
    """Obstacle i's geometry: traced curves in the plane, ray samples and path curves in ℝⁿ."""
    if composite.dim == 2:
        return reactive_geometry(i, composite.obstacles[i])
    return geometry_nd(composite, i)


def reactive_geometry(i: int, obstacle: Any) -> _Geometry:
    phi = obstacle.reactive
    try:
        lowest = lowest_point(phi)
        curves, box = closed_levels(phi, 0.0, sublevel_box(phi, start=lowest))
    except ParameterError as error:
        raise ParameterError(
            f"obstacles[{i}]", f"a traceable reactive boundary ({error.rule})", phi
        ) from None
    return _Geometry(box, curves, lowest)


def obstacle_setup(
    composite: CompositeField, geometry: tuple, i: int, eps: float, delta: float, gain: float, radius
):
    obstacle, level = composite.obstacles[i], composite.equal_levels[i]
    bound = min(abs(level), abs(obstacle.c - level))
    if not eps < bound:
        raise ParameterError(
            f"epsilon[{i}]",
            f"below min(|l₂c/(l₁+l₂)|, |c − l₂c/(l₁+l₂)|) = {bound:.6g} for obstacle {i}, so that the band "
            f"|φ − {level:.6g}| ≤ ε lies inside its mixed area {obstacle.c:.6g} < φ < 0",
            eps,
        )
    if composite.dim == 2:
        found = _equilibria(composite, i, geometry[i])
    else:
        found = equilibria_nd(composite, i, geometry[i], _classifier(i)) if composite.normalized else None
    used, curve, crossings, exits, normals, stop = _choose_delta(composite, geometry, i, delta)
    common = dict(index=i, level=level, epsilon=eps, delta=used, delta_requested=delta, k_delta=gain)
    common.update(boundary=curve, intersections=crossings, exits=exits, normals=normals, equilibria=found)
    if len(exits) and composite.dim != 2:
        radius = _eps_o_nd(composite, i, exits, normals, level + eps, radius)
    if len(exits) and composite.dim == 2:
        others = [curve for j, g in enumerate(geometry) if j != i for curve in g.reactive]
        radius = _eps_o(composite, i, exits, normals, level, eps, geometry[i].box, radius, others)
    if len(exits):
        raised = f" (raised from {delta:.6g})" if used != delta else ""
        reason = f"on: J_int^o has {len(exits)} point(s) at δ = {used:.6g}{raised}; {_summary(found)}"
        return ObstacleSwitching(**common, eps_o=radius, enabled=True, reason=reason)
    stable = [e for e in found or () if e.stable]
    if found is None or stable:
        why = (
            f"obstacle {i} has a stable equilibrium at {np.round(stable[0].point, 6).tolist()}"
            if stable
            else "the equilibria of an unnormalized composite field are not analysed"
        )
        raise ParameterError(
            f"delta[{i}]",
            f"a value for which φ = δ of obstacle {i} meets the path where the path field points outwards "
            f"(J_int^o non-empty), as {why}; none found from δ = {delta:.6g} up ({stop})",
            delta,
        )
    reason = (
        f"off: J_int^o is empty for every δ from {delta:.6g} up ({stop}), and the composite field has no "
        f"stable equilibrium on E ({_summary(found)}), so no trajectory is trapped in the mixed area"
    )
    return ObstacleSwitching(**common, eps_o=None, enabled=False, reason=reason)


def _summary(found: tuple[Equilibrium, ...] | None) -> str:
    if found is None:
        return "equilibria on E not analysed (unnormalized composite field)"
    kinds = Counter(e.kind for e in found)
    return f"{len(found)} equilibria on E" + "".join(f", {n} {k}" for k, n in sorted(kinds.items()))


def _choose_delta(composite: CompositeField, geometry: tuple, i: int, delta: float) -> tuple:
    """(δ, 𝓡_δ, J_int, J_int^o, N_o, why the search stopped) for the first δ with J_int^o ≠ ∅."""
    curve, problem = _perturbed_boundary(composite, geometry, i, delta)
    if curve is None:
        raise ParameterError(f"delta[{i}]", f"a value for which φ = δ of obstacle {i} is {problem}", delta)
    first = (delta, curve, *_exits(composite, geometry, i, curve, delta))
    current, stop = first, f"δ reached {delta * _DELTA_GROWTH**_DELTA_STEPS:.6g}"
    for _ in range(_DELTA_STEPS):
        if len(current[3]):
            return (*current, "")
        larger = current[0] * _DELTA_GROWTH
        curve, problem = _perturbed_boundary(composite, geometry, i, larger)
        if curve is None:
            stop = f"at δ = {larger:.6g} φ = δ is no longer {problem}"
            break
        current = (larger, curve, *_exits(composite, geometry, i, curve, larger))
    return (*current, "") if len(current[3]) else (*first, stop)


def _perturbed_boundary(composite: CompositeField, geometry: tuple, i: int, delta: float) -> tuple:
    """(𝓡_δ, "") if φᵢ = δ is a closed curve around the reactive area clear of the others, or (None, why)."""
    if composite.dim != 2:
        return perturbed_nd(composite, geometry, i, delta)
    phi = composite.obstacles[i].reactive
    try:
        curves, _ = closed_levels(phi, delta, sublevel_box(phi, delta, start=geometry[i].lowest))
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


def _exits(composite: CompositeField, geometry: tuple, i: int, curve: Any, delta: float) -> tuple:
    """J_int = 𝓡_δ ∩ {φ = 0}, J_int^o = {q ∈ J_int : χ̂_P(q)·N_o(q) > 0} and N_o there."""
    if composite.dim != 2:
        return exits_nd(composite, i, geometry[i], delta)
    crossings = curve_intersections(curve, composite.path, 0.0)
    if not len(crossings):
        return crossings, crossings, crossings
    grad = composite.obstacles[i].reactive.gradient(crossings)
    normals = grad / np.hypot(*grad.T)[:, None]
    chi = composite.path_field(crossings)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.sum(chi * normals, axis=-1) / np.hypot(*chi.T)
    outward = np.nan_to_num(cosine) > _EXIT_MARGIN
    return crossings, crossings[outward], normals[outward]


def _eps_o(composite, i, exits, normals, level, eps, box, radius, others=()) -> float:
    """The given radius if it meets the three conditions; if None, the largest 0.9·bound·2⁻ᵏ that does."""
    phi = composite.obstacles[i].reactive
    band = [
        c
        for lv in (level - eps, level + eps)
        for c in _levels(phi, lv, box, f"epsilon[{i}]", "the band edge")
    ]
    band += list(others)  # the balls also stay out of the other reactive areas (and so their bands)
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


def _eps_o_nd(composite, i, exits, normals, above: float, radius) -> float:
    """As :func:`_eps_o`, on sampled balls in ℝⁿ (see :mod:`gvfield.switching.spatial`)."""
    if radius is not None:
        problem = ball_problem_nd(composite, i, exits, normals, above, radius)
        if problem:
            raise ParameterError(f"eps_o[{i}]", f"{problem} (obstacle {i})", radius)
        return radius
    trial = first_radius_nd(composite, i, exits, above)
    for _ in range(40):
        problem = ball_problem_nd(composite, i, exits, normals, above, trial)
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
                f"below the distance {reach:.6g} from {np.round(q, 6).tolist()} to the band E^ε "
                "(or to another obstacle's reactive boundary)"
            )
        sample = q + _ball_sample(radius)
        chi = composite.path_field(sample)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosine = np.nan_to_num((chi @ n) / np.hypot(*chi.T))
        if np.min(cosine) <= 0.0:
            where = np.round(sample[np.argmin(cosine)], 6).tolist()
            return (
                f"small enough that χ̂_P·N_o > 0 on the ball around {np.round(q, 6).tolist()} (not at {where})"
            )
    return ""


def _ball_sample(radius: float) -> np.ndarray:
    """Offsets of a dense sample of the closed disc of ``radius``: its centre and rings × spokes."""
    radii = radius * np.arange(1, _RINGS + 1) / _RINGS
    angles = np.linspace(0.0, 2 * np.pi, _SPOKES, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return np.vstack([np.zeros((1, 2)), (radii[:, None, None] * ring).reshape(-1, 2)])


def _equilibria(composite: CompositeField, i: int, geometry: _Geometry) -> tuple[Equilibrium, ...] | None:
    """Zeros of χ_c on 𝓔ᵢ: where χ_P × χ_Rᵢ changes sign with χ_P·χ_Rᵢ < 0, refined by Newton."""
    if not composite.normalized:
        return None
    obstacle = composite.obstacles[i]
    curves = _levels(obstacle.reactive, composite.equal_levels[i], geometry.box, f"obstacles[{i}]", "E:")
    path, reactive = composite.path_field, obstacle.field

    def cross(p: np.ndarray) -> np.ndarray:
        a, b = path(p), reactive(p)
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    zeros = [z for c in curves for z in zeros_along(c, cross) if path(z) @ reactive(z) < 0.0]
    return tuple(_refine(composite, i, z) for z in zeros)


def _classifier(i: int) -> Any:
    """Equilibrium.classify for the mixed area of obstacle i."""
    return lambda point, jac: Equilibrium.classify(point, jac, obstacle=i, region="mixed")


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
    return _classifier(i)(x, composite.jacobian(x, backend="numpy"))


# -- guards (callable objects, so that a SwitchingField pickles) --------------------------------------
@dataclass(frozen=True)
class _Level:
    """g(t, ξ) = φ(ξ) − level."""

    phi: Any
    level: float

    def __call__(self, t: float, x: np.ndarray) -> float:
        return float(self.phi.value(x, t)) - self.level


@dataclass(frozen=True, eq=False)
class _Ball:
    """g(t, ξ) = ‖ξ − q‖² − ε_o²."""

    centre: np.ndarray
    radius: float

    def __call__(self, t: float, x: np.ndarray) -> float:
        return float(np.sum((np.asarray(x) - self.centre) ** 2)) - self.radius**2


@dataclass(frozen=True, eq=False)
class _InBalls:
    """ξ lies in one of the closed balls of radius ε_o around the points of J_int^o."""

    centres: np.ndarray
    radius: float

    def __call__(self, t: float, x: np.ndarray) -> bool:
        return bool(np.min(np.sum((self.centres - np.asarray(x)) ** 2, axis=-1)) <= self.radius**2)


@dataclass(frozen=True)
class _Outside:
    """ξ lies outside the reactive area: φᵢ(ξ) ≥ 0."""

    phi: Any

    def __call__(self, t: float, x: np.ndarray) -> bool:
        return float(self.phi.value(x, t)) >= 0.0


def enter_guards(composite: CompositeField, s: ObstacleSwitching) -> tuple[Guard, Guard]:
    """φᵢ crossing ℓ + ε downwards or ℓ − ε upwards: ξ enters E^ε_i → Mode(2, i)."""
    phi, target = composite.obstacles[s.index].reactive, Mode(2, s.index)
    return (
        Guard("enter_band_outer", s.index, _Level(phi, s.level + s.epsilon), -1, target),
        Guard("enter_band_inner", s.index, _Level(phi, s.level - s.epsilon), 1, target),
    )


def leave_guards(composite: CompositeField, s: ObstacleSwitching) -> tuple[Guard, ...]:
    """φᵢ crossing 0 upwards inside a ball, or ‖ξ − q‖² − ε_o² crossing 0 downwards with φᵢ ≥ 0 → σ = 1."""
    phi, i = composite.obstacles[s.index].reactive, s.index
    boundary = Guard("leave_reactive_in_ball", i, _Level(phi, 0.0), 1, COMPOSITE, _InBalls(s.exits, s.eps_o))
    balls = (Guard("leave_into_ball", i, _Ball(q, s.eps_o), -1, COMPOSITE, _Outside(phi)) for q in s.exits)
    return (boundary, *balls)

"""Theorem 1's and Theorem 2's conditions, and Lemma "A common limitation", checked for a planar scenario.

- :func:`check_theorem1` — C.1 (Corollary 3 where φ(q)H(q) is negative definite; repelling extrema;
  saddle insets traced backwards), C.2 (no path singular point in a reactive area, one equilibrium in each
  mixed area), C.3 (a simulated trajectory from the repulsive to the reactive boundary). A moving obstacle
  is checked at a frozen time t (Remark remark_moving_obs carries the static results over).
- :func:`check_limitation` — the Poincaré–Hopf bookkeeping of Lemma lem_limitation: the indices of χ_c
  along 𝒬ᵢ and 𝓡ᵢ, and their difference equal to the sum of the indices of the zeros found in the mixed
  area (so a missed equilibrium shows); without a path singular point inside, 1 and 0 and one saddle more
  than nodes, foci and centres.
- :func:`check_theorem2` — Theorem 2 for a :class:`~gvfield.switching.field.SwitchingField`: 𝓔ᵢ one closed
  curve, C.1, C.2 (𝒲(𝒞_Rδ) ∩ E^ε = ∅), C.3 (ξ(0) outside the reactive areas and σ(0) = 1), the ε_o balls.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.compiled_tracing import compiled_level
from ..geometry.equilibria import Equilibrium, find_equilibria, search_bounds
from ..geometry.level_curves import closed_levels, project, sublevel_bounds
from ..geometry.level_surfaces import AtTime
from ..geometry.poincare import poincare_index
from ..geometry.points import grid, newton, unique
from ..geometry.systems import analysed_field
from ..model.composite import CompositeField
from ..model.guiding import GuidingField
from ..model.hybrid import COMPOSITE
from ..model.implicit import nonfinite_allowed
from ..simulation.simulator import simulate
from ..switching.field import SwitchingField
from .assumptions import boundaries
from .insets import INSET_HORIZON, INSET_OPTIONS, compiled_inset_reaches
from .report import Check, advised

__all__ = ["ADVICE", "backward_flow", "check_limitation", "check_theorem1", "check_theorem2", "starts"]

#: What to change when a condition of a theorem (or the lemma's bookkeeping) fails, by the check's name.
ADVICE = {
    "theorem 1 C.1": "reshape φᵢ (or move cᵢ) so the insets of χ_Rᵢ's singular points miss the repulsive "
    "boundary, and do not start on the path's singular points",
    "theorem 1 C.2": "change cᵢ, l₁, l₂, the gains or φᵢ until each mixed area holds one equilibrium "
    "(Remark 7), keep the path's singular points out of the reactive areas, or use a SwitchingField",
    "theorem 1 C.3": "simulate longer (t_final), or use a SwitchingField",
    "lemma limitation": "refine the equilibrium search (a larger resolution or box): an equilibrium was "
    "missed",
    "theorem 2 E": "choose cᵢ, l₁, l₂ so that the level l₂cᵢ/(l₁+l₂) is one closed curve",
    "theorem 2 C.2": "change δ or ε so that no inset of χ_Rδ's singular points meets the band E^ε",
    "theorem 2 C.3": "start outside every reactive area",
    "theorem 2 ε_o": "change δ (𝓡_δ must cross the path) or ε_o",
}


def starts(x0: Any, dim: int = 2) -> list[np.ndarray]:
    """The initial positions of ``x0``: None (none), one state ``(n_state,)`` or several ``(k, n_state)``;
    a car's heading (after the ``dim`` coordinates) is dropped."""
    if x0 is None:
        return []
    rule = f"one state or a (k, n_state) array of finite states in ℝ^{dim} (real numbers)"
    array = validation.real_array(x0, "x0", rule)
    rows = array.reshape(1, -1) if array.ndim == 1 else array
    if rows.ndim != 2 or rows.shape[1] < dim or not np.all(np.isfinite(rows)):
        raise ParameterError("x0", rule, x0)
    return list(rows[:, :dim])


def _planar(system: Any, what: str) -> CompositeField:
    """The planar composite field χ_c whose ``what`` are checked (a switching field's mode-1 field)."""
    composite = analysed_field(system, what)
    if composite.dim != 2:
        rule = "a planar field (the theorems are planar; in ℝⁿ check() reports the Hessian conditions)"
        raise ParameterError("system", rule, f"a field in ℝ{composite.dim}")
    return composite


@nonfinite_allowed()
def check_theorem1(
    system: Any,
    *,
    x0: Any = None,
    t_final: float = 50.0,
    found: list | None = None,
    t: float = 0.0,
) -> tuple[Check, ...]:
    """Theorem 1's conditions C.1–C.3 per obstacle (Assumption 3 lets each be considered alone).

    - C.1: where φ(q)H_φ(q) has all negative eigenvalues (Corollary 3) the local inset is the singular
      point itself; a strict extremum of φᵢ on the far side of the level repels; at a saddle of χ_Rᵢ the
      inset (its stable manifold) is traced backwards from the saddle and must not reach 𝒬ᵢ; a
      degenerate singular point leaves the condition undecided. Path singular points need at least one
      negative eigenvalue of φH (their insets then have measure zero, Lemma lemma_inset), and ξ(0) (if
      given) must not be one. A moving obstacle's critical points are those of φᵢ(·, t) (where ϖ is not
      defined), checked by Corollary 3 only.
    - C.2: no singular point of the path in the reactive area, and exactly one equilibrium of χ_c in the
      mixed area (:func:`gvfield.geometry.equilibria.find_equilibria` at time t).
    - C.3: a trajectory of χ_c from the repulsive boundary reaches the reactive boundary (simulated from
      points of 𝒬ᵢ at t = 0 for ``t_final``; undecided if none does).

    ``system`` is a planar composite field, or a switching field (the conditions of its mode-1 field χ_c;
    a baseline is refused: its field is not χ_c). ``found`` is the result of
    :func:`gvfield.geometry.equilibria.find_equilibria` on the field at time t, if known.
    """
    composite = _planar(system, "Theorem 1 conditions")
    found = find_equilibria(composite, t=t) if found is None else found
    path_points = [e.point for e in found if e.singular and e.obstacle is None]
    count = len(composite.obstacles)
    checks = [_condition1(composite, i, found, path_points, x0, t) for i in range(count)]
    checks += [_condition2(composite, i, found, path_points, t) for i in range(count)]
    checks += [_condition3(composite, i, t_final) for i in range(count)]
    return tuple(advised(c, ADVICE) for c in checks)


def _negative_definite(phi: Any, point: np.ndarray) -> list[float]:
    """The eigenvalues of φ(q)H_φ(q) (Corollary 3)."""
    matrix = float(phi.value(point)) * phi.hessian(point)
    return sorted(float(v) for v in np.linalg.eigvalsh(matrix))


def _critical_points(phi: Any, box: np.ndarray) -> list[Equilibrium]:
    """The critical points of a (frozen) φᵢ in the box ``(2, 2)``, as equilibria of its gradient (Newton)."""
    size = float(np.max(box[:, 1] - box[:, 0]))
    points = newton(lambda x: (phi.gradient(x), phi.hessian(x)), grid(box, 32), reach=0.25 * size)
    inside = points[np.all((points >= box[:, 0]) & (points <= box[:, 1]), axis=-1)]
    return [Equilibrium.classify(p, phi.hessian(p)) for p in unique(inside, 1e-7 * size)]


def _condition1(
    composite: CompositeField, i: int, found: list, path_points: list, x0: Any, t: float = 0.0
) -> Check:
    obstacle = composite.obstacles[i]
    phi = AtTime(obstacle.reactive, t)
    if obstacle.moving:
        own = _critical_points(phi, search_bounds(replace(composite, obstacles=(obstacle,)), None, t))
    else:
        own = [e for e in found if e.singular and e.obstacle == i]
    spectra = {tuple(e.point.tolist()): _negative_definite(phi, e.point) for e in own}
    path_spectra = [_negative_definite(composite.path, p) for p in path_points]
    figures = {"eigenvalues of φH": {str(k): v for k, v in spectra.items()}, "path": path_spectra}
    name = f"theorem 1 C.1, obstacle {i}"
    on = [x.tolist() for x in starts(x0) if any(np.allclose(x, p) for p in path_points)]
    if on:
        return Check(name, "fails", {**figures, "starts": on}, "ξ(0) is a singular point of the path")
    if any(min(s) >= 0.0 for s in path_spectra):
        return Check(
            name, "undecided", figures, "φ(p)H(p) has no negative eigenvalue at a path singular point"
        )
    open_points = [e for e in own if max(spectra[tuple(e.point.tolist())]) >= 0.0]
    if obstacle.moving and open_points:
        return Check(name, "undecided", figures, "Corollary 3 does not apply at a critical point of φᵢ(·, t)")
    undecided = [e for e in open_points if e.kind != "saddle" and not _repels(phi, e.point, 0.0)]
    crossing = [e.point.tolist() for e in open_points if e.kind == "saddle" and _inset_meets(obstacle, e)]
    if crossing:
        figures["inset meets the repulsive boundary from"] = crossing
        return Check(
            name, "fails", figures, "the inset of a singular point of χ_R reaches the repulsive boundary"
        )
    if undecided:
        return Check(name, "undecided", figures, "a degenerate singular point: its inset is not computed")
    why = (
        "Corollary 3 holds at every critical point of φᵢ(·, t)"
        if obstacle.moving
        else "the insets of the singular points stay off the repulsive boundary (Corollary 3, repelling "
        "extrema, traced saddle insets)"
    )
    return Check(name, "holds", figures, why)


def _repels(phi: Any, point: np.ndarray, level: float) -> bool:
    """Whether a critical point q of φ repels the guiding field γE∇φ − k(φ − level)∇φ: along it
    dφ/dt = −k(φ − level)‖∇φ‖², so φ increases near a strict local minimum below ``level`` (and decreases
    near a strict local maximum above it) and no trajectory converges to q — its inset is {q}. Strictness
    is checked on rings of radii 1e-3 … 5e-2 around q (a quartic minimum rises by only r⁴)."""
    value = float(phi.value(point))
    angles = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    around = np.concatenate([phi.value(point + r * ring) for r in (1e-3, 1e-2, 5e-2)])
    return bool((value < level and np.all(around > value)) or (value > level and np.all(around < value)))


def _inset_meets(obstacle: Any, equilibrium: Any) -> bool:
    """Whether the stable manifold of a saddle of χ_R (traced backwards from it) reaches φ = c: compiled
    (:mod:`gvfield.verify.insets`) for a static planar reactive field, else :func:`_inset_reaches`."""
    point = equilibrium.point
    field, c = obstacle.field, obstacle.c
    reached = compiled_inset_reaches(field, point, _stable_direction(field, point), c)
    if reached is not None:
        return reached
    side = float(obstacle.reactive.value(point)) - c
    return _inset_reaches(field, point, lambda x: (obstacle.reactive.value(x) - c) * side <= 0.0)


def _stable_direction(field: Any, point: np.ndarray) -> np.ndarray:
    """The eigenvector ``(n,)`` of the Jacobian of ``field`` at ``point`` with the smallest real part (the
    stable direction of a saddle), real part taken."""
    values, vectors = np.linalg.eig(field.jacobian(point))
    return np.real(vectors[:, int(np.argmin(values.real))])


def _inset_reaches(field: Any, point: np.ndarray, bad: Any) -> bool:
    """Whether the stable manifold of the saddle ``point`` of ``field`` (integrated backwards from it along
    the stable eigenvector, both ways, by ``solve_ivp``: :mod:`gvfield.verify.insets`' options) meets the
    set where ``bad(points)`` is true."""
    from scipy.integrate import solve_ivp

    stable, backwards = _stable_direction(field, point), backward_flow(field)
    for sign in (1.0, -1.0):
        run = solve_ivp(backwards, (0.0, INSET_HORIZON), point + sign * 1e-6 * stable, **INSET_OPTIONS)
        if np.any(bad(run.y.T)):
            return True
    return False


def backward_flow(field: Any) -> Callable[[float, np.ndarray], np.ndarray]:
    """The right-hand side (t, ξ) ↦ −χ(ξ) of the backward flow of a static field, for ``solve_ivp``.

    A static planar :class:`~gvfield.model.guiding.GuidingField` χ = γE∇φ − kφ∇φ is evaluated on φ's
    compiled (φ, ∇φ) (its kernel part, :func:`~gvfield.geometry.compiled_tracing.compiled_level`, as the
    level-set tracer uses): one point costs a few µs instead of ~0.1 ms through NumPy, the values agree to
    round-off. Any other field is called as it is.
    """
    compiled = None
    if isinstance(field, GuidingField) and field.dim == 2 and not field.phi.time_varying and not field.v:
        compiled = compiled_level(field.phi)
    if compiled is None:
        return lambda t, x: -field(x)
    g, p = compiled.gradient, compiled.params
    gamma, k = float(field.direction), float(field.k)

    def backwards(t: float, x: np.ndarray) -> np.ndarray:
        f, gx, gy = g(float(x[0]), float(x[1]), 0.0, p, 0)
        kf = k * f
        return np.array([-(gamma * -gy - kf * gx), -(gamma * gx - kf * gy)])

    return backwards


def _condition2(composite: CompositeField, i: int, found: list, path_points: list, t: float = 0.0) -> Check:
    obstacle = composite.obstacles[i]
    inside = [p.tolist() for p in path_points if float(obstacle.reactive.value(p, t)) < 0.0]
    mixed = [e for e in found if not e.singular and e.obstacle == i]
    figures = {
        "path singular points inside": inside,
        "equilibria": [(e.kind, e.point.tolist()) for e in mixed],
    }
    name = f"theorem 1 C.2, obstacle {i}"
    if not inside and len(mixed) == 1:
        return Check(name, "holds", figures, "one equilibrium in the mixed area")
    why = (
        "a singular point of the path lies in the reactive area"
        if inside
        else f"the mixed area holds {len(mixed)} equilibria, not one"
    )
    return Check(name, "fails", figures, why)


def _condition3(composite: CompositeField, i: int, t_final: float) -> Check:
    obstacle = composite.obstacles[i]
    alone = replace(composite, obstacles=(obstacle,))
    (_, repulsive) = boundaries(obstacle, 0.0)
    name = f"theorem 1 C.3, obstacle {i}"
    if not repulsive:
        return Check(name, "undecided", {}, "the repulsive boundary is not traced")
    ring = repulsive[0].points
    starts = project(obstacle.reactive, ring[:: max(1, len(ring) // 8)], 0.5 * obstacle.c)
    for start in starts:
        run = simulate(alone, start, t_final)
        values = _values_along(obstacle.reactive, run)
        if float(np.max(values)) >= 0.0:
            figures = {"start": start.tolist(), "reached at t": float(run.t[np.argmax(values >= 0.0)])}
            return Check(
                name, "holds", figures, "a trajectory goes from the repulsive to the reactive boundary"
            )
    return Check(name, "undecided", {"t_final": t_final}, "no simulated trajectory left the mixed area")


def _values_along(phi: Any, run: Any) -> np.ndarray:
    """φᵢ(ξ(t), t) along a trajectory (one call per sample when φᵢ moves)."""
    states = run.states[:, :2]
    if not phi.time_varying:
        return phi.value(states)
    return np.array([float(phi.value(x, t)) for x, t in zip(states, run.t, strict=True)])


# -- Lemma "A common limitation" ----------------------------------------------------------------------
@nonfinite_allowed()
def check_limitation(system: Any, found: list) -> tuple[Check, ...]:
    """Lemma lem_limitation's index bookkeeping per static obstacle (consistency of the search).

    ind(𝓡ᵢ) − ind(𝒬ᵢ) must equal the sum of the indices of the zeros of χ_c found in the mixed area
    (equilibria, and path singular points there, each measured on a small circle around it); with no path
    singular point in the reactive area the lemma gives ind(𝒬ᵢ) = 1, ind(𝓡ᵢ) = 0 and one saddle more than
    nodes, foci and centres. ``system``: a planar composite field or a switching field (its χ_c).
    """
    composite = _planar(system, "indices")
    checks = []
    for i, obstacle in enumerate(composite.obstacles):
        name = f"lemma limitation, obstacle {i}"
        reactive, repulsive = boundaries(obstacle, 0.0)
        zeros = [e for e in found if e.region == "mixed" and (e.obstacle == i or e.obstacle is None)]
        zeros = [e for e in zeros if float(obstacle.reactive.value(e.point)) < 0.0]
        try:
            outer = sum(poincare_index(composite, c) for c in reactive)
            inner = sum(poincare_index(composite, c) for c in repulsive)
            indices = [_local_index(composite, e.point, found) for e in zeros]
        except ParameterError as error:
            why = "an index is not defined: the field vanishes on or next to a boundary or a small circle"
            checks.append(Check(name, "undecided", {"error": str(error)}, why))
            continue
        if not reactive or not repulsive:
            checks.append(Check(name, "undecided", {}, "a boundary could not be traced"))
            continue
        saddles = sum(1 for e in zeros if not e.singular and e.kind == "saddle")
        others = sum(1 for e in zeros if not e.singular and e.kind != "saddle")
        figures = {
            "index along the repulsive boundary": inner,
            "index along the reactive boundary": outer,
            "saddles": saddles,
            "nodes, foci and centres": others,
            "indices of the zeros in the mixed area": indices,
        }
        consistent = outer - inner == sum(indices)
        path_inside = any(
            e.singular and e.obstacle is None and float(obstacle.reactive.value(e.point)) < 0.0 for e in found
        )
        lemma = path_inside or (inner == 1 and outer == 0 and saddles == others + 1)
        if consistent and lemma:
            why = (
                "the indices add up (a path singular point lies inside: the lemma's count does not apply)"
                if path_inside
                else "indices 1 and 0, and one saddle more than nodes, foci and centres, as the lemma says"
            )
            checks.append(Check(name, "holds", figures, why))
        else:
            failed = Check(name, "fails", figures, "the zeros found do not add up to the boundaries' indices")
            checks.append(advised(failed, ADVICE))
    return tuple(checks)


def _local_index(composite: CompositeField, point: np.ndarray, found: list) -> int:
    """The index of the zero ``point`` on a circle around it, clear of the other zeros ``found``."""
    others = [np.linalg.norm(e.point - point) for e in found if np.linalg.norm(e.point - point) > 0.0]
    radius = min([1e-3, *(0.25 * d for d in others)])
    angles = np.linspace(0.0, 2 * np.pi, 64, endpoint=False)
    circle = point + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return poincare_index(composite, circle)


# -- Theorem 2 ----------------------------------------------------------------------------------------
@nonfinite_allowed()
def check_theorem2(system: Any, *, x0: Any = None, found: list | None = None) -> tuple[Check, ...]:
    """Theorem 2's conditions for a planar switching field, per obstacle with switching on.

    - 𝓔ᵢ is one closed curve; C.1 as Theorem 1's;
    - C.2: 𝒲(𝒞_Rδ) ∩ E^ε = ∅ — at a node or focus q of χ_Rδ (a critical point of φᵢ) with (φᵢ(q) − δ)H(q)
      negative definite the inset is q, which must lie outside the band; a saddle's inset is traced
      backwards and must not enter the band;
    - C.3: ξ(0) (if given) outside the reactive areas and σ(0) = 1;
    - the ε_o balls: radius and the points of J_int^o of the construction (which checked them).
    """
    if not isinstance(system, SwitchingField):
        rule = (
            "a SwitchingField (Theorem 2 is about the switching field; check_theorem1 for a composite field)"
        )
        raise ParameterError("system", rule, type(system).__name__)
    composite = _planar(system, "Theorem 2 conditions")
    found = find_equilibria(composite) if found is None else found
    path_points = [e.point for e in found if e.singular and e.obstacle is None]
    checks = []
    for s in system.switching:
        i, obstacle = s.index, composite.obstacles[s.index]
        curves, _ = closed_levels(obstacle.reactive, s.level, sublevel_bounds(obstacle.reactive, s.level))
        ok = len(curves) == 1
        checks.append(
            Check(
                f"theorem 2 E is one closed curve, obstacle {i}",
                "holds" if ok else "fails",
                {"components": len(curves)},
                "𝓔 is a simple closed curve" if ok else "𝓔 has several components",
            )
        )
        checks.append(_condition1(composite, i, found, path_points, x0))
        checks.append(_perturbed_insets(system, s, [e for e in found if e.singular and e.obstacle == i]))
        balls = {"eps_o": s.eps_o, "exits": s.exits.tolist()}
        checks.append(
            Check(f"theorem 2 ε_o balls, obstacle {i}", "holds" if s.enabled else "fails", balls, s.reason)
        )
    points = starts(x0)
    for k, point in enumerate(points):
        outside = all(float(o.reactive.value(point)) >= 0.0 for o in composite.obstacles)
        first = system.initial_mode(point, 0.0) == COMPOSITE
        verdict = "holds" if outside and first else "fails"
        why = (
            "ξ(0) lies outside every reactive area and σ(0) = 1"
            if verdict == "holds"
            else "ξ(0) starts in a reactive area"
        )
        name = "theorem 2 C.3" if len(points) == 1 else f"theorem 2 C.3, start {k}"
        checks.append(Check(name, verdict, {"x0": point.tolist()}, why))
    return tuple(advised(c, ADVICE) for c in checks)


def _perturbed_insets(system: Any, s: Any, singular: list) -> Check:
    composite = system.composite
    obstacle = composite.obstacles[s.index]
    phi = obstacle.reactive

    def in_band(points: np.ndarray) -> np.ndarray:
        return np.abs(phi.value(points) - s.level) <= s.epsilon

    figures = {"singular points": [e.point.tolist() for e in singular]}
    name = f"theorem 2 C.2, obstacle {s.index}"
    perturbed = _Perturbed(system, s.index)
    for e in singular:
        spectrum = np.linalg.eigvalsh((float(phi.value(e.point)) - s.delta) * phi.hessian(e.point))
        if np.all(spectrum < 0.0):
            if in_band(e.point[None])[0]:
                return Check(name, "fails", figures, "a singular point of χ_Rδ lies in the band E^ε")
            continue
        if e.kind != "saddle":
            if _repels(phi, e.point, s.delta):  # a repelling extremum: its inset is the point itself
                if in_band(e.point[None])[0]:
                    return Check(name, "fails", figures, "a singular point of χ_Rδ lies in the band E^ε")
                continue
            return Check(
                name, "undecided", figures, "a degenerate singular point of χ_Rδ: its inset is not computed"
            )
        if _inset_reaches(perturbed, e.point, in_band):
            return Check(name, "fails", figures, "the inset of a saddle of χ_Rδ enters the band E^ε")
    return Check(name, "holds", figures, "no inset of a singular point of χ_Rδ meets the band E^ε")


@dataclass(frozen=True)
class _Perturbed:
    """χ_Rδ of one obstacle as a field of points (for tracing insets)."""

    system: Any
    index: int

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.system.perturbed(self.index, x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self.system.perturbed_jacobian(self.index, x)

"""The paper's assumptions on the path and the obstacles, checked numerically for a planar scenario.

Each check is a :class:`Check`: a name, a verdict (``"holds"``, ``"fails"``, ``"undecided"``), the figures
behind it and one sentence of explanation. :func:`check_assumptions` runs, per obstacle and pair:

- **boundaries** (Assumption assump1bounded and the text after it): the reactive boundary φᵢ = 0 and the
  repulsive boundary φᵢ = cᵢ are each one closed bounded curve (traced by :mod:`gvfield.levelset`);
- **Assumption 1**: the repulsive boundary lies strictly inside the reactive one, dist(𝒬ᵢ, 𝓡ᵢ) > 0;
- **Assumption 2**: a point of the path lies outside every closed reactive area;
- **Assumption 3**: the reactive areas are pairwise disjoint, dist(𝓡ᵢ, 𝓡ⱼ) > 0 with neither inside the other;
- **regular values**: no critical point of φ on the path, of φᵢ on 𝓡ᵢ or 𝒬ᵢ (min ‖∇‖ along the curves).

:func:`check_theorem1` adds Theorem 1's C.1–C.3, :func:`check_theorem2` Theorem 2's conditions for a
switching field, and :func:`check` combines them into a :class:`Report` with a verdict (planar, static
obstacles; moving obstacles on a time grid come next).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from . import _validate
from .composite import CompositeField
from .errors import ParameterError
from .levelset import LevelCurve, closed_levels, lowest_point, sublevel_box, trace_level

__all__ = ["VERDICTS", "Check", "Report", "check", "check_assumptions", "check_theorem1", "check_theorem2"]

VERDICTS = ("holds", "fails", "undecided")
_REGULAR = 1e-8  # ‖∇φ‖ below this (relative to its largest value on the curve) is a critical point


@dataclass(frozen=True)
class Check:
    """One assumption or condition: its verdict, the figures behind it and why.

    Attributes
    ----------
    name
        E.g. ``"assumption 1, obstacle 0"``.
    verdict
        ``"holds"``, ``"fails"`` or ``"undecided"``.
    figures
        Named numbers (distances, gradients, points) as plain Python values (JSON-ready).
    explanation
        One sentence.
    """

    name: str
    verdict: str
    figures: dict = field(default_factory=dict)
    explanation: str = ""

    def __post_init__(self) -> None:
        _validate.choice("verdict", self.verdict, VERDICTS)

    def as_dict(self) -> dict:
        """The check as a JSON-ready dictionary."""
        return {
            "name": self.name,
            "verdict": self.verdict,
            "figures": self.figures,
            "explanation": self.explanation,
        }


def check_assumptions(composite: CompositeField, *, t: float = 0.0, box: Any = None) -> tuple[Check, ...]:
    """The checks of the boundaries, Assumptions 1–3 and the regular values of a planar composite field.

    ``box`` ``(x_min, x_max, y_min, y_max)`` is where the path is traced (default: around the reactive
    areas, enlarged by their size); moving obstacles are checked at time ``t``.
    """
    if not isinstance(composite, CompositeField) or composite.dim != 2:
        raise ParameterError("composite", "a planar CompositeField (the assumptions are planar)", composite)
    time = _validate.finite_float("t", t)
    curves = [_boundaries(i, o, time) for i, o in enumerate(composite.obstacles)]
    checks: list[Check] = []
    for i, (obstacle, (reactive, repulsive)) in enumerate(zip(composite.obstacles, curves, strict=True)):
        checks.append(_closed_check(i, reactive, repulsive))
        if reactive and repulsive:
            checks.append(_assumption1(i, reactive, repulsive))
            checks += [_regular(f"regular value, reactive boundary {i}", reactive, obstacle.reactive, time)]
            checks += [_regular(f"regular value, repulsive boundary {i}", repulsive, obstacle.reactive, time)]
    checks += _assumption3(curves)
    path = _path_curves(composite, curves, box)
    checks.append(_assumption2(composite, path, time))
    checks += [_regular("regular value, path", c, composite.path, 0.0) for c in path[:1]]
    return tuple(checks)


def _boundaries(i: int, obstacle: Any, t: float) -> tuple:
    """The reactive and repulsive curves of obstacle i (empty tuples if they cannot be traced closed)."""
    phi = obstacle.reactive
    try:
        box = sublevel_box(phi, 0.0, t=t, start=lowest_point(phi, t=t))
        reactive, _ = closed_levels(phi, 0.0, box, t=t)
        repulsive, _ = closed_levels(phi, obstacle.c, box, t=t)
    except ParameterError:
        return (), ()
    return reactive, repulsive


def _closed_check(i: int, reactive: tuple, repulsive: tuple) -> Check:
    figures = {"reactive components": len(reactive), "repulsive components": len(repulsive)}
    if len(reactive) == 1 and len(repulsive) == 1:
        return Check(f"boundaries {i}", "holds", figures, "each boundary is one closed bounded curve")
    why = (
        "a boundary could not be traced as closed bounded curves"
        if not reactive or not repulsive
        else ("a boundary has several components (a connected curve is assumed; split the obstacle)")
    )
    return Check(f"boundaries {i}", "fails", figures, why)


def _curve_distance(a: tuple[LevelCurve, ...], b: tuple[LevelCurve, ...]) -> float:
    return float(min(np.min(ca.distance(cb.points)) for ca in a for cb in b))


def _assumption1(i: int, reactive: tuple, repulsive: tuple) -> Check:
    distance = _curve_distance(repulsive, reactive)
    inside = all(np.all(r.contains(q.points)) for r in reactive for q in repulsive)
    figures = {"distance": distance}
    if inside and distance > 0.0:
        return Check(
            f"assumption 1, obstacle {i}", "holds", figures, "the repulsive boundary lies strictly inside"
        )
    return Check(
        f"assumption 1, obstacle {i}", "fails", figures, "the repulsive boundary is not strictly inside"
    )


def _assumption3(curves: list) -> list[Check]:
    checks = []
    for i in range(len(curves)):
        for j in range(i + 1, len(curves)):
            a, b = curves[i][0], curves[j][0]
            if not a or not b:
                checks.append(
                    Check(f"assumption 3, obstacles {i} and {j}", "undecided", {}, "untraced boundary")
                )
                continue
            overlap = any(
                np.any(ca.contains(cb.points)) or np.any(cb.contains(ca.points)) for ca in a for cb in b
            )
            distance = 0.0 if overlap else _curve_distance(a, b)
            ok = distance > 0.0
            why = (
                "the reactive areas are disjoint"
                if ok
                else "the reactive areas overlap (merge the obstacles)"
            )
            verdict = "holds" if ok else "fails"
            checks.append(Check(f"assumption 3, obstacles {i} and {j}", verdict, {"distance": distance}, why))
    return checks


def _path_curves(composite: CompositeField, curves: list, box: Any) -> tuple[LevelCurve, ...]:
    if box is None:
        points = [c.points for reactive, _ in curves for c in reactive]
        if not points:
            raise ParameterError("box", "given for a field without traceable obstacles", None)
        stacked = np.vstack(points)
        low, high = stacked.min(axis=0), stacked.max(axis=0)
        pad = np.max(high - low)
        box = (low[0] - pad, high[0] + pad, low[1] - pad, high[1] + pad)
    try:
        return trace_level(composite.path, 0.0, box)
    except ParameterError:
        return ()


def _assumption2(composite: CompositeField, path: tuple, t: float) -> Check:
    if not path:
        return Check("assumption 2", "undecided", {}, "the path could not be traced in the search box")
    points = np.vstack([c.points for c in path])
    outside = np.ones(len(points), dtype=bool)
    for obstacle in composite.obstacles:
        outside &= obstacle.reactive.value(points, t) > 0.0
    figures = {"fraction of the path's vertices outside": float(outside.mean())}
    if outside.any():
        figures["point"] = points[np.argmax(outside)].tolist()
        return Check("assumption 2", "holds", figures, "a point of the path lies outside every reactive area")
    return Check("assumption 2", "fails", figures, "the reactive areas cover the path (in the search box)")


def _regular(name: str, curve: Any, phi: Any, t: float) -> Check:
    curves = curve if isinstance(curve, tuple) else (curve,)
    points = np.vstack([c.points for c in curves])
    norms = np.linalg.norm(phi.gradient(points, t), axis=-1)
    figures = {"min gradient norm": float(norms.min()), "at": points[np.argmin(norms)].tolist()}
    if norms.min() > _REGULAR * max(1.0, float(norms.max())):
        return Check(name, "holds", figures, "the gradient does not vanish on the curve")
    return Check(
        name, "fails", figures, "a critical point lies on the curve (the level is not a regular value)"
    )


# -- Theorem 1 and the report -------------------------------------------------------------------
def check_theorem1(
    composite: CompositeField, *, x0: Any = None, t_final: float = 50.0, found: list | None = None
) -> tuple[Check, ...]:
    """Theorem 1's conditions C.1–C.3 per obstacle (Assumption 3 lets each be considered alone).

    - C.1: where φ(q)H_φ(q) has all negative eigenvalues (Corollary 3) the local inset is the singular
      point itself; at a saddle of χ_Rᵢ the inset (its stable manifold) is traced backwards from the saddle
      and must not reach 𝒬ᵢ; a degenerate singular point leaves the condition undecided. Path singular
      points need at least one negative eigenvalue of φH (their insets then have measure zero, Lemma
      lemma_inset), and ξ(0) (if given) must not be one. 𝒞_P is bounded within the search box.

    ``found`` is the result of :func:`gvfield.analysis.find_equilibria` on the field, if already computed.
    - C.2: no singular point of the path in the reactive area, and exactly one equilibrium of χ_c in the
      mixed area (:func:`gvfield.analysis.find_equilibria`).
    - C.3: a trajectory of χ_c from the repulsive boundary reaches the reactive boundary (simulated from
      points of 𝒬ᵢ for ``t_final``; undecided if none does).
    """
    from .analysis import find_equilibria

    if not isinstance(composite, CompositeField) or composite.dim != 2 or composite.moving:
        raise ParameterError("composite", "a planar CompositeField of static obstacles", composite)
    found = find_equilibria(composite) if found is None else found
    path_points = [e.point for e in found if e.singular and e.obstacle is None]
    checks = [_condition1(composite, i, found, path_points, x0) for i in range(len(composite.obstacles))]
    checks += [_condition2(composite, i, found, path_points) for i in range(len(composite.obstacles))]
    checks += [_condition3(composite, i, t_final) for i in range(len(composite.obstacles))]
    return tuple(checks)


def _negative_definite(phi: Any, point: np.ndarray) -> list[float]:
    """The eigenvalues of φ(q)H_φ(q) (Corollary 3)."""
    matrix = float(phi.value(point)) * phi.hessian(point)
    return sorted(float(v) for v in np.linalg.eigvalsh(matrix))


def _condition1(composite: CompositeField, i: int, found: list, path_points: list, x0: Any) -> Check:
    obstacle = composite.obstacles[i]
    own = [e for e in found if e.singular and e.obstacle == i]
    spectra = {tuple(e.point.tolist()): _negative_definite(obstacle.reactive, e.point) for e in own}
    path_spectra = [_negative_definite(composite.path, p) for p in path_points]
    figures = {"eigenvalues of φH": {str(k): v for k, v in spectra.items()}, "path": path_spectra}
    name = f"theorem 1 C.1, obstacle {i}"
    if x0 is not None and any(np.allclose(x0, p) for p in path_points):
        return Check(name, "fails", figures, "ξ(0) is a singular point of the path")
    if any(min(s) >= 0.0 for s in path_spectra):
        return Check(
            name, "undecided", figures, "φ(p)H(p) has no negative eigenvalue at a path singular point"
        )
    open_points = [e for e in own if max(spectra[tuple(e.point.tolist())]) >= 0.0]
    undecided = [
        e for e in open_points if e.kind != "saddle" and not _repels(obstacle.reactive, e.point, 0.0)
    ]
    crossing = [e.point.tolist() for e in open_points if e.kind == "saddle" and _inset_meets(obstacle, e)]
    if crossing:
        figures["inset meets the repulsive boundary from"] = crossing
        return Check(
            name, "fails", figures, "the inset of a singular point of χ_R reaches the repulsive boundary"
        )
    if undecided:
        return Check(name, "undecided", figures, "a degenerate singular point: its inset is not computed")
    return Check(
        name,
        "holds",
        figures,
        "the insets of the singular points stay off the repulsive boundary (Corollary 3, repelling extrema, "
        "traced saddle insets)",
    )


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
    """Whether the stable manifold of a saddle of χ_R (traced backwards from it) reaches φ = c."""
    side = float(obstacle.reactive.value(equilibrium.point)) - obstacle.c
    return _inset_reaches(
        obstacle.field, equilibrium.point, lambda x: (obstacle.reactive.value(x) - obstacle.c) * side <= 0.0
    )


def _inset_reaches(field: Any, point: np.ndarray, bad: Any, t_final: float = 50.0) -> bool:
    """Whether the stable manifold of the saddle ``point`` of ``field`` (integrated backwards from it along
    the stable eigenvector, both ways) meets the set where ``bad(points)`` is true."""
    from scipy.integrate import solve_ivp

    values, vectors = np.linalg.eig(field.jacobian(point))
    stable = np.real(vectors[:, int(np.argmin(values.real))])
    for sign in (1.0, -1.0):
        start = point + sign * 1e-6 * stable
        run = solve_ivp(lambda t, x: -field(x), (0.0, t_final), start, rtol=1e-9, atol=1e-12, max_step=0.05)
        if np.any(bad(run.y.T)):
            return True
    return False


def _condition2(composite: CompositeField, i: int, found: list, path_points: list) -> Check:
    obstacle = composite.obstacles[i]
    inside = [p.tolist() for p in path_points if float(obstacle.reactive.value(p)) < 0.0]
    mixed = [e for e in found if not e.singular and e.obstacle == i]
    figures = {
        "path singular points inside": inside,
        "equilibria": [(e.kind, e.point.tolist()) for e in mixed],
    }
    if not inside and len(mixed) == 1:
        return Check(f"theorem 1 C.2, obstacle {i}", "holds", figures, "one equilibrium in the mixed area")
    why = (
        "a singular point of the path lies in the reactive area"
        if inside
        else f"the mixed area holds {len(mixed)} equilibria, not one (change c, l₁, l₂, the gains or φᵢ)"
    )
    return Check(f"theorem 1 C.2, obstacle {i}", "fails", figures, why)


def _condition3(composite: CompositeField, i: int, t_final: float) -> Check:
    from .levelset import project
    from .simulate import simulate

    obstacle = composite.obstacles[i]
    alone = replace(composite, obstacles=(obstacle,))
    (_, repulsive) = _boundaries(i, obstacle, 0.0)
    if not repulsive:
        return Check(f"theorem 1 C.3, obstacle {i}", "undecided", {}, "the repulsive boundary is not traced")
    ring = repulsive[0].points
    starts = project(obstacle.reactive, ring[:: max(1, len(ring) // 8)], 0.5 * obstacle.c)
    for start in starts:
        run = simulate(alone, start, t_final)
        if float(np.max(obstacle.reactive.value(run.states))) >= 0.0:
            figures = {
                "start": start.tolist(),
                "reached at t": float(run.t[np.argmax(obstacle.reactive.value(run.states) >= 0.0)]),
            }
            return Check(
                f"theorem 1 C.3, obstacle {i}",
                "holds",
                figures,
                "a trajectory goes from the repulsive to the reactive boundary",
            )
    return Check(
        f"theorem 1 C.3, obstacle {i}",
        "undecided",
        {"t_final": t_final},
        "no simulated trajectory left the mixed area",
    )


@dataclass(frozen=True)
class Report:
    """The checks of a scenario and the verdict they give.

    ``verdict`` is ``"composite field suffices"``, ``"switching needed"`` (a stable equilibrium in a
    mixed area: ``explanation`` says where) or ``"conditions not met"`` (``explanation`` says which).
    """

    checks: tuple[Check, ...]
    verdict: str
    explanation: str

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "verdict": self.verdict,
            "explanation": self.explanation,
            "checks": [c.as_dict() for c in self.checks],
        }

    def __str__(self) -> str:
        width = max(len(c.name) for c in self.checks)
        lines = [f"{c.name:<{width}}  {c.verdict:<9}  {c.explanation}" for c in self.checks]
        return "\n".join([*lines, f"verdict: {self.verdict} — {self.explanation}"])


def check(system: Any, *, x0: Any = None) -> Report:
    """The assumptions and Theorem 1's conditions of a planar composite field (or, for a planar
    :class:`~gvfield.switching.SwitchingField`, Theorem 2's), and the verdict."""
    from .analysis import find_equilibria
    from .switching import SwitchingField

    if isinstance(system, SwitchingField):
        checks = check_assumptions(system.composite) + check_theorem2(system, x0=x0)
        failed = [c.name for c in checks if c.verdict != "holds"]
        if failed:
            return Report(checks, "conditions not met", "not shown to hold: " + "; ".join(failed))
        return Report(checks, "switching field suffices", "every assumption and condition of Theorem 2 holds")
    composite = system
    found = find_equilibria(composite)
    checks = check_assumptions(composite) + check_theorem1(composite, x0=x0, found=found)
    stable = [e for e in found if not e.singular and e.stable]
    if stable:
        where = ", ".join(f"{np.round(e.point, 4).tolist()} (obstacle {e.obstacle})" for e in stable)
        return Report(
            checks,
            "switching needed",
            f"a stable equilibrium in a mixed area at {where}: use a SwitchingField",
        )
    failed = [c.name for c in checks if c.verdict != "holds"]
    if failed:
        return Report(checks, "conditions not met", "not shown to hold: " + "; ".join(failed))
    return Report(checks, "composite field suffices", "every assumption and condition of Theorem 1 holds")


def check_theorem2(system: Any, *, x0: Any = None) -> tuple[Check, ...]:
    """Theorem 2's conditions for a planar switching field, per obstacle with switching on.

    - 𝓔ᵢ is one closed curve; C.1 as Theorem 1's;
    - C.2: 𝒲(𝒞_Rδ) ∩ E^ε = ∅ — at a node or focus q of χ_Rδ (a critical point of φᵢ) with (φᵢ(q) − δ)H(q)
      negative definite the inset is q, which must lie outside the band; a saddle's inset is traced
      backwards and must not enter the band;
    - C.3: ξ(0) (if given) outside the reactive areas and σ(0) = 1;
    - the ε_o balls: radius and the points of J_int^o of the construction (which checked them).
    """
    from .analysis import find_equilibria
    from .hybrid import COMPOSITE
    from .levelset import closed_levels, sublevel_box

    composite = system.composite
    if composite.dim != 2:
        raise ParameterError("system", "a planar SwitchingField (Theorem 2 is planar)", composite.dim)
    found = find_equilibria(composite)
    path_points = [e.point for e in found if e.singular and e.obstacle is None]
    checks = []
    for s in system.switching:
        i, obstacle = s.index, composite.obstacles[s.index]
        curves, _ = closed_levels(obstacle.reactive, s.level, sublevel_box(obstacle.reactive, s.level))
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
    if x0 is not None:
        point = np.asarray(x0, dtype=float)
        outside = all(float(o.reactive.value(point)) >= 0.0 for o in composite.obstacles)
        first = system.initial_mode(0.0, point) == COMPOSITE
        verdict = "holds" if outside and first else "fails"
        why = (
            "ξ(0) lies outside every reactive area and σ(0) = 1"
            if verdict == "holds"
            else "ξ(0) starts in a reactive area"
        )
        checks.append(Check("theorem 2 C.3", verdict, {"x0": point.tolist()}, why))
    return tuple(checks)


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

"""The paper's assumptions on the path and the obstacles, checked numerically for a planar scenario.

:func:`check_assumptions` runs, at one time t, per obstacle and pair:

- **boundaries** (Assumption assump1bounded and the text after it): the reactive boundary φᵢ = 0 and the
  repulsive boundary φᵢ = cᵢ are each one closed bounded curve (traced by
  :mod:`gvfield.geometry.level_curves`);
- **Assumption 1**: the repulsive boundary lies strictly inside the reactive one, dist(𝒬ᵢ, 𝓡ᵢ) > 0;
- **Assumption 2**: a point of the path lies outside every closed reactive area;
- **Assumption 3**: the reactive areas are pairwise disjoint, dist(𝓡ᵢ, 𝓡ⱼ) > 0 with neither inside the other;
- **regular values**: no critical point of φ on the path, of φᵢ on 𝓡ᵢ or 𝒬ᵢ (min ‖∇‖ along the curves).

:func:`check_assumptions_over` repeats them on a time grid for moving obstacles and keeps, per check, the
worst time. :func:`check_assumption_yuri` gives numerical evidence for Assumption assump_yuri (|φ| and
‖∇φ‖ bounded away from zero away from 𝒫 and 𝒞_P), on a box and along rays out to 1024 times its size.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.continuation import polyline_distance
from ..geometry.equilibria import path_box
from ..geometry.level_curves import LevelCurve, closed_levels, shared_result, sublevel_bounds, trace_level
from ..geometry.level_surfaces import lowest_point
from ..geometry.points import checked_bounds
from ..model.components import composite_of
from ..model.composite import CompositeField
from ..model.implicit import nonfinite_allowed
from .report import Check, advised, severity

__all__ = [
    "ADVICE",
    "boundaries",
    "check_assumption_yuri",
    "check_assumptions",
    "check_assumptions_over",
    "path_bounds",
]

_REGULAR = 1e-8  # ‖∇φ‖ below this (relative to its largest value on the curve) is a critical point

#: What to change when an assumption fails, by the start of the check's name.
ADVICE = {
    "boundaries": "choose cᵢ (or reshape φᵢ) so that φᵢ = 0 and φᵢ = cᵢ are single closed curves, or split "
    "the obstacle into several",
    "assumption 1": "choose cᵢ < 0 with φᵢ increasing outwards, so that the repulsive boundary lies inside",
    "assumption 2": "shrink the reactive areas (raise cᵢ towards 0 or scale φᵢ) so part of the path is free",
    "assumption 3": "shrink the overlapping reactive areas, or merge the obstacles into one reactive area",
    "regular value": "move the level off the critical value (change cᵢ) or reshape the function",
    "assumption yuri": "describe the same path by another φ whose |φ| and ‖∇φ‖ grow away from the path "
    "and its critical points (e.g. a polynomial such as x² + y² − R²)",
}


@nonfinite_allowed()
def check_assumptions(system: Any, *, t: float = 0.0, bounds: Any = None) -> tuple[Check, ...]:
    """The checks of the boundaries, Assumptions 1–3 and the regular values of a planar system.

    ``system`` is a planar system :func:`gvfield.simulate` takes (its composite field's path and obstacles
    are checked, :func:`~gvfield.model.components.composite_of`); ``bounds`` ``(2, 2)`` is where the path
    is traced (default :func:`path_bounds`); moving obstacles are checked at time ``t``.
    """
    composite = composite_of(system)
    time = validation.finite_float("t", t)
    bounds = None if bounds is None else checked_bounds(bounds, 2)
    curves = [boundaries(o, time) for o in composite.obstacles]
    checks: list[Check] = []
    for i, (obstacle, (reactive, repulsive)) in enumerate(zip(composite.obstacles, curves, strict=True)):
        checks.append(_closed_check(i, reactive, repulsive))
        if reactive and repulsive:
            checks.append(_assumption1(i, reactive, repulsive))
            phi, c = obstacle.reactive, obstacle.c
            checks.append(_regular(f"regular value, reactive boundary {i}", reactive, phi, time, 0.0))
            checks.append(_regular(f"regular value, repulsive boundary {i}", repulsive, phi, time, c))
    checks += _assumption3(curves)
    path, error = _path_curves(composite, curves, bounds)
    checks.append(_assumption2(composite, path, time))
    if path:
        checks.append(_regular("regular value, path", path, composite.path, 0.0))
    elif error is not None and "regular value" in str(error):
        bad = "the path cannot be traced through a critical point of φ (0 is not a regular value)"
        checks.append(Check("regular value, path", "fails", {"error": str(error)}, bad))
    return tuple(advised(c, ADVICE) for c in checks)


@nonfinite_allowed()
def boundaries(obstacle: Any, t: float) -> tuple:
    """The reactive and repulsive curves of an obstacle at time t (empty tuples if not traced closed);
    found once per :func:`~gvfield.geometry.level_curves.shared_traces` block (once per check)."""
    return shared_result(("boundaries", id(obstacle), float(t)), lambda: _boundaries(obstacle, t), obstacle)


def _boundaries(obstacle: Any, t: float) -> tuple:
    phi = obstacle.reactive
    try:
        box = sublevel_bounds(phi, 0.0, t=t, start=lowest_point(phi, t=t))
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
    figures = {"distance": distance, "repulsive inside reactive": inside}
    name = f"assumption 1, obstacle {i}"
    if inside and distance > 0.0:
        return Check(name, "holds", figures, "the repulsive boundary lies strictly inside the reactive one")
    return Check(name, "fails", figures, "the repulsive boundary is not strictly inside the reactive one")


def _assumption3(curves: list) -> list[Check]:
    checks = []
    for i in range(len(curves)):
        for j in range(i + 1, len(curves)):
            name = f"assumption 3, obstacles {i} and {j}"
            a, b = curves[i][0], curves[j][0]
            if not a or not b:
                checks.append(Check(name, "undecided", {}, "a reactive boundary could not be traced"))
                continue
            overlap = any(
                np.any(ca.contains(cb.points)) or np.any(cb.contains(ca.points)) for ca in a for cb in b
            )
            distance = 0.0 if overlap else _curve_distance(a, b)
            if distance > 0.0:
                checks.append(Check(name, "holds", {"distance": distance}, "the reactive areas are disjoint"))
            else:
                checks.append(Check(name, "fails", {"distance": distance}, "the reactive areas overlap"))
    return checks


@nonfinite_allowed()
def path_bounds(composite: CompositeField, curves: list | None = None, t: float = 0.0) -> np.ndarray:
    """The box ``(2, 2)`` around the reactive areas at t (of the reactive ``curves`` of :func:`boundaries`,
    if traced already), enlarged by their size on every side; without obstacles, around the closed path
    (:func:`~gvfield.geometry.equilibria.path_box`)."""
    curves = [boundaries(o, t) for o in composite.obstacles] if curves is None else curves
    points = [c.points for reactive, _ in curves for c in reactive]
    if not composite.obstacles:
        return path_box(composite)  # around the closed path, or ParameterError (bounds)
    if not points:
        raise ParameterError("bounds", "given for a field without traceable obstacles", None)
    stacked = np.vstack(points)
    low, high = stacked.min(axis=0), stacked.max(axis=0)
    pad = np.max(high - low)
    return np.stack([low - pad, high + pad], axis=-1)


def _path_curves(composite: CompositeField, curves: list, bounds: Any) -> tuple[tuple, Exception | None]:
    """The path's components in the box, and the tracing error if it failed."""
    try:
        box = path_bounds(composite, curves) if bounds is None else bounds
        return trace_level(composite.path, 0.0, box), None
    except ParameterError as error:
        return (), error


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


def _regular(name: str, curves: tuple, phi: Any, t: float, level: float = 0.0) -> Check:
    """min ‖∇φ‖ over the vertices, and Newton's method on ∇φ = 0 from the vertices where ‖∇φ‖ is
    locally smallest along the curve: a critical point on the level (a crossing the tracing stepped over,
    as at a lemniscate's node) fails too."""
    points = np.vstack([c.points for c in curves])
    norms = np.linalg.norm(phi.gradient(points, t), axis=-1)
    scale = max(1.0, float(norms.max()))
    figures = {"min gradient norm": float(norms.min()), "at": points[np.argmin(norms)].tolist()}
    bad = "a critical point lies on the curve (the level is not a regular value)"
    if not norms.min() > _REGULAR * scale:
        return Check(name, "fails", figures, bad)
    for q in _critical_near(phi, t, curves):
        if abs(float(phi.value(q, t)) - level) <= 1e-9 * (1.0 + abs(level)):
            figures.update({"min gradient norm": 0.0, "at": q.tolist()})
            return Check(name, "fails", figures, bad)
    return Check(name, "holds", figures, "the gradient does not vanish on the curve")


def _critical_near(phi: Any, t: float, curves: tuple, count: int = 8) -> list[np.ndarray]:
    """Critical points of φ(·, t) reached by Newton's method from the vertices of local minimum ‖∇φ‖."""
    found = []
    for curve in curves:
        norms = np.linalg.norm(phi.gradient(curve.points, t), axis=-1)
        minima = np.flatnonzero((norms <= np.roll(norms, 1)) & (norms <= np.roll(norms, -1)))
        for x in curve.points[minima[np.argsort(norms[minima])][:count]]:
            y = np.array(x, dtype=float)
            with np.errstate(all="ignore"):
                for _ in range(12):
                    try:
                        y = y - np.linalg.solve(phi.hessian(y, t), phi.gradient(y, t))
                    except np.linalg.LinAlgError:
                        break
            if np.all(np.isfinite(y)) and np.linalg.norm(phi.gradient(y, t)) <= 1e-10 * (1 + np.abs(y).max()):
                found.append(y)
    return found


# -- moving obstacles: the worst time of a grid -------------------------------------------------------
@nonfinite_allowed()
def check_assumptions_over(system: Any, times: Sequence[float], *, bounds: Any = None) -> tuple[Check, ...]:
    """:func:`check_assumptions` at every time of ``times``; per check the worst time is kept.

    For equal verdicts the time with the smallest distance (or gradient norm) is the worst; the figures
    gain ``"t"`` (that time) and ``"times checked"``, and the explanation says over which interval.
    """
    grid = _times(times)
    per_time = [check_assumptions(system, t=t, bounds=bounds) for t in grid]
    names = list(dict.fromkeys(c.name for checks in per_time for c in checks))
    result = []
    for name in names:
        found = [(t, c) for t, checks in zip(grid, per_time, strict=True) for c in checks if c.name == name]
        t, chosen = max(found, key=lambda tc: (severity(tc[1]), -_margin(tc[1])))
        figures = {**chosen.figures, "t": t, "times checked": len(grid)}
        span = f" (worst of {len(grid)} times in [{grid[0]:g}, {grid[-1]:g}], at t = {t:g})"
        result.append(Check(name, chosen.verdict, figures, chosen.explanation + span, chosen.advice))
    return tuple(result)


def _times(times: Any) -> list[float]:
    grid = np.atleast_1d(np.asarray(times, dtype=float))
    if grid.ndim != 1 or len(grid) == 0 or not np.all(np.isfinite(grid)):
        raise ParameterError("times", "a non-empty sequence of finite times", times)
    return sorted(float(t) for t in grid)


def _margin(check: Check) -> float:
    for key in ("distance", "min gradient norm", "fraction of the path's vertices outside"):
        if key in check.figures:
            return float(check.figures[key])
    return 0.0


# -- Assumption yuri ----------------------------------------------------------------------------------
@nonfinite_allowed()
def check_assumption_yuri(
    system: Any, *, bounds: Any = None, singular: Sequence[Any] = ()
) -> tuple[Check, ...]:
    """Numerical evidence for Assumption assump_yuri: for every κ > 0,
    inf{|φ(ξ)| : dist(ξ, 𝒫) ≥ κ} > 0 and inf{‖∇φ(ξ)‖ : dist(ξ, 𝒞_P) ≥ κ} > 0.

    Inside the box ``bounds`` ``(2, 2)`` (default :func:`path_bounds`) the minimum of |φ| (of ‖∇φ‖) over
    a 101 × 101 grid, at the points at least κ = 2 % of the box from the traced path (from the
    ``singular`` points 𝒞_P), must be positive. Beyond it, along 72 rays from the box's centre at radii
    R·2ᵏ (R its half-diagonal, k = 0 … 10): the assumption fails if |φ| (‖∇φ‖) decreases at every step
    to below 10⁻³ of its first value along a ray whose far points Newton's method does not bring within
    κ·2ᵏ of 𝒫 (of 𝒞_P) — the values decay to zero away from the set. This is evidence, not a proof: a
    decay beyond 1024 R, or between the rays, is not seen. ``system``: as for :func:`check_assumptions`.
    """
    composite = composite_of(system)
    phi = composite.path
    box = path_bounds(composite) if bounds is None else checked_bounds(bounds, 2)
    try:
        path = trace_level(phi, 0.0, box)
    except ParameterError:
        path = ()
    points = [np.asarray(p, dtype=float) for p in singular]
    return (
        advised(_yuri(False, phi, box, _near_path(path), _value_newton(phi)), ADVICE),
        advised(_yuri(True, phi, box, _near_points(points), _gradient_newton(phi)), ADVICE),
    )


def _yuri(gradient: bool, phi: Any, box: np.ndarray, near: Any, newton: Any) -> Check:
    """The part of Assumption yuri on ‖∇φ‖ (``gradient``) or on |φ|, in the box ``(2, 2)``."""
    name = "assumption yuri, ‖∇φ‖" if gradient else "assumption yuri, |φ|"
    (x0, x1), (y0, y1) = box
    size = float(np.hypot(x1 - x0, y1 - y0))
    kappa = 0.02 * size

    def measure(x: np.ndarray) -> np.ndarray:
        return np.linalg.norm(phi.gradient(x), axis=-1) if gradient else np.abs(phi.value(x))

    xs, ys = np.meshgrid(np.linspace(x0, x1, 101), np.linspace(y0, y1, 101))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=-1)
    far = near(grid) >= kappa
    inside = float(measure(grid[far]).min()) if far.any() else float("inf")
    decay = _decaying_ray(measure, newton, box, kappa)
    figures = {"kappa": kappa, "min in the box": inside}
    what = "‖∇φ‖" if gradient else "|φ|"
    away = "𝒞_P" if gradient else "𝒫"
    if decay is not None:
        figures["decays along the ray through"] = decay
        return Check(name, "fails", figures, f"{what} decays to zero along a ray away from {away}")
    if not inside > 0.0:
        return Check(name, "fails", figures, f"{what} vanishes in the box at a point away from {away}")
    return Check(name, "holds", figures, f"{what} stays away from zero away from {away} (box and 72 rays)")


def _decaying_ray(measure: Any, newton: Any, box: np.ndarray, kappa: float) -> list[float] | None:
    """A far point of a ray from the box's centre along which the measure decays to zero away from the
    set (Newton's method does not bring it near), or None."""
    (x0, x1), (y0, y1) = box
    centre = np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)])
    radius = 0.5 * float(np.hypot(x1 - x0, y1 - y0))
    angles = np.linspace(0.0, 2 * np.pi, 72, endpoint=False)
    units = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    scales = radius * 2.0 ** np.arange(11)
    rays = centre + scales[:, None, None] * units[None]  # (11, 72, 2)
    with np.errstate(all="ignore"):
        values = measure(rays.reshape(-1, 2)).reshape(len(scales), len(angles))
    first = values[0]
    with np.errstate(invalid="ignore"):
        steps = np.diff(values, axis=0) <= 0.0
    decreasing = np.all(steps, axis=0) & (values[-1] < 1e-3 * first) & (first > 0)
    for j in np.flatnonzero(decreasing):
        far_point = rays[-1, j]
        landed = newton(far_point)
        if landed is None or np.linalg.norm(landed - far_point) > kappa * scales[-1] / radius:
            return far_point.tolist()
    return None


def _near_path(path: tuple) -> Any:
    if not path:
        return lambda x: np.full(len(x), np.inf)
    return lambda x: np.min([polyline_distance(c.points, c.closed, x) for c in path], axis=0)


def _near_points(points: list[np.ndarray]) -> Any:
    if not points:
        return lambda x: np.full(len(x), np.inf)
    stacked = np.stack(points)
    return lambda x: np.min(np.linalg.norm(x[:, None, :] - stacked[None], axis=-1), axis=1)


def _value_newton(phi: Any) -> Any:
    """Newton's method onto φ = 0 from a point: the point reached, or None if it does not converge."""

    def newton(x: np.ndarray) -> np.ndarray | None:
        y = np.array(x, dtype=float)
        for _ in range(30):
            g = phi.gradient(y)
            norm2 = float(g @ g)
            if not norm2 > 0.0:
                return None
            y = y - float(phi.value(y)) / norm2 * g
        return y if abs(float(phi.value(y))) <= 1e-9 * max(1.0, float(np.sqrt(norm2))) else None

    return newton


def _gradient_newton(phi: Any) -> Any:
    """Newton's method onto ∇φ = 0 from a point: the point reached, or None if it does not converge."""

    def newton(x: np.ndarray) -> np.ndarray | None:
        y = np.array(x, dtype=float)
        for _ in range(30):
            try:
                y = y - np.linalg.solve(phi.hessian(y), phi.gradient(y))
            except np.linalg.LinAlgError:
                return None
        return y if np.linalg.norm(phi.gradient(y)) <= 1e-9 else None

    return newton

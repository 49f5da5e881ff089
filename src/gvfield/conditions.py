"""The paper's assumptions on the path and the obstacles, checked numerically for a planar scenario.

Each check is a :class:`Check`: a name, a verdict (``"holds"``, ``"fails"``, ``"undecided"``), the figures
behind it and one sentence of explanation. :func:`check_assumptions` runs, per obstacle and pair:

- **boundaries** (Assumption assump1bounded and the text after it): the reactive boundary φᵢ = 0 and the
  repulsive boundary φᵢ = cᵢ are each one closed bounded curve (traced by :mod:`gvfield.levelset`);
- **Assumption 1**: the repulsive boundary lies strictly inside the reactive one, dist(𝒬ᵢ, 𝓡ᵢ) > 0;
- **Assumption 2**: a point of the path lies outside every closed reactive area;
- **Assumption 3**: the reactive areas are pairwise disjoint, dist(𝓡ᵢ, 𝓡ⱼ) > 0 with neither inside the other;
- **regular values**: no critical point of φ on the path, of φᵢ on 𝓡ᵢ or 𝒬ᵢ (min ‖∇‖ along the curves).

The theorem conditions and the report that combines them are built on these (issue 5).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _validate
from .composite import CompositeField
from .errors import ParameterError
from .levelset import LevelCurve, closed_levels, lowest_point, sublevel_box, trace_level

__all__ = ["VERDICTS", "Check", "check_assumptions"]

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

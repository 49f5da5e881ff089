"""The Poincaré index (winding number) of a planar field along a closed curve, refined adaptively so that
no turn is missed (Lemma "A common limitation" counts the equilibria of χ_c with it).

>>> import numpy as np
>>> angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
>>> square = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
>>> poincare_index(lambda p: p * [1.0, -1.0], square)  # a saddle
-1
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.implicit import nonfinite_allowed
from .systems import analysed_field, is_field_of_points

__all__ = ["poincare_index"]

_MAX_DEPTH = 40


@nonfinite_allowed()
def poincare_index(field: Any, curve: Any, *, t: float = 0.0, max_turn: float = math.pi / 8) -> int:
    """The Poincaré index (winding number) of a planar field along a closed curve.

    Parameters
    ----------
    field
        A planar system :func:`gvfield.simulate` takes — a
        :class:`~gvfield.model.composite.CompositeField`, a baseline (its own field), a
        :class:`~gvfield.switching.field.SwitchingField` (the index of its mode-1 field χ_c, see
        :mod:`gvfield.geometry.systems`) — or a callable ``points (m, 2) → (m, 2)``.
    curve
        A closed polyline ``(m, 2)`` (the last vertex is joined to the first) or a closed
        :class:`~gvfield.geometry.level_curves.LevelCurve` (new vertices are then projected onto its level).
    t
        The time at which a system is evaluated (moving obstacles).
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
        after refinement, on it), or is not closed; for a field that is not planar.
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
    """points ``(m, 2)`` → vectors ``(m, 2)`` (NaN where a normalized field is undefined)."""
    system = field
    if hasattr(field, "composite") and not is_field_of_points(field):
        system = analysed_field(field, "index")  # a switching field: χ_c
    if is_field_of_points(system) and hasattr(system, "dim"):
        if system.dim != 2:
            raise ParameterError(
                "field", "a planar field (the Poincaré index is defined in the plane)", system.dim
            )
        return lambda p: system(p, t, on_singular="nan", backend="numpy")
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
    if depth >= _MAX_DEPTH:
        raise ParameterError(
            "curve", "a curve that keeps clear of the equilibria (the field turns ever faster)", a.tolist()
        )
    mid = np.asarray(project(0.5 * (a + b)), dtype=float)
    vm = evaluate(mid[None])[0]
    return _turn(evaluate, project, a, mid, va, vm, max_turn, scale, depth + 1) + _turn(
        evaluate, project, mid, b, vm, vb, max_turn, scale, depth + 1
    )

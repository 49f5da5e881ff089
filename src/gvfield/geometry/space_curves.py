"""Curves in ℝⁿ, {φ₁ = … = φₙ₋₁ = 0} of a :class:`~gvfield.model.curve_path.CurvePath`, traced as polylines.

:func:`trace_curve` follows the path from a seed by predictor–corrector continuation
(:mod:`gvfield.geometry.continuation`): steps along the unit tangent γ⊗(∇φ₁, …, ∇φₙ₋₁)/‖⊗‖ — the path's
direction of travel — each corrected back onto the curve by minimum-norm Gauss–Newton to round-off. A closed
curve is returned closed; a curve that leaves the search box ``bounds`` ``(n, 2)`` is returned open,
clipped at the box (and followed in both directions from the seed). The result, a :class:`SpaceCurve`,
is the traced curve of the model's :class:`~gvfield.model.curve_path.CurvePath` (the equations); it works
with :func:`gvfield.geometry.curve_zeros.zeros_along` and
:func:`gvfield.geometry.curve_zeros.curve_intersections` as planar level curves do.
:func:`path_equations` gives the equations continued, for a projection onto the path curve
(:func:`~gvfield.geometry.continuation.project_onto`).

>>> from gvfield.model.curve_path import CurvePath
>>> curve = trace_curve(CurvePath(["z", "x**2 + y**2 - 1"]), [1.0, 0.0, 0.1])
>>> curve.closed, round(curve.length, 3)
(True, 6.283)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.curve_path import CurvePath
from ..model.implicit import nonfinite_allowed
from .continuation import CurveEquations, Polyline, march, project_onto
from .points import checked_bounds

__all__ = ["SpaceCurve", "path_equations", "trace_curve"]


@dataclass(frozen=True, eq=False)
class SpaceCurve(Polyline):
    """One component of a path curve in ℝⁿ, traced: a polyline whose vertices lie on the curve.

    The traced counterpart of a :class:`~gvfield.model.curve_path.CurvePath` (the surfaces whose common
    zero set the curve is), as :class:`~gvfield.geometry.level_curves.LevelCurve` is of a planar level.

    Attributes
    ----------
    points
        The vertices, ``(m, n)``, in the path's direction of travel; a closed curve does not repeat
        its first vertex.
    closed
        False if the curve leaves the search box (it then ends at its first vertices outside).
    path
        The :class:`~gvfield.model.curve_path.CurvePath`.
    t
        The time of the surfaces (they are static: 0).
    """

    points: np.ndarray
    closed: bool
    path: CurvePath
    t: float = 0.0

    def __post_init__(self) -> None:
        points = np.array(self.points, dtype=float)
        points.setflags(write=False)
        object.__setattr__(self, "points", points)

    @property
    def functions(self) -> tuple:
        """The surfaces φ₁, …, φₙ₋₁."""
        return tuple(self.path.surfaces)

    @property
    def levels(self) -> np.ndarray:
        """Their levels (zeros)."""
        return np.zeros(len(self.path.surfaces))

    def project(self, points: Any) -> np.ndarray:
        """Points ``(..., n)`` moved onto the curve by minimum-norm Gauss–Newton (unmoved if it fails)."""
        p = np.array(points, dtype=float)
        curve = path_equations(self.path, self.t, tol=1e-13)
        flat = p.reshape(-1, p.shape[-1])
        for k, x in enumerate(flat):
            y = project_onto(curve, x)
            if y is not None:
                flat[k] = y
        return flat.reshape(p.shape)


def _anywhere(x: np.ndarray) -> bool:
    return True


@nonfinite_allowed()
def path_equations(
    path: CurvePath,
    t: float = 0.0,
    *,
    max_step: float = 1.0,
    max_angle: float = 0.5,
    tol: float = 1e-12,
    inside: Any = _anywhere,
) -> CurveEquations:
    """The equations φ₁ = … = φₙ₋₁ = 0 of the path curve, to be continued or projected onto.

    ``max_step``, ``max_angle`` (radians) and ``tol`` as for :func:`trace_curve`; ``inside`` the search box
    as a predicate on points ``(n,)`` (default: everywhere).
    """
    levels = np.zeros(len(path.surfaces))
    return CurveEquations(tuple(path.surfaces), levels, t, max_step, math.cos(max_angle), tol, inside)


@nonfinite_allowed()
def trace_curve(
    path: CurvePath,
    seed: Any,
    *,
    bounds: Any = None,
    max_step: float | None = None,
    max_angle: float = 0.05,
    tol: float = 1e-12,
) -> SpaceCurve:
    """The component of the path curve through (a point near) ``seed``, as a polyline.

    Parameters
    ----------
    path
        The path, a :class:`~gvfield.model.curve_path.CurvePath` in ℝⁿ.
    seed
        A point near the curve, ``(n,)``: it is first moved onto the curve.
    bounds
        The search box ``(n, 2)`` of (low, high) per coordinate, holding the seed; default a cube of
        half-side 100 (1 + ‖seed‖) around the seed.
    max_step
        The longest segment (default 0.025 (1 + ‖seed‖)).
    max_angle
        The largest turn of the tangent per segment (radians, at most 0.5).
    tol
        ‖φ‖∞ at every vertex is at most ``tol``.

    Raises
    ------
    ParameterError
        For a bad argument, a seed that cannot be moved onto the curve, or where the curve cannot be
        followed (the gradients become dependent, a singular point of the path).
    """
    if not isinstance(path, CurvePath):
        raise ParameterError("path", "a CurvePath", path)
    n = path.dim
    x0 = np.asarray(validation.vector("seed", seed, n), dtype=float)
    scale = 1.0 + float(np.linalg.norm(x0))
    box = _bounds(bounds, x0, scale, n)
    step = 0.025 * scale if max_step is None else validation.positive_float("max_step", max_step)
    angle = validation.positive_float("max_angle", max_angle)
    if angle > 0.5:
        raise ParameterError("max_angle", "at most 0.5 (radians)", max_angle)
    accuracy = validation.positive_float("tol", tol)

    def inside(x: np.ndarray) -> bool:
        return bool(np.all(x >= box[:, 0]) and np.all(x <= box[:, 1]))

    curve = path_equations(path, max_step=step, max_angle=angle, tol=accuracy, inside=inside)
    start = project_onto(curve, x0)
    if start is None:
        raise ParameterError("seed", "a point close enough to the curve to be moved onto it", x0.tolist())

    def critical(x: np.ndarray) -> None:
        raise ParameterError(
            "path",
            "a curve along which the surfaces' gradients stay independent (it cannot be followed near "
            f"{validation.rounded(x)})",
            path,
        )

    sign = float(path.direction)
    forward, closed = march(curve, start, sign, critical)
    if closed:
        return SpaceCurve(np.array(forward), True, path)
    backward, _ = march(curve, start, -sign, critical)
    return SpaceCurve(np.array(backward[:0:-1] + forward), False, path)


def _bounds(bounds: Any, seed: np.ndarray, scale: float, n: int) -> np.ndarray:
    """The search box ``(n, 2)``: the given one, which must hold the seed, or the default cube."""
    if bounds is None:
        return np.stack([seed - 100 * scale, seed + 100 * scale], axis=-1)
    box = checked_bounds(bounds, n)
    if not np.all((box[:, 0] <= seed) & (seed <= box[:, 1])):
        raise ParameterError("bounds", "a box that holds the seed", bounds)
    return box

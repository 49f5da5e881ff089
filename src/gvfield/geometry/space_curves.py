"""Curves in ℝⁿ, {φ₁ = … = φₙ₋₁ = 0} of a :class:`~gvfield.model.curve_path.CurvePath`, traced as polylines.

:func:`trace_curve` follows the path from a seed by predictor–corrector continuation
(:mod:`gvfield.geometry.continuation`): steps along the unit tangent γ⊗(∇φ₁, …, ∇φₙ₋₁)/‖⊗‖ — the path's
direction of travel — each corrected back onto the curve by minimum-norm Gauss–Newton to round-off. A closed
curve is returned closed; a curve that leaves the search box is returned open, clipped at the box (and
followed in both directions from the seed). The result works with
:func:`gvfield.geometry.level_curves.zeros_along` and
:func:`gvfield.geometry.level_curves.curve_intersections` as planar level curves do.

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
from .continuation import Curve, Polyline, march, project_onto

__all__ = ["SpaceCurve", "trace_curve"]


@dataclass(frozen=True, eq=False)
class SpaceCurve(Polyline):
    """One component of a path curve in ℝⁿ: a polyline whose vertices lie on the curve.

    Attributes
    ----------
    points
        The vertices, ``(m, n)``, in the path's direction of travel; a closed curve does not repeat
        its first vertex.
    closed
        False if the curve leaves the search box (it then ends at its first vertices outside).
    path
        The :class:`~gvfield.model.curve_path.CurvePath`.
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
        curve = _curve(self.path, self.t, 1.0, 0.5, 1e-13, lambda x: True)
        flat = p.reshape(-1, p.shape[-1])
        for k, x in enumerate(flat):
            y = project_onto(curve, x)
            if y is not None:
                flat[k] = y
        return flat.reshape(p.shape)


def _curve(path: CurvePath, t: float, max_step: float, max_angle: float, tol: float, inside: Any) -> Curve:
    levels = np.zeros(len(path.surfaces))
    return Curve(tuple(path.surfaces), levels, t, max_step, math.cos(max_angle), tol, inside)


def trace_curve(
    path: CurvePath,
    seed: Any,
    *,
    box: Any = None,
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
    box
        The search box ``(n, 2)`` of (low, high) per coordinate, default a cube of half-side
        100 (1 + ‖seed‖) around the seed.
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
    bounds = _box(box, x0, scale, n)
    step = 0.025 * scale if max_step is None else validation.positive_float("max_step", max_step)
    angle = validation.positive_float("max_angle", max_angle)
    if angle > 0.5:
        raise ParameterError("max_angle", "at most 0.5 (radians)", max_angle)
    accuracy = validation.positive_float("tol", tol)

    def inside(x: np.ndarray) -> bool:
        return bool(np.all(x >= bounds[:, 0]) and np.all(x <= bounds[:, 1]))

    curve = _curve(path, 0.0, step, angle, accuracy, inside)
    start = project_onto(curve, x0)
    if start is None:
        raise ParameterError("seed", "a point close enough to the curve to be moved onto it", x0.tolist())

    def critical(x: np.ndarray) -> None:
        raise ParameterError(
            "path",
            "a curve along which the surfaces' gradients stay independent (it cannot be followed near "
            f"{np.round(x, 6).tolist()})",
            path,
        )

    sign = float(path.direction)
    forward, closed = march(curve, start, sign, critical)
    if closed:
        return SpaceCurve(np.array(forward), True, path)
    backward, _ = march(curve, start, -sign, critical)
    return SpaceCurve(np.array(backward[:0:-1] + forward), False, path)


def _box(box: Any, seed: np.ndarray, scale: float, n: int) -> np.ndarray:
    if box is None:
        return np.stack([seed - 100 * scale, seed + 100 * scale], axis=-1)
    try:
        bounds = np.asarray(box, dtype=float)
    except (TypeError, ValueError):
        bounds = None
    if bounds is None or bounds.shape != (n, 2) or not np.all(np.isfinite(bounds)):
        rule = f"finite (low, high) bounds for each of the {n} coordinates, shape ({n}, 2)"
        raise ParameterError("box", rule, box)
    if not np.all(bounds[:, 0] < bounds[:, 1]) or not np.all((bounds[:, 0] <= seed) & (seed <= bounds[:, 1])):
        raise ParameterError("box", "low < high per coordinate, with the seed inside", box)
    return bounds

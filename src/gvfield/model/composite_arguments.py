"""The arguments of :class:`~gvfield.model.composite.CompositeField`, validated: the path, the obstacles,
and whether gains given again agree with the path's own."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ParameterError
from .curve_path import CurvePath
from .implicit import Implicit, ImplicitFunction
from .obstacle import Obstacle

__all__ = ["composite_obstacles", "composite_path", "same_gains"]


def composite_path(value: Any) -> ImplicitFunction | CurvePath:
    """Validate the path: a planar φ (or formula), or a CurvePath in any dimension."""
    if isinstance(value, CurvePath):
        return value
    path = Implicit(value) if isinstance(value, str) else value
    if not isinstance(path, ImplicitFunction):
        raise ParameterError("path", "an implicit function, a formula or a CurvePath", value)
    if path.dim != 2:
        raise ParameterError(
            "path",
            "a CurvePath in ℝⁿ for n > 2 (a path is the intersection of n − 1 surfaces: "
            "CurvePath([φ₁, …, φₙ₋₁], k=...); one function is a path only in ℝ²)",
            f"a function of dimension {path.dim}",
        )
    if path.time_varying:
        raise ParameterError("path", "a static function (the desired path does not move)", path)
    return path


def composite_obstacles(value: Any, dim: int) -> tuple[Obstacle, ...]:
    """The obstacles as a tuple of :class:`Obstacle` of dimension ``dim``, or :class:`ParameterError`."""
    rule = "a sequence of Obstacle (empty for none)"
    if isinstance(value, str | bytes | dict):
        raise ParameterError("obstacles", rule, value)
    try:
        obstacles = tuple(value)
    except TypeError:  # not iterable (None, a number, a 0-d array)
        raise ParameterError("obstacles", rule, value) from None
    for i, obstacle in enumerate(obstacles):
        if not isinstance(obstacle, Obstacle):
            raise ParameterError(f"obstacles[{i}]", "an Obstacle", obstacle)
        if obstacle.dim != dim:
            raise ParameterError(f"obstacles[{i}]", f"of the path's dimension {dim}", obstacle.dim)
    return obstacles


def same_gains(given: Any, own: tuple[float, ...]) -> bool:
    """Whether ``given`` (a number or a sequence, lists and arrays alike) equals the numbers ``own``."""
    try:
        gains = np.broadcast_to(np.asarray(given, dtype=float), (len(own),))
    except (TypeError, ValueError):
        return False
    return bool(np.all(gains == np.asarray(own, dtype=float)))

"""Attribute a numerical failure of a builder to the user's function at fault (internal).

When building the composite or the switching field fails with a numerical problem (an overflow, a NaN,
an :class:`~gvfield.errors.EvaluationError`) that the library reports at the whole system
(``switching: … overflow …``), :func:`blame` samples each function of the scenario — the path, then
the obstacles in order — on the region the construction samples (a box around the obstacles' reactive
boundaries, enlarged by half its size on every side; ``[-10, 10]ⁿ`` if none can be traced) and returns a
:class:`~gvfield.scenario.schema.Fail` at the key of the first function whose value, gradient or
Hessian is not finite there (or is beyond :data:`HUGE`, where the field's products overflow), naming the
point. None if every function is finite there (the failure is then reported where it happened).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import GvfieldError
from ..model.composite import CompositeField
from ..model.implicit import nonfinite_allowed
from ..switching.setup import geometry_module
from .schema import Fail

__all__ = ["HUGE", "blame", "sample_box"]

#: Values of a function or of its derivatives beyond this size are unusable (their products overflow).
HUGE = 1e150
#: The box searched when no obstacle's box can be computed.
_DEFAULT_HALF_WIDTH = 10.0


def sample_box(composite: CompositeField) -> np.ndarray:
    """The box ``(n, 2)`` around the obstacles' reactive boundaries, enlarged by half its size per side."""
    corners = []
    side = geometry_module(composite)
    for i in range(len(composite.obstacles)):
        try:
            with nonfinite_allowed(), np.errstate(all="ignore"):
                geometry = side.obstacle_geometry(composite, i)
        except (GvfieldError, ArithmeticError, ValueError):
            continue
        bounds = getattr(geometry, "bounds", None)
        if bounds is None:  # ℝⁿ: the sampled reactive surface
            points = np.asarray(getattr(getattr(geometry, "reactive", None), "points", np.empty((0, 0))))
            if points.ndim != 2 or not len(points):
                continue
            bounds = np.stack([points.min(axis=0), points.max(axis=0)], axis=-1)
        bounds = np.asarray(bounds, dtype=float)
        if np.all(np.isfinite(bounds)):
            corners.append(bounds)
    n = composite.dim
    if not corners:
        return np.tile([-_DEFAULT_HALF_WIDTH, _DEFAULT_HALF_WIDTH], (n, 1))
    low = np.min([b[:, 0] for b in corners], axis=0)
    high = np.max([b[:, 1] for b in corners], axis=0)
    pad = 0.5 * np.maximum(high - low, 1e-3)
    return np.stack([low - pad, high + pad], axis=-1)


def _grid(box: np.ndarray) -> np.ndarray:
    """Sample points ``(m, n)`` of the box: a 41 × 41 grid in the plane, 7ⁿ or 2000 random points in ℝⁿ."""
    n = len(box)
    if n <= 4:
        count = 41 if n == 2 else 7
        axes = [np.linspace(lo, hi, count) for lo, hi in box]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    unit = np.random.default_rng(0).random((2000, n))
    return box[:, 0] + unit * (box[:, 1] - box[:, 0])


def _problem(phi: Any, points: np.ndarray) -> str | None:
    """What is not finite (or huge) about φ on the points, and where first; None if nothing."""
    for what, method in (("its value", "value"), ("its gradient", "gradient"), ("its Hessian", "hessian")):
        try:
            with nonfinite_allowed(), np.errstate(all="ignore"):
                values = np.asarray(getattr(phi, method)(points, 0.0), dtype=float)
        except (GvfieldError, ArithmeticError, ValueError) as error:
            return f"{what} cannot be evaluated there ({error})"
        flat = values.reshape(len(points), -1)
        bad = ~np.all(np.isfinite(flat) & (np.abs(flat) <= HUGE), axis=1)
        if bad.any():
            j = int(np.argmax(bad))
            value = flat[j][~(np.isfinite(flat[j]) & (np.abs(flat[j]) <= HUGE))][0]
            point = ", ".join(f"{c:.4g}" for c in points[j])
            return f"{what} is {value:.4g} at ({point})"
    return None


def blame(functions: Sequence[tuple[tuple, Any]], composite: CompositeField, failure: str) -> Fail | None:
    """A :class:`Fail` at the key of the first of ``functions`` (key path, φ) that is not finite on the
    region the construction samples, quoting ``failure`` (what went wrong); None if none is."""
    box = sample_box(composite)
    points = _grid(box)
    region = " × ".join(f"[{lo:.3g}, {hi:.3g}]" for lo, hi in box)
    for keys, phi in functions:
        problem = _problem(phi, points)
        if problem is not None:
            return Fail(
                keys,
                "must be finite, with a finite gradient and Hessian, where the field is built (the box "
                f"{region} around the obstacles); {problem} (building the field failed: {failure})",
            )
    return None

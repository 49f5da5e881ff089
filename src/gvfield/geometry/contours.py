"""Level sets of a planar function on a grid, as polylines (what the figures draw), and the view's box.

:func:`level_lines` is the fast tracer of the figures: marching squares (contourpy) on a grid of the view,
then every vertex moved onto the level by Newton's method. :func:`~gvfield.geometry.level_curves.trace_level`
follows each component by continuation instead (adaptive steps, a component that cannot be followed is an
error): about ten times slower, and its vertices differ, so the figures keep this tracer; both lie on the
same curves (within the chords' sagitta, ≲ 10⁻³ on the demo's views).

A box is ``bounds``: an array ``(n, 2)`` of rows (low, high), one per coordinate
(:func:`~gvfield.geometry.points.checked_bounds`), as everywhere in gvfield.

>>> from gvfield.model.primitives import circle
>>> lines = level_lines(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
>>> lines.shape[1], bool(np.allclose(np.hypot(*lines.T), 1.0))
(2, True)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from contourpy import contour_generator

from ..model.implicit import ImplicitFunction, nonfinite_allowed
from .level_curves import project
from .points import checked_bounds

__all__ = ["Bounds", "level_lines", "plane_grid"]

#: A box: rows (low, high), one per coordinate, shape ``(n, 2)`` (an array or nested sequences).
Bounds = np.ndarray | Sequence[Sequence[float]]


def plane_grid(bounds: Bounds, count: int) -> tuple[np.ndarray, np.ndarray]:
    """A grid of the box ``bounds`` ``(2, 2)``: ``count`` points along x and as many along y as keep the
    spacing (about) equal (at least 2); returns the coordinates ``xs, ys``, each ``(rows, count)``."""
    (xmin, xmax), (ymin, ymax) = checked_bounds(bounds, 2).tolist()
    rows = max(2, round((count - 1) * (ymax - ymin) / (xmax - xmin)) + 1)
    return np.meshgrid(np.linspace(xmin, xmax, count), np.linspace(ymin, ymax, rows))


@nonfinite_allowed()
def level_lines(
    phi: ImplicitFunction, level: float, bounds: Bounds, *, t: float = 0.0, resolution: int = 300
) -> np.ndarray:
    """The level set {ξ : φ(ξ, t) = level} in the box ``bounds`` ``(2, 2)`` as polylines.

    Marching squares (contourpy) on a ``resolution``-point grid along x (:func:`plane_grid`), then every
    vertex moved onto the level by Newton's method along the gradient, ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖²
    (:func:`gvfield.geometry.level_curves.project`), so that |φ − L| is at round-off; a vertex whose
    projection fails or moves by more than a grid cell (next to a critical point) keeps its marching-squares
    position.

    Returns
    -------
    numpy.ndarray
        The vertices ``(m, 2)``: the components one after another, separated by a row of NaN; a closed
        component repeats its first vertex at its end. ``(0, 2)`` if the level is not met.
    """
    box = checked_bounds(bounds, 2)
    xs, ys = plane_grid(box, resolution)
    values = phi.value(np.stack([xs, ys], axis=-1), t)
    cell = float(np.max(box[:, 1] - box[:, 0])) / (resolution - 1)
    pieces = []
    for line in contour_generator(xs, ys, values, line_type="Separate").lines(level):
        moved = project(phi, line, level, t)
        far = ~np.all(np.isfinite(moved), axis=-1) | (np.linalg.norm(moved - line, axis=-1) > cell)
        moved[far] = line[far]
        pieces += [moved, np.full((1, 2), np.nan)]
    return np.vstack(pieces[:-1]) if pieces else np.empty((0, 2))

"""The composite field (or one of its terms) in the plane: arrows or streamlines coloured by region.

:func:`plot_field` samples a term of eq. eqcompvf (:func:`gvfield.model.components.field_component`) on a
grid of the view and draws it: one arrow per grid point, its *tail* at the point as in the paper, or the
streamlines; coloured by the region of each arrow's tail or streamline segment (:data:`REGION_COLORS`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap

from ..errors import ParameterError
from ..geometry.contours import Bounds, plane_grid
from ..geometry.points import checked_bounds
from ..model.components import composite_of, field_component
from ..model.composite import CompositeField, Region
from ..model.implicit import nonfinite_allowed
from .style import COMPONENT_COLORS, DEFAULT_BOUNDS, REGION_COLORS, frame, new_axes

__all__ = ["plot_field"]


@nonfinite_allowed()
def plot_field(
    field: Any,
    bounds: Bounds = DEFAULT_BOUNDS,
    density: int | None = None,
    t: float = 0.0,
    ax: Any = None,
    *,
    kind: str = "arrows",
    color_by: str | None = "region",
    component: str = "composite",
    obstacle: int = 0,
    normalize: bool = True,
    color: str | None = None,
    scale: float | None = None,
    streamline_density: float = 1.2,
    **style: Any,
) -> dict[Any, Any]:
    """Arrows or streamlines of χ_c (or of one of its terms) on a grid, coloured by region.

    Parameters
    ----------
    field
        A planar :class:`CompositeField` (or a :class:`~gvfield.switching.field.SwitchingField`: its χ_c;
        or a baseline of :mod:`gvfield.baselines`: its own field).
    bounds
        The view ``(2, 2)``: rows (x_min, x_max), (y_min, y_max).
    density
        Grid points along x (along y as many as keep the spacing equal): one arrow per point (default
        31), or the grid the streamlines are integrated on (default 101).
    t
        The time (of moving obstacles).
    kind
        ``"arrows"`` (one arrow per grid point, its *tail* at the point, as in the paper) or
        ``"streamlines"``.
    color_by
        ``"region"``: green in the closed repulsive areas, blue in the mixed areas, red outside
        (:data:`REGION_COLORS`, by :meth:`CompositeField.regions` of each arrow's tail or each streamline
        segment's midpoint); None: one colour, ``color`` or the component's (:data:`COMPONENT_COLORS`).
    component
        Which term of eq. eqcompvf to draw (:func:`~gvfield.model.components.field_component`):
        ``"composite"`` (χ_c), ``"path"`` (χ̂_P), ``"reactive"`` (χ̂_R of ``obstacle``), ``"S_path"``
        (S χ̂_P) or ``"Z_reactive"`` (Z χ̂_R).
    normalize
        True: unit arrows v/‖v‖ (directions only); False: the vectors v themselves, a unit vector drawn
        ``scale`` long (default 0.7 grid spacings), so that S χ̂_P fades out towards the repulsive area.
    streamline_density
        ``density`` of :meth:`~matplotlib.axes.Axes.streamplot`.
    style
        More keyword arguments of ``ax.quiver`` or ``ax.streamplot``.

    Returns
    -------
    dict
        Arrows: one quiver per region that has arrows (keys :class:`Region`), or ``{"all": quiver}``
        for ``color_by=None``; ``quiver.get_offsets()`` are the tails ``(k, 2)`` and ``quiver.U``,
        ``quiver.V`` the drawn vectors. Zero vectors (singular points, a vanishing weight) are left out.
        Streamlines: ``{"lines": LineCollection, "arrows": [FancyArrowPatch, ...]}``.
    """
    if kind not in ("arrows", "streamlines"):
        raise ParameterError("kind", "'arrows' or 'streamlines'", kind)
    if color_by not in ("region", None):
        raise ParameterError("color_by", "'region' or None", color_by)
    box = checked_bounds(bounds, 2)
    ax = new_axes(ax)
    count = density or (31 if kind == "arrows" else 101)
    xs, ys = plane_grid(box, count)
    values = field_component(field, np.stack([xs, ys], axis=-1), component, t, obstacle)
    color = color or COMPONENT_COLORS[component]
    if kind == "arrows":
        spacing = (box[0, 1] - box[0, 0]) / (count - 1)
        length = 0.7 * spacing if scale is None else scale
        artists = _arrows(ax, field, xs, ys, values, t, color_by, color, normalize, length, style)
    else:
        artists = _streamlines(ax, field, xs, ys, values, t, color_by, color, streamline_density, style)
    frame(ax, box)
    return artists


def _arrows(
    ax: Any,
    field: Any,
    xs: np.ndarray,
    ys: np.ndarray,
    values: np.ndarray,
    t: float,
    color_by: str | None,
    color: str,
    unit: bool,
    length: float,
    style: dict[str, Any],
) -> dict[Any, Any]:
    """One quiver per colour: tails at the grid points, vectors v or v/‖v‖ (a unit one ``length`` long)."""
    points, vectors = np.stack([xs, ys], axis=-1).reshape(-1, 2), values.reshape(-1, 2)
    norm = np.linalg.norm(vectors, axis=-1)
    keep = norm > 0.0
    points, vectors = points[keep], vectors[keep]
    if unit:
        vectors = vectors / norm[keep, None]
    groups = {"all": (np.ones(len(points), dtype=bool), color)}
    if color_by == "region":
        kinds = composite_of(field).regions(points, t).kind
        groups = {region: (kinds == region, c) for region, c in REGION_COLORS.items()}
    style = {"width": 0.0025, "headwidth": 4, **style}
    artists = {}
    for key, (mask, c) in groups.items():
        if np.any(mask):
            p, v = points[mask], vectors[mask]
            artists[key] = ax.quiver(
                p[:, 0], p[:, 1], v[:, 0], v[:, 1], color=c, angles="xy", scale_units="xy",
                scale=1.0 / length, pivot="tail", **style,
            )  # fmt: skip
    return artists


_REGION_CMAP = ListedColormap([REGION_COLORS[r] for r in Region])
_REGION_NORM = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], len(Region))


def _streamlines(
    ax: Any,
    field: Any,
    xs: np.ndarray,
    ys: np.ndarray,
    values: np.ndarray,
    t: float,
    color_by: str | None,
    color: str,
    density: float,
    style: dict[str, Any],
) -> dict[str, Any]:
    """Streamlines, as two-point segments (a colour array makes streamplot split them), then recoloured:
    each segment by its midpoint's region (or all ``color``); zero vectors are masked out."""
    speed = np.linalg.norm(values, axis=-1)
    u, v = (np.ma.masked_where(speed == 0.0, values[..., j]) for j in (0, 1))
    composite = composite_of(field)
    codes = composite.regions(np.stack([xs, ys], axis=-1), t).kind.astype(float)
    options = {"density": density, "linewidth": 0.8, "arrowsize": 0.8, **style}
    before = len(ax.patches)
    stream = ax.streamplot(xs, ys, u, v, color=codes, cmap=_REGION_CMAP, norm=_REGION_NORM, **options)
    arrows = list(ax.patches[before:])
    middles = np.array([s.mean(axis=0) for s in stream.lines.get_segments()]).reshape(-1, 2)
    heads = np.array([a.get_path().vertices.mean(axis=0) for a in arrows]).reshape(-1, 2)
    stream.lines.set_array(None)
    stream.lines.set_color(_colors(composite, middles, t, color_by, color))
    for arrow, c in zip(arrows, _colors(composite, heads, t, color_by, color), strict=True):
        arrow.set_color(c)
    return {"lines": stream.lines, "arrows": arrows}


def _colors(
    composite: CompositeField, points: np.ndarray, t: float, color_by: str | None, color: str
) -> list:
    """The colour of each point ``(k, 2)``: its region's (``color_by="region"``) or ``color``."""
    if color_by != "region":
        return [color] * len(points)
    return [REGION_COLORS[Region(k)] for k in composite.regions(points, t).kind]

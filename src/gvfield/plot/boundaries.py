"""The level sets of a field's construction in the plane: the path, the boundaries, 𝓔, 𝓡_δ, the obstacles.

:func:`boundary_levels` names the level sets {φ = L} of a composite (or switching) field that a figure
shows; :func:`plot_boundaries` draws each as polylines (:func:`gvfield.geometry.contours.level_lines`:
vertices on the level to round-off) in the paper's styles (:data:`BOUNDARY_STYLES`), and
:func:`update_boundaries` redraws those of moving obstacles at another time (the animations).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.patches import Circle, PathPatch
from matplotlib.path import Path

from ..errors import ParameterError
from ..geometry.contours import Bounds, level_lines
from ..geometry.points import checked_bounds
from ..model.components import composite_of
from ..model.composite import CompositeField
from ..model.implicit import nonfinite_allowed
from ..switching.field import SwitchingField
from .style import BOUNDARY_STYLES, DEFAULT_BOUNDS, OBSTACLE_STYLE, frame, new_axes

__all__ = ["boundary_levels", "plot_boundaries", "update_boundaries"]


def _region_path(lines: np.ndarray) -> Path:
    """A compound path of the components of :func:`level_lines` (each closed by a straight segment)."""
    vertices, codes = [], []
    breaks = np.flatnonzero(np.isnan(lines[:, 0]))
    for piece in np.split(lines, breaks):
        piece = piece[np.isfinite(piece[:, 0])]
        if len(piece) >= 3:
            vertices += [piece, piece[:1]]
            codes += [Path.MOVETO, *[Path.LINETO] * (len(piece) - 1), Path.CLOSEPOLY]
    if not vertices:
        return Path(np.zeros((1, 2)), [Path.MOVETO])
    return Path(np.vstack(vertices), codes)


@nonfinite_allowed()
def boundary_levels(
    field: Any,
    *,
    equal_level: bool = False,
    delta_level: bool | float | None = None,
    fill: bool | Sequence[float | None] = False,
) -> dict[str, tuple[Any, float]]:
    """The level sets :func:`plot_boundaries` draws, as ``{key: (φ, level)}``.

    Keys: ``"path"`` (φ = 0); per obstacle i ``"reactive[i]"`` (φᵢ = 0), ``"repulsive[i]"`` (φᵢ = cᵢ),
    with ``equal_level`` ``"equal[i]"`` (the set 𝓔ᵢ: φᵢ = l₂cᵢ/(l₁ + l₂), where Sᵢ = Zᵢ), with
    ``delta_level`` ``"delta[i]"`` (𝓡_δ: φᵢ = δᵢ; True: the δᵢ a :class:`SwitchingField` uses, a
    number: that δ for every obstacle), and with ``fill`` ``"obstacle[i]"`` (the obstacle drawn as the
    region φᵢ ≤ level; True: the closed repulsive area, level cᵢ; a sequence: one level per obstacle,
    None for none).
    """
    composite = composite_of(field)
    levels = {"path": (composite.path_field.surfaces[0], 0.0)}
    fills = _fill_levels(composite, fill)
    deltas = _delta_levels(field, composite, delta_level)
    for i, (obstacle, equal) in enumerate(zip(composite.obstacles, composite.equal_levels, strict=True)):
        phi = obstacle.reactive
        levels[f"reactive[{i}]"] = (phi, 0.0)
        levels[f"repulsive[{i}]"] = (phi, obstacle.c)
        if equal_level:
            levels[f"equal[{i}]"] = (phi, equal)
        if deltas[i] is not None:
            levels[f"delta[{i}]"] = (phi, deltas[i])
        if fills[i] is not None:
            levels[f"obstacle[{i}]"] = (phi, fills[i])
    return levels


def _fill_levels(composite: CompositeField, fill: Any) -> list[float | None]:
    m = len(composite.obstacles)
    if fill is True or fill is False:
        return [o.c if fill else None for o in composite.obstacles]
    levels = list(fill)
    if len(levels) != m:
        raise ParameterError("fill", f"True, False or one level (or None) per obstacle ({m})", fill)
    return [None if level is None else float(level) for level in levels]


def _delta_levels(field: Any, composite: CompositeField, delta: Any) -> list[float | None]:
    m = len(composite.obstacles)
    if delta is None or delta is False:
        return [None] * m
    if delta is True:
        if not isinstance(field, SwitchingField):
            raise ParameterError("delta_level", "a number δ > 0 (True needs a SwitchingField)", delta)
        return [s.delta for s in field.switching]
    return [float(delta)] * m


@nonfinite_allowed()
def plot_boundaries(
    field: Any,
    bounds: Bounds = DEFAULT_BOUNDS,
    resolution: int = 300,
    t: float = 0.0,
    ax: Any = None,
    *,
    equal_level: bool = False,
    delta_level: bool | float | None = None,
    fill: bool | Sequence[float | None] = False,
) -> dict[str, Any]:
    """The path φ = 0 (red), reactive boundaries φᵢ = 0 (solid green), repulsive boundaries φᵢ = cᵢ (dashed).

    Optionally 𝓔ᵢ = φᵢ⁻¹(l₂cᵢ/(l₁ + l₂)) (``equal_level``, blue dash-dot), the perturbed reactive
    boundaries 𝓡_δ = φᵢ⁻¹(δᵢ) (``delta_level``, green dashed; with ``True`` and a
    :class:`SwitchingField` also its closed ε_o balls around the exit points J_int^o, grey) and the
    obstacles as red translucent regions (``fill``); see :func:`boundary_levels` for the levels. Each
    level set is :func:`~gvfield.geometry.contours.level_lines` in the view ``bounds`` ``(2, 2)`` (rows
    (x_min, x_max), (y_min, y_max)) on a ``resolution``-point grid at time ``t``.

    Returns
    -------
    dict
        One ``Line2D`` per level set (components separated by NaN), keyed as in
        :func:`boundary_levels`; ``"obstacle[i]"`` is a ``PathPatch``; ``"exits[i]"`` a list of
        ``Circle`` patches.
    """
    box = checked_bounds(bounds, 2)
    ax = new_axes(ax)
    artists: dict[str, Any] = {}
    for key, (phi, level) in boundary_levels(
        field, equal_level=equal_level, delta_level=delta_level, fill=fill
    ).items():
        lines = level_lines(phi, level, box, t=t, resolution=resolution)
        if key.startswith("obstacle"):
            artists[key] = ax.add_patch(PathPatch(_region_path(lines), **OBSTACLE_STYLE, zorder=0.5))
        else:
            artists[key] = ax.plot(*lines.T, **BOUNDARY_STYLES[key.split("[")[0]])[0]
    if delta_level is True:
        for s in field.switching:
            if s.enabled:
                balls = [Circle(q, s.eps_o, color="gray", alpha=0.4, lw=0) for q in s.exits]
                artists[f"exits[{s.index}]"] = [ax.add_patch(ball) for ball in balls]
    frame(ax, box)
    return artists


@nonfinite_allowed()
def update_boundaries(
    artists: dict[str, Any], field: Any, bounds: Bounds, t: float, resolution: int = 300, **levels: Any
) -> list[Any]:
    """Redraw the time-varying level sets of :func:`plot_boundaries`' ``artists`` at time ``t``.

    ``bounds`` ``(2, 2)`` and ``resolution`` as in :func:`plot_boundaries`; ``levels`` are the options
    given to it (``equal_level``, ``delta_level``, ``fill``). Only the level sets of moving obstacles
    change; returns the artists updated.
    """
    box = checked_bounds(bounds, 2)
    changed = []
    for key, (phi, level) in boundary_levels(field, **levels).items():
        if key not in artists or not phi.time_varying:
            continue
        lines = level_lines(phi, level, box, t=t, resolution=resolution)
        if key.startswith("obstacle"):
            artists[key].set_path(_region_path(lines))
        else:
            artists[key].set_data(*lines.T)
        changed.append(artists[key])
    return changed

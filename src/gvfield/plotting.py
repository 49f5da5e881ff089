"""Figures: fields coloured by region and the boundaries (the only module that imports matplotlib).

Conventions of the paper's figures: the desired path in red, reactive boundaries solid green, repulsive
boundaries dashed black; arrows of the composite field green in the closed repulsive areas (χ̂_R),
blue in the mixed areas (S χ̂_P + Z χ̂_R) and red outside every reactive area (χ̂_P) — the paper's
Fig. "Construction of the composite vector field", panel (e). Functions take ``ax=None`` (a new
figure) and return the artists they drew, so that tests can check the plotted data.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .composite import CompositeField, Region

__all__ = ["REGION_COLORS", "plot_boundaries", "plot_field"]

#: Arrow colour per region.
REGION_COLORS = {Region.REPULSIVE: "tab:green", Region.MIXED: "tab:blue", Region.OUTSIDE: "tab:red"}
PATH_COLOR = "red"
REACTIVE_STYLE = {"colors": "green", "linestyles": "solid", "linewidths": 1.5}
REPULSIVE_STYLE = {"colors": "black", "linestyles": "dashed", "linewidths": 1.2}

Bounds = Sequence[float]


def _axes(ax: Any) -> Any:
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 6))
    return ax


def _grid(bounds: Bounds, count: int) -> tuple[np.ndarray, np.ndarray]:
    xmin, xmax, ymin, ymax = bounds
    return np.meshgrid(np.linspace(xmin, xmax, count), np.linspace(ymin, ymax, count))


def plot_field(
    field: CompositeField, bounds: Bounds = (-4, 4, -4, 4), density: int = 31, t: float = 0.0, ax: Any = None
) -> dict[Region, Any]:
    """Arrows of χ_c on a ``density × density`` grid, coloured by region.

    Arrows are drawn with unit length (for an unnormalized field too); singular points are left out.

    Returns
    -------
    dict
        The quiver artist of each region that has points.
    """
    ax = _axes(ax)
    xs, ys = _grid(bounds, density)
    points = np.stack([xs, ys], axis=-1).reshape(-1, 2)
    values = field(points, t, on_singular="zero")
    norm = np.linalg.norm(values, axis=-1)
    keep = norm > 0.0
    unit = values[keep] / norm[keep, None]
    kinds = field.regions(points, t).kind[keep]
    spacing = (bounds[1] - bounds[0]) / (density - 1)
    artists = {}
    for region, color in REGION_COLORS.items():
        mask = kinds == region
        if np.any(mask):
            p, u = points[keep][mask], unit[mask]
            artists[region] = ax.quiver(
                p[:, 0], p[:, 1], u[:, 0], u[:, 1], color=color, angles="xy",
                scale_units="xy", scale=1.4 / spacing, width=0.0025, headwidth=4,
            )  # fmt: skip
    ax.set_aspect("equal")
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    return artists


def plot_boundaries(
    field: CompositeField,
    bounds: Bounds = (-4, 4, -4, 4),
    resolution: int = 400,
    t: float = 0.0,
    ax: Any = None,
) -> dict[str, Any]:
    """The path φ = 0 (red), reactive boundaries φᵢ = 0 (solid) and repulsive boundaries φᵢ = cᵢ (dashed).

    Returns
    -------
    dict
        ``"path"``, and ``"reactive[i]"`` / ``"repulsive[i]"`` for each obstacle: contour sets.
    """
    ax = _axes(ax)
    xs, ys = _grid(bounds, resolution)
    points = np.stack([xs, ys], axis=-1)
    artists = {"path": ax.contour(xs, ys, field.path.value(points), levels=[0.0], colors=PATH_COLOR)}
    for i, obstacle in enumerate(field.obstacles):
        values = obstacle.reactive.value(points, t)
        artists[f"reactive[{i}]"] = ax.contour(xs, ys, values, levels=[0.0], **REACTIVE_STYLE)
        artists[f"repulsive[{i}]"] = ax.contour(xs, ys, values, levels=[obstacle.c], **REPULSIVE_STYLE)
    ax.set_aspect("equal")
    return artists


def _legend_handles() -> list[Any]:
    from matplotlib.lines import Line2D

    return [
        Line2D([], [], color=PATH_COLOR, label="desired path φ = 0"),
        Line2D([], [], color="green", label="reactive boundary φᵢ = 0"),
        Line2D([], [], color="black", linestyle="dashed", label="repulsive boundary φᵢ = cᵢ"),
        Line2D([], [], color=REGION_COLORS[Region.OUTSIDE], marker=">", ls="", label="χ̂_P (outside)"),
        Line2D([], [], color=REGION_COLORS[Region.MIXED], marker=">", ls="", label="S χ̂_P + Z χ̂_R (mixed)"),
        Line2D([], [], color=REGION_COLORS[Region.REPULSIVE], marker=">", ls="", label="χ̂_R (repulsive)"),
    ]


def field_figure(
    field: CompositeField, bounds: Bounds = (-4, 4, -4, 4), density: int = 31, title: str | None = None
) -> Any:
    """A figure with the field arrows and the boundaries; returns the matplotlib figure."""
    fig, ax = plt.subplots(figsize=(7, 7))
    plot_field(field, bounds, density, ax=ax)
    plot_boundaries(field, bounds, ax=ax)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(handles=_legend_handles(), loc="upper right", fontsize=8, framealpha=0.9)
    if title:
        ax.set_title(title)
    return fig


#: Trajectory colour per mode σ (switching fields).
MODE_COLORS = {1: "tab:purple", 2: "orange"}


def plot_trajectory(
    trajectory: Any, ax: Any = None, color: str | None = None, poses: int = 0, label: str | None = None
) -> list[Any]:
    """The trajectory's positions; coloured by mode σ unless ``color`` is given.

    ``poses`` > 0 draws that many robot poses as triangles (for states with a heading θ). The start
    is a dot. Returns the artists (lines, then the start marker, then the pose markers).
    """
    ax = _axes(ax)
    positions, sigma = trajectory.states[:, :2], trajectory.sigma
    artists = []
    if color is not None or np.all(sigma == sigma[0]):
        chosen = color or MODE_COLORS.get(int(sigma[0]), "tab:purple")
        artists += ax.plot(positions[:, 0], positions[:, 1], color=chosen, lw=1.4, label=label)
    else:
        breaks = np.flatnonzero(np.diff(sigma)) + 1
        for start, stop in zip(np.r_[0, breaks], np.r_[breaks, len(sigma)], strict=True):
            piece = positions[max(start - 1, 0) : stop]
            artists += ax.plot(piece[:, 0], piece[:, 1], color=MODE_COLORS[int(sigma[start])], lw=1.4)
    artists += ax.plot(*positions[0], "o", color=artists[0].get_color(), ms=4)
    if poses and trajectory.states.shape[1] >= 3:
        for k in np.linspace(0, len(positions) - 1, poses).astype(int):
            marker = (3, 0, np.degrees(trajectory.states[k, 2]) - 90)
            artists += ax.plot(*positions[k], marker=marker, ms=9, color=artists[0].get_color(), ls="")
    return artists

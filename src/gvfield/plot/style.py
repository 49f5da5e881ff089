"""The conventions of the paper's figures: colours, line styles and markers, the legend, the axes.

The desired path red, reactive boundaries solid green, repulsive boundaries dashed black, obstacles red and
translucent; arrows of the composite field green in the closed repulsive areas (χ̂_R), blue in the mixed
areas (S χ̂_P + Z χ̂_R) and red outside every reactive area (χ̂_P) — the paper's Fig. "Construction of the
composite vector field", panel (e). Every drawing module of :mod:`gvfield.plot` takes its colours from
here; :func:`new_axes` and :func:`frame` are the axes handling they share.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D

from ..model.composite import Region

__all__ = [
    "BOUNDARY_STYLES",
    "COMPONENT_COLORS",
    "DEFAULT_BOUNDS",
    "EQUILIBRIUM_MARKERS",
    "MODE_COLORS",
    "OBSTACLE_STYLE",
    "PATH_COLOR",
    "REGION_COLORS",
    "frame",
    "legend_handles",
    "new_axes",
]

#: The desired path's colour, in the plane and in ℝ³.
PATH_COLOR = "red"
#: The default view of the planar plotting functions: ``bounds`` ``(2, 2)``, rows (low, high) of x and y.
DEFAULT_BOUNDS = ((-4.0, 4.0), (-4.0, 4.0))
#: Arrow colour per region.
REGION_COLORS = {Region.REPULSIVE: "tab:green", Region.MIXED: "tab:blue", Region.OUTSIDE: "tab:red"}
#: Line styles of the level sets drawn by :func:`~gvfield.plot.boundaries.plot_boundaries` (keyword
#: arguments of ``ax.plot``).
BOUNDARY_STYLES = {
    "path": {"color": PATH_COLOR, "ls": "-", "lw": 1.6},
    "reactive": {"color": "green", "ls": "-", "lw": 1.5},
    "repulsive": {"color": "black", "ls": "--", "lw": 1.2},
    "equal": {"color": "tab:blue", "ls": "-.", "lw": 1.0},
    "delta": {"color": "green", "ls": (0, (5, 3)), "lw": 1.0},
}
#: The obstacles' filling (keyword arguments of a ``PathPatch``).
OBSTACLE_STYLE = {"facecolor": "red", "edgecolor": "none", "alpha": 0.3}
#: Arrow colour of each component of :func:`~gvfield.plot.fields.plot_field` when ``color_by=None``.
COMPONENT_COLORS = {
    "path": "tab:red",
    "reactive": "tab:green",
    "S_path": "tab:red",
    "Z_reactive": "tab:green",
    "composite": "tab:blue",
}
#: Trajectory colour per mode σ (switching fields): σ = 1 the composite field, σ = 2 χ_Rδ.
MODE_COLORS = {1: "darkorange", 2: "tab:cyan"}
#: Marker and filling per equilibrium type (:data:`gvfield.geometry.equilibria.KINDS`): filled = stable.
EQUILIBRIUM_MARKERS = {
    "saddle": ("x", True),
    "stable node": ("o", True),
    "unstable node": ("o", False),
    "stable focus": ("D", True),
    "unstable focus": ("D", False),
    "center": ("*", True),
    "degenerate": ("s", False),
}


def new_axes(ax: Any, figsize: tuple[float, float] = (6, 6)) -> Any:
    """``ax``, or the axes of a new figure of size ``figsize`` (inches) if ``ax`` is None."""
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def frame(ax: Any, bounds: np.ndarray) -> None:
    """Show exactly the box ``bounds`` ``(2, 2)`` (rows (low, high) of x and y) on ``ax``, equal aspect."""
    ax.set_aspect("equal")
    ax.set_xlim(bounds[0, 0], bounds[0, 1])
    ax.set_ylim(bounds[1, 0], bounds[1, 1])


def legend_handles(
    *, regions: bool = True, equal_level: bool = False, delta_level: bool = False
) -> list[Any]:
    """Legend entries of the boundaries (path, reactive, repulsive; 𝓔 and 𝓡_δ if asked) and of the
    arrow colours per region (``regions``)."""
    styles = BOUNDARY_STYLES
    handles = [
        Line2D([], [], **styles["path"], label="desired path φ = 0"),
        Line2D([], [], **styles["reactive"], label="reactive boundary φᵢ = 0"),
        Line2D([], [], **styles["repulsive"], label="repulsive boundary φᵢ = cᵢ"),
    ]
    if equal_level:
        handles.append(Line2D([], [], **styles["equal"], label=r"$\mathcal{E}$: φᵢ = l₂cᵢ/(l₁+l₂), S = Z"))
    if delta_level:
        handles.append(Line2D([], [], **styles["delta"], label=r"$\mathcal{R}_\delta$: φᵢ = δ"))
    if regions:
        labels = {
            Region.OUTSIDE: r"$\hat\chi_P$ (outside the reactive areas)",
            Region.MIXED: r"$S\hat\chi_P + Z\hat\chi_R$ (mixed areas)",
            Region.REPULSIVE: r"$\hat\chi_R$ (closed repulsive areas)",
        }
        handles += [
            Line2D([], [], color=REGION_COLORS[r], marker=">", ls="", label=labels[r]) for r in labels
        ]
    return handles

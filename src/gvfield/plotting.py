"""Figures: fields coloured by region and the boundaries (the only module that imports matplotlib).

Conventions of the paper's figures: the desired path in red, reactive boundaries solid green, repulsive
boundaries dashed black; arrows of the composite field green in the closed repulsive areas (χ̂_R),
blue in the mixed areas (S χ̂_P + Z χ̂_R) and red outside every reactive area (χ̂_P) — the paper's
Fig. "Construction of the composite vector field", panel (e). Functions take ``ax=None`` (a new
figure) and return the artists they drew, so that tests can check the plotted data.

In ℝ³ (Simulation IV, the paper's Fig. "3dsim"): :func:`plot_surface` draws a level surface of an
implicit function as a mesh (:func:`surface_mesh`, by bisection along rays from an interior point),
:func:`plot_path3d` the path curve φ₁ = φ₂ = 0 (red) and :func:`plot_trajectory3d` a trajectory with
pose triangles; ``ax=None`` creates a 3D axes.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .composite import CompositeField, Region
from .curve import CurvePath
from .errors import ParameterError
from .spacecurve import SpaceCurve, trace_curve

__all__ = [
    "REGION_COLORS",
    "plot_boundaries",
    "plot_field",
    "plot_path3d",
    "plot_surface",
    "plot_trajectory3d",
    "surface_mesh",
]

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


# -- ℝ³ ------------------------------------------------------------------------------------------

#: The default box (xmin, xmax, ymin, ymax, zmin, zmax) of the 3D functions.
BOX3D = (-4.0, 4.0, -4.0, 4.0, -4.0, 4.0)
TRAJECTORY3D_COLOR = "tab:blue"


def _axes3d(ax: Any) -> Any:
    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    return ax


def _box(box: Any) -> np.ndarray:
    """The box as ``(3, 2)`` rows (low, high) from (xmin, xmax, ymin, ymax, zmin, zmax)."""
    rows = np.asarray(box, dtype=float).reshape(-1)
    if rows.shape != (6,) or not np.all(np.isfinite(rows)) or np.any(rows[1::2] <= rows[::2]):
        raise ParameterError("box", "(xmin, xmax, ymin, ymax, zmin, zmax) with each min < max", box)
    return rows.reshape(3, 2)


def _interior_point(phi: Any, box: np.ndarray, t: float) -> np.ndarray:
    """The point of a 21³ grid of the box where φ is smallest (an interior point of a convex surface)."""
    axes = [np.linspace(low, high, 21) for low, high in box]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[int(np.argmin(phi.value(grid, t)))]


def _ray_lengths(center: np.ndarray, directions: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Distance from ``center`` along each unit direction ``(k, 3)`` to the box's boundary."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ends = np.where(directions > 0, box[:, 1], box[:, 0])
        lengths = np.where(directions != 0, (ends - center) / directions, np.inf)
    return np.min(lengths, axis=-1)


def _first_crossing(
    phi: Any,
    level: float,
    center: np.ndarray,
    directions: np.ndarray,
    r_max: np.ndarray,
    t: float,
    samples: int = 64,
) -> tuple[np.ndarray, np.ndarray]:
    """Per ray, the bracket [r₀, r₁] of the first sample step where φ − level changes from < 0 to ≥ 0.

    Rays without such a step get NaN brackets.
    """
    r = r_max[:, None] * np.linspace(0.0, 1.0, samples + 1)
    points = center + r[..., None] * directions[:, None, :]
    above = phi.value(points, t) >= level
    first = np.argmax(above, axis=-1)
    found = above[np.arange(len(r)), first] & (first > 0)
    low = np.where(found, r[np.arange(len(r)), np.maximum(first - 1, 0)], np.nan)
    high = np.where(found, r[np.arange(len(r)), first], np.nan)
    return low, high


def _bisect(
    phi: Any,
    level: float,
    center: np.ndarray,
    directions: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    t: float,
) -> np.ndarray:
    """The points where φ = level on the rays, by bisection of the brackets to round-off (NaN: none)."""
    found = np.isfinite(low)
    for _ in range(60):  # the brackets shrink below the spacing of doubles
        middle = 0.5 * (low + high)
        above = np.zeros(len(directions), dtype=bool)
        above[found] = phi.value(center + middle[found, None] * directions[found], t) >= level
        low, high = np.where(above, low, middle), np.where(above, middle, high)
    ends = np.stack([low, high], axis=-1)
    candidates = center + ends[..., None] * directions[:, None, :]
    errors = np.full(ends.shape, np.inf)
    errors[found] = np.abs(phi.value(candidates[found], t) - level)
    return candidates[np.arange(len(directions)), np.argmin(errors, axis=-1)]


def surface_mesh(
    phi: Any,
    level: float = 0.0,
    *,
    center: Any = None,
    box: Any = BOX3D,
    resolution: tuple[int, int] = (25, 49),
    t: float = 0.0,
) -> np.ndarray:
    """Points on the level surface φ = ``level`` in ℝ³, on a (polar angle × azimuth) grid of rays.

    From an interior point ``center`` (φ(center) < level), the rays ``center + r d`` with directions
    d on a latitude–longitude grid are sampled (64 steps to the box's boundary); the first step where
    φ reaches ``level`` is refined by bisection to round-off, so every vertex satisfies φ = level to
    about ‖∇φ‖ times the machine precision. This draws any surface that is star-shaped about
    ``center`` (spheres, ellipsoids, convex surfaces) exactly; of another surface only the first
    crossing of each ray is found. Rays that leave the box without reaching ``level`` give NaN points.

    Parameters
    ----------
    phi
        An implicit function of ℝ³ (``phi.value(points, t)``), e.g. an obstacle's ``reactive``.
    level
        The level of the surface.
    center
        The interior point; default: the point of a 21³ grid of the box where φ is smallest.
    box
        (xmin, xmax, ymin, ymax, zmin, zmax): the rays end at its boundary.
    resolution
        Number of polar angles in [0, π] and of azimuths in [0, 2π] (the last repeats the first, so
        the mesh is closed).
    t
        The time (of a moving surface).

    Returns
    -------
    numpy.ndarray
        The vertices, ``resolution + (3,)``.

    Raises
    ------
    ParameterError
        For a bad box or resolution, or a ``center`` where φ is not below ``level``.
    """
    bounds = _box(box)
    polar, azimuth = (int(n) for n in resolution)
    if polar < 2 or azimuth < 3:
        raise ParameterError("resolution", "(polar ≥ 2, azimuth ≥ 3)", resolution)
    c = _interior_point(phi, bounds, t) if center is None else np.asarray(center, dtype=float)
    inside = c.shape == (3,) and bool(np.all((bounds[:, 0] < c) & (c < bounds[:, 1])))
    if not inside or not float(phi.value(c, t)) < level:
        raise ParameterError("center", f"a point inside the box where φ < level = {level:g}", c.tolist())
    theta, psi = np.meshgrid(
        np.linspace(0.0, np.pi, polar), np.linspace(0.0, 2 * np.pi, azimuth), indexing="ij"
    )
    directions = np.stack([np.sin(theta) * np.cos(psi), np.sin(theta) * np.sin(psi), np.cos(theta)], axis=-1)
    flat = directions.reshape(-1, 3)
    low, high = _first_crossing(phi, level, c, flat, _ray_lengths(c, flat, bounds), t)
    best = _bisect(phi, level, c, flat, low, high, t)
    return best.reshape(polar, azimuth, 3)


def plot_surface(
    phi: Any,
    level: float = 0.0,
    ax: Any = None,
    box: Any = BOX3D,
    *,
    center: Any = None,
    resolution: tuple[int, int] = (25, 49),
    t: float = 0.0,
    color: str = "orange",
    alpha: float = 0.25,
    **style: Any,
) -> Any:
    """The level surface φ = ``level`` as a mesh (:func:`surface_mesh`), one face per grid cell.

    ``style`` goes to :meth:`~mpl_toolkits.mplot3d.axes3d.Axes3D.plot_surface` (e.g. ``shade``,
    ``zorder``). Returns the :class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection`.
    """
    ax = _axes3d(ax)
    mesh = surface_mesh(phi, level, center=center, box=box, resolution=resolution, t=t)
    style = {"linewidth": 0.0, "edgecolor": "none", "antialiased": True, **style}
    return ax.plot_surface(*np.moveaxis(mesh, -1, 0), rstride=1, cstride=1, color=color, alpha=alpha, **style)


def plot_path3d(path: Any, ax: Any = None, *, seed: Any = None, box: Any = None, **style: Any) -> list[Any]:
    """The path curve φ₁ = φ₂ = 0 through (a point near) ``seed``, in red (:func:`trace_curve`).

    ``path`` is a :class:`~gvfield.curve.CurvePath` in ℝ³ or a composite field with one (then ``seed``
    is required; ``box`` is the search box ``(3, 2)`` of :func:`~gvfield.spacecurve.trace_curve`), or
    a curve it traced already (a :class:`~gvfield.spacecurve.SpaceCurve`, to draw it on several axes).
    A closed curve is drawn closed; ``style`` goes to ``ax.plot``. Returns the artists (one line).
    """
    ax = _axes3d(ax)
    curve = path if isinstance(path, SpaceCurve) else trace_curve(_curve_path3d(path, seed), seed, box=box)
    points = np.vstack([curve.points, curve.points[:1]]) if curve.closed else curve.points
    return ax.plot(*points.T, **{"color": PATH_COLOR, "lw": 1.6, **style})


def _curve_path3d(path: Any, seed: Any) -> CurvePath:
    """The :class:`~gvfield.curve.CurvePath` in ℝ³ of ``path`` (itself or a composite field's)."""
    curve_path = path.path_field if isinstance(path, CompositeField) else path
    if not isinstance(curve_path, CurvePath) or curve_path.dim != 3:
        raise ParameterError("path", "a CurvePath in ℝ³, a composite field with one, or a SpaceCurve", path)
    if seed is None:
        raise ParameterError("seed", "a point near the path curve (to trace it from)", seed)
    return curve_path


def _headings(trajectory: Any) -> np.ndarray:
    """θ per sample: the state's heading (x, y, z, θ), else the direction of motion in the plane (x, y)."""
    states = trajectory.states
    if states.shape[1] >= 4:
        return states[:, 3]
    if len(states) < 2:
        return np.zeros(len(states))
    velocity = np.gradient(states[:, :2], axis=0)
    return np.arctan2(velocity[:, 1], velocity[:, 0])


def plot_trajectory3d(
    trajectory: Any,
    ax: Any = None,
    color: str = TRAJECTORY3D_COLOR,
    poses: Sequence[float] = (),
    label: str | None = None,
    lw: float = 1.4,
) -> list[Any]:
    """The trajectory's positions (x, y, z) in ℝ³ (line width ``lw``), a dot at the start and pose triangles.

    ``poses`` are times: at the last sample at or before each, a triangle points along the heading θ
    (the state's θ of a 3D Dubins car, the direction of motion of a single integrator) as seen from
    above: exact in the X–Y view, the screen direction of θ otherwise. Returns the artists (the line,
    the start marker, then one marker per pose).
    """
    ax = _axes3d(ax)
    positions = trajectory.states[:, :3]
    artists = ax.plot(*positions.T, color=color, lw=lw, label=label)
    artists += ax.plot(*positions[:1].T, "o", color=color, ms=4)
    if len(poses):
        headings = _headings(trajectory)
        indices = np.clip(np.searchsorted(trajectory.t, np.asarray(poses) + 1e-9, side="right") - 1, 0, None)
        for k in indices:
            marker = (3, 0, np.degrees(headings[k]) - 90)
            artists += ax.plot(*positions[k : k + 1].T, marker=marker, ms=9, color=color, ls="")
    return artists

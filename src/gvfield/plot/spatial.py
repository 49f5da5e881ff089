"""Figures in ℝ³ (Simulation IV, the paper's Fig. "3dsim"): level surfaces, the path curve, trajectories.

:func:`surface_mesh` finds a level surface φ = L of an implicit function of ℝ³ as a (polar angle ×
azimuth) grid of vertices, by bisection along rays from an interior point; :func:`plot_surface` draws it
as a mesh, :func:`plot_path3d` the path curve φ₁ = φ₂ = 0 (red) and :func:`plot_trajectory3d` a trajectory
with pose triangles. ``ax=None`` creates a 3D axes; every function returns its artists. A box is
``bounds`` ``(3, 2)``: rows (low, high) of x, y and z.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ..errors import ParameterError
from ..geometry.contours import Bounds
from ..geometry.points import checked_bounds
from ..geometry.space_curves import SpaceCurve, trace_curve
from ..model.composite import CompositeField
from ..model.curve_path import CurvePath
from ..model.implicit import nonfinite_allowed
from .style import PATH_COLOR

__all__ = [
    "BOUNDS3D",
    "headings",
    "plot_path3d",
    "plot_surface",
    "plot_trajectory3d",
    "surface_mesh",
]

#: The default box of the 3D functions: ``bounds`` ``(3, 2)``, rows (low, high) of x, y and z.
BOUNDS3D = ((-4.0, 4.0), (-4.0, 4.0), (-4.0, 4.0))
TRAJECTORY3D_COLOR = "tab:blue"


def _axes3d(ax: Any) -> Any:
    if ax is None:
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
    return ax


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


@nonfinite_allowed()
def surface_mesh(
    phi: Any,
    level: float = 0.0,
    *,
    center: Any = None,
    bounds: Bounds = BOUNDS3D,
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
    bounds
        The box ``(3, 2)`` (rows (low, high) of x, y, z): the rays end at its boundary.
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
    box = checked_bounds(bounds, 3)
    polar, azimuth = (int(n) for n in resolution)
    if polar < 2 or azimuth < 3:
        raise ParameterError("resolution", "(polar ≥ 2, azimuth ≥ 3)", resolution)
    c = _interior_point(phi, box, t) if center is None else np.asarray(center, dtype=float)
    inside = c.shape == (3,) and bool(np.all((box[:, 0] < c) & (c < box[:, 1])))
    if not inside or not float(phi.value(c, t)) < level:
        raise ParameterError("center", f"a point inside the box where φ < level = {level:g}", c.tolist())
    theta, psi = np.meshgrid(
        np.linspace(0.0, np.pi, polar), np.linspace(0.0, 2 * np.pi, azimuth), indexing="ij"
    )
    directions = np.stack([np.sin(theta) * np.cos(psi), np.sin(theta) * np.sin(psi), np.cos(theta)], axis=-1)
    flat = directions.reshape(-1, 3)
    low, high = _first_crossing(phi, level, c, flat, _ray_lengths(c, flat, box), t)
    best = _bisect(phi, level, c, flat, low, high, t)
    return best.reshape(polar, azimuth, 3)


@nonfinite_allowed()
def plot_surface(
    phi: Any,
    level: float = 0.0,
    ax: Any = None,
    bounds: Bounds = BOUNDS3D,
    *,
    center: Any = None,
    resolution: tuple[int, int] = (25, 49),
    t: float = 0.0,
    color: str = "orange",
    alpha: float = 0.25,
    **style: Any,
) -> Any:
    """The level surface φ = ``level`` in the box ``bounds`` ``(3, 2)`` as a mesh (:func:`surface_mesh`),
    one face per grid cell.

    ``style`` goes to :meth:`~mpl_toolkits.mplot3d.axes3d.Axes3D.plot_surface` (e.g. ``shade``,
    ``zorder``). Returns the :class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection`.
    """
    ax = _axes3d(ax)
    mesh = surface_mesh(phi, level, center=center, bounds=bounds, resolution=resolution, t=t)
    style = {"linewidth": 0.0, "edgecolor": "none", "antialiased": True, **style}
    return ax.plot_surface(*np.moveaxis(mesh, -1, 0), rstride=1, cstride=1, color=color, alpha=alpha, **style)


@nonfinite_allowed()
def plot_path3d(
    path: Any, ax: Any = None, *, seed: Any = None, bounds: Bounds | None = None, **style: Any
) -> list[Any]:
    """The path curve φ₁ = φ₂ = 0 through (a point near) ``seed``, in red (:func:`trace_curve`).

    ``path`` is a :class:`~gvfield.model.curve_path.CurvePath` in ℝ³ or a composite field with one (then
    ``seed`` is required; ``bounds`` is the search box ``(3, 2)`` of
    :func:`~gvfield.geometry.space_curves.trace_curve`), or a curve it traced already (a
    :class:`~gvfield.geometry.space_curves.SpaceCurve`, to draw it on several axes). A closed curve is drawn
    closed; ``style`` goes to ``ax.plot``. Returns the artists (one line).
    """
    ax = _axes3d(ax)
    if isinstance(path, SpaceCurve):
        curve = path
    else:
        curve = trace_curve(_curve_path3d(path, seed), seed, bounds=bounds)
    points = np.vstack([curve.points, curve.points[:1]]) if curve.closed else curve.points
    return ax.plot(*points.T, **{"color": PATH_COLOR, "lw": 1.6, **style})


def _curve_path3d(path: Any, seed: Any) -> CurvePath:
    """The :class:`~gvfield.model.curve_path.CurvePath` in ℝ³ of ``path`` (itself or a composite field's)."""
    curve_path = path.path_field if isinstance(path, CompositeField) else path
    if not isinstance(curve_path, CurvePath) or curve_path.dim != 3:
        raise ParameterError("path", "a CurvePath in ℝ³, a composite field with one, or a SpaceCurve", path)
    if seed is None:
        raise ParameterError("seed", "a point near the path curve (to trace it from)", seed)
    return curve_path


def headings(states: np.ndarray, dim: int = 3) -> np.ndarray:
    """θ per sample ``(N,)``: the heading of a car (the state's column ``dim``: (x, y, θ) in the plane,
    (x, y, z, θ) in ℝ³), else the direction of motion in the (x, y) plane (central differences)."""
    if states.shape[1] > dim:
        return states[:, dim]
    if len(states) < 2:
        return np.zeros(len(states))
    velocity = np.gradient(states[:, :2], axis=0)
    return np.arctan2(velocity[:, 1], velocity[:, 0])


@nonfinite_allowed()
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
        theta = headings(trajectory.states, 3)
        indices = np.clip(np.searchsorted(trajectory.t, np.asarray(poses) + 1e-9, side="right") - 1, 0, None)
        for k in indices:
            marker = (3, 0, np.degrees(theta[k]) - 90)
            artists += ax.plot(*positions[k : k + 1].T, marker=marker, ms=9, color=color, ls="")
    return artists

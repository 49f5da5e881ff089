"""The paper's figures, reproduced: one function per figure of the built-in demo (:mod:`gvfield.paper.demo`).

Each function takes the field(s), the trajectories and the equilibria it draws and returns the matplotlib
figure (:func:`save_simulation3_animation` writes the Simulation III GIF and returns its path); the demo
runs the simulations, searches the equilibria and saves the figures with
:func:`gvfield.plot.figures.save_figure`. A plotting module: it imports matplotlib (the demo does not).

- :func:`simulation1_field_figure`: Simulation I's composite field, arrows coloured by region;
- :func:`simulation1_figure`: the paper's Fig. "Simulation I" (trajectories, obstacles, boundaries);
- :func:`simulation2_figure`: Simulation II's composite field deadlocking at the stable node;
- :func:`switching_figure`: the paper's Fig. "Simulation II" (the switching field escapes);
- :func:`snapshots_figure`: the paper's Fig. "Simulation III" (six snapshots of the moving obstacle);
- :func:`save_simulation3_animation`: Simulation III as a GIF;
- :func:`simulation4_figure`: the paper's Fig. "3dsim" (Simulation IV, 3D and X–Y views);
- :func:`construction_figure`: the paper's Fig. "Construction of the composite vector field".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..geometry.contours import Bounds
from ..geometry.equilibria import Equilibrium, mixed_equilibria
from ..geometry.space_curves import SpaceCurve, trace_curve
from ..plot.animation import animate
from ..plot.boundaries import plot_boundaries
from ..plot.equilibria import plot_equilibria
from ..plot.fields import plot_field
from ..plot.figures import composite_construction_figure, field_figure
from ..plot.spatial import plot_path3d, plot_surface, plot_trajectory3d
from ..plot.style import MODE_COLORS, legend_handles
from ..plot.trajectories import plot_trajectory, trajectory_until
from ..simulation.simulator import Trajectory
from .simulations import SIMULATION3_SNAPSHOTS, SIMULATION4_POINTS

__all__ = [
    "CONSTRUCTION_BOUNDS",
    "SIMULATION1_BOUNDS",
    "SIMULATION1_OBSTACLE_LEVELS",
    "SIMULATION2_BOUNDS",
    "SIMULATION3_BOUNDS",
    "SIMULATION3_FRAMES",
    "SIMULATION4_BALL_LEVEL",
    "SIMULATION4_BOUNDS",
    "SIMULATION4_POSES",
    "SWITCHING_BOUNDS",
    "construction_figure",
    "save_simulation3_animation",
    "simulation1_field_figure",
    "simulation1_figure",
    "simulation2_figure",
    "simulation4_figure",
    "snapshots_figure",
    "switching_figure",
]

#: Simulation I's obstacles as the published figure draws them: the regions φᵢ ≤ cᵢ − 0.2, − 0.1, − 0.2,
#: − 0.2, − 0.3 (inside the repulsive areas).
SIMULATION1_OBSTACLE_LEVELS = (-0.92, -0.82, -0.4, -0.4, -0.53)
#: The views of the figures, ``bounds`` ``(2, 2)``: rows (x_min, x_max), (y_min, y_max).
SIMULATION1_BOUNDS = ((-3.6, 3.6), (-3.0, 3.0))
SIMULATION2_BOUNDS = ((-3.4, 3.4), (-4.3, 1.5))
SWITCHING_BOUNDS = ((-3.3, 3.3), (-2.6, 1.3))
SIMULATION3_BOUNDS = ((-8.0, 2.0), (-1.6, 1.6))
#: The frame times of ``simulation3.gif`` (0–12.6 s, 5 frames a second of simulated time, shown at 10 per
#: second: the obstacle passes, the robots return to the path and reach the left of the view).
SIMULATION3_FRAMES = np.linspace(0.0, 12.6, 64)
#: The view of ``construction.png``: the obstacle and the arc of the path through it.
CONSTRUCTION_BOUNDS = ((-1.6, 1.6), (-2.8, -1.2))
TRAJECTORY_COLOR = "magenta"
#: Simulation IV's figure: the box drawn (``bounds`` ``(3, 2)``), the level of φ drawn as the obstacle itself
#: (a ball of radius 0.4 inside the repulsive sphere of radius √0.28 ≈ 0.53; the paper does not give its
#: size) and the times of the pose triangles.
SIMULATION4_BOUNDS = ((-4.0, 2.8), (-3.4, 3.4), (-1.2, 1.2))
SIMULATION4_BALL_LEVEL = -0.84
SIMULATION4_POSES = (0.0, 3.0, 6.0, 9.0, 12.0, 18.0, 24.0)


def _faint_field(field: Any, bounds: Bounds, ax: Any, density: int = 25, t: float = 0.0) -> None:
    """The field's arrows coloured by region, faint (a background for trajectories)."""
    for quiver in plot_field(field, bounds, density, t, ax).values():
        quiver.set_alpha(0.22)


def _line(color: str, label: str, **style: Any) -> Line2D:
    """A legend entry: a line of ``color`` (and ``style``) named ``label``."""
    return Line2D([], [], color=color, label=label, **style)


def simulation1_field_figure(field: Any) -> Any:
    """Simulation I's composite field χ_c: arrows coloured by region, the boundaries and a legend.

    Parameters
    ----------
    field
        Simulation I's composite field (:func:`gvfield.paper.simulation1`).

    Returns
    -------
    matplotlib.figure.Figure
        :func:`gvfield.plot.figures.field_figure` of ``field`` with the demo's title.
    """
    return field_figure(field, title=r"Simulation I: the composite vector field $\chi_c$")


def simulation1_figure(
    field: Any, runs: Mapping[Any, Trajectory], bounds: Bounds = SIMULATION1_BOUNDS
) -> Any:
    """The paper's Fig. "Simulation I": trajectories (magenta) from their starts, obstacles and boundaries.

    Parameters
    ----------
    field
        Simulation I's composite field.
    runs
        The trajectories by start (drawn in order, magenta, a dot at each start).
    bounds
        The view ``(2, 2)``: rows (x_min, x_max), (y_min, y_max).

    Returns
    -------
    matplotlib.figure.Figure
        One axes: the faint field, the boundaries, the obstacles at :data:`SIMULATION1_OBSTACLE_LEVELS`
        and the trajectories, with a legend.
    """
    fig, ax = plt.subplots(figsize=(7.5, 6.4))
    _faint_field(field, bounds, ax)
    plot_boundaries(field, bounds, ax=ax, fill=SIMULATION1_OBSTACLE_LEVELS)
    for trajectory in runs.values():
        plot_trajectory(trajectory, ax, color=TRAJECTORY_COLOR)
    handles = legend_handles(regions=False)
    ax.legend(handles=[*handles, _line(TRAJECTORY_COLOR, "trajectories (100 s) from ●")], fontsize=8)
    ax.set(xlabel="x", ylabel="y", title="Simulation I: eight starts, the composite field")
    return fig


def simulation2_figure(
    field: Any,
    runs: Mapping[Any, Trajectory],
    bounds: Bounds = SIMULATION2_BOUNDS,
    equilibria: Sequence[Equilibrium] | None = None,
) -> Any:
    """Simulation II with the composite field only: every trajectory ends at the stable equilibrium.

    Parameters
    ----------
    field
        Simulation II's composite field (:func:`gvfield.paper.simulation2`).
    runs
        The trajectories by start (magenta).
    bounds
        The view ``(2, 2)``: rows (x_min, x_max), (y_min, y_max).
    equilibria
        The equilibria marked by type; default :func:`~gvfield.geometry.equilibria.mixed_equilibria` of
        ``field``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes: the faint field, the boundaries with 𝓔, the obstacle, the trajectories and the
        equilibria, with a legend.
    """
    fig, ax = plt.subplots(figsize=(7.5, 6.6))
    _faint_field(field, bounds, ax)
    plot_boundaries(field, bounds, ax=ax, equal_level=True, fill=True)
    for trajectory in runs.values():
        plot_trajectory(trajectory, ax, color=TRAJECTORY_COLOR)
    marks = plot_equilibria(mixed_equilibria(field) if equilibria is None else equilibria, ax, legend=False)
    handles = [*legend_handles(regions=False, equal_level=True), *marks.values()]
    ax.legend(handles=[*handles, _line(TRAJECTORY_COLOR, "trajectories of χ_c (50 s)")], fontsize=8)
    ax.set(xlabel="x", ylabel="y", title="Simulation II: the composite field deadlocks at a stable node")
    return fig


def switching_figure(
    switching: Any,
    stuck: Trajectory,
    escape: Trajectory,
    equilibria: Sequence[Equilibrium] | None = None,
) -> Any:
    """The paper's Fig. "Simulation II": deadlock of χ_c, escape of the switching field (coloured by σ).

    Parameters
    ----------
    switching
        Simulation II's switching field (:func:`gvfield.paper.simulation2_switching`).
    stuck
        The composite field's trajectory (magenta, thick) that stalls at the stable node.
    escape
        The switching field's trajectory from the same start, one line per run of σ in its colour.
    equilibria
        The equilibria marked by type; default :func:`~gvfield.geometry.equilibria.mixed_equilibria` of the
        switching field's composite field.

    Returns
    -------
    matplotlib.figure.Figure
        One axes (view :data:`SWITCHING_BOUNDS`): the boundaries with 𝓔, 𝓡_δ and the ε_o balls, the
        obstacle, both trajectories and the equilibria; the legend outside on the right.
    """
    bounds = SWITCHING_BOUNDS
    fig, ax = plt.subplots(figsize=(10, 5.4), layout="constrained")
    plot_boundaries(switching, bounds, ax=ax, equal_level=True, delta_level=True, fill=True)
    plot_trajectory(stuck, ax, color=TRAJECTORY_COLOR, lw=2.0)
    plot_trajectory(escape, ax)
    found = mixed_equilibria(switching.composite) if equilibria is None else equilibria
    marks = plot_equilibria(found, ax, legend=False)
    handles = [
        *legend_handles(regions=False, equal_level=True, delta_level=True),
        *marks.values(),
        _line(TRAJECTORY_COLOR, "χ_c from (2, 0): stuck", lw=2.0),
        _line(MODE_COLORS[1], "switching field, σ = 1 (χ_c)"),
        _line(MODE_COLORS[2], "switching field, σ = 2 (χ_Rδ)"),
        _line("gray", "ε_o balls around J_int^o", marker="o", ls="", alpha=0.5, ms=9),
    ]
    fig.legend(handles=handles, loc="outside right center", fontsize=8)
    ax.set(xlabel="x", ylabel="y", title="Simulation II: the switching field escapes the deadlock")
    return fig


def snapshots_figure(field: Any, point: Trajectory, car: Trajectory) -> Any:
    """The paper's Fig. "Simulation III": six snapshots of the moving obstacle and the two robots.

    Parameters
    ----------
    field
        Simulation III's field (its obstacle moves; :func:`gvfield.paper.simulation3`).
    point
        The single integrator's trajectory (black, a dot where it is at each snapshot).
    car
        The unicycle's trajectory (magenta, its pose a triangle at each snapshot).

    Returns
    -------
    matplotlib.figure.Figure
        Six axes (3 × 2, view :data:`SIMULATION3_BOUNDS`), one per time of
        :data:`gvfield.paper.SIMULATION3_SNAPSHOTS`, each titled ``"t = … s"``; a legend below.
    """
    bounds = SIMULATION3_BOUNDS
    fig, axes = plt.subplots(3, 2, figsize=(12, 6.6), sharex=True, sharey=True, layout="constrained")
    for ax, t in zip(axes.flat, SIMULATION3_SNAPSHOTS, strict=True):
        _faint_field(field, bounds, ax, density=34, t=t)
        plot_boundaries(field, bounds, t=t, ax=ax, fill=True)
        plot_trajectory(point, ax, color="black", until=t, lw=1.6)
        ax.plot(*trajectory_until(point, t)[1][-1], "o", color="black", ms=5)
        plot_trajectory(car, ax, color="magenta", poses=[t], until=t, lw=1.6, ms=11)
        ax.set_title(f"t = {t:g} s", fontsize=10)
    handles = [
        *legend_handles(regions=False),
        _line("black", "single integrator from (0.8, −0.6)", marker="o", ms=5),
        _line("magenta", "unicycle from (0.8, −0.6, 0)", marker=(3, 0, -90), ms=9),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle("Simulation III: a moving obstacle (ellipse moving along +x at 0.5)")
    return fig


def save_simulation3_animation(field: Any, point: Trajectory, car: Trajectory, path: Path) -> Path:
    """Write Simulation III animated (``simulation3.gif``) to ``path``, close its figure, return the path.

    Parameters
    ----------
    field
        Simulation III's field.
    point, car
        The single integrator's and the unicycle's trajectories.
    path
        The GIF to write: one frame per time of :data:`SIMULATION3_FRAMES`, 10 frames per second, view
        :data:`SIMULATION3_BOUNDS` (:func:`gvfield.plot.animation.animate`).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    labels = ["single integrator", "unicycle"]
    movie = animate(field, [point, car], path, t=SIMULATION3_FRAMES, bounds=SIMULATION3_BOUNDS, fps=10,
                    labels=labels, title="Simulation III")  # fmt: skip
    plt.close(movie.figure)
    return path


def _simulation4_panel(ax: Any, field: Any, path: SpaceCurve, point: Trajectory, car: Trajectory) -> None:
    """The scene of Simulation IV on one 3D axes (drawn in this order: surfaces, path, trajectories)."""
    obstacle = field.obstacles[0]
    plot_surface(obstacle.reactive, SIMULATION4_BALL_LEVEL, ax, SIMULATION4_BOUNDS, color="red", alpha=1.0)
    plot_surface(obstacle.reactive, obstacle.c, ax, SIMULATION4_BOUNDS, color="magenta", alpha=0.3)
    plot_surface(obstacle.reactive, 0.0, ax, SIMULATION4_BOUNDS, color="orange", alpha=0.18)
    plot_path3d(path, ax, zorder=5)
    plot_trajectory3d(car, ax, color="magenta", poses=SIMULATION4_POSES, lw=2.4)  # under the blue one
    plot_trajectory3d(point, ax, color="tab:blue", poses=SIMULATION4_POSES)
    xlim, ylim, zlim = SIMULATION4_BOUNDS
    ax.set(xlim=xlim, ylim=ylim, zlim=zlim)
    ax.set(xlabel="x", ylabel="y", zlabel="z")
    ax.set_aspect("equal")


def _simulation4_legend() -> list[Any]:
    """The legend entries of :func:`simulation4_figure`."""
    return [
        _line("red", "desired path φ₁ = φ₂ = 0"),
        Patch(color="red", label="obstacle (ball)"),
        Patch(color="magenta", alpha=0.3, label="repulsive surface φ = c"),
        Patch(color="orange", alpha=0.3, label="reactive surface φ = 0"),
        _line("tab:blue", "single integrator from (2, 1, 1)", marker=">"),
        _line("magenta", "3D Dubins car from (0.5, −1, 0.3, −π/2)", marker=">"),
    ]


def simulation4_figure(field: Any, point: Trajectory, car: Trajectory) -> Any:
    """The paper's Fig. "3dsim": (a) the 3D view, (b) the X–Y view (seen from +z, orthographic).

    The obstacle (solid red ball), the repulsive surface φ = c (magenta) and the reactive surface
    φ = 0 (orange, both translucent), the path (red, traced from the first RBF point), the single
    integrator (blue) and the 3D Dubins car (magenta) with pose triangles at :data:`SIMULATION4_POSES`.

    Parameters
    ----------
    field
        Simulation IV's composite field in ℝ³ (:func:`gvfield.paper.simulation4`).
    point
        The single integrator's trajectory.
    car
        The 3D Dubins car's trajectory.

    Returns
    -------
    matplotlib.figure.Figure
        Two 3D axes (the views (a) and (b)) and a legend below.
    """
    fig = plt.figure(figsize=(13, 6))
    panels = [fig.add_subplot(1, 2, k, projection="3d", computed_zorder=False) for k in (1, 2)]
    path = trace_curve(field.path_field, (*SIMULATION4_POINTS[0], 0.0))
    for ax, title in zip(panels, ("(a) 3D view", "(b) X–Y view"), strict=True):
        _simulation4_panel(ax, field, path, point, car)
        ax.set_title(title, fontsize=10)
    panels[0].view_init(elev=28, azim=-125)
    panels[1].view_init(elev=90, azim=-90)
    panels[1].set_proj_type("ortho")
    panels[1].set(zticks=[], zlabel="")
    fig.legend(handles=_simulation4_legend(), loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle("Simulation IV: a ball on the path in ℝ³ (blue: single integrator, magenta: 3D Dubins car)")
    return fig


def construction_figure(field: Any) -> Any:
    """The paper's Fig. "Construction of the composite vector field", panels (a)–(e), as the demo draws it.

    Parameters
    ----------
    field
        A planar composite field (the demo's :func:`gvfield.paper.demo.construction_scenario`).

    Returns
    -------
    matplotlib.figure.Figure
        :func:`gvfield.plot.figures.composite_construction_figure` of ``field`` in
        :data:`CONSTRUCTION_BOUNDS`, 23 arrows per side.
    """
    return composite_construction_figure(field, CONSTRUCTION_BOUNDS, density=23)

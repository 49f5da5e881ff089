"""The built-in demonstration: the paper's simulations, their figures and their metrics.

``run_demo(out)`` writes to the folder ``out`` (:data:`OUTPUTS`):

- ``simulation1_field.png``: the composite field of Simulation I, arrows coloured by region;
- ``simulation1_trajectories.png``: the paper's Fig. "Simulation I": the eight trajectories (100 s,
  magenta) from their starts (dots), the obstacles (red, the published figure's levels), reactive and
  repulsive boundaries;
- ``simulation2_composite.png``: Simulation II's composite field: the three trajectories deadlock at the
  stable equilibrium, marked with the two saddles on 𝓔 (:func:`~gvfield.analysis.find_equilibria`);
- ``simulation2_switching.png``: the paper's Fig. "Simulation II": the composite-field trajectory from
  (2, 0) stuck at the stable node (magenta), the switching trajectory from there coloured by σ, the
  equilibria by type (two saddles ×, the stable node ●), 𝓔, 𝓡_δ and the ε_o balls;
- ``simulation3_snapshots.png``: the paper's Fig. "Simulation III" at t = 0, 4.47, 5.67, 6.57, 7.82 and
  10.32 s: the moving obstacle, the single integrator (unnormalized field, black) and the unicycle
  (normalized, as published; magenta, its pose a triangle);
- ``simulation3.gif``: Simulation III animated, 0–12.6 s (:func:`~gvfield.animation.animate`);
- ``simulation4_3d.png``: Simulation IV (the paper's Fig. "3dsim"), (a) the 3D view and (b) the X–Y
  view: the RBF path (red), the ball, the repulsive (magenta) and reactive (orange) spheres, the single
  integrator from (2, 1, 1) (blue) and the 3D Dubins car from (0.5, −1, 0.3, −π/2) (magenta), 30 s;
- ``construction.png``: the paper's Fig. "Construction of the composite vector field", panels (a)–(e),
  for :func:`construction_scenario`;
- ``metrics.json``: per simulation and start, the status and the figures of the trajectory.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from .analysis import find_equilibria
from .animation import animate
from .composite import CompositeField
from .figures import composite_construction_figure, field_figure
from .obstacle import Obstacle
from .paper import (
    SIMULATION1_STARTS,
    SIMULATION2_STARTS,
    SIMULATION3_SNAPSHOTS,
    SIMULATION3_START,
    SIMULATION4_CAR_START,
    SIMULATION4_POINTS,
    SIMULATION4_START,
    simulation1,
    simulation2,
    simulation2_switching,
    simulation3,
    simulation4,
)
from .plotting import (
    MODE_COLORS,
    legend_handles,
    plot_boundaries,
    plot_equilibria,
    plot_field,
    plot_trajectory,
    trajectory_until,
)
from .plotting3d import plot_path3d, plot_surface, plot_trajectory3d
from .primitives import circle, ellipse
from .robots import Dubins3D, Unicycle
from .simulate import Trajectory, simulate
from .spacecurve import SpaceCurve, trace_curve

__all__ = [
    "OUTPUTS",
    "construction_scenario",
    "mixed_equilibria",
    "run_demo",
    "simulation1_figure",
    "simulation2_figure",
    "simulation4_figure",
    "snapshots_figure",
    "switching_figure",
]

#: The files ``run_demo`` writes, in order.
OUTPUTS = (
    "simulation1_field.png",
    "simulation1_trajectories.png",
    "simulation2_composite.png",
    "simulation2_switching.png",
    "simulation3_snapshots.png",
    "simulation3.gif",
    "simulation4_3d.png",
    "construction.png",
    "metrics.json",
)
#: Simulation I's obstacles as the published figure draws them: the regions φᵢ ≤ cᵢ − 0.2, − 0.1, − 0.2,
#: − 0.2, − 0.3 (inside the repulsive areas).
SIMULATION1_OBSTACLE_LEVELS = (-0.92, -0.82, -0.4, -0.4, -0.53)
SIMULATION1_BOUNDS = (-3.6, 3.6, -3.0, 3.0)
SIMULATION2_BOUNDS = (-3.4, 3.4, -4.3, 1.5)
SWITCHING_BOUNDS = (-3.3, 3.3, -2.6, 1.3)
SIMULATION3_BOUNDS = (-8.0, 2.0, -1.6, 1.6)
#: The frame times of ``simulation3.gif`` (0–12.6 s, 5 frames a second of simulated time, shown at 10 per
#: second: the obstacle passes, the robots return to the path and reach the left of the view).
SIMULATION3_FRAMES = np.linspace(0.0, 12.6, 64)
#: The view of ``construction.png``: the obstacle and the arc of the path through it.
CONSTRUCTION_BOUNDS = (-1.6, 1.6, -2.8, -1.2)
TRAJECTORY_COLOR = "magenta"


def construction_scenario() -> CompositeField:
    """The scenario of ``construction.png``: one obstacle on the path (the paper's eq. eqcompvf_single).

    The paper does not give that figure's parameters, nor does the published code draw it; this is
    Simulation I's circle path x² + y² − 4 (k_p = 1) with its first obstacle alone: the ellipse
    x² + (y + 2)²/0.25 − 1 (semi-axes 1 and 0.5 at (0, −2), on the path), c = −0.72, k_r = 1,
    l₁ = l₂ = 0.1, normalized fields.
    """
    obstacle = Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72, k=1.0)
    return CompositeField(circle((0.0, 0.0), 2.0), [obstacle], k=1.0, l1=0.1, l2=0.1)


def _summary(start: Any, trajectory: Trajectory) -> dict:
    return {
        "start": list(start),
        "status": trajectory.status,
        "message": trajectory.message,
        "final_state": trajectory.final_state.tolist(),
        **trajectory.metrics.as_dict(),
    }


def _save(fig: Any, path: Path) -> Path:
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def _faint_field(field: Any, bounds: tuple, ax: Any, density: int = 25, t: float = 0.0) -> None:
    """The field's arrows coloured by region, faint (a background for trajectories)."""
    for quiver in plot_field(field, bounds, density, t, ax).values():
        quiver.set_alpha(0.22)


def simulation1_figure(field: Any, runs: dict, bounds: tuple = SIMULATION1_BOUNDS) -> Any:
    """The paper's Fig. "Simulation I": trajectories (magenta) from their starts, obstacles and boundaries."""
    fig, ax = plt.subplots(figsize=(7.5, 6.4))
    _faint_field(field, bounds, ax)
    plot_boundaries(field, bounds, ax=ax, fill=SIMULATION1_OBSTACLE_LEVELS)
    for trajectory in runs.values():
        plot_trajectory(trajectory, ax, color=TRAJECTORY_COLOR)
    handles = legend_handles(regions=False)
    ax.legend(handles=[*handles, _line(TRAJECTORY_COLOR, "trajectories (100 s) from ●")], fontsize=8)
    ax.set(xlabel="x", ylabel="y", title="Simulation I: eight starts, the composite field")
    return fig


def _line(color: str, label: str, **style: Any) -> Any:
    from matplotlib.lines import Line2D

    return Line2D([], [], color=color, label=label, **style)


def mixed_equilibria(field: CompositeField) -> list:
    """The equilibria of χ_c in its mixed areas (:func:`~gvfield.analysis.find_equilibria` without the
    singular points of χ_P and χ_R): Simulation II's two saddles and its stable node."""
    return [e for e in find_equilibria(field) if not e.singular]


def simulation2_figure(
    field: Any, runs: dict, bounds: tuple = SIMULATION2_BOUNDS, equilibria: list | None = None
) -> Any:
    """Simulation II with the composite field only: every trajectory ends at the stable equilibrium
    (``equilibria`` marked by type; default :func:`mixed_equilibria`)."""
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
    switching: Any, stuck: Trajectory, escape: Trajectory, equilibria: list | None = None
) -> Any:
    """The paper's Fig. "Simulation II": deadlock of χ_c, escape of the switching field (coloured by σ),
    ``equilibria`` marked by type (default :func:`mixed_equilibria` of the composite field)."""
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
    """The paper's Fig. "Simulation III": six snapshots of the moving obstacle and the two robots."""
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


#: Simulation IV's figure: the box drawn, the level of φ drawn as the obstacle itself (a ball of radius 0.4
#: inside the repulsive sphere of radius √0.28 ≈ 0.53; the paper does not give its size) and the times of
#: the pose triangles.
SIMULATION4_BOX = (-4.0, 2.8, -3.4, 3.4, -1.2, 1.2)
SIMULATION4_BALL_LEVEL = -0.84
SIMULATION4_POSES = (0.0, 3.0, 6.0, 9.0, 12.0, 18.0, 24.0)


def _simulation4_panel(ax: Any, field: Any, path: SpaceCurve, point: Trajectory, car: Trajectory) -> None:
    """The scene of Simulation IV on one 3D axes (drawn in this order: surfaces, path, trajectories)."""
    obstacle = field.obstacles[0]
    plot_surface(obstacle.reactive, SIMULATION4_BALL_LEVEL, ax, SIMULATION4_BOX, color="red", alpha=1.0)
    plot_surface(obstacle.reactive, obstacle.c, ax, SIMULATION4_BOX, color="magenta", alpha=0.3)
    plot_surface(obstacle.reactive, 0.0, ax, SIMULATION4_BOX, color="orange", alpha=0.18)
    plot_path3d(path, ax, zorder=5)
    plot_trajectory3d(car, ax, color="magenta", poses=SIMULATION4_POSES, lw=2.4)  # under the blue one
    plot_trajectory3d(point, ax, color="tab:blue", poses=SIMULATION4_POSES)
    low, high = SIMULATION4_BOX[::2], SIMULATION4_BOX[1::2]
    ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]))
    ax.set(xlabel="x", ylabel="y", zlabel="z")
    ax.set_aspect("equal")


def _simulation4_legend() -> list[Any]:
    from matplotlib.patches import Patch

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
    φ = 0 (orange, both translucent), the path (red), the single integrator (blue) and the 3D Dubins
    car (magenta) with pose triangles at :data:`SIMULATION4_POSES`.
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


def _simulation3_gif(field: Any, point: Trajectory, car: Trajectory, path: Path) -> Path:
    labels = ["single integrator", "unicycle"]
    movie = animate(field, [point, car], path, t=SIMULATION3_FRAMES, bounds=SIMULATION3_BOUNDS, fps=10,
                    labels=labels, title="Simulation III")  # fmt: skip
    plt.close(movie.figure)
    return path


def run_demo(out: Path) -> list[Path]:
    """Run the built-in simulations and write their figures and metrics to ``out``; returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    field1, field2, switching = simulation1(), simulation2(), simulation2_switching()
    runs1 = {start: simulate(field1, start, 100.0) for start in SIMULATION1_STARTS}
    runs2 = {start: simulate(field2, start, 50.0) for start in SIMULATION2_STARTS}
    runs2s = {start: simulate(switching, start, 50.0) for start in SIMULATION2_STARTS}
    first = SIMULATION2_STARTS[0]
    field3 = simulation3()
    point3 = simulate(field3, SIMULATION3_START[:2], 50.0)
    car3 = simulate(simulation3(normalized=True), SIMULATION3_START, 50.0, robot=Unicycle(1.0, 3.0))
    equilibria2 = mixed_equilibria(field2)  # the same field as the switching field's composite
    field4 = simulation4()
    point4 = simulate(field4, SIMULATION4_START, 30.0)
    car4 = simulate(field4, SIMULATION4_CAR_START, 30.0, robot=Dubins3D(1.0, 3.0))
    figures = {
        "simulation1_field": lambda: field_figure(
            field1, title=r"Simulation I: the composite vector field $\chi_c$"
        ),
        "simulation1_trajectories": lambda: simulation1_figure(field1, runs1),
        "simulation2_composite": lambda: simulation2_figure(field2, runs2, equilibria=equilibria2),
        "simulation2_switching": lambda: switching_figure(
            switching, runs2[first], runs2s[first], equilibria2
        ),
        "simulation3_snapshots": lambda: snapshots_figure(field3, point3, car3),
        "simulation4_3d": lambda: simulation4_figure(field4, point4, car4),
        "construction": lambda: composite_construction_figure(
            construction_scenario(), CONSTRUCTION_BOUNDS, density=23
        ),
    }
    written = {f"{name}.png": _save(make(), out / f"{name}.png") for name, make in figures.items()}
    written["simulation3.gif"] = _simulation3_gif(field3, point3, car3, out / "simulation3.gif")
    metrics = {
        "simulation1": [_summary(s, t) for s, t in runs1.items()],
        "simulation2_composite": [_summary(s, t) for s, t in runs2.items()],
        "simulation2_switching": [_summary(s, t) for s, t in runs2s.items()],
        "simulation3": [_summary(SIMULATION3_START[:2], point3), _summary(SIMULATION3_START, car3)],
        "simulation4": [_summary(SIMULATION4_START, point4), _summary(SIMULATION4_CAR_START, car4)],
    }
    written["metrics.json"] = out / "metrics.json"
    written["metrics.json"].write_text(json.dumps(metrics, indent=2))
    return [written[name] for name in OUTPUTS]

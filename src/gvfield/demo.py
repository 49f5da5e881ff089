"""The built-in demonstration: the paper's simulations, their figures and their metrics.

``run_demo(out)`` writes to the folder ``out``:

- ``simulation1_field.png``: the composite field of Simulation I, arrows coloured by region;
- ``simulation1_trajectories.png``: the eight trajectories of Simulation I over 100 s;
- ``simulation2_composite.png``: Simulation II's composite field deadlocking at a stable equilibrium;
- ``simulation2_switching.png``: the switching field from (2, 0) escaping it (coloured by σ), with the
  equilibria on 𝓔 (crosses: saddles, circle: stable), 𝓡_δ and the ε_o balls;
- ``simulation3_snapshots.png``: Simulation III at the paper's six times: the moving obstacle, the
  single integrator (unnormalized field, black) and the unicycle (normalized, as published; magenta);
- ``simulation4_3d.png``: Simulation IV (the paper's Fig. "3dsim"), (a) the 3D view and (b) the X–Y
  view: the RBF path (red), the ball, the repulsive (magenta) and reactive (orange) spheres, the single
  integrator from (2, 1, 1) (blue) and the 3D Dubins car from (0.5, −1, 0.3, −π/2) (magenta), 30 s;
- ``metrics.json``: per simulation and start, the status and the figures of the trajectory.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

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
    field_figure,
    plot_boundaries,
    plot_field,
    plot_path3d,
    plot_surface,
    plot_trajectory,
    plot_trajectory3d,
)
from .robots import Dubins3D, Unicycle
from .simulate import Trajectory, simulate
from .spacecurve import SpaceCurve, trace_curve

__all__ = ["run_demo", "simulation4_figure", "snapshots_figure", "switching_figure"]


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


def _trajectories_figure(field: Any, runs: dict, bounds: tuple, title: str) -> Any:
    fig, ax = plt.subplots(figsize=(7, 7))
    plot_field(field, bounds, density=25, ax=ax)
    for artists in ax.collections:
        artists.set_alpha(0.25)
    plot_boundaries(field, bounds, ax=ax)
    for trajectory in runs.values():
        plot_trajectory(trajectory, ax=ax, color="tab:purple")
    ax.set_title(title)
    return fig


def switching_figure(switching: Any, stuck: Trajectory, escape: Trajectory) -> Any:
    bounds = (-4, 4, -4.5, 2)
    fig, ax = plt.subplots(figsize=(8, 6))
    plot_boundaries(switching.composite, bounds, ax=ax)
    info = switching.switching[0]
    ax.plot(*info.boundary.points.T, color="green", ls="dashdot", lw=1, label=r"$\mathcal{R}_\delta$")
    for q in info.exits:
        ax.add_patch(plt.Circle(q, info.eps_o, color="gray", alpha=0.35))
    plot_trajectory(stuck, ax=ax, color="magenta", label="composite field (deadlock)")
    plot_trajectory(escape, ax=ax)
    for equilibrium in info.equilibria:
        marker = "o" if equilibrium.stable else "x"
        ax.plot(*equilibrium.point, marker, color="red", ms=8, mfc="none", mew=2)
    ax.set_title("Simulation II: the switching field escapes (purple σ = 1, orange σ = 2)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])
    return fig


def _until(trajectory: Trajectory, t: float) -> Any:
    """The trajectory's samples up to time t (a light stand-in with the attributes plotting uses)."""
    keep = trajectory.t <= t + 1e-9
    return type("Partial", (), {"states": trajectory.states[keep], "sigma": trajectory.sigma[keep]})


def snapshots_figure(field: Any, point: Trajectory, car: Trajectory) -> Any:
    bounds = (-8, 4, -3, 3)
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True, sharey=True)
    for ax, t in zip(axes.flat, SIMULATION3_SNAPSHOTS, strict=True):
        plot_boundaries(field, bounds, resolution=250, t=t, ax=ax)
        plot_trajectory(_until(point, t), ax=ax, color="black")
        plot_trajectory(_until(car, t), ax=ax, color="magenta", poses=4)
        ax.set_title(f"t = {t:g} s", fontsize=9)
        ax.set_xlim(bounds[0], bounds[1])
        ax.set_ylim(bounds[2], bounds[3])
    fig.suptitle("Simulation III: a moving obstacle (black: single integrator, magenta: unicycle)")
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
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    return [
        Line2D([], [], color="red", label="desired path φ₁ = φ₂ = 0"),
        Patch(color="red", label="obstacle (ball)"),
        Patch(color="magenta", alpha=0.3, label="repulsive surface φ = c"),
        Patch(color="orange", alpha=0.3, label="reactive surface φ = 0"),
        Line2D([], [], color="tab:blue", marker=">", label="single integrator from (2, 1, 1)"),
        Line2D([], [], color="magenta", marker=">", label="3D Dubins car from (0.5, −1, 0.3, −π/2)"),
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


def run_demo(out: Path) -> list[Path]:
    """Run the built-in simulations and write their figures and metrics to ``out``; returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    field1, field2, switching = simulation1(), simulation2(), simulation2_switching()
    runs1 = {start: simulate(field1, start, 100.0) for start in SIMULATION1_STARTS}
    runs2 = {start: simulate(field2, start, 50.0) for start in SIMULATION2_STARTS}
    runs2s = {start: simulate(switching, start, 50.0) for start in SIMULATION2_STARTS}
    first = SIMULATION2_STARTS[0]
    point3 = simulate(simulation3(), SIMULATION3_START[:2], 50.0)
    car3 = simulate(simulation3(normalized=True), SIMULATION3_START, 50.0, robot=Unicycle(1.0, 3.0))
    field4 = simulation4()
    point4 = simulate(field4, SIMULATION4_START, 30.0)
    car4 = simulate(field4, SIMULATION4_CAR_START, 30.0, robot=Dubins3D(1.0, 3.0))
    figures = {
        "simulation1_field": lambda: field_figure(
            field1, title=r"Simulation I: the composite vector field $\chi_c$"
        ),
        "simulation1_trajectories": lambda: _trajectories_figure(
            field1, runs1, (-4, 4, -4, 4), "Simulation I: eight starts, 100 s (composite field)"
        ),
        "simulation2_composite": lambda: _trajectories_figure(
            field2, runs2, (-4, 4, -4.5, 2), "Simulation II: the composite field deadlocks in the mixed area"
        ),
        "simulation2_switching": lambda: switching_figure(switching, runs2[first], runs2s[first]),
        "simulation3_snapshots": lambda: snapshots_figure(simulation3(), point3, car3),
        "simulation4_3d": lambda: simulation4_figure(field4, point4, car4),
    }
    written = [_save(make(), out / f"{name}.png") for name, make in figures.items()]
    metrics = {
        "simulation1": [_summary(s, t) for s, t in runs1.items()],
        "simulation2_composite": [_summary(s, t) for s, t in runs2.items()],
        "simulation2_switching": [_summary(s, t) for s, t in runs2s.items()],
        "simulation3": [_summary(SIMULATION3_START[:2], point3), _summary(SIMULATION3_START, car3)],
        "simulation4": [_summary(SIMULATION4_START, point4), _summary(SIMULATION4_CAR_START, car4)],
    }
    target = out / "metrics.json"
    target.write_text(json.dumps(metrics, indent=2))
    return [*written, target]

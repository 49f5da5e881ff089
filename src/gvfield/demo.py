"""The built-in demonstration: the paper's simulations, their figures and their metrics.

``run_demo(out)`` writes to the folder ``out``:

- ``simulation1_field.png``: the composite field of Simulation I, arrows coloured by region;
- ``simulation1_trajectories.png``: the eight trajectories of Simulation I over 100 s;
- ``simulation2_composite.png``: Simulation II's composite field deadlocking at a stable equilibrium;
- ``simulation2_switching.png``: the switching field from (2, 0) escaping it (coloured by σ), with the
  equilibria on 𝓔 (crosses: saddles, circle: stable), 𝓡_δ and the ε_o balls;
- ``simulation3_snapshots.png``: Simulation III at the paper's six times: the moving obstacle, the
  single integrator (unnormalized field, black) and the unicycle (normalized, as published; magenta);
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
    simulation1,
    simulation2,
    simulation2_switching,
    simulation3,
)
from .plotting import field_figure, plot_boundaries, plot_field, plot_trajectory
from .robots import Unicycle
from .simulate import Trajectory, simulate

__all__ = ["run_demo", "snapshots_figure", "switching_figure"]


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
        marker = "o" if equilibrium.kind == "stable" else "x"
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
    }
    written = [_save(make(), out / f"{name}.png") for name, make in figures.items()]
    metrics = {
        "simulation1": [_summary(s, t) for s, t in runs1.items()],
        "simulation2_composite": [_summary(s, t) for s, t in runs2.items()],
        "simulation2_switching": [_summary(s, t) for s, t in runs2s.items()],
        "simulation3": [_summary(SIMULATION3_START[:2], point3), _summary(SIMULATION3_START, car3)],
    }
    target = out / "metrics.json"
    target.write_text(json.dumps(metrics, indent=2))
    return [*written, target]

"""The built-in demonstration: the paper's simulations, their figures and their metrics.

``run_demo(out)`` writes to the folder ``out`` (:data:`OUTPUTS`):

- ``simulation1_field.png``: the composite field of Simulation I, arrows coloured by region;
- ``simulation1_trajectories.png``: the paper's Fig. "Simulation I": the eight trajectories (100 s,
  magenta) from their starts (dots), the obstacles (red, the published figure's levels), reactive and
  repulsive boundaries;
- ``simulation2_composite.png``: Simulation II's composite field: the three trajectories deadlock at the
  stable equilibrium, marked with the two saddles on 𝓔 (:func:`~gvfield.geometry.equilibria.find_equilibria`);
- ``simulation2_switching.png``: the paper's Fig. "Simulation II": the composite-field trajectory from
  (2, 0) stuck at the stable node (magenta), the switching trajectory from there coloured by σ, the
  equilibria by type (two saddles ×, the stable node ●), 𝓔, 𝓡_δ and the ε_o balls;
- ``simulation3_snapshots.png``: the paper's Fig. "Simulation III" at t = 0, 4.47, 5.67, 6.57, 7.82 and
  10.32 s: the moving obstacle, the single integrator (unnormalized field, black) and the unicycle
  (normalized, as published; magenta, its pose a triangle);
- ``simulation3.gif``: Simulation III animated, 0–12.6 s (:func:`~gvfield.plot.animation.animate`);
- ``simulation4_3d.png``: Simulation IV (the paper's Fig. "3dsim"), (a) the 3D view and (b) the X–Y
  view: the RBF path (red), the ball, the repulsive (magenta) and reactive (orange) spheres, the single
  integrator from (2, 1, 1) (blue) and the 3D Dubins car from (0.5, −1, 0.3, −π/2) (magenta), 30 s;
- ``construction.png``: the paper's Fig. "Construction of the composite vector field", panels (a)–(e),
  for :func:`construction_scenario`;
- ``metrics.json``: per simulation and start, the status and the figures of the trajectory.

This module runs the simulations, searches Simulation II's equilibria and writes the files; the figures
themselves are drawn by the plotting module :mod:`gvfield.paper.figures` (re-exported here:
``simulation1_figure``, ``simulation2_figure``, ``switching_figure``, ``snapshots_figure``,
``simulation4_figure``), so that this module imports no plotting library.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..geometry.equilibria import mixed_equilibria
from ..model.composite import CompositeField
from ..model.obstacle import Obstacle
from ..model.primitives import circle, ellipse
from ..plot.figures import save_figure
from ..simulation.robots import Dubins3D, Unicycle
from ..simulation.simulator import Trajectory, simulate

# The figures are drawn by the plotting module gvfield.paper.figures; this module draws nothing.
from .figures import (
    construction_figure,
    save_simulation3_animation,
    simulation1_field_figure,
    simulation1_figure,
    simulation2_figure,
    simulation4_figure,
    snapshots_figure,
    switching_figure,
)
from .simulations import (
    SIMULATION1_STARTS,
    SIMULATION2_STARTS,
    SIMULATION3_START,
    SIMULATION4_CAR_START,
    SIMULATION4_START,
    simulation1,
    simulation2,
    simulation2_switching,
    simulation3,
    simulation4,
)

__all__ = ["OUTPUTS", "construction_scenario", "run_demo"]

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


def run_demo(out: Path) -> list[Path]:
    """Run the built-in simulations and write their figures and metrics to ``out``; returns the files.

    The simulations run and Simulation II's equilibria are searched (once, for both of its figures) here;
    the figures are drawn by :mod:`gvfield.paper.figures` and saved by
    :func:`gvfield.plot.figures.save_figure` (130 dpi).

    Parameters
    ----------
    out
        The folder (created if missing).

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of :data:`OUTPUTS`.
    """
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
        "simulation1_field": lambda: simulation1_field_figure(field1),
        "simulation1_trajectories": lambda: simulation1_figure(field1, runs1),
        "simulation2_composite": lambda: simulation2_figure(field2, runs2, equilibria=equilibria2),
        "simulation2_switching": lambda: switching_figure(
            switching, runs2[first], runs2s[first], equilibria2
        ),
        "simulation3_snapshots": lambda: snapshots_figure(field3, point3, car3),
        "simulation4_3d": lambda: simulation4_figure(field4, point4, car4),
        "construction": lambda: construction_figure(construction_scenario()),
    }
    written = {f"{name}.png": save_figure(make(), out / f"{name}.png") for name, make in figures.items()}
    written["simulation3.gif"] = save_simulation3_animation(field3, point3, car3, out / "simulation3.gif")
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

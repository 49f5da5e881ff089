"""simulate_batch's progress and rejoin figures: exact on a circle, and equal to the same figures
computed in NumPy from an event-accurate simulate() trajectory."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, Obstacle, Unicycle, circle, simulate
from gvfield.batch.simulator import TRACK_FIGURES, simulate_batch
from gvfield.paper import simulation2, simulation2_switching


def _lone_circle(direction: int = 1, normalized: bool = True) -> CompositeField:
    """The circle of radius 2 with one small obstacle far from it (it never takes part)."""
    far = Obstacle(circle((30.0, 30.0), 0.2), c=-0.02)
    return CompositeField(circle((0.0, 0.0), 2.0), [far], k=1.0, direction=direction, normalized=normalized)


@pytest.mark.parametrize("direction", [1, -1])
def test_progress_on_the_path_is_the_arc_length_in_the_direction_of_travel(direction) -> None:
    batch = simulate_batch(_lone_circle(direction), [[2.0, 0.0]], 10.0, dt=0.01, progress_step=0.5)
    assert batch.progress[0] == pytest.approx(10.0, rel=1e-4)  # unit speed along the path
    assert batch.max_idle[0] == pytest.approx(0.5, abs=0.011)  # 0.5 of progress takes 0.5 s
    assert batch.rejoined[0] and batch.rejoin_time[0] == 0.0 and batch.passes[0] == 0
    assert batch.last_on_path[0] == pytest.approx(10.0) and batch.last_exit[0] == 0.0
    assert not batch.passing[0]
    assert len(TRACK_FIGURES) == 8


def test_a_start_off_the_path_rejoins_after_converging() -> None:
    start = [[3.0, 0.0]]  # first-order distance (9 − 4)/6 from the circle
    batch = simulate_batch(_lone_circle(), start, 20.0, dt=0.01, path_tolerance=1e-3)
    run = simulate(_lone_circle(), start[0], 20.0, max_step=0.01)
    x = run.states
    distance = np.abs(np.sum(x * x, axis=1) - 4.0) / (2.0 * np.linalg.norm(x, axis=1))
    first = run.t[np.argmax(distance <= 1e-3)]
    assert batch.rejoined[0] and batch.rejoin_time[0] == pytest.approx(first, abs=0.02)


def test_a_stalled_robot_is_idle_from_the_start() -> None:
    # Simulation II: the composite field has a stable node at (−1.0144, −1.608) (issue 5's report)
    batch = simulate_batch(simulation2(), [[-1.0144, -1.608]], 30.0, dt=0.01, stall_time=50.0)
    assert abs(batch.progress[0]) < 1e-3 and batch.max_idle[0] == pytest.approx(30.0)
    assert not batch.rejoined[0] and np.isnan(batch.last_on_path[0])


def _reference(system, run, tolerance: float, step: float):
    """The figures from a dense trajectory: passes, the last exit, progress, the longest idle and the
    last time on the path (NumPy, the same definitions)."""
    composite = getattr(system, "composite", system)
    x, t = run.states[:, :2], run.t
    values = np.stack([o.reactive.value(x, 0.0) for o in composite.obstacles], axis=1)
    inside = (values < 0.0).any(axis=1)
    if run.sigma is not None:
        inside |= np.asarray(run.sigma) == 2
    gradient = composite.path.gradient(x)
    norm = np.linalg.norm(gradient, axis=1)
    tangent = composite.path_field.direction * np.stack([-gradient[:, 1], gradient[:, 0]], 1) / norm[:, None]
    steps = 0.5 * np.sum((tangent[1:] + tangent[:-1]) * np.diff(x, axis=0), axis=1)
    steps[inside[1:] | inside[:-1]] = 0.0  # progress counts outside the obstacles
    progress = np.concatenate([[0.0], np.cumsum(steps)])
    anchor, anchor_t, idle = 0.0, t[0], 0.0
    for p, time in zip(progress, t, strict=True):
        if p - anchor >= step:
            anchor, anchor_t = p, time
        idle = max(idle, time - anchor_t)
    on = ~inside & (np.abs(composite.path.value(x)) / norm <= tolerance)
    exits = t[1:][inside[:-1] & ~inside[1:]]
    return {
        "passes": int(np.sum(~inside[:-1] & inside[1:])),
        "last_exit": exits[-1] if len(exits) else t[0],
        "progress": progress[-1],
        "max_idle": idle,
        "last_on_path": t[on][-1],
    }


@pytest.mark.parametrize(
    ("system", "start"),
    [(sim(), (12.0, 0.5)), (sim(), (-5.0, 8.0)), (simulation2_switching(), (3.0, 3.0))],
    ids=["simulation1-a", "simulation1-b", "simulation2-switching"],
)
def test_the_kernel_figures_equal_those_of_a_dense_trajectory(system, start) -> None:
    batch = simulate_batch(system, [start], 40.0, dt=0.005, path_tolerance=0.02)
    run = simulate(system, start, 40.0, max_step=0.005)
    expected = _reference(system, run, 0.02, 0.5)
    assert batch.passes[0] == expected["passes"] and batch.passes[0] > 0
    assert batch.last_exit[0] == pytest.approx(expected["last_exit"], abs=0.02)
    assert batch.progress[0] == pytest.approx(expected["progress"], rel=2e-3)
    assert batch.max_idle[0] == pytest.approx(expected["max_idle"], abs=0.05)
    assert batch.last_on_path[0] == pytest.approx(expected["last_on_path"], abs=0.02)


def test_the_cars_track_progress_too() -> None:
    field = _lone_circle()
    car = simulate_batch(field, [[2.0, 0.0, np.pi / 2]], 10.0, dt=0.01, robot=Unicycle(speed=1.0))
    assert car.progress[0] == pytest.approx(10.0, rel=1e-3) and car.rejoined[0]
    switching = simulate_batch(simulation2_switching(), [[3.0, 3.0, np.pi]], 30.0, dt=0.01, robot=Unicycle())
    assert switching.passes[0] > 0 and switching.progress[0] > 5.0

"""simulate on the compiled DOP853 core (the default) is simulate on the Python stepper (the reference).

The two take the same steps to rounding (scipy sums the stages with BLAS, the compiled core left to right),
so over a run their step sequences drift apart within the solver's tolerances: trajectories are compared on
the output grid (the times k·output_dt both sample exactly), at tolerance; events by kind, obstacle and
order, their times to 1e-6; statuses and messages exactly; the sampled metrics to the grid's resolution.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, Implicit, ParameterError, circle
from gvfield.paper import SIMULATION3_START, simulation2_switching, simulation3
from gvfield.simulation.robots import Unicycle
from gvfield.simulation.simulator import Trajectory, simulate

OUTPUT_DT = 0.01


def runs(system, x0, t_final, **options) -> tuple[Trajectory, Trajectory]:
    compiled = simulate(system, x0, t_final, engine="compiled", **options)
    python = simulate(system, x0, t_final, engine="python", **options)
    return compiled, python


def assert_same(compiled: Trajectory, python: Trajectory, tolerance: float = 1e-6) -> None:
    assert (compiled.engine, python.engine) == ("compiled", "python")
    assert compiled.status == python.status
    assert compiled.message == python.message
    assert [(e.kind, e.obstacle) for e in compiled.events] == [(e.kind, e.obstacle) for e in python.events]
    for a, b in zip(compiled.events, python.events, strict=True):
        assert abs(a.t - b.t) < tolerance
        np.testing.assert_allclose(a.state, b.state, atol=tolerance)
    assert compiled.t[0] == python.t[0] and abs(compiled.t[-1] - python.t[-1]) < tolerance
    np.testing.assert_allclose(compiled.final_state, python.final_state, atol=tolerance)
    common, i, j = np.intersect1d(compiled.t, python.t, return_indices=True)
    grid = python.t[np.isclose(python.t / OUTPUT_DT, np.round(python.t / OUTPUT_DT), rtol=0, atol=1e-9)]
    assert len(common) >= 0.99 * len(grid)  # the grid k·output_dt, but where a step ends on it
    np.testing.assert_allclose(compiled.states[i], python.states[j], atol=tolerance)
    np.testing.assert_array_equal(compiled.sigma[i], python.sigma[j])
    assert_same_metrics(compiled.metrics.as_dict(), python.metrics.as_dict(), tolerance)


def assert_same_metrics(compiled: dict, python: dict, tolerance: float) -> None:
    assert compiled.keys() == python.keys()
    for key, value in python.items():
        # times in areas are sums over the samples, whose times differ by the step ends
        atol = 2 * OUTPUT_DT if key in ("time_in_reactive", "time_in_mode2") else tolerance
        if isinstance(value, bool | str) or value is None:
            assert compiled[key] == value, key
        else:
            np.testing.assert_allclose(compiled[key], value, atol=atol, err_msg=key)


@cache
def simulation1_runs() -> tuple[Trajectory, Trajectory]:
    return runs(sim(), (2.0, 2.0), 40.0)


def test_simulation1_is_the_steppers_trajectory_with_its_events():
    compiled, python = simulation1_runs()
    kinds = {e.kind for e in python.events}
    assert {"enter_reactive", "leave_reactive"} <= kinds  # the comparison covers located crossings
    assert compiled.status == "completed"
    assert_same(compiled, python)


def test_simulation3_moving_obstacle_is_the_steppers_trajectory():
    compiled, python = runs(simulation3(), SIMULATION3_START[:2], 12.0)
    assert compiled.status == "completed"
    assert_same(compiled, python)


def test_an_unnormalized_field_stalls_as_on_the_stepper():
    compiled, python = runs(CompositeField(circle((0, 0), 2), normalized=False), (0.0, 0.0), 10.0)
    assert compiled.status == "stalled"
    assert_same(compiled, python)


def test_a_singular_point_stops_both_with_the_same_partial_result():
    """The centre of a circle path: the normalized field is undefined there (∇φ = 0)."""
    compiled, python = runs(CompositeField(circle((0, 0), 2)), (0.0, 0.0), 1.0)
    assert compiled.status == "reached_singular_set"
    assert compiled.events[-1].kind == "reached_singular_set"
    assert_same(compiled, python)


def test_a_start_in_a_repulsive_area_is_pushed_out_as_on_the_stepper():
    """(0.1, −2) is inside obstacle 0's closed repulsive area (φ₀ = −0.99 < c₀ = −0.72)."""
    field = sim()
    assert field.obstacles[0].reactive.value(np.array([0.1, -2.0])) < field.obstacles[0].c
    compiled, python = runs(field, (0.1, -2.0), 5.0)
    assert [e.kind for e in compiled.events[:2]] == ["leave_repulsive", "leave_reactive"]
    assert_same(compiled, python)


def test_max_steps_stops_both_at_the_same_step():
    compiled, python = runs(sim(), (1.0, -1.0), 100.0, max_steps=50)
    assert compiled.status == "max_steps"
    assert_same(compiled, python)


def test_a_steep_unscaled_field_takes_the_steppers_steps():
    """φ = 50 (x² + y² − 4), unnormalized: |χ| ~ 10³ near the start, so many short steps."""
    field = CompositeField(Implicit("50*(x**2 + y**2 - 4)"), normalized=False)
    compiled, python = runs(field, (3.0, 1.0), 0.1)
    assert compiled.status == "completed"
    assert_same(compiled, python)


@pytest.mark.parametrize("case", ["switching", "car"])
def test_what_the_core_cannot_run_goes_through_the_stepper(case):
    if case == "switching":
        system, x0, options = simulation2_switching(), (2.0, 0.0), {}
    else:
        system, x0, options = sim(), (2.0, 2.0, 0.0), {"robot": Unicycle(speed=1.0, k_theta=3.0)}
    compiled, python = runs(system, x0, 3.0, **options)
    assert compiled.engine == python.engine == "python"
    np.testing.assert_array_equal(compiled.t, python.t)
    np.testing.assert_array_equal(compiled.states, python.states)
    assert [(e.t, e.kind, e.obstacle) for e in compiled.events] == [
        (e.t, e.kind, e.obstacle) for e in python.events
    ]
    assert (compiled.status, compiled.message) == (python.status, python.message)


def test_read_only_inputs_are_accepted():
    """A scenario's start can be a read-only array (another numba type than the kernel's)."""
    x0 = np.array([2.0, 2.0])
    x0.flags.writeable = False
    compiled, python = runs(sim(), x0, 0.5)
    assert_same(compiled, python)


def test_the_default_engine_is_compiled_and_a_bad_engine_names_it():
    assert simulate(sim(), (2.0, 2.0), 0.1).engine == "compiled"
    with pytest.raises(ParameterError, match="engine"):
        simulate(sim(), (2.0, 2.0), 1.0, engine="fortran")

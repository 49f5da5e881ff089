"""simulate_batch(): agrees with simulate(), and reports the same outcomes."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from helpers import assert_car_batch_agrees, car_on_switching_field_runs, sim

from gvfield import CompositeField, Obstacle, ParameterError, SwitchingField, Unicycle, circle, simulate
from gvfield.batch.simulator import BATCH_STATUSES, simulate_batch
from gvfield.paper import (
    SIMULATION1_STARTS,
    SIMULATION2_STARTS,
    SIMULATION3_START,
    simulation2,
    simulation2_switching,
    simulation3,
)


def test_batch_agrees_with_simulate_on_the_simulation1_starts():
    starts = np.array(SIMULATION1_STARTS)
    batch = simulate_batch(sim(), starts, 20.0, dt=2e-3)
    assert list(batch.status) == ["completed"] * 8
    for i, start in enumerate(SIMULATION1_STARTS):
        reference = simulate(sim(), start, 20.0, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        assert batch.final_path_error[i] == pytest.approx(reference.metrics.final_path_error, abs=1e-6)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
        np.testing.assert_allclose(batch.time_in_reactive[i], reference.metrics.time_in_reactive, atol=0.02)
        assert batch.path_error_decreasing[i] == reference.metrics.path_error_decreasing
    assert not batch.entered_repulsive.any()
    assert batch.counts() == {"completed": 8, **dict.fromkeys(BATCH_STATUSES[1:], 0)}


def test_batch_detects_the_simulation2_deadlock():
    batch = simulate_batch(simulation2(), [[2.0, 0.0]], 50.0, dt=5e-3)
    assert batch.status[0] == "stalled"
    reference = simulate(simulation2(), (2.0, 0.0), 50.0)
    np.testing.assert_allclose(batch.final_states[0], reference.final_state, atol=1e-5)


def test_a_step_over_the_repulsive_boundary_counts_and_the_entry_is_located_in_it():
    # a thin mixed area and a long step: RK4 jumps from outside the reactive area into the repulsive one
    field = CompositeField(circle((0, 0), 2), [Obstacle(circle((2, 0), 0.5), c=-0.01)])
    batch = simulate_batch(field, [[2.0, -0.8]], 3.0, dt=0.5)
    assert batch.status[0] == "entered_repulsive_area"
    assert batch.entered_repulsive[0]
    obstacle = field.obstacles[0]
    assert float(obstacle.reactive.value(batch.final_states[0])) == pytest.approx(obstacle.c, abs=1e-9)
    assert 0.0 < batch.t_stop[0] < 3.0


def test_a_singular_start_is_reported():
    batch = simulate_batch(CompositeField(circle((0, 0), 2)), [[0.0, 0.0], [1.0, 0.0]], 1.0)
    assert list(batch.status) == ["reached_singular_set", "completed"]


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (([[1.0, 2.0, 3.0]], 1.0, 0.1), "x0"),
        (([1.0, 2.0], 1.0, 0.1), "x0"),
        (([[1.0, 2.0]], 0.0, 0.1), "t_final"),
        (([[1.0, 2.0]], 1.0, -0.1), "dt"),
    ],
)
def test_bad_arguments(args, name):
    x0, t_final, dt = args
    with pytest.raises(ParameterError) as error:
        simulate_batch(sim(), x0, t_final, dt=dt)
    assert error.value.name == name


def test_only_composite_fields_are_compiled():
    with pytest.raises(ParameterError, match=r"^system: must be a CompositeField or a SwitchingField"):
        simulate_batch("field", [[1.0, 2.0]], 1.0)


def test_switching_batch_agrees_with_simulate_on_the_simulation2_starts():
    field = simulation2_switching()
    starts = np.array(SIMULATION2_STARTS)
    batch = simulate_batch(field, starts, 50.0, dt=1e-3)
    for i, start in enumerate(SIMULATION2_STARTS):
        reference = simulate(field, start, 50.0, rtol=1e-11, atol=1e-13)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        assert batch.switches[i] == reference.metrics.switches
        assert batch.min_dwell_time[i] == pytest.approx(reference.metrics.min_dwell_time, abs=1e-8)
        assert batch.time_in_mode2[i] == pytest.approx(reference.metrics.time_in_mode2, abs=1e-8)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
    assert not batch.entered_repulsive.any()


def test_a_step_that_jumps_over_the_band_counts_as_entering_it():
    # a band much thinner than one step: the level changes sign within the step, and the switch is
    # still taken, at the located point, so the trajectory escapes the deadlock as with small steps
    thin = SwitchingField(simulation2(), epsilon=0.005, delta=0.5, k_delta=0.4, normalized=False)
    coarse = simulate_batch(thin, [[2.0, 0.0]], 50.0, dt=0.05)
    assert coarse.status[0] == "completed"
    assert coarse.switches[0] >= 2 and coarse.min_dwell_time[0] > 0.1
    assert coarse.min_clearance[0, 0] > 0.0
    fine = simulate_batch(thin, [[2.0, 0.0]], 50.0, dt=1e-3)
    assert coarse.switches[0] == fine.switches[0]


@pytest.mark.parametrize("car", [False, True], ids=["single-integrator", "unicycle"])
def test_a_step_through_an_exit_ball_smaller_than_itself_takes_the_exit(car):
    # ε_o = 0.002, steps 0.01 long: a step's end is rarely in the ball, but its chord passes
    # through it, and the exit is located in the step (before: the robot stayed in mode 2, circling)
    tiny = SwitchingField(simulation2(), epsilon=0.1, delta=0.5, k_delta=0.4, eps_o=0.002, normalized=False)
    robot = Unicycle(speed=1.0, k_theta=3.0) if car else None
    start = (2.0, 0.0, np.pi / 2) if car else (2.0, 0.0)
    coarse = simulate_batch(tiny, [start], 40.0, dt=0.01, robot=robot)
    reference = simulate(tiny, start, 40.0, robot=robot, rtol=1e-10, atol=1e-12)
    assert coarse.switches[0] == reference.metrics.switches >= 4
    assert coarse.min_dwell_time[0] == pytest.approx(reference.metrics.min_dwell_time, abs=0.02)
    np.testing.assert_allclose(coarse.final_states[0][:2], reference.final_state[:2], atol=0.05)


def test_composite_batch_reports_no_switches():
    batch = simulate_batch(sim(), [[1.0, -1.0]], 1.0)
    assert (batch.switches[0], batch.min_dwell_time[0], batch.time_in_mode2[0]) == (0, np.inf, 0.0)


def test_unicycle_batch_agrees_with_simulate():
    car = Unicycle(speed=1.0, k_theta=3.0)
    starts = [(*start, 0.0) for start in SIMULATION1_STARTS[:4]]
    batch = simulate_batch(sim(), starts, 20.0, dt=1e-3, robot=car)
    assert batch.final_states.shape == (4, 3)
    for i, start in enumerate(starts):
        reference = simulate(sim(), start, 20.0, robot=car, rtol=1e-11, atol=1e-13)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)


def test_unicycle_batch_on_the_moving_obstacle_and_its_zero():
    car = Unicycle(speed=1.0, k_theta=3.0)
    published = simulate_batch(simulation3(normalized=True), [SIMULATION3_START], 50.0, dt=1e-3, robot=car)
    reference = simulate(simulation3(normalized=True), SIMULATION3_START, 50.0, robot=car, rtol=1e-11)
    assert published.status[0] == "completed"
    np.testing.assert_allclose(published.final_states[0], reference.final_state, atol=1e-6)
    # the unnormalized field has a moving zero a constant-speed robot cannot pass: reported by both
    stuck = simulate_batch(simulation3(), [SIMULATION3_START], 50.0, dt=1e-3, robot=car)
    assert stuck.status[0] == "reached_singular_set"
    assert stuck.t_stop[0] == pytest.approx(5.06, abs=0.05)


def test_unicycle_batch_arguments():
    with pytest.raises(ParameterError, match=r"^x0: must be an array of shape \(\.\.\., 3\)"):
        simulate_batch(sim(), [[1.0, 2.0]], 1.0, robot=Unicycle())
    with pytest.raises(ParameterError, match=r"^robot: must be a SingleIntegrator or a Unicycle"):
        simulate_batch(sim(), [[1.0, 2.0]], 1.0, robot="car")


def test_switching_batch_locates_a_repulsive_entry_in_the_step():
    # a step far too long for the stiff perturbed field (RK4 at dt = 0.1 overshoots in mode 2): the
    # violation is reported, and its time and state are located on the repulsive boundary
    field = simulation2_switching()
    batch = simulate_batch(field, [[2.0, 0.0]], 50.0, dt=0.1)
    assert batch.status[0] == "entered_repulsive_area"
    assert batch.switches[0] == 1
    obstacle = field.composite.obstacles[0]
    assert float(obstacle.reactive.value(batch.final_states[0])) == pytest.approx(obstacle.c, abs=1e-9)


def test_progress_bar_for_long_batches(capsys):
    simulate_batch(sim(), np.full((6, 2), 1.0) + np.arange(6)[:, None] * 0.01, 0.01, chunk=1, progress=True)
    assert "simulate_batch" in capsys.readouterr().err


def test_unicycle_batch_on_a_switching_field_agrees_with_simulate():
    assert_car_batch_agrees(*car_on_switching_field_runs(dt=1e-3))


def test_a_step_too_long_for_the_field_is_reported_as_diverged():
    # RK4 at dt = 0.3 is unstable for the stiff perturbed field of Simulation II: non-finite states
    batch = simulate_batch(simulation2_switching(), [[2.0, 0.0]], 50.0, dt=0.3)
    assert batch.status[0] == "diverged"
    assert batch.counts()["diverged"] == 1


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one thread only")
@pytest.mark.parametrize("robot", [None, Unicycle(speed=1.0, k_theta=3.0)], ids=["point", "unicycle"])
def test_the_results_do_not_depend_on_the_number_of_threads(robot):
    """Every trajectory is integrated on its own: one thread and two give the same arrays, bit for bit."""
    field = simulation2_switching()
    starts = np.array(SIMULATION2_STARTS * 4)
    if robot is not None:
        starts = np.column_stack([starts, np.linspace(0.0, 2.0 * np.pi, len(starts))])
    results = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            results.append(simulate_batch(field, starts, 20.0, dt=1e-2, robot=robot))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    one, two = results
    for name in ("final_states", "status", "min_clearance", "time_in_reactive", "switches", "min_dwell_time"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name), err_msg=name)

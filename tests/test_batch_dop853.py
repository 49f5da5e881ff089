"""simulate_batch(method="dop853"): the adaptive Dormand–Prince 8(5,3) loops against scipy's DOP853, the
event-exact ``simulate``, and themselves (tolerances, threads, the rejected-step path).

Few structures (each compiles its small structure module; the DOP853 loops are compiled once per
installation per dimension and kind): Simulation I and II's switching field, a circle and a line whose
formulas stop being finite in a region.
"""

from __future__ import annotations

import itertools

import numba
import numpy as np
import pytest
from helpers import assert_car_batch_agrees, car_on_switching_field_runs, sim
from scipy.integrate import solve_ivp

from gvfield import CompositeField, Obstacle, ParameterError, Unicycle, circle, simulate
from gvfield.batch.simulator import simulate_batch
from gvfield.paper import SIMULATION1_STARTS, SIMULATION2_STARTS, simulation2, simulation2_switching

DOP = {"method": "dop853"}


def _scipy(field: CompositeField, start, t_final: float, rtol: float, atol: float, **options):
    """solve_ivp(DOP853) on the compiled field (NaN where it is not finite, as the loops see it)."""

    def rhs(t, y):
        return field.compiled.field(np.ascontiguousarray(y[None]), t)[0][0]

    return solve_ivp(
        rhs, (0.0, t_final), np.asarray(start, float), method="DOP853", rtol=rtol, atol=atol, **options
    )


def _steps(solution) -> tuple[int, int]:
    """solve_ivp's accepted and rejected DOP853 steps: 12 evaluations a trial, 2 for the initial step."""
    accepted = len(solution.t) - 1
    return accepted, (solution.nfev - 2) // 12 - accepted


def test_the_batch_takes_scipys_steps_on_simulation1():
    """Same method, same step-size control, same initial step: solve_ivp(DOP853)'s accepted and rejected
    steps (unbounded step) and its finals to rounding over the first second; over 20 s the rounding
    (the sums' order differs) grows near the obstacles and the steps part, by a few percent."""
    starts = np.array(SIMULATION1_STARTS[:3])
    for horizon, digits in ((1.0, 1e-12), (20.0, 1e-6)):
        batch = simulate_batch(sim(), starts, horizon, rtol=1e-8, atol=1e-10, max_step=np.inf, **DOP)
        for i, start in enumerate(starts):
            reference = _scipy(sim(), start, horizon, 1e-8, 1e-10)
            accepted, rejected = _steps(reference)
            if horizon == 1.0:
                assert (batch.steps_accepted[i], batch.steps_rejected[i]) == (accepted, rejected)
            else:
                assert batch.steps_accepted[i] == pytest.approx(accepted, rel=0.03)
                assert batch.steps_rejected[i] == pytest.approx(rejected, rel=0.2)
            np.testing.assert_allclose(batch.final_states[i], reference.y[:, -1], atol=digits)


def test_the_batch_agrees_with_simulate_on_the_simulation1_starts():
    starts = np.array(SIMULATION1_STARTS)
    batch = simulate_batch(sim(), starts, 20.0, rtol=1e-9, atol=1e-12, **DOP)
    assert list(batch.status) == ["completed"] * len(starts)
    for i, start in enumerate(SIMULATION1_STARTS):
        reference = simulate(sim(), start, 20.0, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        assert batch.final_path_error[i] == pytest.approx(reference.metrics.final_path_error, abs=1e-6)
        # sampled at the accepted steps' ends (at most max_step = 0.1 apart): never below the minimum
        clearance = np.array(reference.metrics.min_clearance)
        assert np.all(clearance - 1e-6 <= batch.min_clearance[i]) and np.all(
            batch.min_clearance[i] < clearance + 5e-3
        )
        np.testing.assert_allclose(batch.time_in_reactive[i], reference.metrics.time_in_reactive, atol=0.1)
        assert batch.path_error_decreasing[i] == reference.metrics.path_error_decreasing
    assert np.all(batch.steps_accepted > 0) and np.all(batch.steps_accepted < 20.0 / 0.1 * 10)


def test_the_error_decreases_with_rtol():
    starts = np.array(SIMULATION1_STARTS[:4])
    reference = np.array([_scipy(sim(), s, 20.0, 1e-12, 1e-14).y[:, -1] for s in starts])
    errors, steps = [], []
    for rtol in (1e-4, 1e-6, 1e-8, 1e-10):
        batch = simulate_batch(sim(), starts, 20.0, rtol=rtol, atol=rtol / 100, **DOP)
        errors.append(np.abs(batch.final_states - reference).max())
        steps.append(batch.steps_accepted.sum())
    assert all(b < a for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < 1e-8 < 1e-5 < errors[0]
    assert all(b > a for a, b in itertools.pairwise(steps)), steps


def test_the_switching_batch_agrees_with_simulate_on_the_simulation2_starts():
    field = simulation2_switching()
    starts = np.array(SIMULATION2_STARTS)
    batch = simulate_batch(field, starts, 50.0, rtol=1e-9, atol=1e-12, **DOP)
    for i, start in enumerate(SIMULATION2_STARTS):
        reference = simulate(field, start, 50.0, rtol=1e-11, atol=1e-13)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        assert batch.switches[i] == reference.metrics.switches >= 2
        assert batch.min_dwell_time[i] == pytest.approx(reference.metrics.min_dwell_time, abs=1e-6)
        assert batch.time_in_mode2[i] == pytest.approx(reference.metrics.time_in_mode2, abs=1e-6)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=2e-3)
    assert not batch.entered_repulsive.any()


def test_a_trajectory_into_a_region_where_the_field_is_not_finite_diverges_at_its_boundary():
    """The line y = 0 travelled towards −x, its formula not finite for x < −3: the steps are rejected down
    to 10 spacing(t), so the trajectory ends (diverged) at the boundary, not at its first bad stage."""
    line = CompositeField("y + 1e-12*sqrt(x + 3)", [])
    batch = simulate_batch(line, [[0.0, 0.3]], 20.0, rtol=1e-8, atol=1e-10, **DOP)
    assert batch.status[0] == "diverged"
    assert batch.final_states[0, 0] == pytest.approx(-3.0, abs=1e-9)
    assert batch.t_stop[0] == pytest.approx(3.0, abs=0.05)
    assert batch.steps_rejected[0] >= 15  # from |h| ≈ 0.1 down to 1e-14: a factor 0.2 at most each


def test_a_trajectory_that_meets_non_finite_stages_but_can_go_on_completes():
    """A circle whose formula is not finite inside r = 1.99: at rtol 1e-2 some trial stages land there and
    their steps are retried (as scipy's, whose NaN error norm rejects with the factor 0.2); the
    trajectory completes on the circle with scipy's accepted and rejected steps."""
    circle = CompositeField("x**2 + y**2 - 4 + 1e-12*sqrt(x**2 + y**2 - 3.9601)", [])
    batch = simulate_batch(circle, [[2.0, 0.0]], 30.0, rtol=1e-2, atol=1e-4, max_step=np.inf, **DOP)
    bad = []

    def rhs(t, y):
        value = circle.compiled.field(np.ascontiguousarray(y[None]), t)[0][0]
        bad.append(not np.all(np.isfinite(value)))
        return value

    reference = solve_ivp(rhs, (0.0, 30.0), [2.0, 0.0], method="DOP853", rtol=1e-2, atol=1e-4)
    assert any(bad)  # some stages were not finite
    assert batch.status[0] == "completed" and batch.final_path_error[0] < 1e-3
    accepted = len(reference.t) - 1
    assert (batch.steps_accepted[0], batch.steps_rejected[0]) == (
        accepted,
        (reference.nfev - 2) // 12 - accepted,
    )
    np.testing.assert_allclose(batch.final_states[0], reference.y[:, -1], atol=1e-9)


def test_a_step_into_the_repulsive_area_is_located_on_its_boundary_and_tight_tolerances_avoid_it():
    """test_batch's thin mixed area: at a loose rtol one unbounded step jumps from outside the reactive
    area into the repulsive one, and the entry is located by bisection on the partial DOP853 step, on
    φ = c; at rtol 1e-3 the steps resolve the reactive field and the trajectory stays out (Theorem 1)."""
    field = CompositeField(circle((0, 0), 2), [Obstacle(circle((2, 0), 0.5), c=-0.01)])
    obstacle = field.obstacles[0]
    loose = simulate_batch(field, [[2.0, -0.8]], 3.0, rtol=1e-1, atol=1e-1, max_step=np.inf, **DOP)
    assert loose.status[0] == "entered_repulsive_area" and 0.0 < loose.t_stop[0] < 3.0
    assert float(obstacle.reactive.value(loose.final_states[0])) == pytest.approx(obstacle.c, abs=1e-9)
    tight = simulate_batch(field, [[2.0, -0.8]], 3.0, rtol=1e-3, atol=1e-3, max_step=np.inf, **DOP)
    assert tight.status[0] == "completed" and np.all(tight.min_clearance > 0.0)


def test_a_singular_start_is_reported():
    # the centre of a circle: the field's singular point, flagged by the first stage (as RK4's)
    batch = simulate_batch(CompositeField(circle((0, 0), 2)), [[0.0, 0.0], [1.0, 0.0]], 1.0, **DOP)
    assert list(batch.status) == ["reached_singular_set", "completed"]
    assert batch.t_stop[0] == 0.0 and batch.steps_accepted[0] == 0


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="one thread only")
def test_the_results_and_step_counts_do_not_depend_on_the_number_of_threads():
    field = simulation2_switching()
    starts = np.array(SIMULATION2_STARTS * 4)
    results = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            results.append(simulate_batch(field, starts, 20.0, rtol=1e-7, atol=1e-9, **DOP))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    one, two = results
    for name in ("final_states", "status", "t_stop", "switches", "steps_accepted", "steps_rejected"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name), err_msg=name)


def test_stalling_is_by_time():
    # Simulation II's deadlock (the composite field without switching stalls at its saddle)
    batch = simulate_batch(simulation2(), [[2.0, 0.0]], 50.0, stall_time=5.0, **DOP)
    reference = simulate(simulation2(), (2.0, 0.0), 50.0)
    assert batch.status[0] == reference.status == "stalled"
    assert batch.t_stop[0] < 50.0
    np.testing.assert_allclose(batch.final_states[0], reference.final_state, atol=1e-4)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"method": "rk45"}, "method"),
        ({"method": "dop853", "rtol": 0.0}, "rtol"),
        ({"method": "dop853", "atol": -1.0}, "atol"),
        ({"method": "dop853", "max_step": 0.0}, "max_step"),
        ({"method": "dop853", "stall_time": 0.0}, "stall_time"),
        ({"stall_time": -1.0}, "stall_time"),  # RK4 too
    ],
)
def test_bad_arguments(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        simulate_batch(sim(), [[1.0, 1.0]], 1.0, **kwargs)


def test_rk4_results_count_no_steps():
    batch = simulate_batch(sim(), [[1.0, -1.0]], 0.1, dt=0.01)
    assert batch.steps_accepted.tolist() == batch.steps_rejected.tolist() == [-1]  # not counted


def test_the_unicycle_batch_agrees_with_simulate():
    car = Unicycle(speed=1.0, k_theta=3.0)
    starts = [(*start, 0.0) for start in SIMULATION1_STARTS[:4]]
    batch = simulate_batch(sim(), starts, 20.0, robot=car, rtol=1e-9, atol=1e-12, **DOP)
    for i, start in enumerate(starts):
        reference = simulate(sim(), start, 20.0, robot=car, rtol=1e-11, atol=1e-13)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
    assert np.all(batch.steps_accepted > 0)


def test_the_unicycle_batch_on_a_switching_field_agrees_with_simulate():
    assert_car_batch_agrees(*car_on_switching_field_runs(rtol=1e-9, atol=1e-12, **DOP))

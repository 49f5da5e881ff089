"""simulate(): events located exactly, statuses, metrics, and the paper's Simulations I and II (composite)."""

from __future__ import annotations

from functools import cache
from itertools import pairwise

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, Implicit, Obstacle, ParameterError, circle
from gvfield.paper import SIMULATION1_STARTS, SIMULATION3_START, simulation3
from gvfield.simulation.robots import Unicycle
from gvfield.simulation.simulator import STATUSES, simulate


@cache
def simulation1_runs():
    return {start: simulate(sim(), start, 100.0) for start in SIMULATION1_STARTS}


@cache
def simulation2() -> CompositeField:
    square = Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2")
    return CompositeField(Implicit("x**2/9 + y**2 - 1"), [Obstacle(square, c=-1.5, k=0.4)], k=1.0)


def _inside_repulsive(field: CompositeField, point) -> bool:
    return any(float(o.reactive.value(point)) <= o.c for o in field.obstacles)


@pytest.mark.parametrize("start", SIMULATION1_STARTS)
def test_simulation1_safe_counter_clockwise_and_never_stalls(start):
    trajectory = simulation1_runs()[start]
    assert trajectory.status == "completed", trajectory.message
    assert not trajectory.metrics.stalled
    assert not trajectory.metrics.entered_repulsive
    if _inside_repulsive(sim(), start):
        # the one start inside a repulsive area, (0.35, -2), leaves it and never comes back
        assert start == (0.35, -2.0)
        assert any(e.kind == "leave_repulsive" for e in trajectory.events)
        assert not any(e.kind == "enter_repulsive" for e in trajectory.events)
    else:
        assert min(trajectory.metrics.min_clearance) > 0.0
    angle = np.unwrap(np.arctan2(trajectory.states[:, 1], trajectory.states[:, 0]))
    assert angle[-1] - angle[0] > 4 * np.pi  # at least two laps counter-clockwise in 100 s
    assert np.all(np.diff(angle[len(angle) // 2 :]) > -1e-2)  # no turning back once on the path


@pytest.mark.parametrize("start", SIMULATION1_STARTS)
def test_path_error_strictly_decreases_outside_reactive_areas(start):
    assert simulation1_runs()[start].metrics.path_error_decreasing


def test_boundary_events_are_located_to_solver_tolerance():
    field = sim()
    events = [e for run in simulation1_runs().values() for e in run.events]
    assert {e.kind for e in events} >= {"enter_reactive", "leave_reactive"}
    for event in events:
        obstacle = field.obstacles[event.obstacle]
        level = 0.0 if event.kind.endswith("reactive") else obstacle.c
        assert abs(float(obstacle.reactive.value(event.state)) - level) < 1e-9


def test_events_alternate_enter_and_leave_for_each_obstacle():
    for run in simulation1_runs().values():
        for i in range(5):
            kinds = [e.kind for e in run.events if e.obstacle == i and e.kind.endswith("reactive")]
            assert all(a != b for a, b in pairwise(kinds))


def test_time_in_reactive_areas_matches_the_events():
    run = simulation1_runs()[(1.0, -1.0)]
    for i, spent in enumerate(run.metrics.time_in_reactive):
        events = [e for e in run.events if e.obstacle == i and e.kind.endswith("_reactive")]
        total, entered = 0.0, None
        for e in events:
            if e.kind == "enter_reactive":
                entered = e.t
            elif entered is not None:
                total, entered = total + e.t - entered, None
        if entered is not None:
            total += run.t[-1] - entered
        assert spent == pytest.approx(total, abs=0.02)


def test_simulation2_composite_field_stalls_at_a_stable_equilibrium_in_the_mixed_area():
    field = simulation2()
    trajectory = simulate(field, (2.0, 0.0), 50.0)
    assert trajectory.status == "stalled"
    assert "SwitchingField" in trajectory.message
    end = trajectory.final_state
    value = float(field.obstacles[0].reactive.value(end))
    assert -1.5 < value < 0.0  # in the mixed area
    assert value == pytest.approx(field.equal_levels[0], abs=1e-6)  # on the level set E, as the paper says
    assert np.linalg.norm(field.at(end)) < 1e-6
    assert np.all(np.linalg.eigvals(field.jacobian(end)).real < 0)  # stable
    assert not trajectory.metrics.entered_repulsive


def test_unnormalized_field_stalls_at_the_path_singular_point():
    field = CompositeField(circle((0, 0), 2), normalized=False)
    trajectory = simulate(field, (0.0, 0.0), 10.0)
    assert trajectory.status == "stalled"


def test_normalized_field_reports_the_singular_point():
    field = CompositeField(circle((0, 0), 2))
    trajectory = simulate(field, (0.0, 0.0), 1.0)
    assert trajectory.status == "reached_singular_set"
    assert "normalized=False" in trajectory.message


def test_max_steps_is_a_status():
    trajectory = simulate(sim(), (1.0, -1.0), 100.0, max_steps=50)
    assert trajectory.status == "max_steps"
    assert "max_steps" in trajectory.message
    assert trajectory.status in STATUSES


def test_unicycle_heading_converges_to_the_field_direction():
    field = CompositeField(circle((0, 0), 2))
    trajectory = simulate(field, (3.0, 0.0, np.pi), 20.0, robot=Unicycle(speed=1.0, k_theta=3.0))
    assert trajectory.status == "completed", trajectory.message
    for state in trajectory.states[trajectory.t > 5.0][::50]:
        chi = field.at(state[:2])
        error = np.angle(np.exp(1j * (np.arctan2(chi[1], chi[0]) - state[2])))
        assert abs(error) < 1e-3
    assert trajectory.metrics.final_path_error < 1e-3


def test_unicycle_turn_rate_limit_is_respected():
    field = CompositeField(circle((0, 0), 2))
    robot = Unicycle(speed=1.0, k_theta=3.0, max_turn_rate=0.5)
    trajectory = simulate(field, (3.0, 0.0, np.pi), 5.0, robot=robot)
    rates = np.diff(trajectory.states[:, 2]) / np.diff(trajectory.t)
    assert np.max(np.abs(rates)) <= 0.5 + 1e-6


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"x0": (1.0, 2.0, 3.0)}, "x0"),
        ({"x0": (np.nan, 0.0)}, "x0"),
        ({"t_final": 0.0}, "t_final"),
        ({"t_final": -1.0}, "t_final"),
        ({"rtol": 0.0}, "rtol"),
        ({"system": "not a field"}, "system"),
    ],
)
def test_bad_arguments_raise(kwargs, name):
    arguments = {"system": sim(), "x0": (1.0, -1.0), "t_final": 1.0, **kwargs}
    with pytest.raises(ParameterError) as error:
        simulate(arguments.pop("system"), arguments.pop("x0"), arguments.pop("t_final"), **arguments)
    assert error.value.name == name


@pytest.mark.parametrize(("kwargs", "name"), [({"speed": 0.0}, "speed"), ({"k_theta": -1}, "k_theta")])
def test_unicycle_validation(kwargs, name):
    with pytest.raises(ParameterError, match=f"^{name}: must be positive"):
        Unicycle(**kwargs)


@cache
def simulation2_switching_run():
    from gvfield.paper import simulation2_switching

    return simulate(simulation2_switching(), (2.0, 0.0), 50.0)


def test_simulation2_switching_field_escapes_the_deadlock_safely_without_zeno():
    trajectory = simulation2_switching_run()
    metrics = trajectory.metrics
    assert trajectory.status == "completed", trajectory.message
    assert not metrics.entered_repulsive
    assert metrics.min_clearance[0] > 0.0
    assert metrics.switches >= 2
    assert metrics.min_dwell_time > 0.1  # bounded away from zero over 50 s: no Zeno behaviour
    assert metrics.final_path_error < 1e-3  # it rejoined the path
    kinds = [e.kind for e in trajectory.events if e.kind.startswith("switch:")]
    assert kinds[0].startswith("switch:enter_band") and kinds[1].startswith("switch:leave")


def test_switch_events_lie_on_their_guards():
    from gvfield.paper import simulation2_switching

    field = simulation2_switching()
    phi, info = field.composite.obstacles[0].reactive, field.switching[0]
    for event in simulation2_switching_run().events:
        if event.kind.startswith("switch:enter_band"):
            assert abs(abs(float(phi.value(event.state)) - info.level) - info.epsilon) < 1e-9
        elif event.kind.startswith("switch:leave"):
            distances = np.linalg.norm(info.exits - event.state, axis=-1)
            assert float(phi.value(event.state)) >= -1e-9
            assert distances.min() <= info.eps_o + 1e-9


def test_the_switching_field_can_make_the_path_error_grow_outside_the_reactive_area():
    # documented: between R and R_delta the perturbed field may raise |φ| (Objective 3 is not kept)
    metrics = simulation2_switching_run().metrics
    composite_metrics = simulate(sim(), (1.0, -1.0), 20.0).metrics
    assert composite_metrics.path_error_growth == 0.0
    assert metrics.path_error_growth >= 0.0
    assert metrics.path_error_decreasing == (metrics.path_error_growth == 0.0)


@pytest.mark.parametrize(
    ("normalized", "robot", "start"),
    [
        (None, None, SIMULATION3_START[:2]),  # unnormalized, as the paper's remark prescribes
        (True, None, SIMULATION3_START[:2]),
        (True, Unicycle(speed=1.0, k_theta=3.0), SIMULATION3_START),  # as the published run
    ],
)
def test_simulation3_bypasses_the_moving_obstacle_and_converges_to_the_path(normalized, robot, start):
    field = simulation3(normalized=normalized)
    trajectory = simulate(field, start, 50.0, robot=robot)
    assert trajectory.status == "completed", trajectory.message
    assert not trajectory.metrics.entered_repulsive
    assert trajectory.metrics.min_clearance[0] > 0.2
    assert trajectory.metrics.time_in_reactive[0] > 0.5  # it did meet the obstacle
    assert trajectory.metrics.final_path_error < 1e-6


def test_simulation3_unicycle_on_the_unnormalized_field_meets_a_zero_of_the_field():
    # a constant-speed robot cannot follow a field through a zero: reported, not integrated forever
    trajectory = simulate(simulation3(), SIMULATION3_START, 50.0, robot=Unicycle(speed=1.0, k_theta=3.0))
    assert trajectory.status == "reached_singular_set"
    assert "normalized=True" in trajectory.message
    assert not trajectory.metrics.entered_repulsive

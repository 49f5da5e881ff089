"""The stepper locates events on accepted steps, exactly; simulate() switches modes at them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from gvfield import CompositeField, Guard, Mode, line, simulate
from gvfield.simulation.stepper import EventFunction, Segment, integrate_segment

OPTIONS = {"rtol": 1e-10, "atol": 1e-12, "max_step": np.inf, "max_steps": 10_000, "output_dt": 0.1}


def rotation(t: float, y: np.ndarray) -> np.ndarray:
    return np.array([-y[1], y[0]])  # y(t) = (cos t, sin t) from (1, 0)


def test_zeros_are_located_to_machine_precision_in_their_direction():
    events = [
        EventFunction(lambda t, y: y[1], -1, False, "down"),  # sin t crosses 0 downward at t = π
        EventFunction(lambda t, y: y[0], +1, False, "up"),  # cos t crosses 0 upward at t = 3π/2
    ]
    segment = integrate_segment(rotation, 0.0, np.array([1.0, 0.0]), 7.0, events, OPTIONS, Segment())
    assert segment.end == "t_end"
    found = {(c.event.label, round(c.t, 6)) for c in segment.crossings}
    assert found == {("down", round(np.pi, 6)), ("up", round(1.5 * np.pi, 6))}
    for crossing in segment.crossings:
        exact = np.pi if crossing.event.label == "down" else 1.5 * np.pi
        assert crossing.t == pytest.approx(exact, abs=1e-9)
        assert abs(crossing.event.function(crossing.t, crossing.y)) < 1e-9


def test_terminal_event_stops_only_when_its_condition_holds():
    events = [EventFunction(lambda t, y: y[1], 0, True, "axis", condition=lambda t, y: y[0] < 0)]
    segment = integrate_segment(rotation, 0.0, np.array([1.0, 0.0]), 10.0, events, OPTIONS, Segment())
    assert segment.end == "event"
    assert segment.times[-1] == pytest.approx(np.pi, abs=1e-9)  # not at 0: the condition fails there
    assert [c.fired for c in segment.crossings] == [True]


def test_an_event_at_zero_at_the_start_is_not_found_again():
    events = [EventFunction(lambda t, y: y[1], 0, True, "axis")]
    segment = integrate_segment(rotation, 0.0, np.array([1.0, 0.0]), 4.0, events, OPTIONS, Segment())
    assert segment.times[-1] == pytest.approx(np.pi, abs=1e-9)


def test_max_steps_ends_the_segment():
    options = {**OPTIONS, "max_steps": 3}
    segment = integrate_segment(rotation, 0.0, np.array([1.0, 0.0]), 100.0, [], options, Segment())
    assert (segment.end, segment.steps) == ("max_steps", 3)


@dataclass(frozen=True)
class Shuttle:
    """A hybrid field: move right in mode 1 until x = 1, then left in mode 2 until x = 0, and again."""

    composite: CompositeField
    dim: int = 2

    def initial_mode(self, x, t):
        return Mode(1)

    def vector(self, x, t, mode):
        return np.array([1.0, 0.0]) if mode.sigma == 1 else np.array([-1.0, 0.0])

    def jacobian(self, x, t, mode):
        return np.zeros((2, 2))

    def time_derivative(self, x, t, mode):
        return np.zeros(2)

    def guards(self, mode):
        if mode.sigma == 1:
            return (Guard("turn_back", 0, lambda x, t: x[0] - 1.0, +1, Mode(2, 0)),)
        return (Guard("turn_again", 0, lambda x, t: x[0], -1, Mode(1)),)


def test_simulate_switches_at_the_located_guards_with_exact_dwell_times():
    shuttle = Shuttle(CompositeField(line((0, 0), (1, 0))))
    trajectory = simulate(shuttle, (0.0, 0.5), 5.5)
    switches = [e for e in trajectory.events if e.kind.startswith("switch:")]
    np.testing.assert_allclose([e.t for e in switches], [1.0, 2.0, 3.0, 4.0, 5.0], atol=1e-9)
    assert [e.kind for e in switches] == ["switch:turn_back", "switch:turn_again"] * 2 + ["switch:turn_back"]
    assert trajectory.metrics.switches == 5
    assert trajectory.metrics.min_dwell_time == pytest.approx(1.0, abs=1e-9)
    assert trajectory.metrics.time_in_mode2 == pytest.approx(2.5, abs=0.02)
    assert np.all((trajectory.states[:, 0] > -1e-9) & (trajectory.states[:, 0] < 1 + 1e-9))
    assert trajectory.sigma[trajectory.t > 5.01][0] == 2


def straight(t: float, y: np.ndarray) -> np.ndarray:
    return np.array([1.0, 0.0])


def test_inner_samples_catch_a_step_that_passes_through_a_small_ball():
    # one DOP853 step covers the whole line (the field is constant); the ball lies inside that step
    ball = lambda t, y: (y[0] - 5.0) ** 2 + y[1] ** 2 - 0.2**2  # noqa: E731
    missed = integrate_segment(
        straight, 0.0, np.array([0.0, 0.0]), 10.0, [EventFunction(ball, -1, True, "ball")], OPTIONS, Segment()
    )
    assert missed.end == "t_end"  # steps far longer than the ball, their ends outside it: nothing seen
    seen = integrate_segment(
        straight, 0.0, np.array([0.0, 0.0]), 10.0, [EventFunction(ball, -1, True, "ball", samples=4)],
        OPTIONS, Segment(),
    )  # fmt: skip
    assert seen.end == "event"
    assert seen.times[-1] == pytest.approx(4.8, abs=1e-9)


def test_at_the_first_segment_an_event_next_to_zero_is_armed():
    # a start 1e-13 above a downward crossing is found (only restarts at a located zero are disarmed)
    event = [EventFunction(lambda t, y: y[0] - (1.0 - 1e-13), -1, True, "edge")]
    down = lambda t, y: np.array([-1.0, 0.0])  # noqa: E731
    first = integrate_segment(down, 0.0, np.array([1.0, 0.0]), 1.0, event, OPTIONS, Segment())
    assert first.end == "event"
    again = integrate_segment(down, 0.0, np.array([1.0, 0.0]), 1.0, event, OPTIONS, Segment(), restart=True)
    assert again.end == "t_end"

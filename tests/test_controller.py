"""The deployment controller gives the same commands as the simulator's robot models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, ParameterError, SingularPointError, Unicycle, circle
from gvfield.control.controller import Controller
from gvfield.model.hybrid import COMPOSITE, SingleMode
from gvfield.paper import simulation2_switching, simulation3
from gvfield.simulation.robots import Dubins3D
from gvfield.simulation.simulator import simulate


def test_single_integrator_command_is_the_field():
    control = Controller(sim())
    for point in np.random.default_rng(0).uniform(-3, 3, (50, 2)):
        np.testing.assert_allclose(control(point, 0.0), sim()(point, on_singular="zero"), atol=1e-15)


@pytest.mark.parametrize("field", [sim(), simulation3(normalized=True), simulation3()])
def test_unicycle_turn_rate_matches_the_robot_model(field):
    robot = Unicycle(speed=1.0, k_theta=3.0, max_turn_rate=2.0)
    control, hybrid = Controller(field, robot), SingleMode(field)
    rng = np.random.default_rng(1)
    for x, y, theta, t in zip(*rng.uniform((-3, -2, -np.pi, 0), (3, 2, np.pi, 10), (40, 4)).T, strict=True):
        state = np.array([x, y, theta])
        if field.singular(state[:2], t):
            continue
        assert control(state, t) == pytest.approx(robot.turn_rate(hybrid, state, t, COMPOSITE), abs=1e-12)


def test_on_the_path_and_aligned_the_unicycle_turns_with_the_path_curvature():
    control = Controller(CompositeField(circle((0, 0), 2)), Unicycle(speed=1.0, k_theta=3.0))
    assert control((2.0, 0.0, math.pi / 2), 0.0) == pytest.approx(0.5)  # s / R


def test_errors():
    with pytest.raises(SingularPointError):
        Controller(sim())((0.0, 0.0), 0.0)
    with pytest.raises(ParameterError, match=r"^state: must be a state of 3 real numbers"):
        Controller(sim(), Unicycle())((1.0, 1.0), 0.0)
    with pytest.raises(ParameterError, match=r"^field: must be a CompositeField or a SwitchingField"):
        Controller("field")
    with pytest.raises(ParameterError, match=r"^robot: must be a SingleIntegrator, a Unicycle or a Dubins3D"):
        Controller(sim(), "car")
    with pytest.raises(ParameterError, match=r"^robot: must be a 3D field for a Dubins3D"):
        Controller(sim(), Dubins3D())


def test_commands_have_the_documented_types():
    point = Controller(sim())((1.0, -1.0), 0.0)
    assert isinstance(point, np.ndarray) and point.shape == (2,)
    assert isinstance(Controller(sim(), Unicycle())((1.0, -1.0, 0.3), 0.0), float)


def test_switching_controller_reproduces_the_automaton_between_ticks():
    field = simulation2_switching()
    control = Controller(field)
    state, t, dt, switches, mode = np.array([2.0, 0.0]), 0.0, 1e-3, [], -1
    while t < 25.0:
        command = control(state, t)
        if control.mode != mode:
            switches.append(t)
            mode = control.mode
        state, t = state + dt * command, t + dt  # explicit Euler at 1 kHz: a control loop
    reference = simulate(field, (2.0, 0.0), 25.0)
    expected = [e.t for e in reference.events if e.kind.startswith("switch:")]
    assert len(switches) == len(expected) == 4
    np.testing.assert_allclose(switches, expected, atol=0.01)
    assert control.mode == -1  # back on the composite field after the second bypass


def test_switching_controller_commands_and_reset():
    field = simulation2_switching()
    control = Controller(field)
    band_point = np.array([-1.0, -1.6])  # inside E^ε of the curved square (near the stable equilibrium)
    assert (
        abs(float(field.composite.obstacles[0].reactive.value(band_point)) - field.switching[0].level) < 0.1
    )
    np.testing.assert_allclose(control(band_point, 0.0), field.perturbed(0, band_point), atol=1e-12)
    assert control.mode == 0
    control.reset()
    assert control.mode == -1
    far = np.array([3.0, 1.0])
    np.testing.assert_allclose(control(far, 0.0), field.composite.at(far), atol=1e-15)
    car, hybrid = Controller(field, Unicycle(1.0, 3.0)), field
    for state in ([-1.0, -1.6, 0.3], [3.0, 1.0, 2.0]):
        car.reset()
        expected = Unicycle(1.0, 3.0).turn_rate(
            hybrid, np.array(state), 0.0, hybrid.initial_mode(np.array(state[:2]), 0.0)
        )
        assert car(state, 0.0) == pytest.approx(expected, abs=1e-10)

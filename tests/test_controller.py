"""The deployment controller gives the same commands as the simulator's robot models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, ParameterError, SingularPointError, Unicycle, circle
from gvfield.controller import Controller
from gvfield.hybrid import COMPOSITE, SingleMode
from gvfield.paper import simulation3


def test_single_integrator_command_is_the_field():
    control = Controller(sim())
    for point in np.random.default_rng(0).uniform(-3, 3, (50, 2)):
        np.testing.assert_allclose(control(0.0, point), sim()(point, on_singular="zero"), atol=1e-15)


@pytest.mark.parametrize("field", [sim(), simulation3(normalized=True), simulation3()])
def test_unicycle_turn_rate_matches_the_robot_model(field):
    robot = Unicycle(speed=1.0, k_theta=3.0, max_turn_rate=2.0)
    control, hybrid = Controller(field, robot), SingleMode(field)
    rng = np.random.default_rng(1)
    for x, y, theta, t in zip(*rng.uniform((-3, -2, -np.pi, 0), (3, 2, np.pi, 10), (40, 4)).T, strict=True):
        state = np.array([x, y, theta])
        if field.singular(state[:2], t):
            continue
        assert control(t, state) == pytest.approx(robot.turn_rate(hybrid, COMPOSITE, t, state), abs=1e-12)


def test_on_the_path_and_aligned_the_unicycle_turns_with_the_path_curvature():
    control = Controller(CompositeField(circle((0, 0), 2)), Unicycle(speed=1.0, k_theta=3.0))
    assert control(0.0, (2.0, 0.0, math.pi / 2)) == pytest.approx(0.5)  # s / R


def test_errors():
    with pytest.raises(SingularPointError):
        Controller(sim())(0.0, (0.0, 0.0))
    with pytest.raises(ParameterError, match=r"^state: must be a state of 3 numbers"):
        Controller(sim(), Unicycle())(0.0, (1.0, 1.0))
    with pytest.raises(ParameterError, match=r"^field: must be a CompositeField"):
        Controller("field")

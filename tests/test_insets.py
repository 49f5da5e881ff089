"""The compiled saddle insets of Theorem 1's C.1 (gvfield.verify.insets) against the solve_ivp reference:
the same verdict whether the backward flow from a saddle of χ_R reaches φ = c, for levels on both sides
of the answer."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gvfield import Implicit, Obstacle
from gvfield.paper.simulations import simulation1
from gvfield.verify.insets import INSET_HORIZON, INSET_OPTIONS, compiled_inset_reaches
from gvfield.verify.theorems import backward_flow

#: Simulation I's Cassini oval (obstacle 4): φ has a saddle at (0, 2), where φ = −0.2439.
SADDLE = np.array([0.0, 2.0])


def _stable(field, point):
    values, vectors = np.linalg.eig(field.jacobian(point))
    return np.real(vectors[:, int(np.argmin(values.real))])


def _reference(obstacle, point) -> bool:
    """solve_ivp on the backward flow, its samples tested against φ = c (both branches)."""
    field, phi, c = obstacle.field, obstacle.reactive, obstacle.c
    side = float(phi.value(point)) - c
    for sign in (1.0, -1.0):
        start = point + sign * 1e-6 * _stable(field, point)
        run = solve_ivp(backward_flow(field), (0.0, INSET_HORIZON), start, **INSET_OPTIONS)
        if np.any((phi.value(run.y.T) - c) * side <= 0.0):
            return True
    return False


@pytest.mark.parametrize("c", [-0.5, -0.3, -0.23, -0.2, -0.1])
def test_the_compiled_inset_reaches_the_level_as_the_reference(c: float) -> None:
    cassini = simulation1().obstacles[4].reactive
    obstacle = Obstacle(cassini, c=c)
    expected = _reference(obstacle, SADDLE)
    assert expected == (c <= -0.3)  # the levels below the saddle's φ are reached (a check that can fail)
    assert compiled_inset_reaches(obstacle.field, SADDLE, _stable(obstacle.field, SADDLE), c) is expected


def test_a_field_without_a_compiled_backward_flow_is_left_to_the_caller() -> None:
    moving = Obstacle(Implicit("(x - t)**2 + y**2 - 1"), c=-0.5)
    assert compiled_inset_reaches(moving.field, np.zeros(2), np.array([1.0, 0.0]), -0.5) is None
    assert compiled_inset_reaches(object(), np.zeros(2), np.array([1.0, 0.0]), -0.5) is None

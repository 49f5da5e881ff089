"""The 4-D joint-space example: the path in ℝ⁴ is followed and the ellipsoid in joint space avoided."""

from __future__ import annotations

import numpy as np
import pytest

from gvfield import simulate
from gvfield.paper import JOINT_SPACE_START, joint_space


@pytest.fixture(scope="module")
def run() -> tuple:
    field = joint_space()
    return field, simulate(field, JOINT_SPACE_START, 40.0)


def test_the_arm_avoids_the_configuration_and_follows_the_path(run: tuple) -> None:
    field, trajectory = run
    obstacle = field.obstacles[0]
    phi = obstacle.reactive.value(trajectory.states)
    assert trajectory.status == "completed"
    assert not trajectory.metrics.entered_repulsive and phi.min() > obstacle.c
    assert phi.min() < 0.0  # it did go through the reactive area: the obstacle is on the path
    angle = np.unwrap(np.arctan2(trajectory.states[:, 1], trajectory.states[:, 0]))
    assert angle[-1] - angle[0] > 4 * 2 * np.pi  # more than four passes by the obstacle
    far = (trajectory.states[:, 1] <= -0.5) & (trajectory.t >= 20.0)
    assert field.path_error(trajectory.states[far]).max() < 5e-3


def test_the_compiled_field_is_the_reference_along_the_run(run: tuple) -> None:
    field, trajectory = run
    points = trajectory.states
    assert np.allclose(field(points), field(points, backend="numpy"), rtol=0, atol=1e-12)
    assert np.allclose(field.jacobian(points), field.jacobian(points, backend="numpy"), rtol=0, atol=1e-10)


def test_the_bypass_plane_contains_the_path_tangent_at_the_obstacle() -> None:
    field = joint_space()
    tangent = field.path_field([0.0, 1.0, 0.0, 0.0])
    v = np.array(field.obstacles[0].v)
    assert np.allclose(v @ tangent, 0.0, atol=1e-12)  # the vᵢ are orthogonal to the path there
    assert np.allclose(v @ [0.0, 1.0, 0.0, 0.0], 0.0)

"""Tracing path curves in ℝⁿ (geometry.space_curves), and the shared continuation of planar level curves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gvfield import ParameterError
from gvfield.geometry.curve_zeros import curve_intersections, zeros_along
from gvfield.geometry.space_curves import trace_curve
from gvfield.model.curve_path import CurvePath
from gvfield.model.primitives import plane, sphere
from gvfield.paper import SIMULATION4_POINTS, simulation4, simulation4_path

HELIX_FREE_CIRCLE = CurvePath(["z", "x**2 + y**2 - 1"])


@given(
    centre=st.tuples(*[st.floats(-3, 3)] * 3),
    radius=st.floats(0.5, 3.0),
    normal=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.2),
)
def test_a_circle_in_space_is_traced_closed_on_the_curve(centre: tuple, radius: float, normal: tuple) -> None:
    path = CurvePath([plane(centre, normal), sphere(centre, radius)])
    n = np.asarray(normal) / np.linalg.norm(normal)
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    seed = np.asarray(centre) + radius * u / np.linalg.norm(u) + 0.01 * n
    curve = trace_curve(path, seed)
    assert curve.closed
    assert curve.length == pytest.approx(2 * math.pi * radius, rel=1e-3)
    residual = np.stack([s.value(curve.points) for s in path.surfaces], axis=-1)
    assert np.max(np.abs(residual)) <= 1e-11 * (1 + radius**2)


def test_the_curve_runs_in_the_paths_direction_of_travel() -> None:
    for direction in (1, -1):
        path = CurvePath(["z", "x**2 + y**2 - 1"], direction=direction)
        curve = trace_curve(path, [1.0, 0.0, 0.0])
        step = curve.points[1] - curve.points[0]
        assert np.dot(step, path([1.0, 0.0, 0.0])) > 0.0


def test_an_open_curve_is_clipped_at_the_box_and_followed_both_ways() -> None:
    line = CurvePath(["y", "z"])  # the x axis, travelled along ∇y × ∇z = +x
    curve = trace_curve(line, [0.0, 0.1, 0.0], bounds=[(-2, 3), (-1, 1), (-1, 1)])
    assert not curve.closed
    assert curve.points[0, 0] < -2 and curve.points[-1, 0] > 3
    assert np.all(np.diff(curve.points[:, 0]) > 0)


def test_simulation4_path_and_its_crossings_with_the_ball() -> None:
    exact = trace_curve(simulation4_path("exact"), [1.5, 0.0, 0.0])
    points = np.array([(x, y, 0.0) for x, y in SIMULATION4_POINTS])
    assert exact.closed and np.max(exact.distance(points)) < 5e-4  # the chords of the polyline
    ball = simulation4().obstacles[0].reactive
    crossings = curve_intersections(exact, ball, 0.0)
    assert len(crossings) == 2
    assert np.allclose(ball.value(crossings), 0.0, atol=1e-12)
    assert np.allclose([s.value(crossings) for s in exact.path.surfaces], 0.0, atol=1e-12)


def test_zeros_along_a_space_curve() -> None:
    curve = trace_curve(HELIX_FREE_CIRCLE, [1.0, 0.0, 0.0])
    zeros = zeros_along(curve, lambda p: p[:, 0] - 0.5)
    assert zeros.shape == (2, 3)
    assert np.allclose(np.sort(zeros[:, 1]), [-math.sqrt(0.75), math.sqrt(0.75)], atol=1e-9)


def test_a_curve_in_four_dimensions() -> None:
    path = CurvePath(["x1**2 + x2**2 - 1", "x3", "x4 - x1*x2"])
    curve = trace_curve(path, [1.0, 0.0, 0.0, 0.1])
    assert curve.closed
    assert np.allclose(curve.points[:, 3], curve.points[:, 0] * curve.points[:, 1], atol=1e-11)


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"path": "z"}, "path", "a CurvePath"),
        ({"seed": [1.0, 0.0]}, "seed", ""),
        ({"seed": [0.0, 0.0, 0.0]}, "seed", "a point close enough to the curve"),
        ({"bounds": [(0, 1)]}, "bounds", "an array of shape \\(3, 2\\): one row \\(low, high\\)"),
        ({"bounds": [(1, 0), (-1, 1), (-1, 1)]}, "bounds", "an array of shape \\(3, 2\\)"),
        ({"bounds": (-2, 2, -1, 1, -1, 1)}, "bounds", "an array of shape \\(3, 2\\)"),
        ({"bounds": [(2, 3), (-1, 1), (-1, 1)]}, "bounds", "a box that holds the seed"),
        ({"max_angle": 1.0}, "max_angle", "at most 0.5"),
        ({"max_step": 0.0}, "max_step", "positive"),
        ({"tol": -1.0}, "tol", "positive"),
    ],
)
def test_arguments_are_validated(kwargs: dict, name: str, rule: str) -> None:
    arguments = {"path": HELIX_FREE_CIRCLE, "seed": [1.0, 0.0, 0.0], **kwargs}
    with pytest.raises(ParameterError, match=f"^{name}: must be {rule}") as error:
        trace_curve(arguments.pop("path"), arguments.pop("seed"), **arguments)
    assert error.value.name == name

"""Level curves as polylines and curve–curve intersections (gvfield.geometry.level_curves, curve_zeros).

Every polyline vertex must lie on its level to 1e-10, closed curves must close, the number of
components in a search box must be right, and intersections must satisfy both equations — checked
against curves with known geometry: circles, ellipses, Cassini ovals (one and two components), the
curved square of the paper's Simulation II, and near-tangent pairs.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gvfield import Implicit, ParameterError
from gvfield.geometry.curve_zeros import curve_intersections, zeros_along
from gvfield.geometry.level_curves import closed_levels, sublevel_bounds, trace_level
from gvfield.geometry.level_surfaces import lowest_point
from gvfield.model.primitives import cassini, circle, ellipse, line

BOUNDS_RULE = "an array of shape (2, 2): one row (low, high) per coordinate, finite, with low < high"
CURVED_SQUARE = Implicit("2*x**4 + 2*(y + 1)**4 - 3*x**2*(y + 1)**2 - 2")


def on_level(curve, tol: float = 1e-10) -> None:
    values = curve.phi.value(curve.points)
    assert np.max(np.abs(values - curve.level)) <= tol


def closes(curve) -> None:
    """A closed curve: its closing segment is no longer than its other segments allow."""
    assert curve.closed
    a, b = curve.segments
    lengths = np.hypot(*(b - a).T)
    assert lengths[-1] <= 1.01 * lengths.max() and lengths.max() < 0.2


def test_circle() -> None:
    (curve,) = trace_level(circle((0.5, -1.0), 1.5), 0.0, ((-3, 3), (-4, 2)))
    on_level(curve)
    closes(curve)
    assert_allclose(np.hypot(*(curve.points - (0.5, -1.0)).T), 1.5, atol=1e-12)
    assert_allclose(curve.area, math.pi * 1.5**2, rtol=1e-3)  # > 0: counter-clockwise
    assert_allclose(curve.length, 3 * math.pi, rtol=1e-3)
    # E∇φ order: the polar angle increases along the polyline
    angles = np.unwrap(np.arctan2(*(curve.points - (0.5, -1.0))[:, ::-1].T))
    assert np.all(np.diff(angles) > 0)


def test_levels_of_a_circle() -> None:
    phi = circle((0, 0), 1)  # x² + y² − 1 = L is the circle of radius √(1 + L)
    for level in (-0.9, -0.5, 0.5, 3.0):
        (curve,) = trace_level(phi, level, ((-3, 3), (-3, 3)))
        on_level(curve)
        assert_allclose(curve.area, math.pi * (1 + level), rtol=2e-3)
    assert trace_level(phi, -1.5, ((-3, 3), (-3, 3))) == ()


def test_rotated_ellipse() -> None:
    (curve,) = trace_level(ellipse((2, 0), (1, 0.5), angle=math.pi / 4), 0.0, ((0, 4), (-2, 2)))
    on_level(curve)
    closes(curve)
    assert_allclose(curve.area, math.pi * 0.5, rtol=2e-3)
    assert curve.contains([2.0, 0.0]) and not curve.contains([2.8, -0.5])


@pytest.mark.parametrize(("constant", "count"), [(1.5, 1), (0.9, 2), (0.5, 2), (3.0, 1)])
def test_cassini_oval(constant: float, count: int) -> None:
    # ((x−1)² + y²)((x+1)² + y²) = C: one curve around both foci for C > 1, two for C < 1
    curves = trace_level(cassini((1, 0), (-1, 0), constant), 0.0, ((-3, 3), (-3, 3)))
    assert len(curves) == count
    for curve in curves:
        on_level(curve)
        closes(curve)
        assert curve.area > 0
    inside = [c.contains([[1.0, 0.0], [-1.0, 0.0]]) for c in curves]
    if count == 2:
        assert sorted(tuple(m) for m in inside) == [(False, True), (True, False)]
    else:
        assert inside[0].all()


def test_the_curved_square() -> None:
    for level in (0.0, 0.5, -0.75, -1.4):
        (curve,) = trace_level(CURVED_SQUARE, level, ((-3, 3), (-4, 2)))
        on_level(curve)
        closes(curve)
        assert curve.contains([0.0, -1.0])
    # the reactive boundary passes through the origin (φ(0, 0) = 0)
    (boundary,) = trace_level(CURVED_SQUARE, 0.0, ((-3, 3), (-4, 2)))
    assert boundary.distance([0.0, 0.0]) < 1e-3


def test_components_in_a_search_box() -> None:
    phi = Implicit("0.25 - (sin(x)*sin(y))**2")  # |sin x sin y| = 1/2: a closed curve in each π × π cell
    curves = trace_level(phi, 0.0, ((0.01, 6.27), (0.01, 6.27)))
    assert len(curves) == 4 and all(c.closed for c in curves)
    for curve in curves:
        on_level(curve)
    centres = np.array([(a, b) for a in (1, 3) for b in (1, 3)]) * math.pi / 2
    assert sorted(sum(c.contains(centres)) for c in curves) == [1, 1, 1, 1]
    assert len(trace_level(phi, 0.0, ((0.01, 3.13), (0.01, 3.13)))) == 1
    assert len(trace_level(phi, 0.0, ((0.01, 3.13), (0.01, 9.41)))) == 3


def test_a_curve_leaving_the_box_is_open() -> None:
    (curve,) = trace_level(line((0, 0), (1, 1)), 0.0, ((-1, 1), (-1, 1)))
    assert not curve.closed and curve.area == 0.0
    on_level(curve)
    # it runs from outside the box to outside the box, along E∇φ = (1, 1)/√2
    assert np.all(np.abs(curve.points[0]) > 1) and np.all(np.abs(curve.points[-1]) > 1)
    assert curve.points[-1][0] > curve.points[0][0]
    (arc,) = trace_level(circle((1, 0), 1), 0.0, ((-1, 1), (-1, 1)))  # half a circle in the box
    assert not arc.closed
    on_level(arc)


def test_closed_levels_grows_the_box() -> None:
    curves, bounds = closed_levels(circle((0, 0), 2), 0.0, ((-1, 3), (-1, 1)))
    assert len(curves) == 1 and curves[0].closed and bounds.shape == (2, 2)
    assert bounds[0, 1] - bounds[0, 0] > 4 and np.all(bounds[:, 0] < -1) and np.all(bounds[:, 1] > [3, 1])
    with pytest.raises(ParameterError, match=r"^level: must be a level whose set \{φ = level\} is bounded"):
        closed_levels(line((0, 0), (1, 0)), 0.0, ((-1, 1), (-1, 1)))


def test_sublevel_bounds() -> None:
    assert_allclose(lowest_point(CURVED_SQUARE), (0.0, -1.0), atol=1e-3)
    bounds = sublevel_bounds(CURVED_SQUARE)
    assert bounds.shape == (2, 2)
    (x0, x1), (y0, y1) = bounds
    (curve,) = trace_level(CURVED_SQUARE, 0.0, bounds)
    assert curve.closed
    assert x0 < curve.points[:, 0].min() and curve.points[:, 0].max() < x1
    assert y0 < curve.points[:, 1].min() and curve.points[:, 1].max() < y1
    with pytest.raises(ParameterError, match=r"^phi: must be below -5"):
        sublevel_bounds(circle((0, 0), 1), -5.0)


def test_a_critical_level() -> None:
    # {x² + y² = 0} is the critical point itself: it cannot be followed
    with pytest.raises(
        ParameterError, match=r"^level: must be a regular value of φ \(the level curve cannot"
    ):
        trace_level(Implicit("x**2 + y**2"), 0.0, ((-1, 1), (-1, 1)))
    # the lemniscate (C = 1, ∇φ = 0 at the origin on the level) is followed through its crossing
    (curve,) = trace_level(cassini((1, 0), (-1, 0), 1.0), 0.0, ((-2, 2), (-2, 2)))
    on_level(curve)
    assert_allclose(curve.area, 2.0, rtol=1e-3)


# -- intersections ----------------------------------------------------------------------------------
def both_hold(curve, other, points: np.ndarray, level: float = 0.0) -> None:
    assert_allclose(curve.phi.value(points), curve.level, atol=1e-10)
    assert_allclose(other.value(points), level, atol=1e-10)


def test_circle_and_ellipse_meet_four_times() -> None:
    (curve,) = trace_level(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
    other = ellipse((0, 0), (2, 0.5))  # x²/4 + 4y² = 1 and x² + y² = 1: x² = 4/5, y² = 1/5
    points = curve_intersections(curve, other)
    both_hold(curve, other, points)
    expected = np.array([(sx * 2, sy) for sx, sy in [(1, 1), (-1, 1), (-1, -1), (1, -1)]]) / math.sqrt(5)
    assert len(points) == 4
    assert_allclose(np.sort(points, axis=0), np.sort(expected, axis=0), atol=1e-12)
    # in curve order: counter-clockwise polar angles
    angles = np.arctan2(points[:, 1], points[:, 0]) % (2 * math.pi)
    assert np.count_nonzero(np.diff(angles) < 0) <= 1


@pytest.mark.parametrize(
    ("other", "count"),
    [
        (circle((5, 0), 1), 0),
        (line((0, 0.5), (1, 0)), 2),
        (circle((1.5, 0), 1), 2),
        (ellipse((0, 0), (2, 0.5)), 4),
        (ellipse((0, 0), (1.2, 0.8)), 4),
        (line((0, 1.000001), (1, 0)), 0),
    ],
)
def test_number_of_intersections(other, count: int) -> None:
    (curve,) = trace_level(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
    points = curve_intersections(curve, other)
    assert len(points) == count
    both_hold(curve, other, points)


@pytest.mark.parametrize("gap", [1e-3, 1e-6, 1e-9])
def test_near_tangent_pairs_are_found(gap: float) -> None:
    # the line y = 1 − gap meets the unit circle at x = ±√(1 − (1 − gap)²), within one segment
    (curve,) = trace_level(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
    other = line((0, 1 - gap), (1, 0))
    points = curve_intersections(curve, other)
    x = math.sqrt(1 - (1 - gap) ** 2)
    assert len(points) == 2
    both_hold(curve, other, points)
    assert_allclose(np.sort(points[:, 0]), [-x, x], rtol=1e-6, atol=1e-12)
    # two circles almost touching: centres 2 − gap apart
    near = circle((2 - gap, 0), 1)
    points = curve_intersections(curve, near)
    assert len(points) == 2
    both_hold(curve, near, points)


def test_exact_tangency_gives_at_most_one_point() -> None:
    (curve,) = trace_level(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
    points = curve_intersections(curve, line((0, 1), (1, 0)))
    assert len(points) <= 1
    assert_allclose(points, np.tile([0.0, 1.0], (len(points), 1)), atol=1e-6)


def test_intersections_with_a_level_of_the_other_function() -> None:
    (curve,) = trace_level(CURVED_SQUARE, 0.5, ((-3, 3), (-4, 2)))
    path = Implicit("x**2/9 + y**2 - 1")
    points = curve_intersections(curve, path, 0.0)
    both_hold(curve, path, points)
    assert len(points) == 2
    assert_allclose(np.sort(points[:, 0]), [-1.05883754, 1.05883754], atol=1e-8)  # x ↦ −x symmetric
    assert_allclose(points[:, 1], points[0, 1], atol=1e-12)
    shifted = curve_intersections(curve, path, -0.2)  # the smaller ellipse x²/9 + y² = 0.8
    assert len(shifted) == 2
    both_hold(curve, path, shifted, -0.2)


def test_zeros_along_a_curve() -> None:
    (curve,) = trace_level(circle((0, 0), 2), 0.0, ((-3, 3), (-3, 3)))
    zeros = zeros_along(curve, lambda p: p[:, 0] * p[:, 1])  # the four axis points
    assert len(zeros) == 4
    assert_allclose(np.sort(np.abs(zeros).max(axis=1)), [2, 2, 2, 2], atol=1e-12)
    assert len(zeros_along(curve, lambda p: p[:, 0] ** 2 + 1.0)) == 0
    with pytest.raises(ParameterError, match=r"^function: must be finite values of shape \(m,\)"):
        zeros_along(curve, lambda p: p)


def test_curve_geometry() -> None:
    (curve,) = trace_level(circle((0, 0), 1), 0.0, ((-2, 2), (-2, 2)))
    assert_allclose(curve.distance([[0.0, 0.0], [3.0, 0.0]]), [1.0, 2.0], atol=1e-3)
    assert curve.contains([[0.0, 0.0], [0.9, 0.0], [1.1, 0.0]]).tolist() == [True, True, False]
    assert_allclose(curve.project([[2.0, 0.0], [0.0, -0.5]]), [[1.0, 0.0], [0.0, -1.0]], atol=1e-14)
    with pytest.raises(ValueError, match="read-only"):
        curve.points[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"bounds": ((1, -1), (-1, 1))}, f"bounds: must be {BOUNDS_RULE}; got ((1, -1), (-1, 1))"),
        ({"bounds": (0, 1, 0)}, f"bounds: must be {BOUNDS_RULE}; got (0, 1, 0)"),
        ({"bounds": (-2, 2, -2, 2)}, f"bounds: must be {BOUNDS_RULE}; got (-2, 2, -2, 2)"),  # flat: refused
        ({"bounds": ((0, 1), (0, float("inf")))}, f"bounds: must be {BOUNDS_RULE}"),
        ({"resolution": 4}, "resolution: must be an integer >= 8; got 4"),
        ({"resolution": 10.0}, "resolution: must be an integer >= 8; got 10.0"),
        ({"max_angle": 1.0}, "max_angle: must be at most 0.5 (radians); got 1.0"),
        ({"max_angle": 0.0}, "max_angle: must be positive; got 0.0"),
        ({"max_step": -1.0}, "max_step: must be positive; got -1.0"),
        ({"level": float("nan")}, "level: must be a finite real number; got nan"),
        ({"phi": "x**2 + y**2 - 1"}, "phi: must be a planar implicit function"),
        ({"phi": Implicit("x**2 + y**2 + z**2 - 1")}, "phi: must be a planar implicit function"),
    ],
)
def test_validation(kwargs: dict, message: str) -> None:
    arguments = {"phi": circle((0, 0), 1), "level": 0.0, "bounds": ((-2, 2), (-2, 2))} | kwargs
    phi, level, bounds = arguments.pop("phi"), arguments.pop("level"), arguments.pop("bounds")
    with pytest.raises(ParameterError, match="^" + re.escape(message)):
        trace_level(phi, level, bounds, **arguments)

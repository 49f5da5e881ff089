"""Compiled level-set tracing (gvfield.geometry.compiled_tracing) against the Python reference
(gvfield.geometry.continuation.march), the compiled polyline distance against NumPy's, and the per-check
memo of traced level sets (gvfield.geometry.level_curves.shared_traces).

The compiled tracer runs the same algorithm on the kernel's (φ, ∇φ): it must give the same components,
with the same number of vertices, the same closed flags and the same vertices to round-off — on Simulation
I's ellipses and Cassini oval, on steep functions (φ scaled by 10³, a Cassini oval near its figure-eight),
and on open curves clipped by the box; a level that cannot be followed is refused alike by both.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from helpers import DelegatingImplicit

from gvfield import Implicit, ParameterError
from gvfield.geometry import level_curves
from gvfield.geometry.continuation import polyline_distance
from gvfield.geometry.level_curves import shared_result, shared_traces, sublevel_bounds, trace_level
from gvfield.model.primitives import cassini, ellipse
from gvfield.paper.simulations import simulation1, simulation2
from gvfield.verify.checks import check
from gvfield.verify.theorems import backward_flow

STEEP = Implicit("1000*(x**2/9 + y**2 - 1)")


def same_curves(phi, level: float, bounds, **options) -> tuple:
    compiled = trace_level(phi, level, bounds, backend="compiled", **options)
    reference = trace_level(phi, level, bounds, backend="numpy", **options)
    assert len(compiled) == len(reference) > 0
    for a, b in zip(compiled, reference, strict=True):
        assert a.closed == b.closed
        assert a.points.shape == b.points.shape
        scale = 1.0 + np.abs(b.points).max()
        assert np.abs(a.points - b.points).max() <= 1e-12 * scale
        values = phi.value(a.points, options.get("t", 0.0))
        assert np.abs(values - level).max() <= 1e-12 * (1.0 + abs(level))  # the vertices lie on the level
    return compiled


@pytest.mark.parametrize("index", range(5))
def test_simulation1_boundaries_are_traced_as_by_the_reference(index: int) -> None:
    obstacle = simulation1().obstacles[index]
    box = sublevel_bounds(obstacle.reactive, 0.0)
    for level in (0.0, obstacle.c):
        (curve,) = same_curves(obstacle.reactive, level, box)
        assert curve.closed and curve.area > 0.0  # counter-clockwise around {φ < level}


def test_the_cassini_oval_near_its_figure_eight_and_beyond_it() -> None:
    oval = cassini((1.0, 0.0), (-1.0, 0.0), 1.0)  # C = 1: the lemniscate through the origin
    box = [(-2.0, 2.0), (-1.5, 1.5)]
    assert len(same_curves(oval, 0.001, box)) == 1  # C = 1.001: one curve, pinched at the origin
    assert len(same_curves(oval, -0.001, box)) == 2  # C = 0.999: two ovals


def test_a_steep_function_and_a_level_off_zero() -> None:
    (curve,) = same_curves(STEEP, 0.0, [(-4.0, 4.0), (-2.0, 2.0)])
    assert curve.area == pytest.approx(3 * math.pi, rel=1e-3)  # the ellipse of semi-axes 3 and 1
    (curve,) = same_curves(STEEP, 500.0, [(-5.0, 5.0), (-3.0, 3.0)])
    assert curve.area == pytest.approx(3 * math.pi * 1.5, rel=1e-3)  # x²/9 + y² = 1.5


def test_open_curves_are_followed_both_ways_and_clipped_at_the_box() -> None:
    curves = same_curves(ellipse((0.0, 0.0), (3.0, 1.0)), 0.0, [(-2.0, 2.0), (-2.0, 2.0)])
    assert len(curves) == 2 and not any(c.closed for c in curves)
    for c in curves:  # from the first vertex outside the box to the last one
        assert abs(c.points[0, 0]) > 2.0 and abs(c.points[-1, 0]) > 2.0
        assert np.all(np.abs(c.points[1:-1, 0]) <= 2.0)
    (wave,) = same_curves(Implicit("y - sin(3*x)"), 0.0, [(-3.0, 3.0), (-2.0, 2.0)])
    assert not wave.closed


def test_an_rbf_interpolant_and_a_moving_function_at_a_time() -> None:
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    samples = np.stack([1.5 * np.cos(angles), np.sin(angles)], axis=-1)
    (curve,) = same_curves(Implicit.rbf(samples), 0.0, [(-3.0, 3.0), (-3.0, 3.0)])
    assert np.max(curve.distance(samples)) <= 1e-3  # through the samples, to a chord's sagitta
    moving = Implicit("(x - t)**2 + y**2 - 1")
    (curve,) = same_curves(moving, 0.0, [(-3.0, 3.0), (-3.0, 3.0)], t=0.7)
    assert np.allclose(np.hypot(curve.points[:, 0] - 0.7, curve.points[:, 1]), 1.0)


def test_both_backends_refuse_a_level_they_cannot_follow_alike() -> None:
    # scaled by 10⁶, |φ − L| ≤ 1e-12 is out of reach of round-off: the corrector fails everywhere
    phi = Implicit("1000000*(x**2/9 + y**2 - 1)")
    messages = []
    for backend in ("compiled", "numpy"):
        with pytest.raises(ParameterError, match="regular value") as error:
            trace_level(phi, 0.0, [(-4.0, 4.0), (-2.0, 2.0)], backend=backend)
        messages.append(str(error.value))
    assert messages[0] == messages[1]


class NoKernel(DelegatingImplicit):
    """An implicit function with no compiled kernel part: traced in NumPy by either backend."""

    def kernel_part(self):
        raise NotImplementedError


def test_a_function_without_a_kernel_part_is_traced_by_the_reference() -> None:
    phi = NoKernel(ellipse((0.0, 0.0), (3.0, 1.0)))
    box = [(-4.0, 4.0), (-2.0, 2.0)]
    (a,) = trace_level(phi, 0.0, box)
    (b,) = trace_level(phi, 0.0, box, backend="numpy")
    assert np.array_equal(a.points, b.points)
    with pytest.raises(ParameterError, match="backend"):
        trace_level(phi, 0.0, box, backend="fortran")


# -- the polyline distance ------------------------------------------------------------------------
def test_the_distance_from_the_centre_of_a_regular_polygon_is_its_apothem() -> None:
    m = 12
    angles = 2 * np.pi * np.arange(m) / m
    polygon = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    assert polyline_distance(polygon, True, np.zeros((1, 2)))[0] == pytest.approx(math.cos(math.pi / m))
    # open: the closing edge is missing, the nearest point of (1.5, -0.1) is the vertex (1, 0)
    assert polyline_distance(polygon, False, np.array([1.5, -0.1])) == pytest.approx(math.hypot(0.5, 0.1))


@pytest.mark.parametrize("n", [2, 3])
def test_the_compiled_polyline_distance_is_numpys(n: int) -> None:
    rng = np.random.default_rng(n)
    vertices = rng.normal(size=(40, n))
    query = rng.normal(size=(5, 7, n))
    for closed in (True, False):
        compiled = polyline_distance(vertices, closed, query)
        reference = polyline_distance(vertices, closed, query, backend="numpy")
        assert compiled.shape == (5, 7)
        np.testing.assert_allclose(compiled, reference, rtol=1e-14, atol=0.0)


# -- the memo of one check ------------------------------------------------------------------------
def count_traces(monkeypatch) -> list:
    """Record every component the compiled tracer follows: (φ's numbers, level, t, box, seed)."""
    calls = []
    trace = level_curves.trace_component

    def recording(function, level, t, seed, bounds, options):
        calls.append((function.params.tobytes(), level, t, np.asarray(bounds).tobytes(), seed.tobytes()))
        return trace(function, level, t, seed, bounds, options)

    monkeypatch.setattr(level_curves, "trace_component", recording)
    return calls


def test_within_a_block_each_level_set_is_traced_once(monkeypatch) -> None:
    calls = count_traces(monkeypatch)
    phi, box = ellipse((0.0, 0.0), (1.0, 0.5)), [(-2.0, 2.0), (-2.0, 2.0)]
    with shared_traces():
        first = trace_level(phi, 0.0, box)
        with shared_traces():  # nested: the same memo
            assert trace_level(phi, 0.0, box) is first
        assert trace_level(phi, 0.1, box) is not first  # another level, another trace
    assert len(calls) == 2
    with shared_traces():  # a new block traces again
        again = trace_level(phi, 0.0, box)
    assert len(calls) == 3 and again is not first
    assert np.array_equal(again[0].points, first[0].points)
    trace_level(phi, 0.0, box)  # outside a block nothing is kept
    assert len(calls) == 4


def test_a_failure_is_kept_too_and_results_are_keyed() -> None:
    computed = []

    def failing():
        computed.append(1)
        raise ParameterError("level", "a regular value", 0.0)

    with shared_traces():
        for _ in range(2):
            with pytest.raises(ParameterError, match="regular value"):
                shared_result(("demo",), failing)
        assert shared_result(("other",), lambda: 7) == 7
    assert len(computed) == 1
    assert shared_result(("other",), lambda: 8) == 8  # no block: computed each time


NUMBER = re.compile(r"-?\d+\.?\d*(?:e[-+]?\d+)?")


def numbers_close(a, b) -> bool:
    """Equal JSON, numbers to round-off (also those in the text of a message)."""
    if isinstance(a, str) and isinstance(b, str):
        numbers = [float(x) for x in NUMBER.findall(a)], [float(x) for x in NUMBER.findall(b)]
        return NUMBER.sub("#", a) == NUMBER.sub("#", b) and numbers_close(*numbers)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(numbers_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(numbers_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


@pytest.fixture(scope="module")
def simulation2_report():
    """check(simulation2) with the compiled tracer, and the components it traced."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        calls = count_traces(monkeypatch)
        report = check(simulation2())
    return report, calls


def test_a_check_traces_each_level_set_once_and_a_second_check_again(simulation2_report, monkeypatch) -> None:
    report, first = simulation2_report
    assert len(first) == len(set(first)) > 0  # nothing traced twice within the check
    second = count_traces(monkeypatch)
    again = check(simulation2())
    assert second == first  # not shared across checks: the second traces the same sets again
    assert again.to_json() == report.to_json()


def test_the_report_is_the_reference_tracers_to_round_off(simulation2_report, monkeypatch) -> None:
    report, _ = simulation2_report
    monkeypatch.setattr(level_curves, "compiled_level", lambda phi: None)  # every trace in NumPy
    reference = check(simulation2())
    assert reference.verdict == report.verdict
    assert numbers_close(json.loads(report.to_json()), json.loads(reference.to_json()))


def test_the_backward_flow_of_a_reactive_field_is_minus_the_field() -> None:
    rng = np.random.default_rng(1)
    for obstacle in simulation1().obstacles:
        flow = backward_flow(obstacle.field)
        for x in rng.uniform(-3.0, 3.0, size=(5, 2)):
            np.testing.assert_allclose(flow(0.0, x), -obstacle.field(x), rtol=1e-13, atol=1e-13)

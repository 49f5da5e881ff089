"""The composite vector field (paper eqs. eqcompvf, eqcompvf_detail and the Remark after Theorem 1).

    χ_c = χ̂_Rᵢ on the closed repulsive area φᵢ ≤ cᵢ, Sᵢχ̂_P + Zᵢχ̂_Rᵢ on the mixed area cᵢ < φᵢ < 0,
    χ̂_P outside every reactive area (and the same with χ_P, χ_Rᵢ when normalized=False),

checked on the paper's Simulation I, together with the exact Jacobian, the regions, the singular points,
the evaluation errors and the validation messages.
"""

from __future__ import annotations

import math
import re
from functools import cache

import numpy as np
import pytest
from helpers import central_jacobian, newton_to_level, sim
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import (
    CompositeField,
    EvaluationError,
    Implicit,
    Obstacle,
    ParameterError,
    Region,
    Regions,
    SingularPointError,
    zero_in,
    zero_out,
)
from gvfield.baselines import BarrierFilter
from gvfield.model.components import composite_of
from gvfield.model.curve_path import CurvePath
from gvfield.model.guiding import GuidingField, normalize
from gvfield.model.primitives import circle, ellipse
from gvfield.paper import simulation2_switching, simulation4

BACKENDS = ("numpy", "compiled")
#: Simulation I: obstacle centres (the critical points of the ellipses; the Cassini saddle) and min φᵢ.
CENTRES = np.array([(0.0, -2.0), (2.0, 0.0), (-2.6, 0.0), (-1.4, 0.0), (0.0, 2.0)])
MINIMA = (-1.0, -1.0, -1.0, -1.0, -0.9)
SINGULAR = np.array([(0.0, 0.0), *CENTRES, (0.9, 2.0), (-0.9, 2.0)])


def ring(centre: np.ndarray, radius: float, n: int, phase: float = 0.1) -> np.ndarray:
    theta = phase + np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return centre + radius * np.stack([np.cos(theta), np.sin(theta)], axis=-1)


@cache
def level_points(i: int, target: float, n: int = 9) -> np.ndarray:
    """Points with φᵢ = target around obstacle i of Simulation I."""
    phi = sim().obstacles[i].reactive
    points = newton_to_level(phi, ring(CENTRES[i], 0.8, n), target)
    assert np.all(np.abs(phi.value(points) - target) <= 1e-14)
    return points


def targets(i: int) -> dict[str, list[float]]:
    c = sim().obstacles[i].c
    return {
        "repulsive": [(c + MINIMA[i]) / 2, 0.6 * c + 0.4 * MINIMA[i]],
        "mixed": [0.9 * c, 0.75 * c, 0.5 * c, 0.25 * c, 0.1 * c],
        "outside": [0.1, 0.4],
    }


def region_points(kind: str) -> list[tuple[int, np.ndarray]]:
    return [(i, level_points(i, t)) for i in range(5) for t in targets(i)[kind]]


def far_from_singular(points: np.ndarray, distance: float = 0.05) -> np.ndarray:
    return np.min(np.linalg.norm(points[:, None, :] - SINGULAR[None], axis=-1), axis=-1) > distance


def unit_or_raw(field: CompositeField, guiding: GuidingField, points: np.ndarray) -> np.ndarray:
    vectors = guiding(points)
    return normalize(vectors)[0] if field.normalized else vectors


def assert_close(actual: np.ndarray, expected: np.ndarray, backend: str, tol: float = 1e-15) -> None:
    """Exact for the NumPy reference; to rounding for the compiled kernel (its own arithmetic)."""
    if backend == "numpy":
        assert_array_equal(actual, expected)
    else:
        scale = np.maximum(1.0, np.linalg.norm(expected, axis=-1, keepdims=True))
        assert np.all(np.abs(actual - expected) <= tol * scale)


points_in_box = st.lists(st.tuples(st.floats(-4.5, 4.5), st.floats(-4.5, 4.5)), min_size=1, max_size=30)


# -- the three cases of eq. eqcompvf_detail ---------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
@given(xs=points_in_box)
def test_outside_every_reactive_area_is_the_path_field(normalized: bool, backend: str, xs: list) -> None:
    field = sim(normalized)
    points = np.array(xs)
    points = points[field.regions(points).kind == Region.OUTSIDE]
    assume(len(points) > 0 and not np.any(np.all(points == 0.0, axis=-1)))
    expected = unit_or_raw(field, field.path_field, points)
    assert_close(field(points, backend=backend), expected, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_outside_on_level_points(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    for i, points in region_points("outside"):
        assert np.all(field.regions(points).kind == Region.OUTSIDE), i
        assert_close(field(points, backend=backend), unit_or_raw(field, field.path_field, points), backend)
    boundary = np.concatenate([level_points(i, 0.0) for i in range(5)])  # φᵢ = 0 (to rounding)
    boundary = boundary[field.regions(boundary).kind == Region.OUTSIDE]
    assert len(boundary) > 10
    assert_close(field(boundary, backend=backend), unit_or_raw(field, field.path_field, boundary), backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_closed_repulsive_area_is_the_reactive_field(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    for i, points in region_points("repulsive") + [(i, CENTRES[i : i + 1]) for i in range(5)]:
        regions = field.regions(points)
        assert np.all(regions.kind == Region.REPULSIVE) and np.all(regions.obstacle == i)
        expected = unit_or_raw(field, field.obstacles[i].field, points)
        # the obstacle's centre is a critical point of φᵢ: there χ̂_R (and so χ_c) is 0 with "zero"
        assert_close(field(points, backend=backend, on_singular="zero"), expected, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_mixed_area_blends_path_and_reactive_fields(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    for i, points in region_points("mixed"):
        regions = field.regions(points)
        assert np.all(regions.kind == Region.MIXED) and np.all(regions.obstacle == i)
        obstacle = field.obstacles[i]
        value = obstacle.reactive.value(points)
        s, z = zero_in(value, obstacle.c), zero_out(value, obstacle.c)
        assert np.all((s > 0) & (s < 1))
        expected = s[:, None] * unit_or_raw(field, field.path_field, points) + z[:, None] * unit_or_raw(
            field, obstacle.field, points
        )
        assert_close(field(points, backend=backend), expected, backend, tol=1e-14)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
@given(xs=points_in_box)
def test_blend_formula_on_random_points(normalized: bool, backend: str, xs: list) -> None:
    field = sim(normalized)
    points = np.array(xs)
    points = points[far_from_singular(points, 1e-6)]
    assume(len(points) > 0)
    regions = field.regions(points)
    expected = np.zeros_like(points)
    for j, (kind, i) in enumerate(zip(regions.kind, regions.obstacle, strict=True)):
        p = points[j : j + 1]
        path = unit_or_raw(field, field.path_field, p)[0]
        if kind == Region.OUTSIDE:
            expected[j] = path
            continue
        obstacle = field.obstacles[i]
        value = obstacle.reactive.value(p)
        reactive = unit_or_raw(field, obstacle.field, p)[0]
        expected[j] = zero_in(value, obstacle.c)[0] * path + zero_out(value, obstacle.c)[0] * reactive
    assert_close(field(points, backend=backend), expected, backend, tol=1e-14)


# -- the equal level ----------------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
def test_equal_weights_on_the_equal_level_exactly(backend: str) -> None:
    # φ₁ = x² + y² − 1, c = −0.875, l₁ = l₂ = 0.5: the level l₂c/(l₁ + l₂) = −0.4375 = φ₁ at (±0.75, 0)
    obstacle = Obstacle(circle((0.0, 0.0), 1.0), c=-0.875)
    field = CompositeField(circle((3.0, 0.0), 2.5), [obstacle], l1=0.5, l2=0.5)
    assert field.equal_levels == (-0.4375,)
    points = np.array([[0.75, 0.0], [-0.75, 0.0], [0.0, 0.75], [0.0, -0.75]])
    value = obstacle.reactive.value(points)
    assert_array_equal(value, -0.4375)
    assert np.all(zero_in(value, -0.875, 0.5, 0.5) == 0.5) and np.all(
        zero_out(value, -0.875, 0.5, 0.5) == 0.5
    )
    expected = 0.5 * normalize(field.path_field(points))[0] + 0.5 * normalize(obstacle.field(points))[0]
    assert_close(field(points, backend=backend), expected, backend)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_equal_weights_on_the_equal_level_of_simulation1(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    assert field.equal_levels == pytest.approx([-0.36, -0.36, -0.1, -0.1, -0.115], rel=1e-15)
    for i, level in enumerate(field.equal_levels):
        points = level_points(i, level)
        half = 0.5 * (
            unit_or_raw(field, field.path_field, points)
            + unit_or_raw(field, field.obstacles[i].field, points)
        )
        scale = np.maximum(1.0, np.linalg.norm(half, axis=-1, keepdims=True))
        # φᵢ equals the level to rounding, so Sᵢ = Zᵢ = 1/2 to about dS/dφ · 1e-16
        assert np.all(np.abs(field(points, backend=backend) - half) <= 1e-12 * scale)


# -- the exact Jacobian -------------------------------------------------------------------------------


def jacobian_points() -> np.ndarray:
    """Simulation I points in every region, away from the boundaries and the singular points."""
    rng = np.random.default_rng(7)
    field = sim()
    random = rng.uniform(-4.0, 4.0, size=(300, 2))
    chosen = [random]
    for kind in ("repulsive", "mixed", "outside"):
        chosen += [p for _, p in region_points(kind)]
    points = np.concatenate(chosen)
    keep = far_from_singular(points, 0.05)
    for o in field.obstacles:
        value = o.reactive.value(points)
        keep &= (np.abs(value) > 0.02) & (np.abs(value - o.c) > 0.02)
    return points[keep]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_jacobian_matches_finite_differences(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    points = jacobian_points()
    regions = field.regions(points)
    for kind in Region:  # every region, of every obstacle
        assert np.any(regions.kind == kind)
    for i in range(5):
        assert np.any(regions.mask(Region.MIXED, i)) and np.any(regions.mask(Region.REPULSIVE, i))
    exact = field.jacobian(points, backend=backend)
    assert exact.shape == (len(points), 2, 2)
    numeric = central_jacobian(lambda p: field(p, backend=backend), points)
    scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
    error = np.abs(exact - numeric) / scale
    assert np.all(error <= 2e-6), (points[np.argmax(error.max(axis=(-2, -1)))], error.max())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
@given(x=st.floats(-4.0, 4.0), y=st.floats(-4.0, 4.0))
def test_jacobian_matches_finite_differences_on_random_points(
    normalized: bool, backend: str, x: float, y: float
) -> None:
    field = sim(normalized)
    point = np.array([[x, y]])
    assume(far_from_singular(point, 0.05)[0])
    for o in field.obstacles:
        value = float(o.reactive.value(point)[0])
        assume(abs(value) > 0.02 and abs(value - o.c) > 0.02)
    exact = field.jacobian(point, backend=backend)
    numeric = central_jacobian(lambda p: field(p, backend=backend), point)
    assert np.all(np.abs(exact - numeric) <= 2e-6 * max(1.0, float(np.abs(exact).max())))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_value_and_jacobian(normalized: bool, backend: str) -> None:
    field = sim(normalized)
    points = jacobian_points()
    values, jac = field.value_and_jacobian(points, backend=backend)
    assert_allclose(values, field(points, backend=backend), rtol=1e-14, atol=1e-14)
    assert_allclose(jac, field.jacobian(points, backend=backend), rtol=1e-14, atol=1e-14)


def test_jacobian_is_that_of_the_active_field() -> None:
    # outside: J_c = Ĵ_P; repulsive: J_c = Ĵ_R (no blending term)
    field = sim()
    outside, repulsive = level_points(0, 0.4), level_points(0, -0.9)
    for points, guiding in ((outside, field.path_field), (repulsive, field.obstacles[0].field)):
        _, expected, _ = normalize(guiding(points), guiding.jacobian(points))
        assert_allclose(field.jacobian(points, backend="numpy"), expected, rtol=1e-14, atol=1e-14)
        assert_allclose(field.jacobian(points), expected, rtol=1e-12, atol=1e-12)


# -- regions ------------------------------------------------------------------------------------------


def test_regions_of_simulation1_by_hand() -> None:
    field = sim()
    points = np.array([*CENTRES, (0.9, 2.0), (0.0, 0.0), (2.0, 2.0), (1.0, -2.0), (0.0, -1.5), (-5.0, 5.0)])
    regions = field.regions(points)
    assert isinstance(regions, Regions)
    assert regions.kind.tolist() == [2, 2, 2, 2, 2, 2, 0, 0, 0, 0, 0]
    assert regions.obstacle.tolist() == [0, 1, 2, 3, 4, 4, -1, -1, -1, -1, -1]
    # (1, −2) and (0, −1.5) lie exactly on the reactive boundary of obstacle 0: φ₀ = 0 counts as outside
    assert_array_equal(field.obstacles[0].reactive.value(points[-3:-1]), 0.0)


def test_regions_on_exact_boundaries() -> None:
    field = sim()
    hits = {Region.REPULSIVE: 0, Region.OUTSIDE: 0}
    for i, obstacle in enumerate(field.obstacles):
        phi = obstacle.reactive
        # φᵢ = cᵢ exactly counts as repulsive, φᵢ = 0 exactly as outside
        for target, kind, index in ((obstacle.c, Region.REPULSIVE, i), (0.0, Region.OUTSIDE, -1)):
            for point in level_points(i, target, 16):
                exact = exact_level_point(phi, point, target)
                if exact is not None:
                    hits[kind] += 1
                    assert phi.value(exact) == target
                    regions = field.regions(exact)
                    assert (regions.kind, regions.obstacle) == (kind, index)
        # the floats on both sides of each boundary
        sides = (
            (obstacle.c, Region.REPULSIVE, Region.MIXED, True),
            (0.0, Region.MIXED, Region.OUTSIDE, False),
        )
        for target, below, above, closed in sides:
            for point in level_points(i, target, 16):
                inside, outside = straddle(phi, point, target, closed)
                assert field.regions(inside).kind == below and field.regions(outside).kind == above
    # φ = c can be hit exactly for the two ellipses with c = −0.72 (the others' values near c are on a
    # coarser grid than c's ulp), φ = 0 for all five
    assert hits[Region.REPULSIVE] >= 16 and hits[Region.OUTSIDE] >= 5 * 8


def exact_level_point(phi: Implicit, point: np.ndarray, target: float, span: int = 256) -> np.ndarray | None:
    """A float point near ``point`` with φ exactly ``target`` (scanning ulps along x, then y), if any."""
    for axis in (0, 1):
        candidates = [point[axis]]
        lo = hi = point[axis]
        for _ in range(span):
            lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
            candidates += [lo, hi]
        trial = np.repeat(point[None, :], len(candidates), axis=0)
        trial[:, axis] = candidates
        hit = np.flatnonzero(phi.value(trial) == target)
        if hit.size:
            return trial[hit[0]]
    return None


def straddle(phi: Implicit, point: np.ndarray, target: float, closed_below: bool) -> tuple[np.ndarray, ...]:
    """Two points a few ulps apart along ∇φ: φ ≤ target (< if not closed_below) and φ > target (≥)."""
    g = phi.gradient(point)
    u = g / np.linalg.norm(g)
    t = np.linspace(-64, 64, 129) * 1e-16
    line = point + t[:, None] * u
    values = phi.value(line)
    above = values > target if closed_below else values >= target
    k = np.flatnonzero(above)[0]
    assert k > 0 and not above[k - 1]
    return line[k - 1], line[k]


@given(xs=points_in_box)
def test_regions_follow_the_definitions(xs: list) -> None:
    field = sim()
    points = np.array(xs)
    regions = field.regions(points)
    values = np.stack([o.reactive.value(points) for o in field.obstacles], axis=-1)
    cs = np.array([o.c for o in field.obstacles])
    for j in range(len(points)):
        repulsive = np.flatnonzero(values[j] <= cs)
        reactive = np.flatnonzero(values[j] < 0.0)
        if repulsive.size:
            assert (regions.kind[j], regions.obstacle[j]) == (Region.REPULSIVE, repulsive[0])
        elif reactive.size:
            assert (regions.kind[j], regions.obstacle[j]) == (Region.MIXED, reactive[0])
        else:
            assert (regions.kind[j], regions.obstacle[j]) == (Region.OUTSIDE, -1)
    for kind in Region:
        assert_array_equal(regions.mask(kind), regions.kind == kind)
        assert_array_equal(regions.mask(kind, 2), (regions.kind == kind) & (regions.obstacle == 2))


def test_regions_shapes() -> None:
    regions = sim().regions(np.zeros((3, 4, 2)))
    assert regions.kind.shape == (3, 4) and regions.obstacle.shape == (3, 4)
    assert sim().regions([0.0, -2.0]).kind == Region.REPULSIVE


def test_overlapping_reactive_areas_prefer_the_deepest_then_the_first() -> None:
    a = Obstacle(circle((0.0, 0.0), 1.0), c=-0.5)
    b = Obstacle(circle((1.0, 0.0), 1.0), c=-0.5)
    field = CompositeField(circle((0.0, 0.0), 3.0), [a, b])
    # (0.9, 0): φ_a = −0.19 (mixed), φ_b = −0.99 (repulsive); (0.5, 0.7): both −0.26 (mixed);
    # (0.5, 0): both −0.75 (repulsive)
    regions = field.regions([[0.9, 0.0], [0.5, 0.7], [0.5, 0.0]])
    assert regions.kind.tolist() == [Region.REPULSIVE, Region.MIXED, Region.REPULSIVE]
    assert regions.obstacle.tolist() == [1, 0, 0]


@cache
def overlapping(normalized: bool) -> CompositeField:
    a = Obstacle(circle((0.0, 0.0), 1.0), c=-0.5)
    b = Obstacle(circle((1.0, 0.0), 1.0), c=-0.5, k=0.6, direction=-1)
    return CompositeField(circle((0.0, 0.0), 3.0), [a, b], normalized=normalized)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_jacobian_where_reactive_areas_overlap(normalized: bool, backend: str) -> None:
    # eq. eqcompvf with two active obstacles: ∇∏Sᵢ = Σᵢ (∏_{j≠i} Sⱼ) Sᵢ′ ∇φᵢ
    field = overlapping(normalized)
    points = np.array([[0.5, 0.7], [0.5, -0.6], [0.45, 0.65], [0.55, -0.75], [0.6, 0.62]])
    values = np.stack([o.reactive.value(points) for o in field.obstacles], axis=-1)
    assert np.all((values > -0.5 + 0.02) & (values < -0.02))  # in both mixed areas
    s = np.prod([zero_in(values[:, i], -0.5) for i in range(2)], axis=0)
    expected = s[:, None] * unit_or_raw(field, field.path_field, points) + sum(
        zero_out(values[:, i], -0.5)[:, None] * unit_or_raw(field, o.field, points)
        for i, o in enumerate(field.obstacles)
    )
    assert_close(field(points, backend=backend), expected, backend, tol=1e-14)
    exact = field.jacobian(points, backend=backend)
    numeric = central_jacobian(lambda p: field(p, backend=backend), points)
    scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
    assert np.all(np.abs(exact - numeric) <= 2e-6 * scale)


# -- singular points ----------------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
def test_singular_point_raises_with_the_point(backend: str) -> None:
    field = sim()
    with pytest.raises(SingularPointError, match=r"undefined at 1 point\(s\), first at \[0.0, 0.0\]"):
        field([[1.0, 1.0], [0.0, 0.0]], backend=backend)
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 0.0\]"):
        field([0.0, 0.0], backend=backend)
    with pytest.raises(SingularPointError, match=r"2 point\(s\), first at \[0.0, -2.0\]"):
        field.jacobian([[1.0, 1.0], [0.0, -2.0], [0.0, 0.0]], backend=backend)
    with pytest.raises(SingularPointError, match="on_singular='zero' or 'nan'"):
        field.value_and_jacobian([[0.0, 0.0]], backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_on_singular_zero_and_nan(backend: str) -> None:
    field = sim()
    points = np.array([[1.0, 1.0], [0.0, 0.0], [2.5, 0.3], *CENTRES, [0.9, 2.0]])
    regular = field(points[[0, 2]], backend=backend)
    zero = field(points, backend=backend, on_singular="zero")
    nan = field(points, backend=backend, on_singular="nan")
    assert_array_equal(zero[[0, 2]], regular)
    assert_array_equal(nan[[0, 2]], regular)
    assert np.all(zero[1:2] == 0.0) and np.all(zero[3:] == 0.0)
    assert np.all(np.isnan(nan[1:2])) and np.all(np.isnan(nan[3:]))
    jac = field.jacobian(points, backend=backend, on_singular="nan")
    assert np.all(np.isnan(jac[1])) and np.all(np.isfinite(jac[0]))
    values, jac = field.value_and_jacobian(points, backend=backend, on_singular="zero")
    assert np.all(values[1] == 0.0) and np.all(jac[1] == 0.0)


def test_singular_mask() -> None:
    field = sim()
    mask = field.singular(np.array([[0.0, 0.0], [1.0, 1.0], *CENTRES, [0.9, 2.0], [-0.9, 2.0], [0.0, 2.5]]))
    assert mask.tolist() == [True, False, True, True, True, True, True, True, True, False]
    assert field.singular(np.zeros((2, 3, 2))).shape == (2, 3)
    rng = np.random.default_rng(0)
    assert not field.singular(rng.uniform(-4, 4, size=(500, 2))).any()
    assert not sim(False).singular(SINGULAR).any()  # an unnormalized field has none


@pytest.mark.parametrize("backend", BACKENDS)
def test_path_field_is_needed_wherever_the_zero_in_product_is_positive(backend: str) -> None:
    # the path's critical point (0, 0) lies in a mixed area with S ≈ 1e-305 > 0: χ̂_P is needed there
    c = -0.75 - 0.1 / (0.1 / 0.75 + 702)
    obstacle = Obstacle(circle((0.5, 0.0), 1.0), c=c)
    s = float(zero_in(obstacle.reactive.value([0.0, 0.0]), c))
    assert 0.0 < s < 1e-300
    field = CompositeField(circle((0.0, 0.0), 2.0), [obstacle])
    assert field.singular([[0.0, 0.0]]).tolist() == [True]
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 0.0\]"):
        field([[0.0, 0.0]], backend=backend)
    # "zero" and "nan" replace the whole value there
    assert_array_equal(field([0.0, 0.0], backend=backend, on_singular="zero"), [0.0, 0.0])
    assert np.all(np.isnan(field([0.0, 0.0], backend=backend, on_singular="nan")))


@pytest.mark.parametrize("backend", BACKENDS)
def test_reactive_field_is_needed_on_the_whole_reactive_area(backend: str) -> None:
    # with c = −0.5 the Cassini saddle (0, 2) (φ = −0.2439) is in the mixed area, where Z > 0
    base = sim()
    cassini_obstacle = Obstacle(base.obstacles[4].reactive, c=-0.5)
    field = CompositeField(base.path, (*base.obstacles[:4], cassini_obstacle))
    assert field.regions([0.0, 2.0]).kind == Region.MIXED
    assert field.singular([[0.0, 2.0], [0.0, 2.2]]).tolist() == [True, False]
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 2.0\]"):
        field([0.0, 2.0], backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_unnormalized_field_is_zero_at_critical_points(backend: str) -> None:
    field = sim(False)
    assert_array_equal(field(SINGULAR, backend=backend), 0.0)
    assert np.all(np.isfinite(field.jacobian(SINGULAR, backend=backend)))
    assert_array_equal(field.at((0.0, 0.0)), [0.0, 0.0])


# -- at() ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("normalized", [True, False])
@given(x=st.floats(-4.5, 4.5), y=st.floats(-4.5, 4.5))
def test_at_equals_field(normalized: bool, x: float, y: float) -> None:
    field = sim(normalized)
    assume(not field.singular([x, y]))
    value = field.at((x, y))
    assert value.shape == (2,)
    assert_array_equal(value, field([x, y]))
    assert_array_equal(field.at(np.array([x, y])), value)


def test_at_raises_at_singular_points() -> None:
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 0.0\]"):
        sim().at((0.0, 0.0))
    with pytest.raises(SingularPointError, match=r"first at \[0.9, 2.0\]"):
        sim().at([0.9, 2.0])


# -- evaluation errors --------------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
@pytest.mark.parametrize("on_singular", ["raise", "zero", "nan"])
def test_formula_outside_its_domain_is_an_error(normalized: bool, backend: str, on_singular: str) -> None:
    # sqrt(x) is NaN for x < 0: never a silent NaN, 0 or "singular point"
    field = domain_field(normalized)
    assert np.all(np.isfinite(field([[1.0, 0.5], [4.0, -1.0]], backend=backend, on_singular=on_singular)))
    with pytest.raises(EvaluationError, match=r"not finite at 2 point\(s\), first at \[-1.0, 0.0\]"):
        field([[1.0, 0.5], [-1.0, 0.0], [-2.0, 3.0]], backend=backend, on_singular=on_singular)
    with pytest.raises(EvaluationError, match="outside its domain"):
        field.jacobian([-1.0, 0.0], backend=backend, on_singular=on_singular)
    with pytest.raises(EvaluationError):
        field.value_and_jacobian([[-1.0, 0.0]], backend=backend, on_singular=on_singular)


def test_formula_outside_its_domain_at_one_point() -> None:
    with pytest.raises(EvaluationError, match=r"first at \[-1.0, 0.0\]"):
        domain_field(True).at((-1.0, 0.0))
    assert not domain_field(True).singular([[-1.0, 0.0]]).any()


def test_formula_domain_error_in_the_mixed_area() -> None:
    # a path NaN inside an obstacle's mixed area (S > 0) is an error; in the repulsive area (S = 0) the
    # path field is not needed and the field is fine
    obstacle = Obstacle(circle((-3.0, 0.0), 1.0), c=-0.5)
    field = CompositeField("sqrt(x + 2.5) + y", [obstacle])
    assert np.all(np.isfinite(field([[-3.0, 0.5], [-3.0, -0.5]], backend="numpy")))  # repulsive
    for backend in BACKENDS:
        assert np.all(np.isfinite(field([[-3.0, 0.5]], backend=backend)))
        with pytest.raises(EvaluationError):
            field([[-3.0, 0.9]], backend=backend)  # mixed: S > 0, sqrt(−0.5)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_obstacle_formula_outside_its_domain_is_an_error(normalized: bool, backend: str) -> None:
    # φ₁ is NaN inside the radius 0.1 (deep in the repulsive area): not "outside the obstacle"
    obstacle = Obstacle("x**2 + y**2 - 1 + 0.01*sqrt(x**2 + y**2 - 0.01)", c=-0.5)
    field = CompositeField(circle((3.0, 0.0), 2.5), [obstacle], normalized=normalized)
    assert np.all(np.isfinite(field([[0.5, 0.0], [0.0, 0.3]], backend=backend)))
    for on_singular in ("raise", "zero", "nan"):
        with pytest.raises(EvaluationError, match=r"first at \[0.0, 0.05\]"):
            field([[0.5, 0.0], [0.0, 0.05]], backend=backend, on_singular=on_singular)
        with pytest.raises(EvaluationError):
            field.jacobian([[0.0, 0.05]], backend=backend, on_singular=on_singular)


@cache
def domain_field(normalized: bool) -> CompositeField:
    return CompositeField("sqrt(x) + y", [], normalized=normalized)


# -- arguments ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "kwargs", "name"),
    [
        ("__call__", {"backend": "cuda"}, "backend"),
        ("jacobian", {"backend": "python"}, "backend"),
        ("value_and_jacobian", {"backend": None}, "backend"),
        ("__call__", {"on_singular": "ignore"}, "on_singular"),
        ("jacobian", {"on_singular": None}, "on_singular"),
        ("value_and_jacobian", {"on_singular": "warn"}, "on_singular"),
        ("__call__", {"t": math.nan}, "t"),
    ],
)
def test_bad_evaluation_arguments(method: str, kwargs: dict, name: str) -> None:
    with pytest.raises(ParameterError) as error:
        getattr(sim(), method)([[1.0, 1.0]], **kwargs)
    assert error.value.name == name
    assert str(error.value).startswith(f"{name}: must be")


@pytest.mark.parametrize("points", [[1.0], [[1.0, 2.0, 3.0]], 1.0, [[np.nan, 1.0]], [[1.0, np.inf]], "xy"])
@pytest.mark.parametrize("method", ["__call__", "jacobian", "value_and_jacobian", "singular", "regions"])
def test_bad_points(method: str, points: object) -> None:
    with pytest.raises(ParameterError) as error:
        getattr(sim(), method)(points)
    assert error.value.name == "points"
    assert str(error.value).startswith("points: must be")


@pytest.mark.parametrize("backend", BACKENDS)
def test_shapes(backend: str) -> None:
    field = sim()
    points = np.random.default_rng(1).uniform(0.5, 1.5, size=(3, 4, 2))
    assert field(points, backend=backend).shape == (3, 4, 2)
    assert field.jacobian(points, backend=backend).shape == (3, 4, 2, 2)
    assert field([1.0, 1.0], backend=backend).shape == (2,)
    assert field.jacobian([1.0, 1.0], backend=backend).shape == (2, 2)
    assert field(np.zeros((0, 2)), backend=backend).shape == (0, 2)
    assert_allclose(field(points, backend=backend)[2, 1], field(points[2, 1], backend=backend), rtol=1e-15)


# -- construction -------------------------------------------------------------------------------------

WALL = Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72)


def test_construction() -> None:
    field = CompositeField("x**2 + y**2 - 4", [WALL], k=2, direction=-1, l1=0.2, l2=0.05)
    assert isinstance(field.path, Implicit) and field.obstacles == (WALL,)
    assert (field.k, field.direction, field.l1, field.l2, field.normalized, field.dim) == (
        2.0,
        -1,
        0.2,
        0.05,
        True,
        2,
    )
    assert field.path_field == CurvePath((field.path,), 2.0, -1)
    assert field.equal_levels == (0.05 * -0.72 / (0.2 + 0.05),)
    assert CompositeField(circle((0, 0), 2), iter([WALL])).obstacles == (WALL,)
    # the path field of a field without obstacles
    bare = CompositeField(circle((0, 0), 2))
    assert_allclose(bare([[2.0, 0.0]], backend="numpy"), [[0.0, 1.0]])


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"k": 0.0}, "k", "positive"),
        ({"k": -1.0}, "k", "positive"),
        ({"k": math.nan}, "k", "a finite real number"),
        ({"l1": 0.0}, "l1", "positive"),
        ({"l1": -0.1}, "l1", "positive"),
        ({"l2": math.inf}, "l2", "a finite real number"),
        ({"l2": -2.0}, "l2", "positive"),
        ({"direction": 0}, "direction", r"\+1 or -1"),
        ({"direction": 2}, "direction", r"\+1 or -1"),
        ({"normalized": 1}, "normalized", "True or False"),
        ({"normalized": "yes"}, "normalized", "True or False"),
        ({"path": "x**2 + y**2 - 4 - t"}, "path", "a static function"),
        ({"path": circle((0, 0), 2).moving((1.0, 0.0))}, "path", "a static function"),
        ({"path": 4.0}, "path", "an implicit function, a formula or a CurvePath"),
        ({"path": "x + y + z"}, "path", "a CurvePath in ℝⁿ for n > 2"),
        ({"obstacles": [circle((0, -2), 1)]}, "obstacles[0]", "an Obstacle"),
        ({"obstacles": [WALL, "x**2 + y**2 - 1"]}, "obstacles[1]", "an Obstacle"),
        (
            {"obstacles": [Obstacle("x**2 + y**2 + z**2 - 1", c=-0.5, v=(1, 0, 0))]},
            "obstacles[0]",
            "of the path's dimension 2",
        ),
    ],
)
def test_constructor_validation(kwargs: dict, name: str, rule: str) -> None:
    arguments = {"path": circle((0, 0), 2), "obstacles": [WALL], **kwargs}
    with pytest.raises(ParameterError, match=f"^{re.escape(name)}: must be {rule}") as error:
        CompositeField(**arguments)
    assert error.value.name == name


def test_dimension_message_gives_the_dimension() -> None:
    with pytest.raises(ParameterError, match=r"got 3$"):
        CompositeField(circle((0, 0), 2), [Obstacle("x**2 + y**2 + z**2 - 1", c=-0.5, v=(1, 0, 0))])


def test_composite_of_finds_the_composite_field_behind_a_system() -> None:
    switching = simulation2_switching()
    assert composite_of(switching.composite) is switching.composite
    assert composite_of(switching) is switching.composite  # a switching field: its χ_c
    baseline = BarrierFilter(switching.composite)
    assert composite_of(baseline) is switching.composite  # a baseline: the field it wraps
    spatial = simulation4()
    assert composite_of(spatial, planar=False) is spatial
    with pytest.raises(ParameterError, match="field: must be a planar CompositeField"):
        composite_of(spatial)
    with pytest.raises(ParameterError, match="field: must be a CompositeField"):
        composite_of(circle((0, 0), 1), planar=False)

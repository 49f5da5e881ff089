"""The fields in ℝ³ and ℝ⁴: reactive fields with bypass vectors, moving obstacles, composite fields.

- Reactive fields χ_R = γ⊗(∇φ, v₁, …, vₙ₋₂) − kφ∇φ (eq. eq3drvf, any n): the tangent term is orthogonal
  to ∇φ and to the vⱼ, so d/dt ½φ² = −kφ²‖∇φ‖² exactly; in ℝ³ the field is γ∇φ × v − kφ∇φ; its
  Jacobian matches finite differences.
- Moving obstacles in ℝ³ (χ′_R = χ_R + ϖ, eqs. eqnewvf, eq14): d/dt ½φ² along χ′_R, with ∂φ/∂t, is
  −kφ²‖∇φ‖² − lφ² (+ρφ, eq. eq22); ∂χ′_R/∂ξ and ∂χ′_R/∂t match finite differences.
- Composite fields (eqs. eqcompvf, eqcompvf_detail) in ℝ³ and ℝ⁴, normalized or not, with static and
  moving obstacles, and the paper's Simulation IV: χ̂_P outside the reactive areas, χ̂_Rᵢ on the closed
  repulsive areas, Sᵢχ̂_P + Zᵢχ̂_Rᵢ on the mixed areas (all written out here with ``np.cross``); the
  compiled kernels against the NumPy reference (every region, 1e-9 from every boundary, and random
  numbers of one structure); ``at``/``derivatives_at``; derivatives against finite differences; the
  singular points; the constructor rules for a CurvePath; kernel sharing across numbers.

Compiling a structure costs seconds (numba, cold cache), so the composite tests share a few fields, built
once below: four structures are compiled, a fifth is checked on the NumPy reference only; random numbers
go through the compiled structures without compiling anything new.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import pytest
from helpers import central_jacobian
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import CompositeField, Obstacle, ParameterError, Region, SingularPointError
from gvfield.kernels.cache import cache_info
from gvfield.model.blending import zero_in, zero_out
from gvfield.model.cross_product import cross
from gvfield.model.curve_path import CurvePath
from gvfield.model.guiding import GuidingField, normalize
from gvfield.model.moving import MovingReactiveField
from gvfield.model.primitives import circle, ellipsoid, plane, rotation_matrix, sphere
from gvfield.paper import simulation4

BACKENDS = ("numpy", "compiled")


# -- helpers ------------------------------------------------------------------------------------------


def newton_to_level(
    phi, starts: np.ndarray, target: float, t: float = 0.0, iterations: int = 60
) -> np.ndarray:
    """Move points along ∇φ(·, t) until φ = target."""
    x = np.array(starts, dtype=float)
    for _ in range(iterations):
        g = phi.gradient(x, t)
        x = x - ((phi.value(x, t) - target) / np.sum(g * g, axis=-1))[..., None] * g
    return x


def directions(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
    u = rng.normal(size=(count, n))
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def assert_rows_close(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> None:
    """|a − b| ≤ tol · max(1, ‖b‖) per vector (the last axis)."""
    assert a.shape == b.shape
    bound = tol * np.maximum(1.0, np.linalg.norm(b, axis=-1, keepdims=True))
    assert np.all(np.abs(a - b) <= bound), np.max(np.abs(a - b) / bound)


def assert_agree(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> None:
    """|a − b| ≤ tol · max(1, |b|), elementwise."""
    assert a.shape == b.shape
    if a.size == 0:
        return
    error = np.abs(a - b) / np.maximum(1.0, np.abs(b))
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert np.all(error <= tol), (worst, a[worst], b[worst], error[worst])


def tangent(rows: np.ndarray) -> np.ndarray:
    """⊗ of the rows (..., n − 1, n): ``np.cross`` in ℝ³, :func:`gvfield.model.cross_product.cross`
    otherwise."""
    if rows.shape[-1] == 3:
        return np.cross(rows[..., 0, :], rows[..., 1, :])
    return cross(rows)


def with_constants(gradient: np.ndarray, constants: tuple) -> np.ndarray:
    """The rows (∇φ, v₁, …) of the reactive tangent term."""
    fixed = np.broadcast_to(np.asarray(constants, dtype=float), (*gradient.shape[:-1], *np.shape(constants)))
    return np.concatenate([gradient[..., None, :], fixed], axis=-2)


def raw_path(path: CurvePath, p: np.ndarray) -> np.ndarray:
    """χ_P = γ⊗(∇φ₁, …) − Σ kᵢφᵢ∇φᵢ, written out."""
    values = np.stack([s.value(p) for s in path.surfaces], axis=-1)
    gradients = np.stack([s.gradient(p) for s in path.surfaces], axis=-2)
    pull = np.einsum("...i,...ij->...j", np.asarray(path.k) * values, gradients)
    return path.direction * tangent(gradients) - pull


def raw_reactive(obstacle: Obstacle, p: np.ndarray, t: float = 0.0) -> np.ndarray:
    """χ_R = γ⊗(∇φ, v…) − kφ∇φ, plus ϖ = (−∂φ/∂t + ρ − lφ)∇φ/‖∇φ‖² for a moving obstacle."""
    phi = obstacle.reactive
    value, gradient = phi.value(p, t), phi.gradient(p, t)
    chi = (
        obstacle.direction * tangent(with_constants(gradient, obstacle.v))
        - obstacle.k * value[..., None] * gradient
    )
    if obstacle.moving:
        w = -phi.time_derivative(p, t) - obstacle.l * value
        if obstacle.dt_error is not None:
            w = w + obstacle.dt_error.value(p, t)
        chi = chi + (w / np.sum(gradient**2, axis=-1))[..., None] * gradient
    return chi


def unit_or_raw(field: CompositeField, vectors: np.ndarray) -> np.ndarray:
    if not field.normalized:
        return vectors
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


# -- the structures -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Scenario:
    """A composite field with what the tests need to place points: obstacle centres (at t) and minima."""

    field: CompositeField
    centres: tuple[Callable[[float], np.ndarray], ...]
    minima: tuple[float, ...]
    sizes: tuple[float, ...]  # a length below the smallest semi-axis (start of the Newton iteration)
    box: float  # half the side of the cube of random points
    times: tuple[float, ...] = (0.0,)


def _fixed(point: tuple) -> Callable[[float], np.ndarray]:
    return lambda t: np.array(point, dtype=float)


def _moving(point: tuple, velocity: tuple) -> Callable[[float], np.ndarray]:
    return lambda t: np.array(point, dtype=float) + t * np.array(velocity, dtype=float)


def path_a(height: float = 0.0, radius: float = 2.0, k: tuple = (1.0, 2.0), direction: int = 1) -> CurvePath:
    """The circle z = height, x² + y² + z² = radius² (travelled counter-clockwise seen from +z)."""
    return CurvePath(
        [plane((0.0, 0.0, height), (0.0, 0.0, 1.0)), sphere((0.0, 0.0, 0.0), radius)],
        k=k,
        direction=direction,
    )


ROTATION_A = rotation_matrix((1.0, 1.0, 1.0), 0.7)
ROTATION_B = rotation_matrix((0.0, 1.0, 1.0), -0.4)
VELOCITY_B = (0.5, 0.1, 0.0)


@cache
def static_a() -> Scenario:
    """ℝ³, normalized, two static obstacles (a ball on the path, a rotated ellipsoid)."""
    ball = Obstacle(sphere((2.0, 0.0, 0.0), 0.6), c=-0.2, k=1.5, v=(1.0, 0.0, 0.0))
    egg = Obstacle(
        ellipsoid((-2.0, 0.0, 0.1), (0.7, 0.5, 0.4), ROTATION_A),
        c=-0.5,
        k=1.0,
        direction=-1,
        v=(0.3, 1.0, 0.2),
    )
    field = CompositeField(path_a(), [ball, egg], l1=0.1, l2=0.1)
    return Scenario(field, (_fixed((2, 0, 0)), _fixed((-2, 0, 0.1))), (-0.36, -1.0), (0.5, 0.3), 3.0)


def _b_obstacles(error: bool) -> list[Obstacle]:
    egg = Obstacle(ellipsoid((0.0, 2.0, 0.0), (0.6, 0.5, 0.4), ROTATION_B), c=-0.5, k=1.0, v=(1.0, 0.0, 0.0))
    ball = Obstacle(
        sphere((-2.5, 0.0, 0.0), 0.6).moving(VELOCITY_B),
        c=-0.2,
        k=1.5,
        l=2.0,
        v=(0.0, 0.0, 1.0),
        dt_error="0.1*sin(t)*x + 0.05*z" if error else None,
    )
    return [egg, ball]


def _b_scenario(field: CompositeField) -> Scenario:
    centres = (_fixed((0, 2, 0)), _moving((-2.5, 0, 0), VELOCITY_B))
    return Scenario(field, centres, (-1.0, -0.36), (0.35, 0.5), 3.0, times=(0.0, 1.3))


@cache
def moving_b() -> Scenario:
    """ℝ³, a static ellipsoid and a moving ball: unnormalized (the default with a moving obstacle)."""
    field = CompositeField(path_a(0.2, 2.2, (2.0, 1.0), -1), _b_obstacles(False))
    assert field.normalized is False
    return _b_scenario(field)


@cache
def moving_c() -> Scenario:
    """As ``moving_b`` but normalized, and with an error ρ on ∂φ/∂t."""
    return _b_scenario(CompositeField(path_a(0.2, 2.2, (2.0, 1.0), -1), _b_obstacles(True), normalized=True))


@cache
def paper_4() -> Scenario:
    """The paper's Simulation IV: the RBF path in the plane z = 0 and the ball (x + 2.8)² + y² + z² = 1."""
    return Scenario(simulation4(), (_fixed((-2.8, 0, 0)),), (-1.0,), (0.8,), 3.5)


SADDLE = ("x1**2 + x2**2 - 1", "x3", "x4 - x1*x2")
V_D = ((0.2, 0.0, 1.0, 0.0), (0.0, 0.3, 0.1, 1.0))


@cache
def four_d() -> Scenario:
    """ℝ⁴: the curve x₁² + x₂² = 1, x₃ = 0, x₄ = x₁x₂ and a ball on it with two bypass vectors."""
    path = CurvePath(list(SADDLE), k=(1.0, 2.0, 0.5))
    ball = Obstacle(sphere((1.0, 0.0, 0.0, 0.0), 0.5), c=-0.15, k=1.0, v=V_D)
    return Scenario(CompositeField(path, [ball]), (_fixed((1, 0, 0, 0)),), (-0.25,), (0.4,), 2.0)


SCENARIOS = {
    "static": static_a,
    "moving": moving_b,
    "moving normalized": moving_c,
    "4d": four_d,
    "paper": paper_4,
}
#: The structures whose kernels the tests compile (each costs seconds of numba compilation on a cold
#: cache); "moving normalized" (a normalized blend with ∂χ̂′_R/∂t and an error ρ) is checked on the NumPy
#: reference only: its generated pieces (normalize_dt, the ρ part) are checked against NumPy in
#: test_kernel_gen and, in the plane, through Simulation III in test_moving.
COMPILED = ("static", "moving", "4d", "paper")
CASES = [
    (name, backend) for name in SCENARIOS for backend in BACKENDS if backend == "numpy" or name in COMPILED
]


def reference_norms(field: CompositeField, p: np.ndarray, t: float) -> tuple[np.ndarray, list]:
    """‖χ_P‖ and per obstacle (φᵢ, ‖χ_Rᵢ‖, ‖∇φᵢ‖) at the points."""
    path = np.linalg.norm(raw_path(field.path_field, p), axis=-1)
    rest = []
    for o in field.obstacles:
        value, gradient = o.reactive.value(p, t), o.reactive.gradient(p, t)
        with np.errstate(all="ignore"):
            reactive = np.linalg.norm(raw_reactive(o, p, t), axis=-1)
        rest.append((value, reactive, np.linalg.norm(gradient, axis=-1)))
    return path, rest


def regular(
    field: CompositeField, p: np.ndarray, t: float, distance: float, boundary: float = 0.0
) -> np.ndarray:
    """Points at least ``distance`` (in field norm) from the singular sets, ``boundary`` from φᵢ = 0, cᵢ."""
    path, rest = reference_norms(field, p, t)
    keep = np.ones(len(p), dtype=bool)
    product_positive = np.ones(len(p), dtype=bool)
    for o, (value, reactive, grad) in zip(field.obstacles, rest, strict=True):
        inside = value < 0.0
        keep &= ~inside | ((reactive > distance) & (grad > distance))
        keep &= (np.abs(value) >= boundary) & (np.abs(value - o.c) >= boundary)
        product_positive &= value > o.c
    return keep & (~product_positive | (path > distance))


@cache
def sample_points(name: str, t: float, seed: int = 0) -> np.ndarray:
    """Random points of the scenario's cube and points within 1e-9 of every boundary (at time t)."""
    scenario = SCENARIOS[name]()
    field, n = scenario.field, scenario.field.dim
    rng = np.random.default_rng(seed)
    chosen = [rng.uniform(-scenario.box, scenario.box, size=(300, n))]
    for i, obstacle in enumerate(field.obstacles):
        c, phi, low = obstacle.c, obstacle.reactive, scenario.minima[i]
        centre = scenario.centres[i](t)
        chosen.append(centre + rng.uniform(-1.0, 1.0, size=(60, n)) * 2 * scenario.sizes[i])
        levels = [c * (1 + 1e-9), c * (1 - 1e-9), -1e-9, 1e-9, c, 0.0]
        levels += [(c + low) / 2, 0.6 * c + 0.4 * low, 0.9 * c, 0.75 * c, 0.5 * c, 0.25 * c, 0.1 * c, 0.3]
        for target in levels:
            starts = centre + scenario.sizes[i] * directions(rng, 10, n)
            points = newton_to_level(phi, starts, target, t)
            assert np.all(np.abs(phi.value(points, t) - target) <= 1e-14), (name, i, target)
            chosen.append(points)
    points = np.concatenate(chosen)
    return points[regular(field, points, t, 0.05)]


def region_of(field: CompositeField, p: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(kind, obstacle) from the definitions, for disjoint reactive areas."""
    kind = np.full(len(p), int(Region.OUTSIDE))
    which = np.full(len(p), -1)
    count = np.zeros(len(p), dtype=int)
    for i, o in enumerate(field.obstacles):
        value = o.reactive.value(p, t)
        inside = value < 0.0
        count += inside
        kind[inside] = np.where(value[inside] <= o.c, int(Region.REPULSIVE), int(Region.MIXED))
        which[inside] = i
    assert np.all(count <= 1)  # the reactive areas of the sample are disjoint (Assumption 3)
    return kind, which


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_sample_points_cover_every_region_and_both_sides_of_every_boundary(name: str) -> None:
    scenario = SCENARIOS[name]()
    for t in scenario.times:
        points = sample_points(name, t)
        kind, which = region_of(scenario.field, points, t)
        assert np.sum(kind == Region.OUTSIDE) > 100
        for i, obstacle in enumerate(scenario.field.obstacles):
            value, c = obstacle.reactive.value(points, t), obstacle.c
            assert np.sum((kind == Region.REPULSIVE) & (which == i)) > 20
            assert np.sum((kind == Region.MIXED) & (which == i)) > 20
            assert np.any((value <= c) & (value > c * (1 + 2e-9)))  # just inside the repulsive boundary
            assert np.any((value > c) & (value < c * (1 - 2e-9)))  # just outside it
            assert np.any((value < 0) & (value > -2e-9)) and np.any((value >= 0) & (value < 2e-9))


# -- reactive fields with bypass vectors ------------------------------------------------------------------


def _frame(entries: np.ndarray) -> np.ndarray:
    n = entries.shape[0]
    q, r = np.linalg.qr(entries + 5.0 * np.eye(n))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, -1] = -q[:, -1]
    return q


@st.composite
def reactive_surfaces(draw: st.DrawFn, dims: tuple[int, ...] = (3, 4)) -> tuple:
    """(φ, v, centre): a sphere or rotated ellipsoid in ℝⁿ and n − 2 independent bypass vectors."""
    n = draw(st.sampled_from(dims))
    centre = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n)))
    if draw(st.booleans()):
        phi = sphere(centre, draw(st.floats(0.3, 2.0)))
    else:
        axes = draw(st.lists(st.floats(0.3, 2.0), min_size=n, max_size=n))
        phi = ellipsoid(centre, axes, _frame(draw(arrays(float, (n, n), elements=st.floats(-1.0, 1.0)))))
    v = draw(arrays(float, (n - 2, n), elements=st.floats(-2.0, 2.0)))
    assume(np.linalg.svd(v, compute_uv=False).min() > 0.1)
    return phi, v, centre


def _around(centre: np.ndarray, data: st.DataObject, count: int = 8) -> np.ndarray:
    return centre + data.draw(arrays(float, (count, len(centre)), elements=st.floats(-2.5, 2.5)))


@given(surface=reactive_surfaces(), k=st.floats(0.1, 5.0), gamma=st.sampled_from([1, -1]), data=st.data())
def test_reactive_field_decreases_half_phi_squared_exactly(
    surface: tuple, k: float, gamma: int, data
) -> None:
    phi, v, centre = surface
    field = GuidingField(phi, k, gamma, v)
    assert field.v == tuple(tuple(row) for row in v.tolist()) and field.dim == len(centre)
    points = _around(centre, data)
    chi = field(points)
    value, gradient = phi.value(points), phi.gradient(points)
    g = np.linalg.norm(gradient, axis=-1)
    # the size of the rounding errors of χ_R
    size = (1 + g) * np.prod(1 + np.linalg.norm(v, axis=-1)) + k * np.abs(value) * g
    # the tangent term γ⊗(∇φ, v…) is orthogonal to ∇φ and to every v: ∇φᵀχ_R = −kφ‖∇φ‖²
    assert np.all(np.abs(np.sum(gradient * chi, axis=-1) + k * value * g**2) <= 1e-12 * (1 + g) * size)
    term = chi + k * value[:, None] * gradient
    for row in v:
        assert np.all(np.abs(term @ row) <= 1e-12 * (1 + np.linalg.norm(row)) * size)
    # ‖⊗(∇φ, v…)‖² is the Gram determinant of (∇φ, v…)
    rows = with_constants(gradient, v)
    gram = np.linalg.det(rows @ np.swapaxes(rows, -1, -2))
    assert np.all(np.abs(np.sum(term**2, axis=-1) - gram) <= 1e-11 * size**2)
    # d/dt ½φ² from values of φ only: φ (φ(ξ + hχ) − φ(ξ − hχ))/2h, exact up to rounding for a quadric
    h = 1e-4
    ahead, behind = phi.value(points + h * chi), phi.value(points - h * chi)
    numeric = value * (ahead - behind) / (2 * h)
    bound = 1e-8 * (1 + np.abs(value) * (1 + np.abs(ahead) + np.abs(behind) + k * np.abs(value) * g**2))
    assert np.all(np.abs(numeric + k * value**2 * g**2) <= bound)
    # the direction γ reverses the tangent term only
    flipped = GuidingField(phi, k, -gamma, v)(points)
    assert np.all(np.abs(flipped + k * value[:, None] * gradient + term) <= 1e-12 * size[:, None])


@given(
    surface=reactive_surfaces(dims=(3,)),
    k=st.floats(0.1, 5.0),
    gamma=st.sampled_from([1, -1]),
    data=st.data(),
)
def test_reactive_field_in_r3_is_the_papers_cross_product_formula(
    surface: tuple, k: float, gamma: int, data
) -> None:
    phi, v, centre = surface
    points = _around(centre, data)
    value, gradient = phi.value(points), phi.gradient(points)
    expected = gamma * np.cross(gradient, v[0]) - k * value[:, None] * gradient  # eq. eq3drvf
    assert_allclose(GuidingField(phi, k, gamma, v[0])(points), expected, rtol=1e-13, atol=1e-12)
    # one vector, or a list of one vector
    assert_allclose(GuidingField(phi, k, gamma, [v[0].tolist()])(points), expected, rtol=1e-13, atol=1e-12)
    obstacle_field = Obstacle(phi, c=-0.05, k=k, direction=gamma, v=v[0]).field
    assert isinstance(obstacle_field, GuidingField)
    assert_allclose(obstacle_field(points), expected, rtol=1e-13, atol=1e-12)


@given(surface=reactive_surfaces(), k=st.floats(0.1, 5.0), gamma=st.sampled_from([1, -1]), data=st.data())
def test_reactive_field_jacobian_matches_finite_differences(
    surface: tuple, k: float, gamma: int, data
) -> None:
    phi, v, centre = surface
    field = GuidingField(phi, k, gamma, v)
    points = _around(centre, data)
    exact = field.jacobian(points)
    n = len(centre)
    assert exact.shape == (len(points), n, n)
    numeric = central_jacobian(field, points, h=1e-5)
    scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
    assert np.all(np.abs(exact - numeric) <= 1e-7 * scale)
    assert_array_equal(field.time_derivative(points), 0.0)


@pytest.mark.parametrize(
    ("n", "v", "rule"),
    [
        (3, (), "1 finite constant vector(s) of length 3"),
        (3, (1.0, 0.0), "1 finite constant vector(s) of length 3"),
        (3, (0.0, float("nan"), 1.0), "1 finite constant vector(s) of length 3"),
        (4, (1.0, 0.0, 0.0, 0.0), "2 finite constant vector(s) of length 4"),
        (4, ((1.0, 0.0, 0.0, 0.0), (2.0, 0.0, 0.0, 0.0)), "linearly independent vectors"),
        (3, (0.0, 0.0, 0.0), "linearly independent vectors"),
        (2, (1.0, 0.0), "empty in ℝ²"),
    ],
)
def test_bypass_vectors_are_validated(n: int, v: tuple, rule: str) -> None:
    phi = sphere((0.0,) * n, 1.0)
    for build in (
        lambda: GuidingField(phi, 1.0, 1, v),
        lambda: Obstacle(phi, c=-0.5, v=v),
        lambda: MovingReactiveField(phi.moving((1.0,) + (0.0,) * (n - 1)), v=v),
    ):
        with pytest.raises(ParameterError, match=r"^v: must be ") as info:
            build()
        assert rule in info.value.rule


# -- moving obstacles in ℝ³ (and ℝ⁴) ----------------------------------------------------------------


@st.composite
def moving_obstacles(draw: st.DrawFn, error: bool = False) -> tuple:
    """(obstacle, centre at t) of a moving sphere or rotated ellipsoid in ℝ³ (or ℝ⁴)."""
    surface, v, centre = draw(reactive_surfaces())
    n = len(centre)
    velocity = draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n))
    rho = "0.3*sin(2*t)*x*y - 0.2*z" if n == 3 else "0.3*sin(2*t)*x1*x2 - 0.2*x4"
    obstacle = Obstacle(
        surface.moving(velocity),
        c=-0.05,
        k=draw(st.floats(0.1, 5.0)),
        direction=draw(st.sampled_from([1, -1])),
        l=draw(st.floats(0.1, 10.0)),
        v=v,
        dt_error=rho if error else None,
    )
    return obstacle, lambda t: centre + t * np.array(velocity)


def _moving_points(obstacle: Obstacle, centre: np.ndarray, t: float, data: st.DataObject) -> np.ndarray:
    points = _around(centre, data, 10)
    gradient = obstacle.reactive.gradient(points, t)
    points = points[np.linalg.norm(gradient, axis=-1) > 0.3]
    assume(len(points) > 0)
    return points


@pytest.mark.parametrize("error", [False, True])
@given(data=st.data(), t=st.floats(-2.0, 2.0))
def test_moving_reactive_field_lyapunov_identity(error: bool, data: st.DataObject, t: float) -> None:
    obstacle, centre = data.draw(moving_obstacles(error))
    field = obstacle.field
    assert isinstance(field, MovingReactiveField) and obstacle.moving
    phi = obstacle.reactive
    points = _moving_points(obstacle, centre(t), t, data)
    chi = field(points, t)
    value, gradient = phi.value(points, t), phi.gradient(points, t)
    q = np.sum(gradient**2, axis=-1)
    rho = obstacle.dt_error.value(points, t) if error else 0.0
    expected = -obstacle.k * value**2 * q - obstacle.l * value**2 + rho * value  # eq. eq22 / k
    # d/dt ½φ(t, ξ(t))² along ξ̇ = χ′_R, from values of φ only (φ is quadratic in (ξ, t): exact)
    h = 1e-4
    ahead, behind = phi.value(points + h * chi, t + h), phi.value(points - h * chi, t - h)
    numeric = value * (ahead - behind) / (2 * h)
    size = np.abs(value) * (
        np.sqrt(q) * np.linalg.norm(chi, axis=-1) + np.abs(phi.time_derivative(points, t))
    )
    size = size + value**2 * (q + obstacle.l) + np.abs(rho * value) + 1.0
    assert np.all(np.abs(numeric - expected) <= 1e-8 * size)
    # and from the exact derivatives: φ(∇φᵀχ′ + ∂φ/∂t)
    exact = value * (np.sum(gradient * chi, axis=-1) + phi.time_derivative(points, t))
    assert np.all(np.abs(exact - expected) <= 1e-12 * size)
    # χ′_R = χ_R + ϖ, the static formula plus the term of eq. eq14
    assert_rows_close(chi, raw_reactive(obstacle, points, t), 1e-12)


@given(data=st.data(), t=st.floats(-2.0, 2.0))
def test_moving_reactive_field_derivatives_match_finite_differences(data: st.DataObject, t: float) -> None:
    obstacle, centre = data.draw(moving_obstacles(data.draw(st.booleans())))
    field = obstacle.field
    points = _moving_points(obstacle, centre(t), t, data)
    exact = field.jacobian(points, t)
    numeric = central_jacobian(lambda p: field(p, t), points)
    scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
    assert np.all(np.abs(exact - numeric) <= 2e-6 * scale)
    h = 1e-6
    exact_t = field.time_derivative(points, t)
    numeric_t = (field(points, t + h) - field(points, t - h)) / (2 * h)
    scale_t = np.maximum(1.0, np.max(np.abs(exact_t), axis=-1, keepdims=True))
    assert np.all(np.abs(exact_t - numeric_t) <= 2e-6 * scale_t)
    vector, jac, dt, singular = field.evaluate(points, t, jacobian=True, time=True)
    assert_array_equal(vector, field(points, t))
    assert_array_equal(jac, exact)
    assert_array_equal(dt, exact_t)
    assert not singular.any()


def test_moving_reactive_field_is_undefined_at_the_moving_centre() -> None:
    field = Obstacle(sphere((1.0, 2.0, 3.0), 1.0).moving((1.0, 0.0, -1.0)), c=-0.5, v=(0, 0, 1)).field
    with pytest.raises(SingularPointError, match=r"first at \[3.0, 2.0, 1.0\], where ∇φ = 0"):
        field([[0.0, 0.0, 0.0], [3.0, 2.0, 1.0]], 2.0)
    assert np.all(np.isfinite(field([[3.0, 2.0, 1.0]], 1.0)))  # at t = 1 the centre is elsewhere


# -- composite fields: the blend, region by region ----------------------------------------------------


@pytest.mark.parametrize(("name", "backend"), CASES)
def test_composite_is_the_blend_region_by_region(name: str, backend: str) -> None:
    scenario = SCENARIOS[name]()
    field = scenario.field
    for t in scenario.times:
        points = sample_points(name, t)
        kind, which = region_of(field, points, t)
        regions = field.regions(points, t)
        assert_array_equal(regions.kind, kind)
        assert_array_equal(regions.obstacle, which)
        for i in range(len(field.obstacles)):
            assert (
                np.sum(regions.mask(Region.REPULSIVE, i)) > 10 and np.sum(regions.mask(Region.MIXED, i)) > 10
            )
        assert np.sum(kind == Region.OUTSIDE) > 10
        values = field(points, t, backend=backend)
        path = unit_or_raw(field, raw_path(field.path_field, points))
        outside = kind == Region.OUTSIDE
        assert_agree(values[outside], path[outside], 1e-11)
        for i, obstacle in enumerate(field.obstacles):
            reactive = unit_or_raw(field, raw_reactive(obstacle, points, t))
            repulsive = (kind == Region.REPULSIVE) & (which == i)
            assert_agree(values[repulsive], reactive[repulsive], 1e-11)
            mixed = (kind == Region.MIXED) & (which == i)
            value = obstacle.reactive.value(points[mixed], t)
            s, z = (
                zero_in(value, obstacle.c, field.l1, field.l2),
                zero_out(value, obstacle.c, field.l1, field.l2),
            )
            assert np.all((s >= 0) & (s <= 1)) and np.any((s > 0.01) & (s < 0.99))
            expected = s[:, None] * path[mixed] + z[:, None] * reactive[mixed]
            assert_agree(values[mixed], expected, 1e-11)


@pytest.mark.parametrize("name", ["static", "4d"])
def test_on_the_path_outside_the_obstacles_the_field_is_the_unit_tangent(name: str) -> None:
    field = SCENARIOS[name]().field
    theta = np.linspace(0.0, 2 * np.pi, 40, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    if name == "static":  # the circle of radius 2 in z = 0, counter-clockwise: ∇z × ∇φ₂ = 2(−y, x, 0)
        points = np.stack([2 * c, 2 * s, 0 * c], axis=-1)
        expected = np.stack([-s, c, 0 * c], axis=-1)
    else:  # ⊗(∇φ₁, ∇φ₂, ∇φ₃) = 2c′(θ), c′ = (−sin θ, cos θ, 0, cos 2θ)
        points = np.stack([c, s, 0 * c, c * s], axis=-1)
        expected = np.stack([-s, c, 0 * c, c * c - s * s], axis=-1)
        expected = expected / np.linalg.norm(expected, axis=-1, keepdims=True)
    outside = field.regions(points).kind == Region.OUTSIDE
    assert 10 < outside.sum() < len(points)  # some points of the path are in the reactive areas
    for backend in BACKENDS:
        assert_allclose(field(points[outside], backend=backend), expected[outside], atol=1e-14)
    assert_allclose(field.path_error(points), 0.0, atol=1e-14)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_path_error_is_the_norm_of_the_path_functions(name: str) -> None:
    field = SCENARIOS[name]().field
    points = sample_points(name, 0.0)
    values = np.stack([s.value(points) for s in field.path_field.surfaces], axis=-1)
    assert_allclose(field.path_error(points), np.sqrt(np.sum(values**2, axis=-1)), rtol=1e-14)
    assert field.path_error(points.reshape(-1, 1, field.dim)).shape == (len(points), 1)


def test_simulation4_structure() -> None:
    field = paper_4().field
    assert field.dim == 3 and field.normalized and not field.moving
    assert isinstance(field.path, CurvePath) and field.k == (2.0, 5.0) and field.direction == 1
    ball = field.obstacles[0]
    assert ball.v == ((1.0, 0.0, 0.0),) and ball.c == -0.72 and ball.k == 2.0
    points = sample_points("paper", 0.0)
    z = points[:, 2]
    rbf = field.path_field.surfaces[1].value(points)
    assert_allclose(field.path_error(points), np.hypot(z, rbf), rtol=1e-14)


# -- compiled against the NumPy reference --------------------------------------------------------------


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_agrees_with_numpy(name: str) -> None:
    scenario = SCENARIOS[name]()
    field = scenario.field
    for t in scenario.times:
        points = sample_points(name, t)
        assert_agree(field(points, t), field(points, t, backend="numpy"))
        values, jac = field.value_and_jacobian(points, t)
        reference_values, reference_jac = field.value_and_jacobian(points, t, backend="numpy")
        assert_agree(values, reference_values)
        assert_agree(jac, reference_jac)
        if field.moving:
            assert_agree(field.time_derivative(points, t), field.time_derivative(points, t, backend="numpy"))
            assert np.any(np.abs(field.time_derivative(points, t)) > 1e-3)
        else:
            assert_array_equal(field.time_derivative(points, t, backend="numpy"), 0.0)


def test_at_and_derivatives_at_equal_the_array_calls() -> None:
    name = "moving"
    field = SCENARIOS[name]().field
    for t in (0.0, 1.3):
        points = sample_points(name, t)[::7]
        values = field(points, t)  # the field loop runs the body of the one-point function
        reference_values, reference_jac = field.value_and_jacobian(points, t)
        dt = field.time_derivative(points, t)
        for j, point in enumerate(points):
            assert_array_equal(field.at(point, t), values[j])
            value, jacobian, rate = field.derivatives_at(tuple(point), t)
            assert value.shape == (3,) and jacobian.shape == (3, 3) and rate.shape == (3,)
            assert_array_equal(rate, dt[j])  # the derivatives loop runs the same function
            # the value and Jacobian are computed with ∂χ/∂t (another function): equal up to rounding
            assert_agree(value, reference_values[j], 1e-14)
            assert_agree(jacobian, reference_jac[j], 1e-13)


def test_at_equals_the_array_call_of_the_static_field() -> None:
    field = static_a().field
    points = sample_points("static", 0.0)[::5]
    values = field(points)
    for j, point in enumerate(points):
        assert_array_equal(field.at(point), values[j])
    for wrong in (points[0][:2], (1.0, 2.0, 3.0, 4.0)):  # (the check comes before any kernel is called)
        with pytest.raises(ParameterError, match=r"point: must be a point of 3 real coordinates"):
            field.at(wrong)
    with pytest.raises(ParameterError, match=r"point: must be a point of 4 real coordinates"):
        four_d().field.derivatives_at((1.0, 2.0, 3.0))


# -- derivatives against finite differences -----------------------------------------------------------


@pytest.mark.parametrize(("name", "backend"), CASES)
def test_derivatives_match_finite_differences(name: str, backend: str) -> None:
    scenario = SCENARIOS[name]()
    field = scenario.field
    for t in scenario.times:
        points = sample_points(name, t)
        points = points[regular(field, points, t, 0.2, boundary=0.02)]
        kind, _ = region_of(field, points, t)
        assert np.sum(kind == Region.MIXED) > 10 and np.sum(kind == Region.REPULSIVE) > 10
        exact = field.jacobian(points, t, backend=backend)
        numeric = central_jacobian(lambda p, t=t: field(p, t, backend=backend), points)
        scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
        error = np.abs(exact - numeric) / scale
        assert np.all(error <= 2e-6), (name, t, points[np.argmax(error.max(axis=(-2, -1)))], error.max())
        if not field.moving:
            continue
        h = 1e-6
        exact_t = field.time_derivative(points, t, backend=backend)
        numeric_t = (field(points, t + h, backend=backend) - field(points, t - h, backend=backend)) / (2 * h)
        scale_t = np.maximum(1.0, np.max(np.abs(exact_t), axis=-1, keepdims=True))
        assert np.all(np.abs(exact_t - numeric_t) <= 2e-6 * scale_t), (name, t)


@pytest.mark.parametrize("backend", BACKENDS)
def test_lyapunov_identity_through_the_unnormalized_composite(backend: str) -> None:
    # on the repulsive area of the moving ball Z = 1, S = 0: χ_c = χ′_R, and so
    # φ(∇φᵀχ_c + ∂φ/∂t) = −kφ²‖∇φ‖² − lφ²
    field = moving_b().field
    ball = field.obstacles[1]
    for t in (0.0, 1.3):
        points = sample_points("moving", t)
        points = points[field.regions(points, t).mask(Region.REPULSIVE, 1)]
        assert len(points) > 10
        phi = ball.reactive
        value, gradient, rate = phi.value(points, t), phi.gradient(points, t), phi.time_derivative(points, t)
        q = np.sum(gradient**2, axis=-1)
        chi = field(points, t, backend=backend)
        lhs = value * (np.sum(gradient * chi, axis=-1) + rate)
        rhs = -ball.k * value**2 * q - ball.l * value**2
        scale = np.abs(value) * (np.sqrt(q) * np.linalg.norm(chi, axis=-1) + np.abs(rate)) + value**2 * (
            q + ball.l
        )
        assert np.all(np.abs(lhs - rhs) <= 1e-12 * scale)


# -- random numbers of one structure ---------------------------------------------------------------------


UNIT = arrays(float, (3,), elements=st.floats(-1.0, 1.0)).filter(lambda u: np.linalg.norm(u) > 0.2)


@st.composite
def static_numbers(draw: st.DrawFn) -> CompositeField:
    """A field of the structure of ``static_a`` with random numbers."""
    point = draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))
    path = CurvePath(
        [
            plane(point, draw(UNIT)),
            sphere(draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)), draw(st.floats(1.0, 3.0))),
        ],
        k=tuple(draw(st.lists(st.floats(0.1, 5.0), min_size=2, max_size=2))),
        direction=draw(st.sampled_from([1, -1])),
    )
    radius = draw(st.floats(0.3, 1.5))
    ball = Obstacle(
        sphere(draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)), radius),
        c=-(radius**2) * draw(st.floats(0.1, 0.9)),
        k=draw(st.floats(0.1, 5.0)),
        direction=draw(st.sampled_from([1, -1])),
        v=draw(UNIT),
    )
    egg = Obstacle(
        ellipsoid(
            draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)),
            draw(st.lists(st.floats(0.3, 1.5), min_size=3, max_size=3)),
            rotation_matrix(draw(UNIT), draw(st.floats(-np.pi, np.pi))),
        ),
        c=-draw(st.floats(0.1, 0.9)),
        k=draw(st.floats(0.1, 5.0)),
        direction=draw(st.sampled_from([1, -1])),
        v=draw(UNIT),
    )
    return CompositeField(path, [ball, egg], l1=draw(st.floats(0.05, 1.0)), l2=draw(st.floats(0.05, 1.0)))


@st.composite
def moving_numbers(draw: st.DrawFn) -> CompositeField:
    """A field of the structure of ``moving_b`` with random numbers."""
    base = draw(static_numbers())
    egg, ball = base.obstacles[1], base.obstacles[0]
    moving = Obstacle(
        ball.reactive.moving(draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))),
        c=ball.c,
        k=ball.k,
        direction=ball.direction,
        l=draw(st.floats(0.1, 10.0)),
        v=ball.v[0],
    )
    return CompositeField(base.path, [egg, moving], l1=base.l1, l2=base.l2)


def quadric_centre(phi, t: float = 0.0) -> np.ndarray:
    """The critical point of a quadric φ(·, t): one Newton step on ∇φ = 0."""
    x = np.zeros(phi.dim)
    return x - np.linalg.solve(phi.hessian(x, t), phi.gradient(x, t))


def _random_points(field: CompositeField, t: float, data: st.DataObject) -> np.ndarray:
    """Random points of the cube, and points of every area of every obstacle (1e-9 from its boundaries)."""
    chosen = [data.draw(arrays(float, (30, 3), elements=st.floats(-3.0, 3.0)))]
    rng = np.random.default_rng(data.draw(st.integers(0, 2**16)))
    for o in field.obstacles:
        centre = quadric_centre(o.reactive, t)
        low = float(o.reactive.value(centre, t))
        for target in ((o.c + low) / 2, 0.5 * o.c, o.c * (1 + 1e-9), o.c * (1 - 1e-9), -1e-9, 1e-9):
            chosen.append(newton_to_level(o.reactive, centre + 0.2 * directions(rng, 4, 3), target, t))
    points = np.concatenate(chosen)
    return points[regular(field, points, t, 0.05)]


#: A new composite costs the generation of its kernel source (~0.3 s, no compilation): fewer examples.
FEW = settings(max_examples=max(4, settings.default.max_examples // 8))


@FEW
@given(field=static_numbers(), data=st.data())
def test_random_numbers_of_the_static_structure(field: CompositeField, data: st.DataObject) -> None:
    assert field.compiled.module is static_a().field.compiled.module  # no new kernel
    points = _random_points(field, 0.0, data)
    assume(len(points) > 0)
    assert_agree(field(points), field(points, backend="numpy"))
    values, jac = field.value_and_jacobian(points)
    assert_agree(jac, field.jacobian(points, backend="numpy"))
    for j in range(0, len(points), 9):
        assert_array_equal(field.at(points[j]), values[j])


@FEW
@given(field=moving_numbers(), t=st.floats(-2.0, 2.0), data=st.data())
def test_random_numbers_of_the_moving_structure(field: CompositeField, t: float, data: st.DataObject) -> None:
    assert field.compiled.module is moving_b().field.compiled.module
    points = _random_points(field, t, data)
    assume(len(points) > 0)
    assert_agree(field(points, t), field(points, t, backend="numpy"))
    assert_agree(field.jacobian(points, t), field.jacobian(points, t, backend="numpy"))
    assert_agree(field.time_derivative(points, t), field.time_derivative(points, t, backend="numpy"))


# -- singular points -----------------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_origin_is_a_singular_point_of_the_normalized_path_field(backend: str) -> None:
    # on the z-axis ∇z ∥ ∇(x² + y² + z² − 4): the tangent term vanishes, and at the origin
    # Σkᵢφᵢ∇φᵢ = k₁·0·e₃ + k₂·(−4)·0 = 0 too: χ_P(0) = 0 and χ̂_P is undefined there
    field = static_a().field
    origin = np.zeros(3)
    assert_array_equal(raw_path(field.path_field, origin[None]), 0.0)
    assert field.regions(origin).kind == Region.OUTSIDE
    with pytest.raises(SingularPointError, match=r"undefined at 1 point\(s\), first at \[0.0, 0.0, 0.0\]"):
        field([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]], backend=backend)
    with pytest.raises(SingularPointError, match="normalized=False"):
        field.jacobian(origin, backend=backend)
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 0.0, 0.0\]"):
        field.value_and_jacobian(origin[None], backend=backend)
    points = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.5]])
    zero = field(points, backend=backend, on_singular="zero")
    nan = field(points, backend=backend, on_singular="nan")
    regular_values = field(points[[1, 3]], backend=backend)
    assert_array_equal(zero[[0, 2]], 0.0)  # the origin and the centre of the ball (∇φ₁ = 0, χ_R = 0)
    assert np.all(np.isnan(nan[[0, 2]]))
    assert_array_equal(zero[[1, 3]], regular_values)
    assert_array_equal(nan[[1, 3]], regular_values)
    # above the origin the gradients are still parallel but χ_P = −(k₁z + 2k₂z(z² − 4))e₃ = 7e₃ ≠ 0
    assert_allclose(regular_values[1], [0.0, 0.0, 1.0], atol=1e-15)
    jac = field.jacobian(points, backend=backend, on_singular="nan")
    assert np.all(np.isnan(jac[[0, 2]])) and np.all(np.isfinite(jac[[1, 3]]))
    assert field.singular(points).tolist() == [True, False, True, False]


@pytest.mark.parametrize("n", [3, 4])
def test_normalize_tiny_vectors_in_rn(n: int) -> None:
    # as in the plane (tests/test_fields.py): ‖χ‖² underflows, ‖χ‖ does not; only an exact 0 is singular
    v = np.zeros((2, n))
    v[0, :2] = (3e-170, 4e-170)
    v[1, :2] = (3e-320, -4e-320)
    unit, _, mask = normalize(v)
    assert mask.tolist() == [False, False]  # got [True, True]
    assert_allclose(unit[:, :2], [[0.6, 0.8], [0.6, -0.8]], rtol=1e-3)  # got zeros


@pytest.mark.parametrize("n", [3, 4])
def test_normalize_huge_vectors_in_rn(n: int) -> None:
    v = np.zeros((1, n))
    v[0, :2] = (3e200, -4e200)
    unit, _, mask = normalize(v)  # np.linalg.norm warns "overflow encountered in multiply"
    assert not mask[0]
    assert_allclose(unit[0, :2], [0.6, -0.8], rtol=1e-12)  # got (0, 0)


@pytest.mark.parametrize("point", [(1e-170, 0.0, 0.0), (1e67, 0.0, 0.0)], ids=["tiny field", "huge field"])
def test_compiled_and_numpy_agree_where_the_path_field_is_tiny_or_huge(point: tuple) -> None:
    # near the singular origin of static_a χ_P ~ 1e-169 (‖χ_P‖² underflows), far away χ_P ~ 1e201
    # (‖χ_P‖² overflows); the compiled kernel returns the unit vector in both cases:
    # (0.99228, 0.12403, 0) and (−1, 5e-135, 0); the NumPy reference flags the first point singular
    # (NaN with on_singular="nan") and returns 0 at the second
    field = static_a().field
    compiled = field([point], on_singular="nan")
    assert np.all(np.isfinite(compiled)) and abs(np.linalg.norm(compiled) - 1.0) < 1e-12
    assert_agree(field([point], backend="numpy", on_singular="nan"), compiled)


def test_at_raises_at_the_singular_point_in_r3() -> None:
    with pytest.raises(SingularPointError, match=r"first at \[0.0, 0.0, 0.0\]"):
        static_a().field.at((0.0, 0.0, 0.0))


@pytest.mark.parametrize("backend", BACKENDS)
def test_unnormalized_fields_vanish_there_and_the_moving_centre_is_singular(backend: str) -> None:
    field = moving_b().field
    egg_centre = np.array([0.0, 2.0, 0.0])
    points = np.array([egg_centre, [1.0, 1.0, 1.0]])
    values = field(points, backend=backend)
    assert_array_equal(values[0], 0.0)  # the static ellipsoid's centre: χ_R = 0, not singular
    assert not field.singular(points, 0.0).any()
    assert_agree(values[1], raw_path(field.path_field, points[1:])[0], 1e-12)
    for t in (0.0, 1.3):
        centre = moving_b().centres[1](t)
        assert field.regions(centre, t).kind == Region.REPULSIVE
        with pytest.raises(SingularPointError, match="the term ϖ of a moving obstacle"):
            field(centre, t, backend=backend)
        with pytest.raises(SingularPointError, match="the term ϖ"):
            field.time_derivative(centre[None], t, backend=backend)
        result = field(np.array([centre, [1.0, 1.0, 1.0]]), t, backend=backend, on_singular="nan")
        assert np.all(np.isnan(result[0])) and np.all(np.isfinite(result[1]))
        zero = field(np.array([centre, [1.0, 1.0, 1.0]]), t, backend=backend, on_singular="zero")
        assert_array_equal(zero[0], 0.0)
        assert field.singular(np.array([centre, [1.0, 1.0, 1.0]]), t).tolist() == [True, False]


def test_the_unnormalized_path_field_is_zero_at_the_origin() -> None:
    # the NumPy reference only (a compiled unnormalized static structure would cost another kernel)
    field = CompositeField(path_a(), static_a().field.obstacles, normalized=False)
    assert_array_equal(field(np.zeros((1, 3)), backend="numpy"), 0.0)
    assert np.all(np.isfinite(field.jacobian(np.zeros((1, 3)), backend="numpy")))
    assert_allclose(field([[0.0, 0.0, 0.5]], backend="numpy"), [[0.0, 0.0, 7.0]], atol=1e-14)


def test_at_and_derivatives_at_raise_at_the_moving_centre() -> None:
    field = moving_b().field
    centre = tuple(moving_b().centres[1](1.3))
    with pytest.raises(SingularPointError, match="ϖ"):
        field.at(centre, 1.3)
    with pytest.raises(SingularPointError, match="ϖ"):
        field.derivatives_at(centre, 1.3)


# -- construction -----------------------------------------------------------------------------------------


def test_a_curve_path_carries_its_gains_and_direction() -> None:
    path = path_a(k=(1.0, 2.0), direction=-1)
    obstacles = static_a().field.obstacles
    field = CompositeField(path, obstacles)
    assert field.k == (1.0, 2.0) and field.direction == -1 and field.path_field is path and field.dim == 3
    for k in ((1.0, 2.0), [1.0, 2.0]):
        assert CompositeField(path, obstacles, k=k, direction=-1).k == (1.0, 2.0)
    equal = path_a(k=3.0)
    assert CompositeField(equal, obstacles, k=3.0, direction=1).k == (3.0, 3.0)  # one number for all
    assert_allclose(field([[0.0, 2.0, 0.0]], backend="numpy"), [[1.0, 0.0, 0.0]], atol=1e-15)  # γ = −1


@pytest.mark.parametrize("k", [np.array([1.0, 2.0]), np.float64(3.0)], ids=["array", "numpy scalar"])
def test_numpy_gains_equal_to_the_curve_paths_are_accepted(k: object) -> None:
    path = path_a(k=(1.0, 2.0)) if np.ndim(k) else path_a(k=3.0)
    field = CompositeField(path, static_a().field.obstacles, k=k)
    assert field.k == path.k


def test_numpy_gains_different_from_the_curve_paths_name_k() -> None:
    with pytest.raises(ParameterError, match=r"^k: must be None \(the CurvePath path carries its own k"):
        CompositeField(path_a(k=(1.0, 2.0)), static_a().field.obstacles, k=np.array([2.0, 1.0]))


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"k": 1.0}, "k", "None (the CurvePath path carries its own k: (1.0, 2.0))"),
        ({"k": (2.0, 1.0)}, "k", "None (the CurvePath path carries its own k: (1.0, 2.0))"),
        ({"k": (1.0, 2.0, 3.0)}, "k", "None (the CurvePath path carries its own k"),
        ({"k": "1, 2"}, "k", "None (the CurvePath path carries its own k"),
        ({"direction": -1}, "direction", "None (the CurvePath path carries its own direction: 1)"),
        ({"path": sphere((0.0, 0.0, 0.0), 2.0)}, "path", "a CurvePath in ℝⁿ for n > 2"),
        ({"path": "x**2 + y**2 + z**2 - 4"}, "path", "a CurvePath in ℝⁿ for n > 2"),
        (
            {"obstacles": [Obstacle(circle((0.0, 0.0), 1.0), c=-0.5)]},
            "obstacles[0]",
            "of the path's dimension 3",
        ),
        (
            {"obstacles": [Obstacle(sphere((0.0, 0.0, 0.0, 0.0), 1.0), c=-0.5, v=V_D)]},
            "obstacles[0]",
            "of the path's dimension 3",
        ),
    ],
)
def test_constructor_rules_for_a_curve_path(kwargs: dict, name: str, rule: str) -> None:
    arguments = {"path": path_a(), "obstacles": static_a().field.obstacles, **kwargs}
    with pytest.raises(ParameterError) as info:
        CompositeField(**arguments)
    assert info.value.name == name
    assert str(info.value).startswith(f"{name}: must be {rule}")
    if name == "path":
        assert "CurvePath([φ₁, …, φₙ₋₁], k=...)" in str(info.value)
        assert "got 'a function of dimension 3'" in str(info.value)


# -- kernel sharing --------------------------------------------------------------------------------------


def test_composites_of_one_structure_share_one_module() -> None:
    first = static_a().field
    points = sample_points("static", 0.0)
    values, jac = first.value_and_jacobian(points)
    first.at(points[0])
    module = first.compiled.module
    dispatchers = ("field_loop", "jacobian_loop", "point_field", "point_jacobian")
    signatures = {name: len(getattr(module, name).signatures) for name in dispatchers}
    info = cache_info()
    ball = Obstacle(sphere((1.5, 1.0, 0.3), 0.8), c=-0.4, k=0.7, direction=-1, v=(0.2, 0.5, 1.0))
    egg = Obstacle(
        ellipsoid((-1.0, -2.0, 0.0), (0.9, 0.6, 0.5), rotation_matrix((0.0, 0.0, 1.0), 1.1)),
        c=-0.3,
        k=2.5,
        direction=1,
        v=(0.0, 1.0, 0.0),
    )
    second = CompositeField(path_a(0.3, 2.5, (3.0, 0.5), -1), [ball, egg], l1=0.2, l2=0.05)
    assert second.compiled.module is module
    second_values, second_jac = second.value_and_jacobian(points, on_singular="zero")
    second.at(points[1])
    after = cache_info()
    assert after["written"] == info["written"] and after["imported"] == info["imported"]
    assert after["reused"] > info["reused"]
    assert {name: len(getattr(module, name).signatures) for name in dispatchers} == signatures
    assert not np.array_equal(second.compiled.params, first.compiled.params)
    # the same module computes the second field with its own numbers
    keep = regular(second, points, 0.0, 0.05)
    assert keep.sum() > 100
    assert_agree(second_values[keep], second(points[keep], backend="numpy"))
    assert_agree(second_jac[keep], second.jacobian(points[keep], backend="numpy"))
    assert not np.allclose(second_values[keep], values[keep])
    assert not np.allclose(second_jac[keep], jac[keep])
    # a different structure is a different module: moving obstacles; normalization with an error term ρ
    assert moving_b().field.compiled.module is not module
    assert moving_c().field.compiled.module is not moving_b().field.compiled.module

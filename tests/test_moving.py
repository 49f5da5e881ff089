"""Moving obstacles: the paper's Remark "Moving obstacles" (eqs. eqcompvf_original, eqnewvf, eqtmp1, eq14)
and Remark "Robustness" (eqs. eq22–eq24).

A moving obstacle's reactive field is χ′_R = γE∇φ − k_r φ∇φ + ϖ with ϖ = (−∂φ/∂t + ρ − lφ)∇φ/‖∇φ‖², so
that along χ′_R alone d/dt ½φ² = φ(∇φᵀχ′_R + ∂φ/∂t) = −k_r φ²‖∇φ‖² − lφ² + ρφ. Checked here: that
identity pointwise (ρ = 0 and ρ ≠ 0) with the inequalities eq23 and eq24; the exponential decrease at
rate 2l and the ultimate bound k ρ_b²/(2(2l − 2ε − 1)) along trajectories integrated with solve_ivp; the
composite field of Simulation III (compiled against NumPy, normalized or not, at several times); the
exact Jacobian and time derivative against finite differences; singular points; the defaults and every
validation message; kernel sharing between moving scenarios that differ only in their numbers.
"""

from __future__ import annotations

import math
import re
from functools import cache

import numpy as np
import pytest
from helpers import DelegatingImplicit, central_jacobian
from numpy.testing import assert_allclose, assert_array_equal
from scipy.integrate import solve_ivp

from gvfield import (
    CompositeField,
    ExpressionError,
    Implicit,
    Obstacle,
    ParameterError,
    Region,
    SingularPointError,
)
from gvfield.kernels.cache import cache_info
from gvfield.kernels.chunks import MIN_CHUNK
from gvfield.kernels.compiler import kernel_source
from gvfield.kernels.parts import KernelPart
from gvfield.model.guiding import GuidingField
from gvfield.model.moving import MovingReactiveField, moving_reactive
from gvfield.model.primitives import cassini, circle, ellipse, sinusoid

BACKENDS = ("numpy", "compiled")
#: Simulation III (published code): φ = (x + 5 − 0.5t)²/4 + y² − 1, c = −0.72, k_r = 1, l = 10.
SIM3_REACTIVE = "(x + 5 - 0.5*t)**2/4 + y**2 - 1"
TIMES = (0.0, 2.5, 6.0, 10.0, 13.7)

#: Enough points for the loops to run on several threads (two chunks or more).
THREADED = 2 * MIN_CHUNK


@cache
def sim3_obstacle() -> Obstacle:
    return Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=10.0)


@cache
def sim3(normalized: bool | None = None) -> CompositeField:
    """Simulation III: the path y − sin x and the moving ellipse."""
    return CompositeField(sinusoid(), [sim3_obstacle()], k=1.0, normalized=normalized)


def sim3_centre(t: float) -> np.ndarray:
    return np.array([-5.0 + 0.5 * t, 0.0])


#: Moving obstacles of several kinds: translating (constant velocity), accelerating (∂²φ/∂t² ≠ 0),
#: rotated, a Cassini oval, opposite direction.
MOVING = {
    "sim3": lambda: sim3_obstacle(),
    "ellipse": lambda: Obstacle(
        ellipse((1.0, -0.5), (1.5, 0.7), angle=0.4).moving((0.3, -0.8)), c=-0.6, k=0.7, direction=-1, l=3.0
    ),
    "accelerating": lambda: Obstacle("(x - cos(t))**2 + (y - 2*sin(t))**2/2 - 1", c=-0.5, k=1.6, l=0.4),
    "cassini": lambda: Obstacle(cassini((0.9, 0.0), (-0.9, 0.0), 0.9).moving((-0.2, 0.5)), c=-0.5, l=2.0),
}


def phi_terms(obstacle: Obstacle, points: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
    phi = obstacle.reactive
    return phi.value(points, t), phi.gradient(points, t), phi.time_derivative(points, t)


def around(obstacle: Obstacle, t: float, n: int, seed: int, spread: float = 2.5) -> np.ndarray:
    """Random points around the obstacle's position at time t (where φ is smallest)."""
    phi = obstacle.reactive
    rng = np.random.default_rng(seed)
    starts = rng.uniform(-6.0, 6.0, size=(400, 2))
    centre = starts[np.argmin(phi.value(starts, t))]
    return centre + rng.uniform(-spread, spread, size=(n, 2))


def newton_to_level(phi: Implicit, starts: np.ndarray, target: float, t: float) -> np.ndarray:
    """Move points along ∇φ(t, ·) until φ(t, ·) = target."""
    x = np.array(starts, dtype=float)
    for _ in range(60):
        g = phi.gradient(x, t)
        x = x - ((phi.value(x, t) - target) / np.sum(g * g, axis=-1))[..., None] * g
    return x


def assert_agree(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> None:
    """|a − b| ≤ tol · max(1, the largest |b| of the point), per point (a row or a matrix)."""
    assert a.shape == b.shape
    axes = tuple(range(1, b.ndim))
    scale = np.maximum(1.0, np.max(np.abs(b), axis=axes, keepdims=True)) if axes else np.maximum(1.0, b)
    error = np.abs(a - b) / scale
    worst = np.unravel_index(np.argmax(error), error.shape) if error.size else None
    assert np.all(error <= tol), (worst, error.max() if error.size else None)


# -- eqs. eqtmp1 and eq14: d/dt ½φ² = −k_r φ²‖∇φ‖² − lφ² along χ′_R --------------------------------------


def test_reactive_field_by_hand() -> None:
    # Simulation III at t = 2, ξ = (−3.4, 0.2): u = x + 5 − 0.5t = 0.6, φ = 0.09 + 0.04 − 1 = −0.87,
    # ∇φ = (u/2, 2y) = (0.3, 0.4), ∂φ/∂t = −u/4 = −0.15, ‖∇φ‖² = 0.25; E∇φ = (−0.4, 0.3),
    # −k_r φ∇φ = (0.261, 0.348), ϖ = (0.15 + 8.7)/0.25 · (0.3, 0.4) = (10.62, 14.16)
    expected = [-0.4 + 0.261 + 10.62, 0.3 + 0.348 + 14.16]
    point, t = np.array([-3.4, 0.2]), 2.0
    assert_allclose(sim3_obstacle().field(point, t), expected, rtol=1e-13)
    # φ ≤ c: the repulsive area, where the unnormalized composite field is χ′_R itself
    field = sim3()
    assert field.regions(point, t).kind == Region.REPULSIVE
    for backend in BACKENDS:
        assert_allclose(field(point, t, backend=backend), expected, rtol=1e-13)
    # the static reactive field (no ϖ) would be (−0.139, 0.648)
    assert_allclose(GuidingField(sim3_obstacle().reactive)(point, t), [-0.139, 0.648], rtol=1e-13)


@pytest.mark.parametrize("name", list(MOVING))
def test_lyapunov_identity_along_the_moving_reactive_field(name: str) -> None:
    obstacle = MOVING[name]()
    k, l = obstacle.k, obstacle.l  # noqa: E741
    for j, t in enumerate((0.0, 0.9, 3.1, -1.7)):
        points = around(obstacle, t, 300, seed=j)
        value, gradient, dt = phi_terms(obstacle, points, t)
        q = np.sum(gradient**2, axis=-1)
        keep = q > 1e-6
        points, value, gradient, dt, q = points[keep], value[keep], gradient[keep], dt[keep], q[keep]
        chi = obstacle.field(points, t)
        lhs = value * (np.sum(gradient * chi, axis=-1) + dt)  # d/dt ½φ² along ξ̇ = χ′_R (eq. eqtmp1)
        rhs = -k * value**2 * q - l * value**2
        scale = np.abs(value) * (np.sqrt(q) * np.linalg.norm(chi, axis=-1) + np.abs(dt)) + value**2 * (
            k * q + l
        )
        assert np.all(np.abs(lhs - rhs) <= 1e-12 * scale), name
        # hence V = ½φ² decreases at least at the rate 2l
        assert np.all(lhs <= -2 * l * (0.5 * value**2) + 1e-12 * scale)


@pytest.mark.parametrize("backend", BACKENDS)
def test_lyapunov_identity_through_the_composite_field(backend: str) -> None:
    # in the repulsive area Z = 1, S = 0: the unnormalized composite field is χ′_R
    field, obstacle = sim3(), sim3_obstacle()
    assert not field.normalized
    for j, t in enumerate(TIMES):
        points = sim3_centre(t) + np.random.default_rng(j).uniform(-1.0, 1.0, size=(400, 2))
        points = points[field.regions(points, t).kind == Region.REPULSIVE]
        value, gradient, dt = phi_terms(obstacle, points, t)
        q = np.sum(gradient**2, axis=-1)
        points, value, gradient, dt, q = (a[q > 1e-6] for a in (points, value, gradient, dt, q))
        assert len(points) > 50
        chi = field(points, t, backend=backend)
        lhs = value * (np.sum(gradient * chi, axis=-1) + dt)
        rhs = -(value**2) * q - 10.0 * value**2
        scale = np.abs(value) * (np.sqrt(q) * np.linalg.norm(chi, axis=-1) + np.abs(dt)) + value**2 * (
            q + 10.0
        )
        assert np.all(np.abs(lhs - rhs) <= 1e-12 * scale)


def test_exponential_decrease_along_trajectories() -> None:
    # ξ̇ = χ′_R alone from points away from the boundary: V(t) ≤ V(0) e^{−2lt} (Theorem 4.9 of Khalil)
    obstacle = Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=1.0)
    field = obstacle.field
    for start in ((-5.0, 2.5), (-1.0, -1.2), (-6.2, 0.4)):
        solution = solve_ivp(lambda t, x: field(x, t), (0.0, 4.0), start, rtol=1e-10, atol=1e-12)
        assert solution.success
        values = np.array(
            [obstacle.reactive.value(x, t) for x, t in zip(solution.y.T, solution.t, strict=True)]
        )
        v = 0.5 * values**2
        assert v[0] > 0.05
        assert np.all(v <= v[0] * np.exp(-2 * obstacle.l * solution.t) * (1 + 1e-6) + 1e-12)
        # the reactive boundary φ(t, ξ) = 0 is reached, although it moves
        assert abs(values[-1]) < 1e-3


# -- Remark "Robustness": an error ρ on ∂φ/∂t ------------------------------------------------------------


def test_robustness_identity_and_inequalities() -> None:
    # eq. eq22: dV/dt = −k k_r φ²‖∇φ‖² − k l φ² + k ρ φ with V = ½kφ²; then eq23 and eq24
    k_v, l, eps = 2.5, 2.0, 0.25  # noqa: E741 (the Lyapunov gain k, the gain l, ε of eq24)
    rho_text = "0.4*sin(3*t)*cos(x*y) + 0.1"
    for name, build in MOVING.items():
        base = build()
        obstacle = Obstacle(
            base.reactive, c=base.c, k=base.k, direction=base.direction, l=l, dt_error=rho_text
        )
        assert obstacle.dt_error == Implicit(rho_text)
        for j, t in enumerate((0.0, 1.1, 2.6)):
            points = around(obstacle, t, 300, seed=10 + j)
            value, gradient, dt = phi_terms(obstacle, points, t)
            q = np.sum(gradient**2, axis=-1)
            keep = q > 1e-6
            points, value, gradient, dt, q = (a[keep] for a in (points, value, gradient, dt, q))
            rho = obstacle.dt_error.value(points, t)
            chi = obstacle.field(points, t)
            dv = k_v * value * (np.sum(gradient * chi, axis=-1) + dt)
            eq22 = -k_v * obstacle.k * value**2 * q - k_v * l * value**2 + k_v * rho * value
            scale = k_v * (
                np.abs(value) * (np.sqrt(q) * np.linalg.norm(chi, axis=-1) + np.abs(dt)) + value**2
            )
            assert np.all(np.abs(dv - eq22) <= 1e-12 * (scale + k_v * value**2 * (q + l))), name
            tiny = 1e-12 * (scale + k_v * value**2 * (q + l) + rho**2)
            assert np.all(dv <= -(l - 0.5) * k_v * value**2 + 0.5 * k_v * rho**2 + tiny)  # eq23
            far = np.abs(value) >= np.abs(rho) / math.sqrt(2 * l - 2 * eps - 1)  # |φ| ≥ α(|ρ|)
            assert far.sum() > 100
            assert np.all(dv[far] <= -eps * k_v * value[far] ** 2 + tiny[far])  # eq24
            # the error enters with its sign: without it dV/dt is smaller by k ρ φ
            plain = Obstacle(base.reactive, c=base.c, k=base.k, direction=base.direction, l=l)
            dv_plain = k_v * value * (np.sum(gradient * plain.field(points, t), axis=-1) + dt)
            assert_allclose(dv - dv_plain, k_v * rho * value, rtol=1e-9, atol=1e-9 * np.max(scale))


@pytest.mark.parametrize("kind", ["sin(3t)", "constant"])
def test_ultimate_bound_with_a_bounded_error(kind: str) -> None:
    # |ρ| ≤ ρ_b: after the transient, V = kφ²/2 ≤ k ρ_b²/(2(2l − 2ε − 1)) (here k = 1)
    rho_b, l, eps = 0.5, 2.0, 0.25  # noqa: E741
    bound = rho_b**2 / (2 * (2 * l - 2 * eps - 1))
    rho_text = f"{rho_b}*sin(3*t)" if kind == "sin(3t)" else f"{rho_b}"
    obstacle = Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=l, dt_error=rho_text)
    field = obstacle.field
    solution = solve_ivp(
        lambda t, x: field(x, t), (0.0, 16.0), (-5.0, 2.5), rtol=1e-9, atol=1e-11, dense_output=True
    )
    assert solution.success
    assert 0.5 * float(obstacle.reactive.value([-5.0, 2.5], 0.0)) ** 2 > 10 * bound  # it starts far outside
    times = np.linspace(8.0, 16.0, 401)
    path = solution.sol(times).T
    values = np.array([obstacle.reactive.value(x, t) for x, t in zip(path, times, strict=True)])
    v = 0.5 * values**2
    assert np.all(v <= bound)
    if kind == "constant":
        # dφ/dt = −(k_r‖∇φ‖² + l)φ + ρ_b along the trajectory: φ settles in (0, ρ_b/l], ‖∇φ‖² ≤ 4 on it
        assert np.all(values > 0.5 * rho_b / (l + 4.0)) and np.all(values <= rho_b / l)
    else:
        assert v.max() > 0.02 * bound  # the error does move the trajectory off the boundary


# -- the composite field of Simulation III: compiled against NumPy ---------------------------------------


def sim3_points(t: float, seed: int) -> np.ndarray:
    """Random points near the path and the obstacle at time t, and points within 1e-9 of its boundaries."""
    rng = np.random.default_rng(seed)
    phi, c = sim3_obstacle().reactive, sim3_obstacle().c
    centre = sim3_centre(t)
    chosen = [
        rng.uniform([-8.0, -2.5], [6.0, 2.5], size=(600, 2)),
        centre + rng.uniform(-2.5, 2.5, size=(300, 2)),
    ]
    theta = rng.uniform(0.0, 2 * np.pi, size=16)
    starts = centre + 0.8 * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    for target in (c * (1 + 1e-9), c * (1 - 1e-9), -1e-9, 1e-9, 0.5 * c, 0.9 * c):
        points = newton_to_level(phi, starts, target, t)
        assert np.all(np.abs(phi.value(points, t) - target) <= 1e-15)
        chosen.append(points)
    points = np.concatenate(chosen)
    return points[np.linalg.norm(points - centre, axis=-1) > 1e-3]


@pytest.mark.parametrize("normalized", [True, False])
def test_compiled_agrees_with_numpy_on_simulation3(normalized: bool) -> None:
    field = sim3(normalized)
    for j, t in enumerate(TIMES):
        points = sim3_points(t, j)
        regions = field.regions(points, t)
        assert all(np.any(regions.kind == kind) for kind in Region)
        assert not field.singular(points, t).any()
        assert_agree(field(points, t), field(points, t, backend="numpy"))
        values, jac = field.value_and_jacobian(points, t)
        assert_agree(values, field(points, t, backend="numpy"))
        assert_agree(jac, field.jacobian(points, t, backend="numpy"))
        assert_agree(field.jacobian(points, t), jac)
        assert_agree(field.time_derivative(points, t), field.time_derivative(points, t, backend="numpy"))
        # the time derivative does not vanish: the obstacle moves
        assert np.max(np.abs(field.time_derivative(points, t))) > 0.1
    # the loops on several threads (≥ 2 chunks; for one variant only, to save compile time) and the
    # one-point path
    t = 2.5
    points = sim3_points(t, 9)
    if not normalized:
        many = np.concatenate([points] * math.ceil(THREADED / len(points) + 1))
        assert len(many) >= THREADED
        assert_agree(field(many, t), field(many, t, backend="numpy"))
        assert_agree(field.time_derivative(many, t), field.time_derivative(many, t, backend="numpy"))
        module = field.compiled.module
        assert module.field_loop.signatures and module.derivatives_loop.signatures
    for point in points[:40]:
        value, jac, dt = field.derivatives_at(point, t)
        assert value.shape == (2,) and jac.shape == (2, 2) and dt.shape == (2,)
        assert_agree(value[None], field.at(point, t)[None], 1e-14)
        assert_agree(jac[None], field.jacobian(point, t)[None], 1e-14)
        assert_agree(dt[None], field.time_derivative(point, t)[None], 1e-14)


def test_normalized_and_unnormalized_differ_by_the_norms() -> None:
    # the published run normalized both fields; the remark blends the raw ones (eq. eqcompvf_original)
    raw, unit = sim3(), sim3(True)
    t = 4.0
    outside = np.array([[2.0, 0.5], [-0.5, -1.0]])
    path = raw.path_field(outside)
    assert_allclose(raw(outside, t), path, rtol=1e-14)
    assert_allclose(unit(outside, t), path / np.linalg.norm(path, axis=-1, keepdims=True), rtol=1e-14)
    repulsive = sim3_centre(t) + np.array([[0.4, 0.1], [-0.3, -0.2]])
    reactive = sim3_obstacle().field(repulsive, t)
    assert_allclose(raw(repulsive, t), reactive, rtol=1e-14)
    assert_allclose(
        unit(repulsive, t), reactive / np.linalg.norm(reactive, axis=-1, keepdims=True), rtol=1e-14
    )


# -- the exact Jacobian and time derivative against finite differences -----------------------------------


@cache
def derivative_scenarios() -> dict[str, list[Obstacle]]:
    rho = "0.2*sin(3*t)*cos(x) + 0.1*y*t"
    sim3_rho = Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=10.0, dt_error=rho)
    # a moving ellipse whose reactive area overlaps a static circle's (both mixed areas at once: the
    # product rule of ∂∏S/∂t), and an accelerating circle with an error term
    mover = Obstacle(ellipse((-1.0, 0.0), (1.2, 0.8)).moving((0.4, 0.1)), c=-0.6, k=0.8, l=2.0, dt_error=rho)
    still = Obstacle(circle((0.6, 0.2), 1.0), c=-0.5, k=1.3, direction=-1)
    swing = Obstacle("(x - 4 - cos(t))**2 + (y - sin(2*t))**2/2 - 1", c=-0.5, l=0.7, dt_error="0.3*x*sin(t)")
    return {"sim3": [sim3_obstacle()], "sim3 with error": [sim3_rho], "overlapping": [mover, still, swing]}


def derivative_points(field: CompositeField, t: float, seed: int) -> np.ndarray:
    """Points of every region, away from the boundaries (the bump is steep there) and the critical points."""
    rng = np.random.default_rng(seed)
    points = rng.uniform([-7.0, -2.5], [6.0, 2.5], size=(1500, 2))
    # and a patch where the first two reactive areas of the "overlapping" scenario overlap at t = 0
    points = np.concatenate([points, rng.uniform([-0.5, -0.2], [0.0, 0.6], size=(100, 2))])
    keep = np.ones(len(points), dtype=bool)
    for o in field.obstacles:
        value, gradient = o.reactive.value(points, t), o.reactive.gradient(points, t)
        keep &= (np.abs(value) > 0.02) & (np.abs(value - o.c) > 0.02)
        keep &= (value > 0) | (np.linalg.norm(gradient, axis=-1) > 0.3)
    return points[keep]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
@pytest.mark.parametrize("scenario", ["sim3", "sim3 with error", "overlapping"])
def test_derivatives_match_finite_differences(scenario: str, normalized: bool, backend: str) -> None:
    field = CompositeField(sinusoid(), derivative_scenarios()[scenario], normalized=normalized)
    for j, t in enumerate((0.0, 3.3, 7.9)):
        points = derivative_points(field, t, j)
        regions = field.regions(points, t)
        assert np.sum(regions.kind == Region.MIXED) > 20 and np.sum(regions.kind == Region.REPULSIVE) > 5
        exact = field.jacobian(points, t, backend=backend)
        numeric = central_jacobian(lambda p, t=t: field(p, t, backend=backend), points)
        scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
        assert np.all(np.abs(exact - numeric) <= 2e-6 * scale), (scenario, t)
        h = 1e-6
        exact_t = field.time_derivative(points, t, backend=backend)
        numeric_t = (field(points, t + h, backend=backend) - field(points, t - h, backend=backend)) / (2 * h)
        scale_t = np.maximum(1.0, np.max(np.abs(exact_t), axis=-1, keepdims=True))
        assert np.all(np.abs(exact_t - numeric_t) <= 2e-6 * scale_t), (scenario, t)
        if scenario == "overlapping" and t == 0.0:  # points in both mixed areas at once
            values = np.stack([o.reactive.value(points, t) for o in field.obstacles[:2]], axis=-1)
            cs = np.array([o.c for o in field.obstacles[:2]])
            assert np.sum(np.all((values < 0) & (values > cs), axis=-1)) > 5


def test_reactive_field_derivatives_match_finite_differences() -> None:
    for name, build in MOVING.items():
        base = build()
        obstacle = Obstacle(base.reactive, c=base.c, k=base.k, l=base.l, dt_error="0.3*sin(2*t)*x*y")
        field = obstacle.field
        assert isinstance(field, MovingReactiveField)
        for t in (0.0, 1.7):
            points = around(obstacle, t, 200, seed=3)
            points = points[np.linalg.norm(obstacle.reactive.gradient(points, t), axis=-1) > 0.3]
            exact = field.jacobian(points, t)
            numeric = central_jacobian(lambda p, t=t, f=field: f(p, t), points)
            scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
            assert np.all(np.abs(exact - numeric) <= 2e-6 * scale), name
            h = 1e-6
            exact_t = field.time_derivative(points, t)
            numeric_t = (field(points, t + h) - field(points, t - h)) / (2 * h)
            assert np.all(np.abs(exact_t - numeric_t) <= 2e-6 * np.maximum(1.0, np.abs(exact_t))), name


def test_guiding_field_time_derivative() -> None:
    # ∂χ/∂t = γE∂∇φ/∂t − k(∂φ/∂t ∇φ + φ ∂∇φ/∂t) for a time-varying φ; 0 for a static one
    guiding = GuidingField(Implicit("(x - cos(t))**2 + (y - 2*sin(t))**2/2 - 1"), k=0.6, direction=-1)
    points = np.random.default_rng(4).uniform(-2.0, 2.0, size=(50, 2))
    h = 1e-6
    for t in (0.0, 1.2):
        numeric = (guiding(points, t + h) - guiding(points, t - h)) / (2 * h)
        assert_allclose(guiding.time_derivative(points, t), numeric, rtol=1e-6, atol=1e-6)
    assert_array_equal(GuidingField(circle((0, 0), 1)).time_derivative(points, 0.3), 0.0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_static_fields_have_zero_time_derivative(backend: str) -> None:
    # (one obstacle of Simulation I: the structure of test_l_is_ignored_for_a_static_obstacle, compiled once)
    field = CompositeField(circle((0, 0), 2), [Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72)])
    points = np.random.default_rng(6).uniform(-3.0, 3.0, size=(300, 2))
    assert np.any(field.regions(points).kind == Region.MIXED)
    points = points[~field.singular(points)]
    for t in (0.0, 5.0):
        assert_array_equal(field.time_derivative(points, t, backend=backend), 0.0)
        assert field.time_derivative(points.reshape(3, -1, 2), t, backend=backend).shape == (
            3,
            len(points) // 3,
            2,
        )
    value, jac, dt = field.derivatives_at(points[0], 1.0)
    assert_array_equal(dt, 0.0)
    assert_allclose(value, field.at(points[0]), rtol=1e-14, atol=1e-14)
    assert_allclose(jac, field.jacobian(points[0]), rtol=1e-14, atol=1e-14)


# -- singular points: ∇φ = 0 in the reactive area of a moving obstacle -----------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("normalized", [True, False])
def test_the_obstacle_centre_is_singular(normalized: bool, backend: str) -> None:
    field = sim3(normalized)
    t = 4.0
    points = np.array([[1.0, 0.5], [-3.0, 0.0], [-3.0, 0.2]])  # the centre (−3, 0) at t = 4
    assert field.singular(points, t).tolist() == [False, True, False]
    assert not field.singular([-3.0, 0.0], 0.0)
    message = r"undefined at 1 point\(s\), first at \[-3.0, 0.0\].*the term ϖ of a moving obstacle"
    for method in ("__call__", "jacobian", "time_derivative", "value_and_jacobian"):
        with pytest.raises(SingularPointError, match=message):
            getattr(field, method)(points, t, backend=backend)
    zero = field(points, t, backend=backend, on_singular="zero")
    assert_array_equal(zero[1], 0.0) and np.all(np.isfinite(zero))
    nan = field(points, t, backend=backend, on_singular="nan")
    assert np.all(np.isnan(nan[1])) and np.all(np.isfinite(nan[[0, 2]]))
    for method in ("jacobian", "time_derivative"):
        result = getattr(field, method)(points, t, backend=backend, on_singular="zero")
        assert np.all(result[1] == 0.0) and np.all(np.isfinite(result))
    with pytest.raises(SingularPointError, match=message):
        field.at([-3.0, 0.0], t)
    with pytest.raises(SingularPointError, match=message):
        field.derivatives_at([-3.0, 0.0], t)


def test_reactive_field_raises_where_the_gradient_vanishes() -> None:
    with pytest.raises(
        SingularPointError, match=r"ϖ .* is undefined at 1 point\(s\), first at \[-3.0, 0.0\]"
    ):
        sim3_obstacle().field([[-3.0, 0.1], [-3.0, 0.0]], 4.0)
    # the NumPy function gives ϖ = 0 there, with the mask
    vector, _, _, singular = moving_reactive(
        sim3_obstacle().reactive, 1.0, 1, 10.0, None, np.array([[-3.0, 0.0], [-3.0, 0.1]]), 4.0, True, True
    )
    assert singular.tolist() == [True, False]
    assert_array_equal(vector[0], 0.0)


# -- defaults -------------------------------------------------------------------------------------------


def test_normalized_default() -> None:
    still = Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72)
    assert CompositeField(circle((0, 0), 2), [still]).normalized is True
    assert CompositeField(circle((0, 0), 2)).normalized is True
    assert CompositeField(sinusoid(), [sim3_obstacle()]).normalized is False
    assert CompositeField(sinusoid(), [still, sim3_obstacle()]).normalized is False
    assert CompositeField(sinusoid(), [sim3_obstacle()], normalized=None).normalized is False
    # an explicit value wins
    assert CompositeField(sinusoid(), [sim3_obstacle()], normalized=True).normalized is True
    assert CompositeField(circle((0, 0), 2), [still], normalized=False).normalized is False
    assert sim3().moving and not CompositeField(circle((0, 0), 2), [still]).moving
    # the default is structure: it selects the kernel
    assert sim3().compiled.module is sim3(False).compiled.module
    assert sim3(True).compiled.module is not sim3().compiled.module


def test_obstacle_defaults_and_attributes() -> None:
    obstacle = Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=10.0)
    assert (obstacle.c, obstacle.k, obstacle.direction, obstacle.l, obstacle.dt_error) == (
        -0.72,
        1.0,
        1,
        10.0,
        None,
    )
    assert obstacle.moving and isinstance(obstacle.l, float)
    assert Obstacle(SIM3_REACTIVE, c=-0.72).l == 1.0
    field = obstacle.field
    assert isinstance(field, MovingReactiveField)
    assert (field.phi, field.k, field.direction, field.l, field.dt_error) == (
        obstacle.reactive,
        1.0,
        1,
        10.0,
        None,
    )
    with_error = Obstacle(SIM3_REACTIVE, c=-0.72, dt_error="0.1*sin(t)")
    assert with_error.dt_error == Implicit("0.1*sin(t)") and with_error.field.dt_error == with_error.dt_error
    still = Obstacle(circle((0, 0), 1), c=-0.5)
    assert not still.moving and isinstance(still.field, GuidingField)
    # the primitive's moving() is a moving obstacle too, here the same as Simulation III's
    primitive = Obstacle(ellipse((-5, 0), (2, 1)).moving((0.5, 0)), c=-0.72, k=1.0, l=10.0)
    assert primitive.moving
    points = np.random.default_rng(5).uniform(-6.0, 2.0, size=(50, 2))
    for t in (0.0, 3.0):
        assert_allclose(primitive.field(points, t), obstacle.field(points, t), rtol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_l_is_ignored_for_a_static_obstacle(backend: str) -> None:
    path = circle((0, 0), 2)
    a = CompositeField(path, [Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72, l=1.0)])
    b = CompositeField(path, [Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)), c=-0.72, l=25.0)])
    points = np.random.default_rng(2).uniform(-3, 3, size=(200, 2))
    points = points[~a.singular(points)]
    assert_array_equal(a(points, backend=backend), b(points, backend=backend))
    assert_array_equal(a.jacobian(points, backend=backend), b.jacobian(points, backend=backend))
    # l is not a kernel parameter of a static obstacle
    assert kernel_source(a)[0] == kernel_source(b)[0]
    assert_array_equal(a.compiled.params, b.compiled.params)


# -- validation -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("l", "rule"),
    [
        (0.0, "positive"),
        (-10.0, "positive"),
        (math.nan, "a finite real number"),
        (math.inf, "a finite real number"),
        ("ten", "a real number"),
        (None, "a real number"),
    ],
)
def test_l_must_be_positive(l: object, rule: str) -> None:  # noqa: E741
    for reactive in (SIM3_REACTIVE, circle((0, 0), 1)):  # validated for static obstacles too
        with pytest.raises(ParameterError, match=f"^l: must be {rule}; got") as error:
            Obstacle(reactive, c=-0.5, l=l)  # type: ignore[arg-type]
        assert error.value.name == "l"


def test_dt_error_validation() -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle(SIM3_REACTIVE, c=-0.72, dt_error=3)  # type: ignore[arg-type]
    assert error.value.name == "dt_error"
    assert (
        str(error.value) == "dt_error: must be None, an implicit function or a formula in x, y and t; got 3"
    )
    with pytest.raises(ParameterError, match=r"^dt_error: must be None, an implicit function"):
        Obstacle(SIM3_REACTIVE, c=-0.72, dt_error=lambda x, y, t: 0.1)  # type: ignore[arg-type]
    with pytest.raises(ParameterError) as error:
        Obstacle(SIM3_REACTIVE, c=-0.72, dt_error=Implicit("x + y + z"))
    assert str(error.value) == "dt_error: must be a function of the obstacle's dimension 2; got 3"
    with pytest.raises(ExpressionError):
        Obstacle(SIM3_REACTIVE, c=-0.72, dt_error="0.1*sin(3*t) + z")
    with pytest.raises(ExpressionError):
        Obstacle(SIM3_REACTIVE, c=-0.72, dt_error="__import__('os')")
    # a static obstacle has no ϖ for ρ to perturb
    with pytest.raises(ParameterError) as error:
        Obstacle(circle((0, 0), 1), c=-0.5, dt_error="0.1*sin(t)")
    assert error.value.name == "dt_error"
    assert str(error.value) == (
        "dt_error: must be None for a static obstacle (ρ perturbs ∂φ/∂t in the term ϖ, which only a moving "
        "obstacle, whose φ depends on t, has); got '0.1*sin(t)'"
    )


def test_normalized_validation_message() -> None:
    for value in (1, "yes", 0.0):
        with pytest.raises(ParameterError) as error:
            CompositeField(sinusoid(), [sim3_obstacle()], normalized=value)  # type: ignore[arg-type]
        assert str(error.value) == (
            f"normalized: must be True or False (or None: False when an obstacle moves, True otherwise); "
            f"got {value!r}"
        )


def test_the_sign_convention_is_checked_at_time_zero() -> None:
    # at t = 0 the ellipse is centred at (−5, 0): min φ = −1 there
    with pytest.raises(ParameterError, match=r"lowest φ found is -1 at \[-5.0, 0.0\]"):
        Obstacle(SIM3_REACTIVE, c=-1.2)
    with pytest.raises(ParameterError, match="negate it") as error:
        Obstacle("1 - (x + 5 - 0.5*t)**2/4 - y**2", c=-0.5)
    assert error.value.name == "reactive"


class _WithoutSecondTimeDerivative(DelegatingImplicit):
    """An implicit function whose hand-written kernel part has no ``_tt`` function."""

    def kernel_part(self) -> KernelPart:
        part = self.phi.kernel_part()
        source = part.source[: part.source.index(f"@_jit\ndef {part.name}_tt(")]
        return KernelPart(part.name, source, part.params)


def test_a_moving_kernel_part_needs_the_second_time_derivative() -> None:
    moving = Obstacle(_WithoutSecondTimeDerivative(Implicit(SIM3_REACTIVE)), c=-0.72)
    with pytest.raises(ParameterError) as error:
        kernel_source(CompositeField(sinusoid(), [moving]))
    assert error.value.name == "obstacles[0].reactive"
    assert re.match(
        r"obstacles\[0\]\.reactive: must be a function whose kernel part defines imp_[0-9a-f]{16}_tt "
        r"\(∂²φ/∂t², needed for a time-varying φ\); got 'imp_[0-9a-f]{16}'",
        str(error.value),
    )
    # a static function may leave it out
    still = Obstacle(_WithoutSecondTimeDerivative(ellipse((0.0, -2.0), (1.0, 0.5))), c=-0.72)
    field = CompositeField(circle((0, 0), 2), [still])
    assert_allclose(field([[1.0, -1.5]]), field([[1.0, -1.5]], backend="numpy"), rtol=1e-12)


# -- numbers are kernel parameters, for moving obstacles too --------------------------------------------


def moving_scenario(numbers: int) -> CompositeField:
    """Two moving scenarios of one structure: the Simulation III ellipse with an error term, and a
    moving rotated ellipse; every number differs between ``numbers = 0`` and ``1``."""
    if numbers == 0:
        first = Obstacle(Implicit(SIM3_REACTIVE), c=-0.72, k=1.0, l=10.0, dt_error="0.2*sin(3*t)")
        second = Obstacle(ellipse((3.0, 0.0), (1.0, 0.5)).moving((-0.3, 0.0)), c=-0.5, l=2.0)
        return CompositeField(sinusoid(), [first, second])
    first = Obstacle(
        Implicit("(x + 4 - 0.3*t)**2/2.25 + y**2 - 1.2"),
        c=-0.9,
        k=0.6,
        direction=-1,
        l=4.0,
        dt_error="0.1*sin(2*t)",
    )
    second = Obstacle(ellipse((2.5, 0.2), (0.8, 0.6), angle=0.3).moving((-0.2, 0.05)), c=-0.4, k=1.4, l=0.5)
    return CompositeField(
        sinusoid(1.2, 0.9, 0.1, -0.2), [first, second], k=1.3, direction=-1, l1=0.2, l2=0.05
    )


def exercise(field: CompositeField) -> tuple[np.ndarray, ...]:
    small = np.random.default_rng(11).uniform([-7.0, -2.5], [5.0, 2.5], size=(200, 2))
    large = np.random.default_rng(12).uniform([-7.0, -2.5], [5.0, 2.5], size=(THREADED + 10, 2))
    t = 1.5
    values = field(small, t, on_singular="zero")
    jac = field.jacobian(small, t, on_singular="zero")
    dt = field.time_derivative(small, t, on_singular="zero")
    field.time_derivative(large, t, on_singular="zero")  # the parallel loop of the new kind
    field.at((1.0, -1.0), t)
    field.derivatives_at((1.0, -1.0), t)
    return values, jac, dt


def test_moving_scenarios_of_one_structure_share_their_kernels() -> None:
    first, second = moving_scenario(0), moving_scenario(1)
    assert first.obstacles[0].reactive.template == second.obstacles[0].reactive.template
    exercise(first)
    module = first.compiled.module
    names = [f"{m}_loop" for m in ("field", "jacobian", "derivatives")]
    names += ["point_field", "point_jacobian", "point_derivatives"]
    signatures = {name: len(getattr(module, name).signatures) for name in names}
    info = cache_info()
    values, jac, dt = exercise(second)
    assert second.compiled.module is module
    after = cache_info()
    assert (after["written"], after["imported"]) == (info["written"], info["imported"])
    assert {name: len(getattr(module, name).signatures) for name in names} == signatures
    # the shared module computes the second scenario with its own numbers
    small = np.random.default_rng(11).uniform([-7.0, -2.5], [5.0, 2.5], size=(200, 2))
    assert_agree(values, second(small, 1.5, backend="numpy", on_singular="zero"))
    assert_agree(jac, second.jacobian(small, 1.5, backend="numpy", on_singular="zero"))
    assert_agree(dt, second.time_derivative(small, 1.5, backend="numpy", on_singular="zero"))
    assert not np.allclose(values, first(small, 1.5, on_singular="zero"))


def test_kernel_source_of_a_moving_obstacle() -> None:
    source, layout = kernel_source(moving_scenario(0))
    assert kernel_source(moving_scenario(1))[0] == source
    for number in ("0.72", "0.5", "10.0", "0.2"):
        assert not re.search(rf"(?<![\d.]){re.escape(number)}(?!\d)", source), number
    # per moving obstacle: c, k, γ, l, its numbers, then the numbers of ρ
    field = moving_scenario(0)
    for obstacle, offset, error_offset in zip(
        field.obstacles, layout.obstacle_offsets, layout.error_offsets, strict=True
    ):
        assert layout.params[offset : offset + 4].tolist() == [
            obstacle.c,
            obstacle.k,
            obstacle.direction,
            obstacle.l,
        ]
        numbers = obstacle.reactive.params
        assert layout.params[offset + 4 : offset + 4 + len(numbers)].tolist() == list(numbers)
        if obstacle.dt_error is None:
            assert error_offset is None
        else:
            assert layout.params[error_offset : error_offset + 2].tolist() == list(obstacle.dt_error.params)
    # a moving obstacle is another structure than a static one, and an error term another again
    still = CompositeField(sinusoid(), [Obstacle(ellipse((-5.0, 0.0), (2.0, 1.0)), c=-0.72)])
    moving = CompositeField(
        sinusoid(), [Obstacle(ellipse((-5.0, 0.0), (2.0, 1.0)).moving((0.5, 0.0)), c=-0.72)]
    )
    perturbed = CompositeField(
        sinusoid(), [Obstacle(ellipse((-5.0, 0.0), (2.0, 1.0)).moving((0.5, 0.0)), c=-0.72, dt_error="0.1")]
    )
    sources = {kernel_source(f)[0] for f in (still, moving, perturbed)}
    assert len(sources) == 3

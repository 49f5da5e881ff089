"""The baselines in the compiled batch simulator (gvfield.baselines.kernels): the generated velocity and
Jacobian equal the NumPy reference (where constraints are active, inside the APF's influence, in the
blend's decay zone; first-order distances, every speed; ℝ³ and a moving obstacle), simulate_batch agrees
with simulate on Simulation I (statuses, final states, figures), one compiled module per structure, the
unicycle and the controller.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from helpers import sim
from numpy.testing import assert_allclose

import gvfield as gv
from gvfield.baselines import BarrierFilter, PotentialFieldFollower, WeightedBlend, solve_qp
from gvfield.baselines.kernels import kernel_source
from gvfield.batch.loops import batch_module
from gvfield.kernels import library
from gvfield.kernels.cache import cache_info
from gvfield.model.hybrid import COMPOSITE
from gvfield.paper import simulation3, simulation4
from gvfield.simulation.laws import unicycle_turn_rate

TIGHT = {"rtol": 1e-11, "atol": 1e-13}
#: The APF's trajectories stall within 15 s when a speed below 10⁻⁴ for 3 s counts (both simulators).
STALL = {"stall_speed": 1e-4, "stall_time": 3.0}

MAKERS = {
    "apf": lambda f: PotentialFieldFollower(f),
    "apf-first-order-raw": lambda f: PotentialFieldFollower(
        f, eta=0.1, rho0=1.0, distance="first_order", speed="raw"
    ),
    "cbf": lambda f: BarrierFilter(f),
    "cbf-unnormalized-raw-margin": lambda f: BarrierFilter(
        f, alpha=3.0, speed="raw", normalized=False, margin=0.01
    ),
    "blend": lambda f: WeightedBlend(f),
    "blend-first-order-unit": lambda f: WeightedBlend(f, decay=0.3, distance="first_order", speed="unit"),
}


@cache
def points() -> np.ndarray:
    """1500 points of [−4, 4]² (serial kernel loops), away from the circle's centre where χ̂_P is undefined."""
    grid = np.random.default_rng(3).uniform(-4.0, 4.0, (1600, 2))
    return grid[np.linalg.norm(grid, axis=-1) > 0.05][:1500]


def clearances(field: gv.CompositeField, p: np.ndarray, t: float = 0.0) -> np.ndarray:
    """φᵢ − cᵢ at points ``(N, n)``, ``(N, m)``."""
    return np.stack([o.reactive.value(p, t) - o.c for o in field.obstacles], axis=-1)


def assert_same(compiled: np.ndarray, reference: np.ndarray, tol: float = 1e-12) -> None:
    """Equal to ``tol`` relative to max(1, |reference|), NaN (undefined) at the same points."""
    assert np.array_equal(np.isnan(compiled), np.isnan(reference))
    finite = ~np.isnan(reference)
    error = np.abs(compiled[finite] - reference[finite]) / np.maximum(1.0, np.abs(reference[finite]))
    assert error.max(initial=0.0) <= tol


def special_points(name: str, field: gv.CompositeField, p: np.ndarray) -> np.ndarray:
    """The mask of the points where the method differs from χ̂_P: inside the APF's influence (dᵢ < ρ₀),
    an active CBF constraint (λ > 0), the blend's decay zone (0 < dᵢ < 5λ)."""
    baseline = MAKERS[name](field)
    if isinstance(baseline, BarrierFilter):
        return np.any(baseline.filter(p)[1] > 0.0, axis=-1)
    d = clearances(field, p)
    if baseline.distance == "first_order":
        d = d / np.stack([np.linalg.norm(o.reactive.gradient(p), axis=-1) for o in field.obstacles], axis=-1)
    if isinstance(baseline, PotentialFieldFollower):
        return np.any(d < baseline.rho0, axis=-1)
    return np.any((d > 0.0) & (d < 5.0 * baseline.decay), axis=-1)


# -- the generated velocity equals the NumPy reference ---------------------------------------------
@pytest.mark.parametrize("name", list(MAKERS))
def test_compiled_velocity_and_jacobian_equal_the_reference(name: str) -> None:
    field, p = sim(), points()
    baseline = MAKERS[name](field)
    special = special_points(name, field, p)
    assert special.sum() >= 100  # the points where the method does something
    compiled = baseline(p, on_singular="nan", backend="compiled")
    reference = baseline(p, on_singular="nan")
    assert_same(compiled, reference)
    assert np.any(compiled[special] != baseline.composite.path_field(p[special]))
    value, jac = baseline.value_and_jacobian(p, on_singular="nan", backend="compiled")
    ref_value, ref_jac = baseline.value_and_jacobian(p, on_singular="nan")
    assert_same(value, ref_value)
    # exact to rounding; the first-order APF's central difference to the rounding of its values / 10⁻⁶
    assert_same(jac, ref_jac, 1e-12 if baseline.analytic_jacobian else 1e-8)
    # one point, as the batch loops and the controller call it
    x = p[np.flatnonzero(special)[0]]
    *out, flag = baseline.compiled.point_derivatives(*x, 0.0, baseline.compiled.params)
    assert flag == 0
    reference_all = baseline.derivatives(x, 0.0, COMPOSITE)
    assert_same(np.array(out), np.concatenate([r.ravel() for r in reference_all]), 1e-8)


def test_the_barrier_kernel_solves_corners_and_flags_what_the_reference_rejects() -> None:
    cbf = BarrierFilter(sim())
    p = points()
    _, lam = cbf.filter(p)
    corners = p[np.sum(lam > 0.0, axis=-1) == 2]  # two active constraints: the size-2 active sets
    assert len(corners) >= 5
    assert_same(cbf(corners, backend="compiled"), cbf(corners))
    # χ̂_P is undefined at the circle's centre: flagged singular, as the reference raises
    with pytest.raises(gv.SingularPointError):
        cbf(np.zeros(2), backend="compiled")
    assert not cbf(np.zeros((1, 2)), on_singular="zero", backend="compiled").any()
    with pytest.raises(gv.ParameterError, match="backend"):
        cbf(p[:1], backend="fortran")


def three_dimensional_points() -> tuple[gv.CompositeField, np.ndarray, float]:
    """Simulation IV (the RBF path in ℝ³ and a ball): points in a box and around the ball, t = 0."""
    rng = np.random.default_rng(7)
    around_ball = rng.uniform((-4.2, -1.4, -1.4), (-1.4, 1.4, 1.4), (100, 3))
    return simulation4(), np.vstack([rng.uniform(-3.0, 3.0, (100, 3)), around_ball]), 0.0


def moving_points() -> tuple[gv.CompositeField, np.ndarray, float]:
    """Simulation III (the ellipse moving along +x) at t = 4, points around it."""
    return simulation3(normalized=True), np.random.default_rng(8).uniform((-6, -3), (3, 3), (200, 2)), 4.0


@pytest.mark.parametrize(
    ("make", "scenario"),
    [
        (lambda f: WeightedBlend(f, 0.3), three_dimensional_points),  # χ_R = γ⊗(∇φ, v) − kφ∇φ in ℝ³
        (BarrierFilter, moving_points),  # ∂φ/∂t in the constraints
        (lambda f: WeightedBlend(f, 0.3), moving_points),  # χ′_R = χ_R + ϖ
    ],
    ids=["blend-3d", "cbf-moving", "blend-moving"],
)
def test_compiled_in_three_dimensions_and_with_a_moving_obstacle(make, scenario) -> None:
    field, p, t = scenario()
    baseline, n = make(field), field.dim
    near = np.any(clearances(field, p, t) < 1.0, axis=-1)
    assert near.sum() >= 20
    compiled = baseline.compiled
    # (χ, ∂χ/∂ξ, ∂χ/∂t) at one point, as the cars' batch loops call it (∂χ/∂t: the reference's central
    # difference, 0 for static obstacles)
    ours = np.array([compiled.point_derivatives(*x, t, compiled.params)[:-1] for x in p[near]])
    reference = [baseline.derivatives(x, t, COMPOSITE) for x in p[near]]
    assert_same(ours[:, :n], np.array([r[0] for r in reference]))
    assert_same(ours[:, n : n + n * n], np.array([r[1].ravel() for r in reference]), 1e-11)
    assert_same(ours[:, n + n * n :], np.array([r[2] for r in reference]), 1e-7)
    assert np.any(ours[:, n + n * n :] != 0.0) == baseline.moving


def kernel_qp(u_ref: np.ndarray, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kernel library's ``qp_solve`` at each point: (u ``(N, n)``, λ ``(N, m)``)."""
    count, m, n = A.shape
    b_at, ref_at, u_at, lam_at = library.qp_offsets(m, n)[:4]
    u, lam = np.empty((count, n)), np.empty((count, m))
    for i in range(count):
        w = np.empty(library.qp_size(m, n))
        w[: m * n], w[b_at : b_at + m], w[ref_at : ref_at + n] = A[i].ravel(), b[i], u_ref[i]
        assert library.qp_solve(w, m, n) == np.sum(w[lam_at : lam_at + m] > 0.0)
        u[i], lam[i] = w[u_at : u_at + n], w[lam_at : lam_at + m]
    return u, lam


@pytest.mark.parametrize(("n", "m"), [(2, 1), (2, 6), (3, 4), (4, 5)])
def test_the_kernel_qp_is_the_reference_qp(n: int, m: int) -> None:
    rng = np.random.default_rng(n * 10 + m)
    u_ref, A, x0 = rng.normal(size=(400, n)), rng.normal(size=(400, m, n)), rng.normal(size=(400, n))
    b = np.einsum("nmj,nj->nm", A, x0) - rng.exponential(size=(400, m))  # feasible
    u, lam = kernel_qp(u_ref, A, b)
    reference = solve_qp(u_ref, A, b)
    assert_same(u, reference[0])
    assert_same(lam, reference[1], 1e-11)
    assert np.sum(np.any(lam > 0, axis=-1)) > 100 and (m == 1 or np.sum(np.sum(lam > 0, axis=-1) > 1) > 10)
    # infeasible constraints: the same set of smallest residual (ill-conditioned: agreement to 10⁻⁶)
    b = rng.normal(scale=2.0, size=(400, m))
    u, lam = kernel_qp(u_ref, A, b)
    reference = solve_qp(u_ref, A, b)
    assert np.array_equal(lam > 0, reference[1] > 0)
    assert_same(u, reference[0], 1e-6)


# -- simulate_batch against simulate on Simulation I ------------------------------------------------
@pytest.mark.parametrize(
    ("make", "starts", "t_final"),
    [
        (PotentialFieldFollower, [(1.0, -1.0), (2.0, 2.0), (-1.0, 1.0)], 15.0),
        (BarrierFilter, [(1.0, -1.0), (2.0, 2.0), (-3.0, 1.5)], 10.0),
        (WeightedBlend, [(1.0, -1.0), (2.0, 2.0), (-3.0, 1.5)], 10.0),
    ],
    ids=["apf", "cbf", "blend"],
)
def test_batch_agrees_with_simulate_on_simulation1(make, starts, t_final) -> None:
    baseline = make(sim())
    batch = gv.simulate_batch(baseline, starts, t_final, dt=1e-3, **STALL)
    for i, start in enumerate(starts):
        reference = gv.simulate(baseline, start, t_final, **STALL, **TIGHT)
        assert batch.status[i] == reference.status
        # a stalled batch trajectory stops where its speed fell below 10⁻⁴ for 3 s, simulate runs on
        tol = 1e-4 if reference.status == "stalled" else 1e-6
        assert_allclose(batch.final_states[i], reference.final_state, atol=tol)
        assert batch.final_path_error[i] == pytest.approx(reference.metrics.final_path_error, abs=tol)
        assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
        if reference.status != "stalled":
            assert_allclose(batch.time_in_reactive[i], reference.metrics.time_in_reactive, atol=0.02)
    if make is PotentialFieldFollower:  # the local minimum in front of the rotated ellipse
        assert list(batch.status) == ["stalled", "stalled", "completed"]
        assert_allclose(batch.final_states[0], (2.280, -0.284), atol=2e-3)
        assert batch.stalled[:2].all() and batch.t_stop[1] < 10.0
    else:
        assert list(batch.status) == ["completed"] * 3
    assert not batch.entered_repulsive.any()
    assert (batch.switches == 0).all() and np.isinf(batch.min_dwell_time).all()


def test_the_barrier_filter_never_enters_a_repulsive_area_from_outside_in_the_batch() -> None:
    field = sim()
    starts = np.random.default_rng(1).uniform(-4.0, 4.0, (600, 2))
    starts = starts[np.all(clearances(field, starts) > 0.0, axis=-1)][:400]
    batch = gv.simulate_batch(BarrierFilter(field), starts, 10.0, dt=2e-3)
    assert not batch.entered_repulsive.any()
    assert batch.min_clearance.min() > 0.0
    assert set(batch.status) <= {"completed", "stalled"}
    # the same starts on the APF: its stalls in front of the obstacles centred on the path
    apf = gv.simulate_batch(PotentialFieldFollower(field), starts, 10.0, dt=2e-3, **STALL)
    assert apf.counts()["stalled"] > 20


# -- one compiled module per structure ---------------------------------------------------------------
def shifted_simulation1() -> gv.CompositeField:
    """Simulation I's structure (a circle, five rotated ellipses and a Cassini oval) with other numbers."""
    boundaries = [
        (gv.ellipse((0.3, -2.2), (1.2, 0.4), angle=0.1), -0.5),
        (gv.ellipse((2.5, 0.5), (0.9, 0.6), angle=-math.pi / 3), -0.6),
        (gv.ellipse((-2.8, 0.3), (0.4, 1.1)), -0.3),
        (gv.ellipse((-1.2, -0.2), (0.6, 0.8), angle=0.5), -0.25),
        (gv.cassini((1.0, 2.2), (-0.7, 2.1), 1.1), -0.4),
    ]
    obstacles = [
        gv.Obstacle(phi, c=c, k=0.5 + 0.3 * j, direction=(-1) ** j) for j, (phi, c) in enumerate(boundaries)
    ]
    return gv.CompositeField(gv.circle((0.2, -0.1), 2.3), obstacles, k=1.7, direction=-1, l1=0.07, l2=0.2)


@pytest.mark.parametrize(
    ("make", "other"),
    [
        (PotentialFieldFollower, {"eta": 0.3, "rho0": 0.25}),
        (BarrierFilter, {"alpha": 10.0, "margin": 1e-6}),
        (WeightedBlend, {"decay": 0.03}),
    ],
    ids=["apf", "cbf", "blend"],
)
def test_a_second_scenario_of_the_structure_reuses_the_kernels(make, other) -> None:
    first = make(sim())
    starts = [(1.0, -1.0), (-3.0, 1.5)]
    car = gv.Unicycle(speed=1.0, k_theta=3.0)
    gv.simulate_batch(first, starts, 0.1)
    gv.simulate_batch(first, [(*s, 0.0) for s in starts], 0.1, robot=car)
    info = cache_info()
    # other centres, axes, levels, gains, directions and baseline parameters: the same structure
    second = make(shifted_simulation1(), **other)
    assert kernel_source(second)[0] == kernel_source(first)[0]
    assert second.compiled.module is first.compiled.module
    assert not np.array_equal(second.compiled.params, first.compiled.params)
    batch = gv.simulate_batch(second, starts, 2.0, dt=2e-3)
    cars = gv.simulate_batch(second, [(*s, 0.0) for s in starts], 2.0, dt=2e-3, robot=car)
    after = cache_info()
    assert (after["written"], after["imported"]) == (info["written"], info["imported"])  # nothing compiled
    assert after["reused"] >= info["reused"] + 3  # the baseline's module, the batch and the car modules
    assert batch.final_states.shape == (2, 2) and cars.final_states.shape == (2, 3)
    loops = batch_module(second.composite, second.compiled)[0].loop
    assert len(loops.signatures) == 1  # one machine code for both scenarios
    # the shared module evaluates each scenario with its own numbers
    p = points()[:300]
    assert_same(second(p, on_singular="nan", backend="compiled"), second(p, on_singular="nan"))
    reference = gv.simulate(second, starts[0], 2.0, **TIGHT)
    assert_allclose(batch.final_states[0], reference.final_state, atol=1e-6)


# -- cars and the controller ---------------------------------------------------------------------------
def test_unicycle_batch_on_the_baselines() -> None:
    field, car = sim(), gv.Unicycle(speed=1.0, k_theta=3.0)
    runs = {
        "blend": (WeightedBlend(field), (1.0, -1.0, 0.0), 4.0),
        "apf": (PotentialFieldFollower(field), (1.0, -1.0, 0.0), 3.0),
        "cbf": (BarrierFilter(field), (1.0, -1.0, 0.0), 3.0),
    }
    for name, (baseline, start, t_final) in runs.items():
        batch = gv.simulate_batch(baseline, [start], t_final, dt=1e-3, robot=car)
        reference = gv.simulate(baseline, start, t_final, robot=car)
        assert batch.status[0] == reference.status, name
        if name == "blend":  # it goes round
            assert batch.status[0] == "completed"
            assert_allclose(batch.final_states[0], reference.final_state, atol=1e-6)
        elif name == "apf":  # the heading is undefined at the local minimum: both stop there
            assert batch.status[0] == "reached_singular_set"
            assert_allclose(batch.final_states[0, :2], (2.28, -0.284), atol=2e-2)
        else:  # a car lags the filtered heading and cuts into the rotated ellipse's repulsive area
            assert batch.status[0] == "entered_repulsive_area" and batch.entered_repulsive[0]
            assert batch.t_stop[0] == pytest.approx(reference.t[-1], abs=1e-2)


def test_controller_on_the_baselines() -> None:
    field, x = sim(), np.array([1.9, -0.6])
    robot = gv.Unicycle(speed=1.0, k_theta=3.0)
    for make in (PotentialFieldFollower, BarrierFilter, WeightedBlend):
        baseline = make(field)
        assert_same(gv.Controller(baseline)(x, 0.0), baseline(x))
        value, jac, dt = baseline.derivatives(x, 0.0, COMPOSITE)
        theta = 0.3
        expected = unicycle_turn_rate(*value, *jac.ravel(), *dt, theta, robot.speed, robot.k_theta, math.inf)
        assert gv.Controller(baseline, robot)((*x, theta), 0.0) == pytest.approx(expected, rel=1e-9)
    with pytest.raises(gv.SingularPointError, match="undefined"):
        gv.Controller(BarrierFilter(field))((0.0, 0.0), 0.0)

"""The baselines of issue 7 (gvfield.baselines): the APF path follower, the CBF safety filter, the weighted
blend — their formulas at points by hand, the far field, the Jacobians, the exact QP (KKT, SLSQP), the CBF
deadlock, simulations of the paper's Simulation I (single integrator and unicycle), ℝ³, moving obstacles,
and every validation message.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from helpers import central_jacobian, sim
from numpy.testing import assert_allclose
from scipy.optimize import minimize

import gvfield as gv
from gvfield.baselines import BASELINES, BarrierFilter, PotentialFieldFollower, WeightedBlend, solve_qp
from gvfield.model.guiding import normalize
from gvfield.model.hybrid import COMPOSITE, HybridField, Mode
from gvfield.paper import SIMULATION1_STARTS, simulation3, simulation4
from gvfield.simulation.simulator import STATUSES

E = np.array([[0.0, -1.0], [1.0, 0.0]])
FAST = {"rtol": 1e-6, "atol": 1e-9}  # the simulations below: loose tolerances, fast


@cache
def one_ellipse() -> gv.CompositeField:
    """The circle x² + y² = 4 and Simulation I's ellipse at (0, −2) (semi-axes 1, 0.5), c = −0.72."""
    return gv.CompositeField(gv.circle((0, 0), 2), [gv.Obstacle(gv.ellipse((0, -2), (1, 0.5)), c=-0.72)])


@cache
def head_on(k: float) -> gv.CompositeField:
    """The line y = 0 travelled along +x (χ_P = (1, −ky)) and the circle of radius 2 at (3, 0), c = −1:
    a repulsive disc of radius r = √3 centred on the path."""
    return gv.CompositeField(gv.line((0, 0), (1, 0)), [gv.Obstacle(gv.circle((3, 0), 2), c=-1.0)], k=k)


# -- hand computations at one point -----------------------------------------------------------------
POINT = np.array([0.3, -1.55])  # in the mixed area of the ellipse: φ₁ = −0.1, d = φ₁ − c = 0.62


def hand_terms(x: np.ndarray) -> dict:
    """χ_P of the circle and φ₁, ∇φ₁, ∇²φ₁, χ_R of the ellipse at x, written out."""
    phi, grad = x @ x - 4.0, 2.0 * x
    phi1 = x[0] ** 2 + (x[1] + 2.0) ** 2 / 0.25 - 1.0
    grad1, hess1 = np.array([2.0 * x[0], 8.0 * (x[1] + 2.0)]), np.diag([2.0, 8.0])
    chi_p = E @ grad - phi * grad
    chi_r = E @ grad1 - phi1 * grad1
    return {
        "unit_p": chi_p / np.linalg.norm(chi_p),
        "unit_r": chi_r / np.linalg.norm(chi_r),
        "d": phi1 + 0.72,
        "grad1": grad1,
        "hess1": hess1,
    }


def test_potential_field_by_hand() -> None:
    h = hand_terms(POINT)
    apf = PotentialFieldFollower(one_ellipse(), eta=0.05, rho0=1.0, speed="raw")
    d = h["d"]
    expected = h["unit_p"] + 0.05 * (1 / d - 1 / 1.0) / d**2 * h["grad1"]
    assert_allclose(apf(POINT), expected, rtol=1e-13)
    saturated = PotentialFieldFollower(one_ellipse(), eta=0.05, rho0=1.0)(POINT)
    assert_allclose(saturated, expected / max(1.0, np.linalg.norm(expected)), rtol=1e-13)
    # the first-order distance (φ₁ − c)/‖∇φ₁‖ and its gradient
    g = np.linalg.norm(h["grad1"])
    d1 = d / g
    grad_d = h["grad1"] / g - d * (h["hess1"] @ h["grad1"]) / g**3
    first = PotentialFieldFollower(one_ellipse(), eta=0.01, rho0=0.5, speed="raw", distance="first_order")
    assert_allclose(first(POINT), h["unit_p"] + 0.01 * (1 / d1 - 2.0) / d1**2 * grad_d, rtol=1e-13)


def test_barrier_filter_by_hand_one_active_constraint() -> None:
    h = hand_terms(POINT)
    a, b, u_ref = h["grad1"], -1.0 * h["d"], h["unit_p"]
    assert a @ u_ref < b  # χ̂_P breaks the barrier condition here
    expected = u_ref + a * (b - a @ u_ref) / (a @ a)
    cbf = BarrierFilter(one_ellipse(), alpha=1.0, speed="raw")
    assert_allclose(cbf(POINT), expected, rtol=1e-13)
    u, lam = cbf.filter(POINT)
    assert_allclose(u, expected, rtol=1e-13)
    assert_allclose(lam, [(b - a @ u_ref) / (a @ a)], rtol=1e-13)
    assert_allclose(a @ u, b, rtol=1e-12)  # active: ḣ = −αh exactly
    kept = BarrierFilter(one_ellipse(), alpha=1.0, speed="raw", margin=0.1)(POINT)  # h = φ₁ − c − 0.1
    assert_allclose(a @ kept, -(h["d"] - 0.1), rtol=1e-12)


def test_weighted_blend_by_hand() -> None:
    h = hand_terms(POINT)
    w = math.exp(-h["d"] / 0.3)
    expected = (1 - w) * h["unit_p"] + w * h["unit_r"]
    assert_allclose(WeightedBlend(one_ellipse(), decay=0.3, speed="raw")(POINT), expected, rtol=1e-13)
    assert_allclose(
        WeightedBlend(one_ellipse(), decay=0.3, speed="unit")(POINT), expected / np.linalg.norm(expected)
    )
    inside = np.array([0.2, -2.0])  # in the ellipse's repulsive area: w = 1, only χ̂_R counts
    chi_r = hand_terms(inside)
    assert_allclose(WeightedBlend(one_ellipse(), speed="raw")(inside), chi_r["unit_r"], atol=1e-15)


def test_blend_sums_the_reactive_fields_with_their_own_weights() -> None:
    field = sim()
    blend = WeightedBlend(field, decay=0.5, speed="raw", normalized=False)
    x = np.array([-2.0, 0.1])  # between the two ellipses of the narrow passage
    w = np.array([math.exp(-max(o.reactive.value(x) - o.c, 0.0) / 0.5) for o in field.obstacles])
    expected = np.prod(1 - w) * field.path_field(x) + sum(
        wi * o.field(x) for wi, o in zip(w, field.obstacles, strict=True)
    )
    assert_allclose(blend(x), expected, rtol=1e-12)


# -- the far field, the Jacobians -------------------------------------------------------------------
def test_far_from_every_obstacle_each_baseline_is_the_normalized_path_field() -> None:
    field = sim()
    xs, ys = np.meshgrid(np.linspace(-6, 6, 61), np.linspace(-6, 6, 61))
    grid = np.stack([xs, ys], axis=-1).reshape(-1, 2)
    grid = grid[np.linalg.norm(grid, axis=-1) > 0.1]  # not the path's critical point, where χ̂_P is undefined
    clear = np.all([o.reactive.value(grid) - o.c > 40 * 0.1 for o in field.obstacles], axis=0)
    cbf = BarrierFilter(field)
    _, lam = cbf.filter(grid)
    far = grid[clear & np.all(lam == 0.0, axis=-1)]
    assert len(far) > 500
    expected, _, _ = normalize(field.path_field(far))
    for baseline in (PotentialFieldFollower(field), cbf, WeightedBlend(field)):
        assert np.array_equal(baseline(far), expected), type(baseline).__name__
        point = far[7]  # one point: the compiled path, the same field to rounding
        assert_allclose(baseline.vector(point, 0.0, COMPOSITE), expected[7], rtol=1e-14)
    # where only the CBF's constraints are all inactive, it is χ̂_P there too
    inactive = np.all(lam == 0.0, axis=-1) & (field.regions(grid).kind == 0)
    loose = grid[inactive & (np.abs(grid) < 3).all(axis=-1)]
    assert np.array_equal(cbf(loose), normalize(field.path_field(loose))[0])


@pytest.mark.parametrize(
    "make",
    [
        lambda f: PotentialFieldFollower(f),
        lambda f: PotentialFieldFollower(f, distance="first_order"),
        lambda f: BarrierFilter(f),
        lambda f: BarrierFilter(f, alpha=3.0, speed="raw", normalized=False),
        lambda f: WeightedBlend(f),
        lambda f: WeightedBlend(f, decay=0.3, distance="first_order", speed="unit"),
    ],
    ids=["apf", "apf-first-order", "cbf", "cbf-raw", "blend", "blend-first-order"],
)
def test_jacobian_against_central_differences(make) -> None:
    baseline = make(sim())
    points = np.random.default_rng(5).uniform(-3.5, 3.5, (400, 2))
    points = points[np.linalg.norm(points, axis=-1) > 0.2]  # away from the path's critical point
    _, jac = baseline.value_and_jacobian(points)
    numeric = central_jacobian(lambda p: baseline(p), points, h=1e-6)
    error = np.abs(jac - numeric).max(axis=(1, 2)) / (1.0 + np.abs(jac).max(axis=(1, 2)))
    # exact but at the kinks (an active set or ‖v‖ = 1 changing within a step of the difference)
    assert np.quantile(error, 0.97) < 1e-6 and np.median(error) < 1e-8
    one = points[3]
    assert_allclose(baseline.jacobian(one, 0.0, COMPOSITE), jac[3], rtol=1e-9, atol=1e-12)


# -- the exact QP -----------------------------------------------------------------------------------
@pytest.mark.parametrize(("n", "m"), [(2, 1), (2, 6), (3, 4), (4, 5)])
def test_qp_satisfies_kkt_and_matches_slsqp(n: int, m: int) -> None:
    rng = np.random.default_rng(n * 10 + m)
    count = 2000
    u_ref, A, x0 = rng.normal(size=(count, n)), rng.normal(size=(count, m, n)), rng.normal(size=(count, n))
    b = np.einsum("nmj,nj->nm", A, x0) - rng.exponential(size=(count, m))  # x0 is feasible
    u, lam = solve_qp(u_ref, A, b)
    slack = np.einsum("nmj,nj->nm", A, u) - b
    assert slack.min() > -1e-12  # primal feasibility
    assert lam.min() >= 0.0  # dual feasibility
    assert np.abs(lam * slack).max() < 1e-12  # complementary slackness
    assert_allclose(u, u_ref + np.einsum("nmj,nm->nj", A, lam), atol=1e-14)  # stationarity
    assert np.any(lam > 0)
    compared = 0
    for i in range(40):
        result = minimize(
            lambda x, i=i: np.sum((x - u_ref[i]) ** 2),
            x0[i],
            jac=lambda x, i=i: 2 * (x - u_ref[i]),
            constraints=[{"type": "ineq", "fun": lambda x, i=i: A[i] @ x - b[i], "jac": lambda x, i=i: A[i]}],
            method="SLSQP",
            options={"ftol": 1e-15, "maxiter": 500},
        )
        if result.success:  # SLSQP's line search sometimes gives up; where it converges it agrees
            assert_allclose(u[i], result.x, atol=1e-7)
            compared += 1
    assert compared >= 20


def test_qp_feasible_reference_is_kept_and_infeasible_constraints_give_the_closest_set() -> None:
    u_ref = np.array([[0.3, 0.1]])
    A = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    u, lam = solve_qp(u_ref, A, np.array([[0.0, 0.0]]))
    assert np.array_equal(u, u_ref) and not lam.any()
    # x ≥ 1 and −x ≥ 1 cannot both hold: no KKT point; a finite answer of smallest residual
    u, lam = solve_qp(u_ref, np.array([[[1.0, 0.0], [-1.0, 0.0]]]), np.array([[1.0, 1.0]]))
    assert np.all(np.isfinite(u)) and lam.min() >= 0.0


# -- the CBF deadlock -------------------------------------------------------------------------------
def test_barrier_filter_has_a_stable_zero_in_front_of_a_centred_obstacle() -> None:
    r = math.sqrt(3.0)
    front = np.array([3.0 - r, 0.0])  # on the repulsive boundary, where χ̂_P = (1, 0) ∥ −∇h
    for k in (1.0, 2.0):  # k_p r = 1.73, 3.46 > 1
        value, jac = BarrierFilter(head_on(k), alpha=1.0, speed="raw").value_and_jacobian(front)
        assert_allclose(value, 0.0, atol=1e-15)
        eigenvalues = np.linalg.eigvals(jac)
        assert np.all(eigenvalues.real < 0)
        assert_allclose(
            sorted(eigenvalues.real), sorted([-1.0, (1 - k * r) / r]), rtol=1e-9
        )  # −α, (1 − k_p r)/r
    # with a weak pull to the path (k_p r < 1) the same zero is a saddle: trajectories slide past it
    weak = BarrierFilter(head_on(0.5), speed="raw").value_and_jacobian(front)[1]
    assert np.linalg.eigvals(weak).real.max() > 0
    # a trajectory near the path stops there (default speed: saturated at 1), and stays safe — but as
    # the zero is on the boundary, hᵢ → 0 like e^{−αt}: after ~20 s it is at the integration error and a
    # numerical trajectory can cross, so the stall is detected early (speed below 10⁻³ for 3 s)
    run = gv.simulate(BarrierFilter(head_on(2.0)), (0.0, 0.3), 15.0, stall_speed=1e-3, stall_time=3.0, **FAST)
    assert run.status == "stalled"
    assert_allclose(run.final_state, front, atol=1e-4)
    assert not run.metrics.entered_repulsive
    # at unit speed the deadlock is a point where the field is undefined
    with pytest.raises(gv.SingularPointError, match="deadlock"):
        BarrierFilter(head_on(1.0), speed="unit")(front)


# -- simulations of the paper's Simulation I --------------------------------------------------------
@cache
def simulation1_runs(name: str) -> tuple:
    baseline = BASELINES[name](sim())
    return tuple(gv.simulate(baseline, x0, 12.0, **FAST) for x0 in SIMULATION1_STARTS)


def test_barrier_filter_never_enters_a_repulsive_area_from_outside() -> None:
    field = sim()
    for x0, run in zip(SIMULATION1_STARTS, simulation1_runs("barrier"), strict=True):
        assert run.status == "completed", (x0, run.message)
        assert not run.metrics.entered_repulsive
        start = [o.reactive.value(np.array(x0)) - o.c for o in field.obstacles]
        for clearance, initial in zip(run.metrics.min_clearance, start, strict=True):
            assert clearance > 0.0 or clearance >= initial  # (0.35, −2) starts inside obstacle 0: it leaves
    # it hugs the repulsive boundaries it slides along (ḣ = −αh while a constraint is active)
    assert min(min(run.metrics.min_clearance) for run in simulation1_runs("barrier")[:5]) < 1e-2


@pytest.mark.parametrize("name", ["potential", "blend"])
def test_simulation1_metrics_make_sense(name: str) -> None:
    field = sim()
    for run in simulation1_runs(name):
        assert run.status in STATUSES and run.status != "max_steps"
        m = run.metrics
        values = np.array([o.reactive.value(run.states) - o.c for o in field.obstacles]).T
        assert_allclose(m.min_clearance, values.min(axis=0), atol=1e-6)  # the samples' minimum (or lower)
        assert m.final_path_error == pytest.approx(float(abs(field.path.value(run.final_state))))
        assert all(time >= 0 for time in m.time_in_reactive) and m.switches == 0
        assert np.all(run.sigma == 1)
    runs = simulation1_runs(name)
    if name == "potential":  # the APF's local minimum next to the rotated ellipse catches most starts
        stuck = [run for run in runs if np.linalg.norm(run.final_state - (2.28, -0.284)) < 0.1]
        assert len(stuck) >= 6
        assert np.linalg.norm(PotentialFieldFollower(field)(runs[0].final_state)) < 1e-3
    else:  # the blend goes round: every trajectory turns more than half a lap around the circle in 12 s
        for run in runs:
            angle = np.unwrap(np.arctan2(run.states[:, 1], run.states[:, 0]))
            assert angle[-1] - angle[0] > 3.0


def test_unicycle_runs_on_every_baseline() -> None:
    field, car = sim(), gv.Unicycle(speed=1.0, k_theta=3.0)
    blend = gv.simulate(WeightedBlend(field), (1.0, -1.0, 0.0), 8.0, robot=car, **FAST)
    assert blend.status == "completed" and blend.states.shape[1] == 3
    assert not blend.metrics.entered_repulsive
    # the APF's local minimum: the car's heading is undefined where the field vanishes
    apf = gv.simulate(PotentialFieldFollower(field), (1.0, -1.0, 0.0), 8.0, robot=car, **FAST)
    assert apf.status == "reached_singular_set"
    assert_allclose(apf.final_state[:2], (2.28, -0.284), atol=1e-2)
    # the filter is designed for a single integrator: a car that turns at a finite rate may cut in
    cbf = gv.simulate(BarrierFilter(field), (-3.0, -2.0, 0.0), 6.0, robot=car, **FAST)
    assert cbf.status in STATUSES and cbf.t[-1] > 1.0


# -- ℝ³ and moving obstacles ------------------------------------------------------------------------
def test_baselines_in_three_dimensions() -> None:
    field = simulation4()
    points = np.random.default_rng(2).uniform(-3, 3, (50, 3))
    for baseline in (PotentialFieldFollower(field), BarrierFilter(field), WeightedBlend(field)):
        assert baseline.dim == 3 and baseline(points).shape == (50, 3)
        jac = baseline.value_and_jacobian(points)[1]
        numeric = central_jacobian(lambda p, b=baseline: b(p), points)
        error = np.abs(jac - numeric).max(axis=(1, 2)) / (1.0 + np.abs(jac).max(axis=(1, 2)))
        assert np.median(error) < 1e-7
    run = gv.simulate(BarrierFilter(field), (2.0, 1.0, 1.0), 4.0, **FAST)
    assert run.status == "completed" and run.states.shape[1] == 3 and not run.metrics.entered_repulsive


def test_moving_obstacle_enters_the_barrier_condition_and_the_time_derivative() -> None:
    field = simulation3(normalized=True)  # the ellipse (x + 5 − 0.5t)²/4 + y² − 1 moving along +x
    cbf = BarrierFilter(field, speed="raw")
    x, t = np.array([-2.4, 0.6]), 1.0
    u, lam = cbf.filter(x, t)
    phi = field.obstacles[0].reactive
    a, h, rate = phi.gradient(x, t), phi.value(x, t) - field.obstacles[0].c, phi.time_derivative(x, t)
    assert lam[0] > 0
    assert_allclose(a @ u, -1.0 * h - rate, rtol=1e-12)  # ḣ = ∇φᵀu + ∂φ/∂t = −αh
    expected = (cbf(x, t + 1e-5) - cbf(x, t - 1e-5)) / 2e-5
    assert_allclose(cbf.time_derivative(x, t, COMPOSITE), expected, rtol=1e-5)
    assert np.any(cbf.time_derivative_at(x, t) != 0)
    static = BarrierFilter(sim())
    assert np.array_equal(static.time_derivative(np.array([1.0, 1.0]), 0.0, COMPOSITE), np.zeros(2))


# -- the interface, the grids, validation ---------------------------------------------------------
def test_one_mode_hybrid_field_interface() -> None:
    field = sim()
    for cls in BASELINES.values():
        baseline = cls(field)
        assert isinstance(baseline, HybridField) and baseline.composite is field
        assert baseline.initial_mode(np.zeros(2), 0.0) == COMPOSITE and baseline.guards(COMPOSITE) == ()
        assert baseline.regions([[0.0, -2.0]]).kind.tolist() == [2]
        value, jac, dt = baseline.derivatives(np.array([1.0, -1.0]), 0.0, COMPOSITE)
        assert value.shape == (2,) and jac.shape == (2, 2) and not dt.any()
        with pytest.raises(gv.ParameterError, match="mode"):
            baseline.vector(np.zeros(2), 0.0, Mode(2, 0))
        with pytest.raises(gv.SingularPointError, match="undefined"):
            baseline(np.zeros(2))  # χ̂_P is undefined at the circle's centre
        assert np.isnan(baseline(np.zeros((1, 2)), on_singular="nan")).all()
        assert not baseline(np.zeros(2), on_singular="zero").any()
        assert baseline(np.zeros((3, 4, 2)) + 1.0).shape == (3, 4, 2)


def test_parameter_grids() -> None:
    field = sim()
    for cls in BASELINES.values():
        grid = cls.PARAMETER_GRID
        assert grid and all(3 <= len(values) <= 5 for values in grid.values())
        settings = cls.settings()
        assert len(settings) == math.prod(len(v) for v in grid.values())
        for setting in settings:
            baseline = cls(field, **setting)
            assert all(getattr(baseline, k) == v for k, v in setting.items())


@pytest.mark.parametrize(
    ("make", "name", "rule"),
    [
        (lambda f: PotentialFieldFollower(f, eta=0.0), "eta", "positive"),
        (lambda f: PotentialFieldFollower(f, rho0=float("nan")), "rho0", "finite"),
        (lambda f: PotentialFieldFollower(f, distance="euclidean"), "distance", "'level'"),
        (lambda f: BarrierFilter(f, alpha=-1.0), "alpha", "positive"),
        (lambda f: BarrierFilter(f, alpha="fast"), "alpha", "real number"),
        (lambda f: BarrierFilter(f, margin=-0.1), "margin", "non-negative"),
        (lambda f: WeightedBlend(f, decay=0), "decay", "positive"),
        (lambda f: WeightedBlend(f, normalized="yes"), "normalized", "True or False"),
        (lambda f: WeightedBlend(f, speed="max"), "speed", "'saturate'"),
        (lambda f: BarrierFilter(f.path_field), "composite", "a CompositeField"),
    ],
)
def test_bad_parameters_raise(make, name: str, rule: str) -> None:
    with pytest.raises(gv.ParameterError, match=f"^{name}: must be .*{rule}") as error:
        make(sim())
    assert error.value.name == name

"""The switching vector field (paper Section V, eqs. eqswitch and eq_jintepsilon, Fig. sigma).

Checked on the paper's Simulation II (the path x²/9 + y² = 1 through the curved square
2x⁴ + 2(y+1)⁴ − 3x²(y+1)² = 2, c = −1.5, k_r = 0.4, ε = 0.1, δ = 0.5, k_δ = 0.4): J_int on both curves,
J_int^o pointing out, the ε_o balls, the three equilibria on E (two saddles, one stable), the guards,
the perturbed field and its Jacobian; on Simulation I (a saddle only in every mixed area); and every
validation message.
"""

from __future__ import annotations

import re
from functools import cache

import numpy as np
import pytest
from helpers import central_jacobian, lifted_simulation2, newton_to_level
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from gvfield import CompositeField, Implicit, Obstacle, ParameterError, SingularPointError
from gvfield.model.hybrid import COMPOSITE, HybridField, Mode
from gvfield.model.primitives import circle, ellipse
from gvfield.paper import simulation1
from gvfield.switching import planar, spatial
from gvfield.switching.field import SwitchingField
from gvfield.switching.setup import ObstacleSwitching, geometry_module, obstacle_switching

SQUARE = "2*x**4 + 2*(y + 1)**4 - 3*x**2*(y + 1)**2 - 2"
#: Simulation I: ε below |c|/2 for the obstacles with c = −0.2, −0.23
EPS1 = (0.1, 0.1, 0.05, 0.05, 0.05)


@cache
def composite2(normalized: bool = True) -> CompositeField:
    obstacle = Obstacle(Implicit(SQUARE), c=-1.5, k=0.4)
    return CompositeField(
        Implicit("x**2/9 + y**2 - 1"), [obstacle], k=1.0, l1=0.1, l2=0.1, normalized=normalized
    )


@cache
def sim2(normalized: bool = False) -> SwitchingField:
    return SwitchingField(composite2(), epsilon=0.1, delta=0.5, k_delta=0.4, normalized=normalized)


@cache
def sim1() -> SwitchingField:
    return SwitchingField(simulation1(), epsilon=EPS1)


def square(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ of the curved square and its gradient, by hand."""
    u, v = x[..., 0], x[..., 1] + 1
    value = 2 * u**4 + 2 * v**4 - 3 * u**2 * v**2 - 2
    return value, np.stack([8 * u**3 - 6 * u * v**2, 8 * v**3 - 6 * u**2 * v], axis=-1)


def disc(centre: np.ndarray, radius: float, n: int = 4000, seed: int = 0) -> np.ndarray:
    """Uniform random points in the closed disc, and its boundary circle."""
    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.uniform(0, 1, n))
    a = rng.uniform(0, 2 * np.pi, n)
    edge = np.linspace(0, 2 * np.pi, 400)
    inner = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    rim = radius * np.stack([np.cos(edge), np.sin(edge)], axis=-1)
    return centre + np.vstack([inner, rim])


def test_it_is_a_hybrid_field() -> None:
    field = sim2()
    assert isinstance(field, HybridField)
    assert field.dim == 2 and field.composite is composite2()
    assert (field.epsilon, field.delta, field.k_delta, field.eps_o) == ((0.1,), (0.5,), (0.4,), (None,))


# -- J_int, J_int^o and the ε_o balls on Simulation II --------------------------------------------
def test_intersections_lie_on_both_curves() -> None:
    s = sim2().switching[0]
    path = composite2().path
    assert s.intersections.shape == (2, 2)
    assert_allclose(square(s.intersections)[0], 0.5, atol=1e-10)
    assert_allclose(path.value(s.intersections), 0.0, atol=1e-10)
    # the picture is symmetric under x ↦ −x
    assert_allclose(np.sort(s.intersections[:, 0]), [-1.05883754, 1.05883754], atol=1e-8)
    assert s.boundary.closed and s.boundary.contains([0.0, 0.0]) and s.delta == 0.5


def test_exits_point_outwards() -> None:
    s = sim2().switching[0]
    path_field = composite2().path_field
    chi = path_field(s.intersections)
    normals = square(s.intersections)[1]
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    cosine = np.sum(chi * normals, axis=-1) / np.linalg.norm(chi, axis=-1)
    # the path runs counter-clockwise: it enters 𝓡_δ on the left and leaves on the right
    assert s.exits.shape == (1, 2) and s.exits[0, 0] > 0
    assert cosine[s.intersections[:, 0] > 0] > 0 and cosine[s.intersections[:, 0] < 0] < 0
    assert_allclose(s.normals, normals[s.intersections[:, 0] > 0], atol=1e-12)


def test_the_eps_o_balls() -> None:
    s = sim2().switching[0]
    assert 0.0 < s.eps_o < 1.0
    for q, n in zip(s.exits, s.normals, strict=True):
        points = disc(q, s.eps_o)
        chi = composite2().path_field(points)
        assert np.all(chi @ n > 0)  # χ̂_P·N_o(q) > 0 in the whole ball
        value = square(points)[0]
        assert np.all(np.abs(value - s.level) > s.epsilon)  # the ball does not reach E^ε
        assert np.any(value < 0) and np.any(value > 0)  # it reaches into the reactive area


@cache
def raised() -> SwitchingField:
    """Simulation I with δ = 0.2 around (−2.6, 0) and (−1.4, 0), where the path misses φ = 0.2."""
    return SwitchingField(simulation1(), epsilon=EPS1, delta=(0.5, 0.5, 0.2, 0.2, 0.5))


def test_balls_of_several_exits_are_disjoint() -> None:
    # around (−1.4, 0) the circle cuts 𝓡_δ at δ = 0.39 near two tangencies: 4 points, 2 exits
    s = raised().switching[3]
    assert len(s.intersections) == 4 and len(s.exits) == 2
    both = (
        simulation1().obstacles[3].reactive.value(s.intersections),
        simulation1().path.value(s.intersections),
    )
    assert_allclose(both[0], s.delta, atol=1e-10) and assert_allclose(both[1], 0.0, atol=1e-10)
    gap = np.linalg.norm(s.exits[0] - s.exits[1])
    assert gap > 2 * s.eps_o
    for q, n in zip(s.exits, s.normals, strict=True):
        chi = simulation1().path_field(disc(q, s.eps_o))
        assert np.all(chi @ n > 0)
    with pytest.raises(ParameterError, match=r"^eps_o\[3\]: must be below half the distance"):
        SwitchingField(
            simulation1(),
            epsilon=EPS1,
            delta=(0.5, 0.5, 0.2, 0.2, 0.5),
            eps_o=(None, None, None, 0.6 * gap, None),
        )


def test_eps_o_must_keep_the_path_field_pointing_out() -> None:
    # at the exit near (−2, −0.16) the path crosses 𝓡_δ at a shallow angle
    text = "eps_o[2]: must be small enough that χ̂_P·N_o > 0 on the ball around [-1.993198, -0.164813]"
    with pytest.raises(ParameterError, match=message(text)):
        SwitchingField(simulation1(), epsilon=EPS1, eps_o=(None, None, 0.05, None, None))
    assert sim1().switching[2].eps_o < 0.05


# -- equilibria --------------------------------------------------------------------------------------
def test_simulation2_has_two_saddles_and_a_stable_equilibrium_on_E() -> None:
    s = sim2().switching[0]
    kinds = sorted(e.kind for e in s.equilibria)
    assert kinds == ["saddle", "saddle", "stable node"]
    for e in s.equilibria:
        assert_allclose(square(e.point)[0], s.level, atol=1e-8)
        assert np.max(np.abs(composite2()(e.point, backend="numpy"))) < 1e-10
        # the eigenvalues of the finite-difference Jacobian agree
        fd = central_jacobian(lambda p: composite2()(p, backend="numpy"), e.point[None])[0]
        assert_allclose(np.sort(np.linalg.eigvals(fd).real), np.sort(e.eigenvalues.real), atol=1e-5)
    assert s.enabled and s.reason.startswith("on: J_int^o has 1 point(s) at δ = 0.5")
    assert "1 stable" in s.reason and "2 saddle" in s.reason


def test_the_composite_field_gets_stuck_at_the_stable_equilibrium() -> None:
    (stable,) = [e for e in sim2().switching[0].equilibria if e.stable]
    field = composite2()
    solution = solve_ivp(lambda t, x: field.at(x), (0, 60), [2.0, 0.0], rtol=1e-9, atol=1e-11)
    assert_allclose(solution.y[:, -1], stable.point, atol=1e-4)


def test_simulation1_has_one_saddle_in_each_mixed_area() -> None:
    for s in sim1().switching:
        assert [e.kind for e in s.equilibria] == ["saddle"]
        assert s.enabled and len(s.exits) == 1 and s.delta == 0.5


def test_without_exits_and_stable_equilibria_switching_is_off() -> None:
    # Simulation I's obstacles with a path around them all: 𝓡_δ meets a neighbour before the path
    composite = CompositeField(circle((0, 0), 6), simulation1().obstacles)
    field = SwitchingField(composite, epsilon=EPS1, delta=(0.5, 0.5, 0.2, 0.2, 0.5))
    for s in field.switching:
        assert not s.enabled and s.eps_o is None and len(s.exits) == 0
        assert s.reason.startswith("off: J_int^o is empty for every δ from")
        assert "no longer clear of the reactive area of obstacle" in s.reason
        assert "no stable equilibrium" in s.reason
    assert field.switching[2].delta == field.switching[2].delta_requested == 0.2
    assert field.guards(COMPOSITE) == ()
    point = newton_to_level(composite.obstacles[0].reactive, np.array([0.5, -2.0]), field.switching[0].level)
    assert field.initial_mode(point, 0.0) == COMPOSITE
    with pytest.raises(ParameterError, match=r"^mode: must be Mode\(1\) or Mode\(2, i\) for an obstacle i"):
        field.vector(point, 0.0, Mode(2, 0))


def test_delta_is_raised_until_the_path_is_met() -> None:
    # around (−2.6, 0) and (−1.4, 0) the circle misses φ = 0.2; it meets φ = 0.2·1.25ᵏ for larger k
    field = raised()
    angle = np.linspace(0, 2 * np.pi, 200001)
    circle_points = 2 * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    for i in (2, 3):
        s = field.switching[i]
        steps = round(np.log(s.delta / 0.2) / np.log(1.25))
        assert s.delta_requested == 0.2 and steps >= 1 and s.delta == pytest.approx(0.2 * 1.25**steps)
        # the first δ of the sequence 0.2·1.25ᵏ at or above the lowest φᵢ on the path
        lowest = simulation1().obstacles[i].reactive.value(circle_points).min()
        assert s.delta / 1.25 < lowest <= s.delta
        assert s.enabled and "raised from 0.2" in s.reason
        assert_allclose(simulation1().obstacles[i].reactive.value(s.exits), s.delta, atol=1e-10)
    assert field.switching[0].delta == 0.5 and "raised" not in field.switching[0].reason


# -- the modes and the guards ------------------------------------------------------------------------
def test_initial_mode() -> None:
    field, s = sim2(), sim2().switching[0]
    for target, expected in [(s.level, Mode(2, 0)), (s.level + 0.99 * s.epsilon, Mode(2, 0))]:
        point = newton_to_level(composite2().obstacles[0].reactive, np.array([0.5, -0.5]), target)
        assert field.initial_mode(point, 0.0) == expected
    for target in (s.level + 1.01 * s.epsilon, s.level - 1.01 * s.epsilon, 0.3):
        point = newton_to_level(composite2().obstacles[0].reactive, np.array([0.5, -0.5]), target)
        assert field.initial_mode(point, 0.0) == COMPOSITE
    assert field.initial_mode(np.array([3.0, 3.0]), 0.0) == COMPOSITE


def test_band_guards() -> None:
    field, s = sim2(), sim2().switching[0]
    phi = composite2().obstacles[0].reactive
    outer, inner = field.guards(COMPOSITE)
    assert (outer.kind, outer.obstacle, outer.direction, outer.target) == (
        "enter_band_outer",
        0,
        -1,
        Mode(2, 0),
    )
    assert (inner.kind, inner.obstacle, inner.direction, inner.target) == (
        "enter_band_inner",
        0,
        1,
        Mode(2, 0),
    )
    starts = np.array([(0.5, -0.3), (-0.8, -1.4), (0.0, -1.9), (1.0, -1.0)])
    for guard, level in ((outer, s.level + s.epsilon), (inner, s.level - s.epsilon)):
        for point in newton_to_level(phi, starts, level):
            assert abs(guard.function(point, 0.0)) < 1e-12 and guard.condition(point, 0.0)
        above = newton_to_level(phi, starts, level + 0.01)
        below = newton_to_level(phi, starts, level - 0.01)
        assert all(guard.function(p, 0.0) > 0 for p in above) and all(
            guard.function(p, 0.0) < 0 for p in below
        )


def test_leave_guards() -> None:
    field, s = sim2(), sim2().switching[0]
    phi = composite2().obstacles[0].reactive
    boundary, ball = field.guards(Mode(2, 0))
    assert (boundary.kind, boundary.direction, boundary.target) == ("leave_reactive_in_ball", 1, COMPOSITE)
    assert (ball.kind, ball.direction, ball.target) == ("leave_into_ball", -1, COMPOSITE)
    q, r = s.exits[0], s.eps_o
    # φ = 0 crossings: the guard vanishes there; its condition holds inside the ball only
    near, far = newton_to_level(phi, np.array([q - (0.05, 0.0), (-1.0, -0.5)]), 0.0)
    assert abs(boundary.function(near, 0.0)) < 1e-12 and abs(boundary.function(far, 0.0)) < 1e-12
    assert np.linalg.norm(near - q) < r and boundary.condition(near, 0.0)
    assert not boundary.condition(far, 0.0)
    # the ball's circle: the guard vanishes there; its condition is φ ≥ 0
    rim = q + r * np.stack([np.cos(np.linspace(0, 2 * np.pi, 50)), np.sin(np.linspace(0, 2 * np.pi, 50))], -1)
    for point in rim:
        assert abs(ball.function(point, 0.0)) < 1e-12
        assert ball.condition(point, 0.0) == (float(phi.value(point)) >= 0)
    assert any(ball.condition(p, 0.0) for p in rim) and not all(ball.condition(p, 0.0) for p in rim)
    assert ball.function(q, 0.0) < 0 < ball.function(q + np.array([2 * r, 0.0]), 0.0)


def test_mode_one_is_the_composite_field() -> None:
    field = sim2()
    for point in ([2.0, 0.0], [0.5, -0.5], [-1.0, -1.6]):
        x = np.array(point)
        assert_allclose(field.vector(x, 0.0, COMPOSITE), composite2().at(x))
        assert_allclose(field.jacobian(x, 0.0, COMPOSITE), composite2().jacobian(x))
    assert_allclose(field.time_derivative(np.array([2.0, 0.0]), 0.0, COMPOSITE), [0.0, 0.0])


@pytest.mark.parametrize("normalized", [False, True])
def test_mode_two_is_the_perturbed_reactive_field(normalized: bool) -> None:
    field = sim2(normalized)
    points = np.array([(0.5, -0.5), (-1.0, -1.6), (1.2, 0.3), (0.1, -1.2)])
    for x in points:
        value, grad = square(x)
        expected = np.array([-grad[1], grad[0]]) - 0.4 * (value - 0.5) * grad  # γE∇φ − k_δ(φ − δ)∇φ
        if normalized:
            expected /= np.linalg.norm(expected)
        assert_allclose(field.vector(x, 0.0, Mode(2, 0)), expected, rtol=1e-12, atol=1e-12)
        fd = central_jacobian(lambda p: field.perturbed(0, p), x[None], h=1e-6)[0]
        assert_allclose(field.jacobian(x, 0.0, Mode(2, 0)), fd, rtol=1e-6, atol=1e-6)
    assert_allclose(field.perturbed(0, points), [field.vector(x, 0.0, Mode(2, 0)) for x in points])
    if normalized:
        with pytest.raises(SingularPointError, match="perturbed reactive field of obstacle 0 is undefined"):
            field.vector(np.array([0.0, -1.0]), 0.0, Mode(2, 0))  # ∇φ(0, −1) = 0
    else:
        assert_allclose(field.vector(np.array([0.0, -1.0]), 0.0, Mode(2, 0)), [0.0, 0.0])


def test_a_switched_trajectory_is_not_trapped() -> None:
    """From (2, 0) the composite field stops at the stable equilibrium; the switching field does not."""
    from gvfield.simulation.simulator import simulate

    (stable,) = [e for e in sim2().switching[0].equilibria if e.stable]
    trajectory = simulate(sim2(), (2.0, 0.0), 25.0)
    assert trajectory.status == "completed"
    kinds = [e.kind for e in trajectory.events]
    assert "switch:enter_band_outer" in kinds and "switch:leave_into_ball" in kinds
    distance = np.linalg.norm(trajectory.states[:, :2] - stable.point, axis=-1)
    assert distance[-1] > 1.0
    # back on the path between the visits to the obstacle
    errors = np.abs(composite2().path.value(trajectory.states[:, :2]))
    assert np.min(errors[trajectory.t > 15.0]) < 1e-4


# -- parameters per obstacle and validation ------------------------------------------------------------
def test_parameters_per_obstacle() -> None:
    field = SwitchingField(
        simulation1(),
        epsilon=EPS1,
        delta=(0.5, 0.4, 0.5, 0.5, 0.3),
        k_delta=(0.4, 1.0, 2.0, 0.5, 0.1),
        eps_o=(None, 0.05, None, 0.02, None),
        normalized=False,  # the formula of χ_Rδ below, unnormalized
    )
    s = field.switching
    assert [x.epsilon for x in s] == list(EPS1) and field.epsilon == EPS1
    assert [x.delta_requested for x in s] == [0.5, 0.4, 0.5, 0.5, 0.3]
    assert [x.k_delta for x in s] == [0.4, 1.0, 2.0, 0.5, 0.1]
    assert s[1].eps_o == 0.05 and s[3].eps_o == 0.02 and s[0].eps_o == sim1().switching[0].eps_o
    x = np.array([1.6, 0.4])
    value, grad = (
        simulation1().obstacles[1].reactive.value(x),
        simulation1().obstacles[1].reactive.gradient(x),
    )
    expected = np.array([-grad[1], grad[0]]) - 1.0 * (value - s[1].delta) * grad
    assert_allclose(field.vector(x, 0.0, Mode(2, 1)), expected, rtol=1e-12)


def message(text: str) -> str:
    return "^" + re.escape(text)


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"epsilon": 0.0}, "epsilon: must be positive; got 0.0"),
        ({"epsilon": "a"}, "epsilon: must be a real number; got 'a'"),
        ({"epsilon": (0.1, 0.1)}, "epsilon: must be a number or a sequence of 1 numbers (one per obstacle)"),
        ({"epsilon": (-0.1,)}, "epsilon[0]: must be positive; got -0.1"),
        ({"epsilon": 0.75}, "epsilon[0]: must be below min(|l₂c/(l₁+l₂)|, |c − l₂c/(l₁+l₂)|) = 0.75"),
        ({"delta": -0.5}, "delta: must be positive; got -0.5"),
        ({"k_delta": 0.0}, "k_delta: must be positive; got 0.0"),
        ({"k_delta": [float("inf")]}, "k_delta[0]: must be a finite real number; got inf"),
        ({"eps_o": -1.0}, "eps_o: must be positive; got -1.0"),
        ({"eps_o": 0.5}, "eps_o[0]: must be below the distance"),
        ({"normalized": 1}, "normalized: must be True, False or None (as the composite field); got 1"),
    ],
)
def test_validation_messages(kwargs: dict, text: str) -> None:
    with pytest.raises(ParameterError, match=message(text)):
        SwitchingField(composite2(), **kwargs)


def test_validation_of_the_composite() -> None:
    with pytest.raises(ParameterError, match=message("composite: must be a CompositeField; got 'str'")):
        SwitchingField("x**2 + y**2 - 1")
    moving = Obstacle(circle((0, 0), 1).moving((1, 0)), c=-0.5)
    with pytest.raises(ParameterError, match=message("composite: must be a field of static obstacles")):
        SwitchingField(CompositeField(circle((0, 0), 3), [moving]))


def test_delta_must_keep_clear_of_the_other_obstacles() -> None:
    # φ = 1 around (−2.6, 0) reaches the ellipse around (−1.4, 0)
    with pytest.raises(
        ParameterError,
        match=message("delta[2]: must be a value for which φ = δ of obstacle 2 is clear of the"),
    ):
        SwitchingField(simulation1(), epsilon=EPS1, delta=(0.5, 0.5, 1.0, 0.5, 0.5))


def test_no_exit_with_a_stable_equilibrium_is_an_error() -> None:
    # a small path inside the obstacle, traversed clockwise: 𝓡_δ never meets it, and E has a stable point
    composite = CompositeField(
        circle((0.5, 0), 0.2), [Obstacle(ellipse((0, 0), (2, 1.5)), c=-0.9)], k=0.3, direction=-1
    )
    with pytest.raises(
        ParameterError, match=message("delta[0]: must be a value for which φ = δ of obstacle 0 meets")
    ) as info:
        SwitchingField(composite)
    assert "has a stable equilibrium at" in str(info.value) and "δ reached" in str(info.value)
    unnormalized = CompositeField(composite.path, composite.obstacles, k=0.3, direction=-1, normalized=False)
    with pytest.raises(
        ParameterError, match="the equilibria of an unnormalized composite field are not analysed"
    ):
        SwitchingField(unnormalized)


def test_invalid_modes() -> None:
    for mode in (Mode(2, 1), Mode(2, None), Mode(3, 0), Mode(1, 0), "σ=1"):
        with pytest.raises(ParameterError, match=message("mode: must be Mode(1) or Mode(2, i)")):
            sim2().guards(mode)


def test_a_switching_field_pickles() -> None:
    import pickle

    composite = CompositeField(Implicit("x**2/9 + y**2 - 1"), [Obstacle(Implicit(SQUARE), c=-1.5, k=0.4)])
    field = SwitchingField(composite)
    copy = pickle.loads(pickle.dumps(field))
    assert copy == field and copy.enabled == field.enabled == (True,)
    x = np.array([1.0, -0.5])
    for mode in (COMPOSITE, Mode(2, 0)):
        for a, b in zip(copy.guards(mode), field.guards(mode), strict=True):
            assert (a.kind, a.direction, a.target) == (b.kind, b.direction, b.target)
            assert a.function(x, 0.0) == b.function(x, 0.0) and a.condition(x, 0.0) == b.condition(x, 0.0)
    assert_allclose(copy.switching[0].exits, field.switching[0].exits)
    with pytest.raises(ValueError, match="read-only"):
        field.switching[0].exits[0, 0] = 0.0


def test_exit_balls_stay_out_of_the_other_reactive_areas():
    from gvfield.paper import simulation1

    field = SwitchingField(simulation1(), epsilon=(0.1, 0.1, 0.05, 0.05, 0.05))
    angles = np.linspace(0.0, 2 * np.pi, 256)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    checked = 0
    for s in field.switching:
        if not s.enabled:
            continue
        for q in s.exits:
            disk = q + s.eps_o * np.concatenate([ring, 0.5 * ring])
            for j, obstacle in enumerate(field.composite.obstacles):
                if j != s.index:
                    assert np.all(obstacle.reactive.value(disk) > 0.0)
            checked += 1
    assert checked > 0


def test_the_construction_is_one_entry_point_per_obstacle() -> None:
    # SwitchingField builds each obstacle's ObstacleSwitching with setup.obstacle_switching, on the geometry
    # of the plane (traced curves) or of ℝⁿ (sampled surfaces), chosen by dimension
    field = sim1()
    composite = field.composite
    side = geometry_module(composite)
    assert side is planar and geometry_module(lifted_simulation2()) is spatial
    geometry = tuple(side.obstacle_geometry(composite, i) for i in range(len(composite.obstacles)))
    for i, s in enumerate(field.switching):
        again = obstacle_switching(composite, geometry, i, EPS1[i], 0.5, 0.4, None)
        assert isinstance(again, ObstacleSwitching) and again.reason == s.reason
        assert (again.delta, again.eps_o, again.enabled) == (s.delta, s.eps_o, s.enabled)
        assert np.array_equal(again.exits, s.exits) and np.array_equal(again.normals, s.normals)
        assert again.boundary.points.shape == s.boundary.points.shape
    with pytest.raises(ParameterError, match=r"^epsilon\[0\]: must be below min"):
        obstacle_switching(composite, geometry, 0, 1.0, 0.5, 0.4, None)

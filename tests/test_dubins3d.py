"""The 3D Dubins car (paper, Simulation IV): its commands, simulate() and the deployment controller.

Tests on :class:`NumpyField` use the composite field's NumPy reference and run without compiled 3D
kernels; the others (simulate() on a CompositeField, the Controller) use the compiled kernels of a 3D
composite field.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import pytest

from gvfield import CompositeField, Implicit, Obstacle, ParameterError, SingularPointError, Unicycle, circle
from gvfield.control.controller import Controller
from gvfield.model.curve_path import CurvePath
from gvfield.model.hybrid import COMPOSITE, Guard, Mode, SingleMode
from gvfield.model.primitives import sphere
from gvfield.simulation.laws import dubins3d_commands
from gvfield.simulation.robots import Dubins3D, climb_rate
from gvfield.simulation.simulator import simulate


@dataclass(frozen=True)
class NumpyField:
    """A :class:`~gvfield.model.hybrid.HybridField` (one mode) evaluated by the composite's NumPy
    reference."""

    composite: CompositeField

    @property
    def dim(self) -> int:
        return self.composite.dim

    def initial_mode(self, x: np.ndarray, t: float) -> Mode:
        return COMPOSITE

    def vector(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.composite(x, t, backend="numpy")

    def jacobian(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.composite.jacobian(x, t, backend="numpy")

    def time_derivative(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        if not self.composite.moving:
            return np.zeros(self.dim)
        return self.composite.time_derivative(x, t, backend="numpy")

    def derivatives(self, x: np.ndarray, t: float, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        chi, jacobian = self.composite.value_and_jacobian(x, t, backend="numpy")
        return chi, jacobian, self.time_derivative(x, t, mode)

    def guards(self, mode: Mode) -> tuple[Guard, ...]:
        return ()


@dataclass(frozen=True)
class FixedField:
    """A field that returns the same χ, ∂χ/∂ξ and ∂χ/∂t everywhere (to test the laws alone)."""

    chi: np.ndarray
    jac: np.ndarray
    chi_t: np.ndarray
    dim: int = 3

    def vector(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.chi

    def jacobian(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.jac

    def time_derivative(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.chi_t


def circle_path(k: tuple[float, float] = (4.0, 1.0), radius: float = 2.0) -> CurvePath:
    """The circle x² + y² = R² in the plane z = 0: φ₁ = z, φ₂ = x² + y² − R².

    Near the path ‖∇φ₁ × ∇φ₂‖ = 2R, so along the normalized field z decays at the rate s k₁/(2R): k₁ = 4.
    """
    return CurvePath(["z", f"x**2 + y**2 - {radius**2}"], k=k)


@cache
def ring() -> CompositeField:
    """The circle of radius 2 in z = 0 (normalized field)."""
    return CompositeField(circle_path())


@cache
def ring_with_ball() -> CompositeField:
    """The circle of radius 2 and a ball of radius 0.5 on it at (2, 0, 0), bypassed over the top (v = e_x)."""
    ball = Obstacle(sphere((2.0, 0.0, 0.0), 0.5), c=-0.2, k=1.0, v=(1.0, 0.0, 0.0))
    return CompositeField(circle_path(), [ball])


@cache
def ring_with_moving_ball() -> CompositeField:
    """A ball moving along x through the circle (time-varying field, unnormalized)."""
    ball = Obstacle("(x - 2.5 + 0.3*t)**2 + y**2 + (z - 0.1)**2 - 0.25", c=-0.2, v=(1.0, 0.0, 0.0), l=2.0)
    return CompositeField(circle_path(), [ball])


def wrapped(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


# -- the model ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"speed": 0.0}, "speed", "positive"),
        ({"k_theta": -1.0}, "k_theta", "positive"),
        ({"max_turn_rate": 0.0}, "max_turn_rate", "positive"),
        ({"max_climb_rate": -0.5}, "max_climb_rate", "positive"),
        ({"max_climb_rate": "fast"}, "max_climb_rate", "a real number"),
        ({"max_climb_rate": math.nan}, "max_climb_rate", "a finite real number"),
        ({"speed": math.inf}, "speed", "a finite real number"),
    ],
)
def test_validation_names_the_parameter(kwargs, name, rule):
    with pytest.raises(ParameterError, match=f"^{name}: must be {rule}") as error:
        Dubins3D(**kwargs)
    assert error.value.name == name


def test_parameters_defaults_and_frozen():
    robot = Dubins3D(2, 4, 1, 0.5)
    assert (robot.speed, robot.k_theta, robot.max_turn_rate, robot.max_climb_rate) == (2.0, 4.0, 1.0, 0.5)
    assert isinstance(robot.max_climb_rate, float)
    assert Dubins3D() == Dubins3D(speed=1.0, k_theta=3.0, max_turn_rate=None, max_climb_rate=None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot.speed = 3.0
    assert not isinstance(robot, Unicycle)  # batch code that takes a Unicycle does not take it
    assert robot.constant_speed and robot.heading_index == 3 and Unicycle.heading_index == 2


@pytest.mark.parametrize("dim", [2, 4])
def test_state_dim_needs_a_3d_field(dim):
    with pytest.raises(ParameterError, match=r"^robot: must be a 3D field for a Dubins3D") as error:
        Dubins3D().state_dim(dim)
    assert error.value.name == "robot"


def test_state_position_and_heading_norm():
    robot, state = Dubins3D(), np.array([1.0, 2.0, 3.0, 0.5])
    assert robot.state_dim(3) == 4
    np.testing.assert_array_equal(robot.position(state), [1.0, 2.0, 3.0])
    assert robot.heading_norm(np.array([3.0, 4.0, 12.0])) == pytest.approx(5.0)


def test_simulate_rejects_mismatched_robots_and_states():
    with pytest.raises(ParameterError) as error:
        simulate(CompositeField(circle((0, 0), 2)), (2.0, 0.0, 0.0, 0.0), 1.0, robot=Dubins3D())
    assert error.value.name == "robot"
    with pytest.raises(ParameterError, match=r"^x0: must be a state of 4 real numbers for Dubins3D"):
        simulate(NumpyField(ring()), (2.0, 0.0, 0.0), 1.0, robot=Dubins3D())


def hand_commands(point, theta, k, speed, k_theta, max_climb=None):
    """χ_P, J and the commands of the circle x² + y² = 1, z = 0 written out by hand (∂χ/∂t = 0).

    χ = ∇z × ∇φ₂ − k₁z∇z − k₂φ₂∇φ₂ = (−2y − 2k₂φ₂x, 2x − 2k₂φ₂y, −k₁z), φ₂ = x² + y² − 1.
    """
    x, y, z = point
    k1, k2 = k
    phi = x * x + y * y - 1.0
    chi = np.array([-2 * y - 2 * k2 * phi * x, 2 * x - 2 * k2 * phi * y, -k1 * z])
    jac = np.array(
        [
            [-2 * k2 * (3 * x * x + y * y - 1), -2 - 4 * k2 * x * y, 0.0],
            [2 - 4 * k2 * x * y, -2 * k2 * (x * x + 3 * y * y - 1), 0.0],
            [0.0, 0.0, -k1],
        ]
    )
    u_z = speed * chi[2] / math.hypot(chi[0], chi[1])
    if max_climb is not None:
        u_z = min(max(u_z, -max_climb), max_climb)
    velocity = np.array([speed * math.cos(theta), speed * math.sin(theta), u_z])
    chi_dot = jac @ velocity
    theta_d_dot = (chi[0] * chi_dot[1] - chi[1] * chi_dot[0]) / (chi[0] ** 2 + chi[1] ** 2)
    u_theta = theta_d_dot + k_theta * math.sin(math.atan2(chi[1], chi[0]) - theta)
    return chi, jac, u_theta, u_z


@pytest.mark.parametrize("max_climb", [None, 0.2])
def test_commands_match_a_hand_computation(max_climb):
    k, point, theta = (2.0, 3.0), np.array([1.2, 0.3, 0.4]), 0.5
    field = NumpyField(CompositeField(CurvePath(["z", "x**2 + y**2 - 1"], k=k), normalized=False))
    chi, jac, u_theta, u_z = hand_commands(point, theta, k, 1.5, 2.0, max_climb)
    np.testing.assert_allclose(field.vector(point, 0.0, COMPOSITE), chi, rtol=1e-14)
    np.testing.assert_allclose(field.jacobian(point, 0.0, COMPOSITE), jac, rtol=1e-14)
    robot = Dubins3D(speed=1.5, k_theta=2.0, max_climb_rate=max_climb)
    state = np.array([*point, theta])
    commands = robot.commands(field, state, 0.0, COMPOSITE)
    assert commands == pytest.approx((u_theta, u_z), abs=1e-12)
    if max_climb is not None:
        assert commands[1] == -max_climb  # saturated: s χ_z/‖(χ_x, χ_y)‖ ≈ −0.26
    expected = [1.5 * math.cos(theta), 1.5 * math.sin(theta), u_z, u_theta]
    np.testing.assert_allclose(robot.derivative(field, state, 0.0, COMPOSITE), expected, atol=1e-12)


def test_turn_rate_limit_clips_u_theta():
    field = NumpyField(CompositeField(circle_path(), normalized=False))
    state = np.array([2.5, 0.0, 0.2, -2.0])  # far from the desired heading: a large turn rate
    free = Dubins3D().commands(field, state, 0.0, COMPOSITE)[0]
    assert abs(free) > 0.5
    assert Dubins3D(max_turn_rate=0.5).commands(field, state, 0.0, COMPOSITE)[0] == math.copysign(0.5, free)


def test_heading_rate_is_the_derivative_of_the_desired_heading_along_the_motion():
    # θ̇_d = d/dt atan2(χ_y, χ_x)(ξ(t), t) with ξ̇ = (s cos θ, s sin θ, u_z): checks J ξ̇ + ∂χ/∂t and u_z
    field = NumpyField(ring_with_moving_ball())
    robot, h = Dubins3D(speed=1.2, k_theta=2.0, max_climb_rate=0.4), 1e-6
    for state, t in (([2.05, -0.3, 0.15, 1.2], 1.0), ([1.75, 0.25, -0.1, 0.3], 2.0)):
        state = np.array(state)
        assert float(ring_with_moving_ball().obstacles[0].reactive.value(state[:3], t)) < 0.0
        u_theta, u_z = robot.commands(field, state, t, COMPOSITE)
        velocity = np.array([1.2 * math.cos(state[3]), 1.2 * math.sin(state[3]), u_z])

        def theta_d(s, state=state, velocity=velocity, t=t):
            chi = field.vector(state[:3] + s * velocity, t + s, COMPOSITE)
            return math.atan2(chi[1], chi[0])

        rate = wrapped(theta_d(h) - theta_d(-h)) / (2 * h)
        assert u_theta - 2.0 * math.sin(wrapped(theta_d(0.0) - state[3])) == pytest.approx(rate, abs=1e-6)


def test_vertical_field_commands():
    # on the z-axis the circle's field is vertical: χ = (0, 0, −k₁z)
    field = NumpyField(CompositeField(circle_path(), normalized=False))
    state = np.array([0.0, 0.0, 0.5, 1.0])
    u_theta, u_z = Dubins3D(max_climb_rate=0.7).commands(field, state, 0.0, COMPOSITE)
    assert (u_theta, u_z) == pytest.approx((3.0 * math.sin(-1.0), -0.7))  # θ̇_d = 0, u_z = −u_max
    with pytest.raises(SingularPointError, match="set max_climb_rate"):
        Dubins3D().commands(field, state, 0.0, COMPOSITE)
    # where χ = 0 (the origin) there is no climb direction: u_z = 0
    assert Dubins3D().commands(field, np.array([0.0, 0.0, 0.0, 1.0]), 0.0, COMPOSITE)[1] == 0.0


def climb_along(field: CompositeField, ys: np.ndarray, limit: float | None) -> np.ndarray:
    """u_z along the segment x = 2, z = 0.1, y = ``ys`` (NumPy reference field)."""
    points = np.stack([np.full_like(ys, 2.0), ys, np.full_like(ys, 0.1)], axis=-1)
    chi = field(points, backend="numpy")
    assert np.min(np.hypot(chi[:, 0], chi[:, 1])) > 0.05  # not vertical: the law is continuous here
    return np.array([climb_rate(v, 1.0, limit) for v in chi])


@pytest.mark.parametrize("limit", [None, 0.5])
def test_climb_law_is_saturated_and_continuous_across_the_obstacle_boundaries(limit):
    # along the path's tangent into the ball, 0.1 above the plane: through φ = 0 and φ = c
    field = ring_with_ball()
    phi, c = field.obstacles[0].reactive, field.obstacles[0].c
    assert phi.value([2.0, -1.0, 0.1]) > 0.0 and phi.value([2.0, -0.1, 0.1]) < c
    coarse = climb_along(field, np.linspace(-1.0, -0.1, 1801), limit)
    fine = climb_along(field, np.linspace(-1.0, -0.1, 3601), limit)
    np.testing.assert_array_equal(fine[::2], coarse)
    # continuity: halving the step halves the largest step of u_z (a jump would not shrink)
    assert np.max(np.abs(np.diff(fine))) < 0.6 * np.max(np.abs(np.diff(coarse)))
    assert np.ptp(fine) > 0.3  # the obstacle does change the climb rate
    if limit is not None:
        assert np.max(np.abs(fine)) == limit  # saturated somewhere, never beyond


def test_compiled_law_matches_the_model_law():
    rng = np.random.default_rng(3)
    for _ in range(200):
        chi, jac, chi_t = rng.normal(size=3), rng.normal(size=(3, 3)), rng.normal(size=3)
        theta, speed, k_theta = rng.uniform(-4, 4), rng.uniform(0.1, 3), rng.uniform(0.1, 5)
        turn, climb = rng.choice([None, 0.5]), rng.choice([None, 0.3, 2.0])
        robot = Dubins3D(speed, k_theta, turn, climb)
        expected = robot.commands(FixedField(chi, jac, chi_t), np.array([0, 0, 0, theta]), 0.0, COMPOSITE)
        limits = (math.inf if turn is None else turn, math.inf if climb is None else climb)
        got = dubins3d_commands(*chi, *jac.ravel(), *chi_t, theta, speed, k_theta, *limits)
        assert got == pytest.approx(expected, abs=1e-12)


# -- simulate() --------------------------------------------------------------------------------------
def alignment(field: Any, robot: Dubins3D, trajectory, after: float) -> tuple[float, float]:
    """Over the samples after ``after``: max |θ_d − θ| (wrapped) and max angle between velocity and χ."""
    heading, parallel = 0.0, 0.0
    for t, state in zip(trajectory.t, trajectory.states, strict=True):
        if t < after:
            continue
        chi = field.vector(state[:3], float(t), COMPOSITE)
        heading = max(heading, abs(wrapped(math.atan2(chi[1], chi[0]) - state[3])))
        velocity = robot.derivative(field, state, float(t), COMPOSITE)[:3]
        cosine = velocity @ chi / (np.linalg.norm(velocity) * np.linalg.norm(chi))
        parallel = max(parallel, math.acos(min(1.0, cosine)))
    return heading, parallel


def misaligned_start(field: Any, point) -> tuple[float, float, float, float]:
    chi = field.vector(np.array(point), 0.0, COMPOSITE)
    return (*point, math.atan2(chi[1], chi[0]) + 2.0)  # θ − θ_d = 2 rad


def test_heading_converges_on_the_numpy_reference():
    field, robot = NumpyField(ring()), Dubins3D(speed=1.0, k_theta=3.0)
    trajectory = simulate(field, misaligned_start(field, (2.2, 0.0, 0.3)), 8.0, robot=robot, rtol=1e-7)
    assert trajectory.status == "completed", trajectory.message
    heading, parallel = alignment(field, robot, trajectory, after=6.0)
    assert heading < 1e-3 and parallel < 1e-3
    assert trajectory.metrics.final_path_error < 1e-3


def test_a_vertical_path_stops_the_car_at_its_singular_set():
    # the z-axis (φ₁ = x, φ₂ = y): χ = (−x, −y, 1) is vertical on it, where the heading is undefined
    field = NumpyField(CompositeField(CurvePath(["x", "y"]), normalized=False))
    start = (1.0, 0.0, 0.0, math.pi - 0.5)  # turning towards the axis, which it reaches at t ≈ 1
    trajectory = simulate(field, start, 3.0, robot=Dubins3D(max_climb_rate=2.0))
    assert trajectory.status == "reached_singular_set", trajectory.message
    assert "horizontal part of the field vanishes" in trajectory.message
    assert np.hypot(*trajectory.final_state[:2]) < 1e-5
    assert trajectory.events[-1].kind == "field_vanishes"
    assert np.all(np.diff(trajectory.states[:, 2]) <= 2.0 * np.diff(trajectory.t) + 1e-9)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_start_on_the_vertical_set(backend):
    # on the z-axis the circle's field is vertical: undefined without a climb limit, else it drives off
    composite = CompositeField(circle_path(), normalized=False)
    field = NumpyField(composite) if backend == "numpy" else composite
    stuck = simulate(field, (0.0, 0.0, 0.5, 0.0), 1.0, robot=Dubins3D())
    assert stuck.status == "reached_singular_set"
    moving = simulate(field, (0.0, 0.0, 0.5, 0.0), 1.0, robot=Dubins3D(max_climb_rate=1.0))
    assert moving.status == "completed", moving.message
    assert np.hypot(*moving.final_state[:2]) > 0.5


def test_heading_converges_and_the_car_follows_the_path():
    field, robot = ring(), Dubins3D(speed=1.0, k_theta=3.0)
    hybrid = SingleMode(field)
    trajectory = simulate(field, misaligned_start(hybrid, (2.2, 0.0, 0.3)), 20.0, robot=robot)
    assert trajectory.status == "completed", trajectory.message
    heading, parallel = alignment(hybrid, robot, trajectory, after=8.0)
    assert heading < 1e-6 and parallel < 1e-6
    assert trajectory.metrics.final_path_error < 1e-6


def test_climb_saturation_is_respected_along_a_trajectory():
    field = CompositeField(circle_path(k=(5.0, 1.0)))
    robot = Dubins3D(speed=1.0, k_theta=3.0, max_climb_rate=0.5)
    trajectory = simulate(field, (2.0, 0.0, 1.5, math.pi / 2), 15.0, robot=robot)
    assert trajectory.status == "completed", trajectory.message
    climb = np.diff(trajectory.states[:, 2]) / np.diff(trajectory.t)
    assert np.max(np.abs(climb)) <= 0.5 + 1e-9
    assert np.min(climb) < -0.5 + 1e-6  # it did descend at the limit
    assert abs(trajectory.final_state[2]) < 1e-6 and trajectory.metrics.final_path_error < 1e-6


def error_between_encounters(field: CompositeField, trajectory) -> float:
    """The smallest path error between leaving the first obstacle's reactive area and meeting it again."""
    events = [e for e in trajectory.events if e.kind in ("enter_reactive", "leave_reactive")]
    leave = next(i for i, e in enumerate(events) if e.kind == "leave_reactive")
    back = events[leave + 1].t if leave + 1 < len(events) else trajectory.t[-1]
    window = (trajectory.t >= events[leave].t) & (trajectory.t <= back)
    return float(np.min(field.path_error(trajectory.states[window, :3])))


def test_the_car_bypasses_a_ball_on_the_path_and_rejoins_it():
    field, robot = ring_with_ball(), Dubins3D(speed=1.0, k_theta=3.0, max_climb_rate=2.0)
    trajectory = simulate(field, (2.0, -1.5, 0.0, math.pi / 2), 14.0, robot=robot)
    assert trajectory.status == "completed", trajectory.message
    metrics = trajectory.metrics
    assert not metrics.entered_repulsive and metrics.min_clearance[0] > 0.0
    assert metrics.time_in_reactive[0] > 0.1  # it did meet the ball (which lies on the path)
    assert np.max(trajectory.states[:, 2]) > 0.1  # over it: v = e_x turns the field upwards
    assert error_between_encounters(field, trajectory) < 1e-4


def test_simulation4_the_3d_dubins_car_avoids_the_ball():
    # the paper's Simulation IV: φ₁ = z, φ₂ an RBF through six points, the ball (x + 2.8)² + y² + z² = 1
    points = ((1.5, 0.0), (1.5, 2.6), (-0.75, 1.3), (-3.0, 0.0), (-0.75, -1.3), (1.5, -2.6))
    weights = (-0.048, 0.035, -0.048, 0.035, -0.048, 0.035)
    rbf = Implicit.rbf(points, dim=3, coordinates=(0, 1), weights=weights)
    ball = Obstacle(sphere((-2.8, 0.0, 0.0), 1.0), c=-0.72, k=2.0, v=(1.0, 0.0, 0.0))
    field = CompositeField(CurvePath([Implicit("z"), rbf], k=(2.0, 5.0)), [ball])
    robot = Dubins3D(1.0, 3.0)
    trajectory = simulate(field, (0.5, -1.0, 0.3, -math.pi / 2), 30.0, robot=robot)
    assert trajectory.status == "completed", trajectory.message
    assert not trajectory.metrics.entered_repulsive
    assert trajectory.metrics.time_in_reactive[0] > 0.5
    assert error_between_encounters(field, trajectory) < 1e-3
    heading, parallel = alignment(SingleMode(field), robot, trajectory, after=5.0)
    assert heading < 1e-5 and parallel < 1e-5  # to the integration's accuracy


# -- the controller ----------------------------------------------------------------------------------
@pytest.mark.parametrize("field", [ring(), ring_with_ball(), ring_with_moving_ball()])
def test_controller_gives_the_robot_law_at_random_states(field):
    robot = Dubins3D(speed=1.0, k_theta=3.0, max_turn_rate=2.0, max_climb_rate=0.8)
    control, hybrid, reference = Controller(field, robot), SingleMode(field), NumpyField(field)
    rng = np.random.default_rng(5)
    low, high = (-3, -3, -1, -np.pi, 0), (3, 3, 1, np.pi, 5)
    for *state, t in rng.uniform(low, high, (60, 5)):
        state = np.array(state)
        command = control(state, t)
        assert command == pytest.approx(robot.commands(hybrid, state, t, COMPOSITE), abs=1e-12)
        assert command == pytest.approx(robot.commands(reference, state, t, COMPOSITE), abs=1e-9)


def test_controller_single_integrator_in_3d_returns_the_field():
    control = Controller(ring_with_ball())
    for point in np.random.default_rng(6).uniform(-3, 3, (30, 3)):
        command = control(point, 0.0)
        assert command.shape == (3,)
        np.testing.assert_allclose(command, ring_with_ball()(point, backend="numpy"), atol=1e-12)


def test_controller_on_the_vertical_set_and_errors():
    field = CompositeField(circle_path(), normalized=False)
    assert Controller(field, Dubins3D(max_climb_rate=0.7))((0.0, 0.0, 0.5, 1.0), 0.0) == pytest.approx(
        (3.0 * math.sin(-1.0), -0.7)
    )
    with pytest.raises(SingularPointError, match="vertical"):
        Controller(field, Dubins3D())((0.0, 0.0, 0.5, 1.0), 0.0)
    with pytest.raises(ParameterError, match=r"^state: must be a state of 4 real numbers"):
        Controller(field, Dubins3D())((1.0, 0.0, 0.0), 0.0)
    with pytest.raises(ParameterError) as error:
        Controller(field, Unicycle())
    assert error.value.name == "robot"


def test_controller_tick_takes_microseconds():
    import timeit

    control, state = Controller(ring_with_ball(), Dubins3D()), (1.9, -0.4, 0.1, 1.5)
    control(state, 0.0)
    seconds = min(timeit.repeat(lambda: control(state, 0.0), number=2000, repeat=3)) / 2000
    assert seconds < 50e-6

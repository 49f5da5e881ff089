"""simulate_batch() in ℝ³ and ℝ⁴: agrees with simulate(), locates repulsive entries, keeps Theorem 1.

Each kernel structure costs a few seconds of numba compilation, so the fields (and the batches) are built
once per module; the thin-obstacle variants differ from them in numbers only (c), which share the kernels.
"""

from __future__ import annotations

import numpy as np
import pytest

from gvfield import CompositeField, CurvePath, Dubins3D, Obstacle, ParameterError, Unicycle, simulate
from gvfield.batch.simulator import simulate_batch
from gvfield.model.primitives import sphere
from gvfield.paper import SIMULATION4_CAR_START, SIMULATION4_START, simulation4

T_FINAL, DT = 20.0, 2e-3
#: The accurate reference (as in tests/test_batch.py).
REFERENCE = {"rtol": 1e-11, "atol": 1e-13}


def _ball3(c: float) -> Obstacle:
    """Simulation IV's ball (v = (1, 0, 0)), with the repulsive level c."""
    return Obstacle(sphere((-2.8, 0.0, 0.0), 1.0), c=c, k=2.0, v=(1.0, 0.0, 0.0))


def _ball4(c: float) -> Obstacle:
    """A ball of radius 0.5 on the 4D path, bypassed in the (x3, x4) directions."""
    return Obstacle(sphere((1.0, 0.0, 0.0, 0.0), 0.5), c=c, v=[(0, 0, 1, 0), (0, 0, 0, 1)])


def _field4(c: float = -0.2) -> CompositeField:
    """The circle x1² + x2² = 1, x3 = 0 lifted to x4 = x1 x2 in ℝ⁴, with one ball on it."""
    return CompositeField(CurvePath(["x1**2 + x2**2 - 1", "x3", "x4 - x1*x2"]), [_ball4(c)])


def _outside(field: CompositeField, points: np.ndarray, level: str = "c") -> np.ndarray:
    """The points outside every closed repulsive area (``level="c"``) or reactive area (``"0"``)."""
    keep = np.ones(len(points), dtype=bool)
    for o in field.obstacles:
        keep &= o.reactive.value(points) > (o.c if level == "c" else 0.0)
    return points[keep]


def _random_starts(field: CompositeField, low, high, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return _outside(field, rng.uniform(low, high, (2 * count, len(low))))[:count]


@pytest.fixture(scope="module")
def field3() -> CompositeField:
    return simulation4()


@pytest.fixture(scope="module")
def field4() -> CompositeField:
    return _field4()


@pytest.fixture(scope="module")
def run3(field3):
    """300 starts of Simulation IV (the paper's (2, 1, 1) first) over 20 s."""
    starts = np.vstack(
        [SIMULATION4_START, _random_starts(field3, (-4.5, -3.5, -1.5), (3.5, 3.5, 1.5), 299, 3)]
    )
    return starts, simulate_batch(field3, starts, T_FINAL, dt=DT)


@pytest.fixture(scope="module")
def run4(field4):
    """100 starts around the 4D path over 20 s."""
    starts = _random_starts(field4, (-1.8,) * 4, (1.8,) * 4, 100, 4)
    return starts, simulate_batch(field4, starts, T_FINAL, dt=DT)


def _agrees_with_simulate(field, starts, batch, indices) -> None:
    """Final states (to RK4's accuracy at DT), status and figures against the adaptive reference."""
    for i in indices:
        reference = simulate(field, starts[i], T_FINAL, **REFERENCE)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=1e-6)
        assert batch.final_path_error[i] == pytest.approx(reference.metrics.final_path_error, abs=1e-6)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
        np.testing.assert_allclose(batch.time_in_reactive[i], reference.metrics.time_in_reactive, atol=0.02)
        assert batch.path_error_decreasing[i] == reference.metrics.path_error_decreasing


def _consistent(field, batch) -> None:
    """Shapes, statuses, and the final path error ‖(φ₁, …, φₙ₋₁)‖ of the final states."""
    n = field.dim
    assert batch.final_states.shape == batch.initial.shape == (len(batch.status), n)
    assert batch.min_clearance.shape == (len(batch.status), len(field.obstacles))
    assert batch.counts()["completed"] == len(batch.status)
    assert not batch.entered_repulsive.any() and np.all(batch.min_clearance > 0.0)
    np.testing.assert_allclose(
        batch.final_path_error, field.path_error(batch.final_states), rtol=1e-9, atol=1e-14
    )
    np.testing.assert_allclose(batch.t_stop, T_FINAL, rtol=1e-12)


def test_3d_batch_agrees_with_simulate(field3, run3):
    starts, batch = run3
    _consistent(field3, batch)
    # the paper's start, and starts that pass through the ball's reactive area
    assert batch.time_in_reactive[0, 0] > 5.0  # the paper's start goes round the ball
    near = np.flatnonzero(batch.time_in_reactive[:, 0] > 0.5)[:4]
    assert len(near) == 4
    _agrees_with_simulate(field3, starts, batch, [*range(6), *near])


def test_4d_batch_agrees_with_simulate(field4, run4):
    starts, batch = run4
    _consistent(field4, batch)
    near = np.flatnonzero(batch.time_in_reactive[:, 0] > 0.5)[:3]
    assert len(near) == 3
    _agrees_with_simulate(field4, starts, batch, [0, 1, 2, *near])


def _rk4_step(field: CompositeField, x: np.ndarray, t: float, h: float) -> np.ndarray:
    """One classical RK4 step of ξ̇ = χ_c(ξ) (the reference for the located partial step)."""
    a = field(x, t)
    b = field(x + 0.5 * h * a, t + 0.5 * h)
    c = field(x + 0.5 * h * b, t + 0.5 * h)
    d = field(x + h * c, t + h)
    return x + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)


@pytest.mark.parametrize(
    ("thin", "box"),
    [
        (
            lambda: CompositeField(simulation4().path, [_ball3(-0.01)], l1=0.1, l2=0.1),
            ((-4.3, -1.5, -1.5), 1.5),
        ),
        (lambda: _field4(-0.005), ((0.4, -0.6, -0.6, -0.6), 0.6)),
    ],
    ids=["3d", "4d"],
)
def test_an_entry_into_a_repulsive_area_is_located_in_its_step(field3, field4, thin, box):
    # a thin mixed area and long steps: RK4 jumps from outside the reactive area into the repulsive one
    field, (low, width) = thin(), box
    starts = _outside(
        field, np.random.default_rng(1).uniform(low, np.add(low, 2 * width), (200, len(low))), "0"
    )
    dt = 0.25  # divides t_final: the kernel's step
    batch = simulate_batch(field, starts, 5.0, dt=dt)
    entered = np.flatnonzero(batch.status == "entered_repulsive_area")
    assert len(entered) > 10
    assert np.array_equal(batch.entered_repulsive, batch.status == "entered_repulsive_area")
    obstacle = field.obstacles[0]
    np.testing.assert_allclose(obstacle.reactive.value(batch.final_states[entered]), obstacle.c, atol=1e-9)
    assert np.all((batch.t_stop[entered] > 0.0) & (batch.t_stop[entered] < 5.0))
    assert np.all(batch.min_clearance[entered, 0] <= 0.0)
    for i in entered[:3]:  # the located state is the RK4 step of the located length from the last step
        steps = int(batch.t_stop[i] // dt)
        before = (
            simulate_batch(field, starts[i : i + 1], steps * dt, dt=dt).final_states[0]
            if steps
            else starts[i]
        )
        located = _rk4_step(field, before, steps * dt, batch.t_stop[i] - steps * dt)
        np.testing.assert_allclose(batch.final_states[i], located, atol=1e-9)


def _grid(field: CompositeField, centre, half: float, count: int) -> np.ndarray:
    axes = [np.linspace(c - half, c + half, count) for c in centre]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(centre))
    return _outside(field, points)


@pytest.mark.parametrize("dim", [3, 4])
def test_no_trajectory_started_outside_the_repulsive_areas_enters_one(field3, field4, dim):
    # the paper's property (Theorem 1, in ℝⁿ): starts on a grid around the ball, inside its reactive and
    # mixed areas too
    field, centre, half, count = (
        (field3, (-2.8, 0, 0), 1.6, 9) if dim == 3 else (field4, (1, 0, 0, 0), 0.7, 6)
    )
    starts = _grid(field, centre, half, count)
    assert np.any(field.obstacles[0].reactive.value(starts) < 0.0)
    batch = simulate_batch(field, starts, 10.0, dt=5e-3)
    assert "entered_repulsive_area" not in set(batch.status)
    assert batch.counts()["completed"] == len(starts)
    assert np.all(batch.min_clearance > 0.0)


def test_nd_statuses(field3, field4):
    # a zero of the normalized 4D field (all gradients vanish at the origin), a start whose φ overflows
    batch = simulate_batch(field4, [[0.0] * 4, [1e200, 0, 0, 0], [1.5, 0.3, 0.2, -0.1]], 1.0, dt=DT)
    assert list(batch.status) == ["reached_singular_set", "diverged", "completed"]
    assert simulate(field4, (0.0,) * 4, 1.0).status == "reached_singular_set"
    assert batch.t_stop[0] == 0.0
    stalled = simulate_batch(field3, [SIMULATION4_START], 5.0, dt=DT, stall_speed=10.0, stall_time=0.5)
    assert stalled.status[0] == "stalled" and stalled.stalled[0]
    assert stalled.t_stop[0] == pytest.approx(0.5)


def test_nd_arguments(field3):
    with pytest.raises(ParameterError, match=r"^x0: must be an array of shape \(\.\.\., 3\)"):
        simulate_batch(field3, [[1.0, 2.0]], 1.0)
    with pytest.raises(ParameterError, match=r"^robot: "):
        simulate_batch(field3, [[1.0, 2.0, 3.0, 0.0]], 1.0, robot=Unicycle())


CAR_STARTS = [SIMULATION4_CAR_START, (2.0, 1.0, 1.0, 0.0), (-1.0, 2.5, -0.5, 2.0)]


@pytest.mark.parametrize(
    ("car", "atol"),
    [
        (Dubins3D(speed=1.0, k_theta=3.0), 1e-6),
        (Dubins3D(1.0, 3.0, max_turn_rate=1.0, max_climb_rate=0.3), 1e-5),
    ],
    ids=["free", "limited"],
)
def test_dubins3d_batch_agrees_with_simulate(field3, car, atol):
    # the clipped laws are not smooth where a limit starts to act: RK4 is less accurate there
    batch = simulate_batch(field3, CAR_STARTS, 30.0, dt=1e-3, robot=car)
    assert batch.final_states.shape == (3, 4)
    for i, start in enumerate(CAR_STARTS):
        reference = simulate(field3, start, 30.0, robot=car, **REFERENCE)
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=atol)
        assert batch.final_path_error[i] == pytest.approx(reference.metrics.final_path_error, abs=atol)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
        np.testing.assert_allclose(batch.time_in_reactive[i], reference.metrics.time_in_reactive, atol=0.02)


def test_dubins3d_batch_statuses(field3):
    # on the z axis the field is vertical (the RBF's critical point): the car's heading is undefined; a
    # thin mixed area and long steps: entries into the repulsive area, located in their step
    thin = CompositeField(field3.path, [_ball3(-0.01)], l1=0.1, l2=0.1)
    rng = np.random.default_rng(2)
    poses = np.c_[
        rng.uniform((-4.3, -1.5, -1.5), (-1.3, 1.5, 1.5), (300, 3)), rng.uniform(-np.pi, np.pi, 300)
    ]
    poses = np.vstack([(0.0, 0.0, 1.0, 0.0), poses[thin.obstacles[0].reactive.value(poses[:, :3]) > 0.0]])
    batch = simulate_batch(thin, poses, 10.0, dt=0.1, robot=Dubins3D())
    assert batch.status[0] == "reached_singular_set" and batch.t_stop[0] == 0.0
    entered = np.flatnonzero(batch.entered_repulsive)
    assert len(entered) > 10
    obstacle = thin.obstacles[0]
    np.testing.assert_allclose(
        obstacle.reactive.value(batch.final_states[entered, :3]), obstacle.c, atol=1e-9
    )
    with pytest.raises(ParameterError, match=r"^x0: must be an array of shape \(\.\.\., 4\)"):
        simulate_batch(field3, [[1.0, 2.0, 3.0]], 1.0, robot=Dubins3D())
    with pytest.raises(ParameterError, match=r"^robot: must be a 3D field for a Dubins3D"):
        simulate_batch(CompositeField("x**2 + y**2 - 1"), [[1.0, 2.0, 3.0, 0.0]], 1.0, robot=Dubins3D())

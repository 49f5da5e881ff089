"""The compiled DOP853 (gvfield.simulation.dop853) is scipy's DOP853 — its tableau, steps, dense output — and
its events are the stepper's (brentq on the dense output of accepted steps); it ends with a status, never
an exception.

How close "the same steps" can be: scipy sums the stages with BLAS (OpenBLAS, fused multiply-adds in blocks),
the compiled code left to right. Both round, and the error estimate Σ E_s K_s cancels most of its terms (its
terms are ~|f|, its value ~rtol |y|), so the two step-size proposals differ by up to ~ε |f| / (8 rtol |y|)
relative — scipy's own rounding noise, which the step-size control then carries along a whole run (and
sometimes amplifies). So each step is checked replayed from scipy's state with scipy's proposed step (equal
to rounding: same decisions, same t, y and dense output, the proposal to ~1e-7), and whole runs by their
step counts and a looser agreement.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import pytest
from scipy.integrate import DOP853
from scipy.integrate._ivp import dop853_coefficients
from scipy.integrate._ivp.common import OdeSolution
from scipy.integrate._ivp.rk import Dop853DenseOutput
from scipy.linalg import expm
from scipy.optimize import brentq

from gvfield.errors import ParameterError
from gvfield.paper.simulations import simulation1
from gvfield.simulation import dop853_tableau
from gvfield.simulation.dop853 import EventSet, SegmentEnd, integrate
from gvfield.simulation.dop853_callbacks import CompositeCallbacks, composite_callbacks
from gvfield.simulation.dop853_core import integrate_kernel
from gvfield.simulation.stepper import EventFunction, Segment, integrate_segment

_jit = numba.njit(cache=True, error_model="numpy", nogil=True)
EPS = np.finfo(float).eps


@_jit
def linear(t, y, p, out):
    """y' = M y, M = [[p0, p1], [p2, p3]]."""
    out[0] = p[0] * y[0] + p[1] * y[1]
    out[1] = p[2] * y[0] + p[3] * y[1]
    return 0


@_jit
def van_der_pol(t, y, p, out):
    """x'' = μ (1 − x²) x' − x, μ = p0."""
    out[0] = y[1]
    out[1] = p[0] * (1.0 - y[0] * y[0]) * y[1] - y[0]
    return 0


@_jit
def axes(t, y, q, out):
    """g0 = y1 (the x axis), g1 = y0 (the y axis)."""
    out[0] = y[1]
    out[1] = y[0]
    return 0


@_jit
def left_half(t, y, q, k):
    return 1 if y[0] < 0.0 else 0


@_jit
def straight(t, y, p, out):
    out[0] = 1.0
    out[1] = 0.0
    return 0


@_jit
def ball(t, y, q, out):
    """g = ‖y − (q0, 0)‖² − q1²: inside a ball on the x axis."""
    out[0] = (y[0] - q[0]) ** 2 + y[1] ** 2 - q[1] ** 2
    return 0


@_jit
def edge(t, y, q, out):
    out[0] = y[0] - q[0]
    return 0


@_jit
def wall(t, y, p, out):
    """y' = (1, 0), not finite beyond x = p0."""
    out[0] = 1.0 if y[0] <= p[0] else np.nan
    out[1] = 0.0
    return 0


@_jit
def stopper(t, y, p, out):
    """y' = (1, 0); the code 7 beyond x = p0."""
    out[0] = 1.0
    out[1] = 0.0
    return 7 if y[0] > p[0] else 0


@_jit
def wrong(t, y):
    return 0


ROTATION = np.array([0.0, -1.0, 1.0, 0.0])  # y(t) = (cos t, sin t) from (1, 0)
SPIRAL = np.array([-0.1, 1.0, -1.0, -0.1])


@pytest.fixture(scope="module")
def simulation() -> CompositeCallbacks:
    """Simulation I's compiled right-hand side and boundary events (the generated callbacks)."""
    return composite_callbacks(simulation1())


def problems(callbacks) -> dict:
    return {
        "linear": (linear, SPIRAL, (1.0, 0.0), 40.0),
        "van_der_pol": (van_der_pol, np.array([5.0]), (2.0, 0.0), 40.0),
        "simulation1": (callbacks.rhs, callbacks.params, (2.0, 2.0), 40.0),
    }


def python(function, p):
    """The compiled function as scipy's fun(t, y)."""

    def f(t, y):
        out = np.empty(len(y))
        function(float(t), np.ascontiguousarray(y, dtype=float), p, out)
        return out

    return f


@dataclass
class Step:
    t_old: float
    t: float
    y_old: np.ndarray
    y: np.ndarray
    F: np.ndarray
    proposed: float  # scipy's h_abs before the step
    trials: int
    next_step: float


def scipy_steps(function, p, y0, t_end, count, **options) -> list[Step]:
    """scipy's DOP853 stepped from Python (a dense output at every step, as the stepper asks for)."""
    solver = DOP853(python(function, p), 0.0, np.array(y0, dtype=float), t_end, **options)
    steps = []
    while solver.status == "running" and len(steps) < count:
        proposed, nfev, y_old = solver.h_abs, solver.nfev, solver.y.copy()
        solver.step()
        F = solver.dense_output().F
        trials = (solver.nfev - nfev - 3) // 12
        steps.append(Step(solver.t_old, solver.t, y_old, solver.y.copy(), F, proposed, trials, solver.h_abs))
    return steps


def interpolant(result, i) -> Dop853DenseOutput:
    """scipy's dense output of step i of a result."""
    return Dop853DenseOutput(result.t[i], result.t[i + 1], result.y[i], result.dense[i])


def test_the_tableau_is_scipys_bit_for_bit():
    for name in ("A", "B", "C", "D", "E3", "E5"):
        assert np.array_equal(getattr(dop853_tableau, name), getattr(dop853_coefficients, name)), name
    assert dop853_tableau.N_STAGES == dop853_coefficients.N_STAGES


@pytest.mark.parametrize("name", ["linear", "van_der_pol", "simulation1"])
def test_the_first_step_is_scipys_initial_step(simulation, name):
    function, p, y0, t_end = problems(simulation)[name]
    for rtol, atol in ((1e-3, 1e-6), (1e-9, 1e-12)):
        (step,) = scipy_steps(function, p, y0, t_end, 1, rtol=rtol, atol=atol)
        ours = integrate(function, 0.0, y0, t_end, params=p, rtol=rtol, atol=atol, max_steps=1)
        assert ours.rejected == step.trials - 1
        assert ours.t[1] == pytest.approx(step.t, rel=1e-13 if step.trials == 1 else 1e-6)


@pytest.mark.parametrize(("name", "rtol", "atol", "count"), [
    ("linear", 1e-6, 1e-9, 30), ("van_der_pol", 1e-6, 1e-9, 80), ("van_der_pol", 1e-3, 1e-6, 40),
    ("simulation1", 1e-9, 1e-12, 60), ("simulation1", 1e-3, 1e-6, 40),
])  # fmt: skip
def test_each_step_replayed_from_scipys_state_is_scipys_step(simulation, name, rtol, atol, count):
    function, p, y0, t_end = problems(simulation)[name]
    steps = scipy_steps(function, p, y0, t_end, count, rtol=rtol, atol=atol)
    assert name == "linear" or sum(s.trials > 1 for s in steps) > 0  # the replay covers rejected trials
    x = np.array([0.1, 0.25, 0.5, 0.75, 0.9])
    for s in steps:
        ours = integrate(
            function, s.t_old, s.y_old, t_end, params=p, rtol=rtol, atol=atol, first_step=s.proposed,
            max_steps=1,
        )  # fmt: skip
        assert (ours.status, ours.rejected) == (SegmentEnd.MAX_STEPS, s.trials - 1)
        assert ours.nfev == 12 * s.trials + 4  # f(t0, y0), 12 per trial, 3 for the dense output
        h = s.t - s.t_old
        if s.trials == 1:
            assert ours.t[1] == s.t  # the same step, t_old + h: bit for bit
        else:  # the rejected trials' error norms round differently: the retried step differs by ~1e-9
            assert ours.t[1] - s.t_old == pytest.approx(h, rel=1e-6)
        # rounding (sums of up to 16 terms with coefficients up to ~500), and the speed times a shorter step
        scale, shift = np.max(np.abs(s.y)), 10 * abs(ours.t[1] - s.t) * np.max(np.abs(s.y - s.y_old)) / h
        np.testing.assert_allclose(ours.y[1], s.y, rtol=0, atol=1e-12 * scale + shift)
        theirs = Dop853DenseOutput(s.t_old, s.t, s.y_old, s.F)(s.t_old + x * h).T
        mine = ours.sample(ours.t[0] + x * (ours.t[1] - ours.t[0]))
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-11 * scale + shift)
        assert ours.next_step == pytest.approx(s.next_step, rel=1e-5)


@pytest.mark.parametrize(("name", "rtol", "atol"), [
    ("linear", 1e-6, 1e-9), ("linear", 1e-9, 1e-12), ("van_der_pol", 1e-6, 1e-9), ("van_der_pol", 1e-9, 1e-12)
])  # fmt: skip
def test_whole_segments_take_scipys_steps(simulation, name, rtol, atol):
    function, p, y0, t_end = problems(simulation)[name]
    steps = scipy_steps(function, p, y0, t_end, 100_000, rtol=rtol, atol=atol)
    ours = integrate(function, 0.0, y0, t_end, params=p, rtol=rtol, atol=atol)
    assert ours.status == SegmentEnd.COMPLETED
    assert ours.steps == len(steps)
    assert ours.rejected == sum(s.trials - 1 for s in steps)
    np.testing.assert_allclose(ours.t[1:], [s.t for s in steps], rtol=1e-5)
    np.testing.assert_allclose(ours.end_y, steps[-1].y, rtol=0, atol=100 * rtol)


def test_a_linear_system_follows_its_exact_solution_on_the_steps_and_between():
    ours = integrate(linear, 0.0, (1.0, 0.0), 20.0, params=SPIRAL, rtol=1e-10, atol=1e-12)
    exact = np.array([expm(np.reshape(SPIRAL, (2, 2)) * t) @ (1.0, 0.0) for t in ours.t])
    np.testing.assert_allclose(ours.y, exact, rtol=0, atol=1e-9)
    grid = np.linspace(0.0, 20.0, 401)
    exact = np.array([expm(np.reshape(SPIRAL, (2, 2)) * t) @ (1.0, 0.0) for t in grid])
    np.testing.assert_allclose(ours.sample(grid), exact, rtol=0, atol=1e-9)


def test_simulation1_ends_where_scipy_ends(simulation):
    function, p, y0, _ = problems(simulation)["simulation1"]
    steps = scipy_steps(function, p, y0, 10.0, 100_000, rtol=1e-9, atol=1e-12)
    ours = integrate(function, 0.0, y0, 10.0, params=p, rtol=1e-9, atol=1e-12)
    assert ours.status == SegmentEnd.COMPLETED and ours.end_t == 10.0
    assert abs(ours.steps - len(steps)) <= 0.02 * len(steps)
    np.testing.assert_allclose(ours.end_y, steps[-1].y, rtol=0, atol=1e-7)


def test_the_dense_output_is_scipys_interpolant_to_the_last_bit():
    ours = integrate(van_der_pol, 0.0, (2.0, 0.0), 10.0, params=np.array([5.0]), rtol=1e-6, atol=1e-9)
    solution = OdeSolution(ours.t, [interpolant(ours, i) for i in range(ours.steps)])
    grid = np.concatenate([np.linspace(0.0, 10.0, 1001), ours.t])  # step ends: on the earlier step
    assert np.array_equal(ours.sample(grid), solution(grid).T)
    np.testing.assert_allclose(ours.sample(ours.t), ours.y, rtol=0, atol=1e-12)


def test_the_integrator_is_compiled_once_for_every_right_hand_side():
    integrate(linear, 0.0, (1.0, 0.0), 1.0, params=ROTATION)
    integrate(van_der_pol, 0.0, (2.0, 0.0), 1.0, params=np.array([5.0]))
    integrate(straight, 0.0, (0.0, 0.0), 1.0, events=EventSet(edge, [1], [True], [0.5]))
    assert len(integrate_kernel().overloads) == 1


# --- events ---

OPTIONS = {"rtol": 1e-10, "atol": 1e-12, "max_step": np.inf, "max_steps": 10_000, "output_dt": 1e9}


def stepper_events(function, q, m, directions, terminal, condition=None, samples=0):
    """The same events as the stepper's EventFunctions (each g_k from the compiled function)."""

    def g(k):
        def value(t, y):
            out = np.empty(m)
            function(float(t), np.ascontiguousarray(y, dtype=float), q, out)
            return out[k]

        return value

    always = lambda t, y: True  # noqa: E731
    cond = always if condition is None else (lambda t, y: bool(condition(t, np.asarray(y, float), q, 0)))
    return [EventFunction(g(k), directions[k], terminal[k], k, cond, samples) for k in range(m)]


def brent_on_our_step(result, j, function, q, m):
    """The stepper's location of event j of a result (its ``_locate``): brentq on the dense output of the
    step it lies in (no inner samples)."""
    k, t = result.event_index[j], result.event_t[j]
    i = int(np.clip(np.searchsorted(result.t, t, side="left") - 1, 0, result.steps - 1))
    dense = interpolant(result, i)

    def g(s):
        out = np.empty(m)
        function(float(s), np.ascontiguousarray(dense(s)), q, out)
        return out[k]

    a, b = result.t[i], result.t[i + 1]
    if g(a) == 0.0:
        return a
    if g(b) == 0.0 or g(a) * g(b) > 0.0:
        return b
    return brentq(g, a, b, xtol=4 * EPS * max(1.0, abs(b)), rtol=4 * EPS)


def test_zeros_are_located_as_brentq_on_the_dense_output_in_their_direction():
    events = EventSet(axes, [-1, 1], [False, False])
    ours = integrate(linear, 0.0, (1.0, 0.0), 7.0, params=ROTATION, events=events, rtol=1e-10, atol=1e-12)
    assert ours.status == SegmentEnd.COMPLETED
    assert list(ours.event_index) == [0, 1]  # sin t down at π, cos t up at 3π/2; not cos t down at π/2
    np.testing.assert_allclose(ours.event_t, [np.pi, 1.5 * np.pi], rtol=0, atol=1e-9)
    for j in range(2):
        assert ours.event_t[j] == brent_on_our_step(ours, j, axes, np.zeros(0), 2)
        i = np.searchsorted(ours.t, ours.event_t[j]) - 1
        assert np.array_equal(ours.event_y[j], interpolant(ours, i)(ours.event_t[j]))
    reference = integrate_segment(
        python(linear, ROTATION), 0.0, np.array([1.0, 0.0]), 7.0,
        stepper_events(axes, np.zeros(0), 2, [-1, 1], [False, False]), OPTIONS, Segment(),
    )  # fmt: skip
    np.testing.assert_allclose(ours.event_t, [c.t for c in reference.crossings], rtol=0, atol=1e-11)


def test_a_terminal_event_ends_the_segment_only_where_its_condition_holds():
    events = EventSet(axes, [0, -1], [True, False], condition=left_half)  # y1 = 0 where x < 0: at π
    ours = integrate(linear, 0.0, (1.0, 0.0), 10.0, params=ROTATION, events=events, rtol=1e-10, atol=1e-12)
    assert ours.status == SegmentEnd.EVENT
    assert list(ours.event_index) == [1, 0]  # x = 0 downward at π/2 logged, then the stop at π
    assert list(ours.event_fired) == [False, True]
    assert ours.end_t == ours.event_t[-1] == pytest.approx(np.pi, abs=1e-9)
    np.testing.assert_allclose(ours.end_y, (-1.0, 0.0), atol=1e-9)
    assert ours.t[-1] >= ours.end_t and ours.t[-2] < ours.end_t  # the step that crossed is kept
    assert np.array_equal(ours.sample(ours.end_t), ours.end_y)
    reference = integrate_segment(
        python(linear, ROTATION), 0.0, np.array([1.0, 0.0]), 10.0,
        stepper_events(axes, np.zeros(0), 2, [0, -1], [True, False], left_half), OPTIONS, Segment(),
    )  # fmt: skip
    assert reference.end == "event"
    assert [(c.event.label, c.fired) for c in reference.crossings] == [(1, False), (0, True)]


def test_the_samples_are_the_steppers_start_step_ends_grid_and_event():
    events = EventSet(axes, [0, -1], [True, False], condition=left_half)
    ours = integrate(linear, 0.0, (1.0, 0.0), 10.0, params=ROTATION, events=events, rtol=1e-10, atol=1e-12)
    times, states = ours.samples(0.1)
    grid = np.arange(1, 32) * 0.1  # below the stop at π
    assert np.all(np.diff(times) > 0) and times[-1] == ours.end_t
    assert set(grid) | set(ours.t[:-1]) | {ours.end_t} == set(times)
    np.testing.assert_allclose(states, np.stack([np.cos(times), np.sin(times)], axis=1), atol=1e-9)
    stepper = stepper_events(axes, np.zeros(0), 2, [0, -1], [True, False], left_half)
    reference = integrate_segment(
        python(linear, ROTATION),
        0.0,
        np.array([1.0, 0.0]),
        10.0,
        stepper,
        {**OPTIONS, "output_dt": 0.1},
        Segment(),
    )
    assert len(times) == len(reference.times)
    np.testing.assert_allclose(times, reference.times, rtol=1e-6)  # the step ends: scipy's, to its noise
    theirs = dict(zip(reference.times, reference.states, strict=True))
    on_grid = [(t, y) for t, y in zip(times, states, strict=True) if t in set(grid)]
    assert len(on_grid) == len(grid)  # the grid: the same times, the same states
    np.testing.assert_allclose([y for _, y in on_grid], [theirs[t] for t, _ in on_grid], rtol=0, atol=1e-10)


def test_an_event_at_zero_is_armed_only_once_it_left_zero_after_a_restart():
    start = (math.cos(1e-13), -math.sin(1e-13))  # y1 = −1e-13: crosses zero upward at once
    events = EventSet(axes, [1, 1], [True, False])
    options = {"params": ROTATION, "events": events, "rtol": 1e-10, "atol": 1e-12}
    first = integrate(linear, 0.0, start, 7.0, **options)
    assert first.status == SegmentEnd.EVENT and first.end_t == pytest.approx(1e-13, abs=1e-14)
    again = integrate(linear, 0.0, start, 7.0, restart=True, **options)
    assert again.status == SegmentEnd.EVENT and again.end_t == pytest.approx(2 * np.pi, abs=1e-9)
    assert list(again.event_index) == [1, 0]  # x = 0 upward at 3π/2, then the stop at 2π
    stepper = stepper_events(axes, np.zeros(0), 2, [1, 1], [True, False])
    for restart, result in ((False, first), (True, again)):
        reference = integrate_segment(
            python(linear, ROTATION), 0.0, np.array(start), 7.0, stepper, OPTIONS, Segment(), restart=restart
        )
        assert reference.times[-1] == pytest.approx(result.end_t, abs=1e-11)


def test_inner_samples_catch_a_step_that_passes_through_a_small_ball():
    def run(samples):
        events = EventSet(ball, [-1], [True], [5.0, 0.2], samples=[samples])
        return integrate(straight, 0.0, (0.0, 0.0), 10.0, events=events, rtol=1e-10, atol=1e-12)

    missed, seen = run(0), run(4)
    assert missed.status == SegmentEnd.COMPLETED  # a step over the whole ball, its ends outside
    assert np.any((missed.t[:-1] < 4.8) & (missed.t[1:] > 5.2))
    assert seen.status == SegmentEnd.EVENT
    assert seen.end_t == pytest.approx(4.8, abs=1e-9)


def test_simulation1_boundary_crossings_are_the_steppers(simulation):
    cb = simulation
    ours = integrate(cb.rhs, 0.0, (2.0, 2.0), 30.0, params=cb.params, events=cb.events, rtol=1e-9, atol=1e-12)
    assert ours.status == SegmentEnd.COMPLETED and len(ours.event_t) >= 10
    assert np.all(np.diff(ours.event_t) >= 0)
    kinds = [cb.labels[k][0] for k in ours.event_index]
    assert {"enter_reactive", "leave_reactive"} <= set(kinds)
    for j in range(len(ours.event_t)):  # each crossing: brentq's zero on the dense output of our step
        located = brent_on_our_step(ours, j, cb.events.function, cb.events.params, cb.events.count)
        assert abs(ours.event_t[j] - located) <= 1e-12
    m = cb.events.count
    events = stepper_events(cb.events.function, cb.events.params, m, cb.events.directions, cb.events.terminal)
    options = {**OPTIONS, "rtol": 1e-9}
    reference = integrate_segment(
        python(cb.rhs, cb.params), 0.0, np.array([2.0, 2.0]), 30.0, events, options, Segment()
    )
    assert [c.event.label for c in reference.crossings] == list(ours.event_index)
    np.testing.assert_allclose(ours.event_t, [c.t for c in reference.crossings], rtol=0, atol=1e-7)


# --- endings ---


def test_a_right_hand_side_that_stops_being_finite_ends_with_the_partial_result():
    ours = integrate(wall, 0.0, (0.0, 0.0), 5.0, params=np.array([1.0]), rtol=1e-9, atol=1e-12)
    assert ours.status == SegmentEnd.NONFINITE
    assert ours.steps > 0 and np.all(np.isfinite(ours.y)) and np.all(np.isfinite(ours.dense))
    assert 1.0 - 1e-9 < ours.end_t <= 1.0 and ours.end_y[0] <= 1.0
    np.testing.assert_allclose(ours.y[:, 0], ours.t, atol=1e-12)
    at_start = integrate(wall, 0.0, (2.0, 0.0), 5.0, params=np.array([1.0]))
    assert (at_start.status, at_start.steps, at_start.end_t) == (SegmentEnd.NONFINITE, 0, 0.0)


def test_a_right_hand_side_that_returns_a_code_stops_there_with_the_partial_result():
    ours = integrate(stopper, 0.0, (0.0, 0.0), 5.0, params=np.array([1.0]), rtol=1e-9, atol=1e-12)
    assert (ours.status, ours.stop_code) == (SegmentEnd.STOPPED, 7)
    assert ours.stop_y[0] > 1.0 and ours.stop_t > ours.end_t
    assert ours.steps > 0 and ours.end_t <= 1.0 and ours.end_t == ours.t[-1]


def test_max_steps_and_an_empty_interval():
    ours = integrate(linear, 0.0, (1.0, 0.0), 100.0, params=ROTATION, max_steps=3)
    assert (ours.status, ours.steps, ours.end_t) == (SegmentEnd.MAX_STEPS, 3, ours.t[3])
    empty = integrate(linear, 2.0, (1.0, 0.0), 2.0, params=ROTATION)
    assert (empty.status, empty.steps, empty.end_t) == (SegmentEnd.COMPLETED, 0, 2.0)
    assert np.array_equal(empty.sample([2.0]), [[1.0, 0.0]])


@pytest.mark.parametrize(("change", "name"), [
    ({"rhs": lambda t, y: y}, "rhs"), ({"rhs": wrong}, "rhs"), ({"y0": ()}, "y0"),
    ({"y0": (1.0, np.nan)}, "y0"), ({"y0": [[1.0, 0.0]]}, "y0"), ({"t0": np.inf}, "t0"),
    ({"t_end": -1.0}, "t_end"), ({"rtol": 0.0}, "rtol"), ({"atol": -1.0}, "atol"),
    ({"atol": (1.0, 1.0, 1.0)}, "atol"), ({"max_step": 0.0}, "max_step"), ({"first_step": 2.0}, "first_step"),
    ({"first_step": 0.0}, "first_step"), ({"max_steps": -1}, "max_steps"), ({"max_steps": 1.5}, "max_steps"),
    ({"params": np.zeros((2, 2))}, "params"), ({"events": "axes"}, "events"),
])  # fmt: skip
def test_bad_arguments_name_the_parameter(change, name):
    arguments = {"rhs": linear, "t0": 0.0, "y0": (1.0, 0.0), "t_end": 1.0, "params": ROTATION, **change}
    rhs, t0, y0, t_end = (arguments.pop(key) for key in ("rhs", "t0", "y0", "t_end"))
    with pytest.raises(ParameterError) as raised:
        integrate(rhs, t0, y0, t_end, **arguments)
    assert raised.value.name == name


@pytest.mark.parametrize(("arguments", "name"), [
    ((axes, [2, 1], [True, False]), "events.directions"),
    ((axes, [1, 1], [True]), "events.terminal"),
    ((axes, [1, 1], [True, False], (), [1, -1]), "events.samples"),
    ((lambda t: t, [1], [True]), "events.function"),
    ((axes, [1], [True], (), None, wrong), "events.condition"),
])  # fmt: skip
def test_bad_events_name_the_parameter(arguments, name):
    with pytest.raises(ParameterError) as raised:
        EventSet(*arguments)
    assert raised.value.name == name

"""Bad arguments to the public API get a ParameterError that names the argument, the rule and the value
(issue 15, items 9 and 10): never a TypeError, AttributeError, OverflowError or numpy's ValueError, and
never a silently accepted value."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gvfield as gv
from gvfield import ParameterError
from gvfield.errors import SHOWN
from gvfield.paper.simulations import simulation1
from gvfield.simulation.simulator import MAX_SAMPLES


@pytest.fixture(scope="module")
def field() -> gv.CompositeField:
    return simulation1()


def _raises(call, name: str, rule: str) -> ParameterError:
    with pytest.raises(ParameterError) as info:
        call()
    error = info.value
    assert error.name == name and rule in error.rule, str(error)
    assert "\n" not in str(error) and len(str(error)) < 400
    return error


def test_composite_obstacles_must_be_a_sequence() -> None:
    _raises(lambda: gv.CompositeField(gv.circle((0, 0), 2), None), "obstacles", "a sequence of Obstacle")
    _raises(lambda: gv.CompositeField(gv.circle((0, 0), 2), "ab"), "obstacles", "a sequence of Obstacle")


@pytest.mark.parametrize(
    ("point", "t", "name"),
    [
        (None, 0.0, "point"),
        (np.ones((2, 2)), 0.0, "point"),
        (("1", "2"), 0.0, "point"),
        ((1 + 1j, 0.0), 0.0, "point"),
        ((1.0,), 0.0, "point"),
        ((math.nan, 0.0), 0.0, "point"),
        ((1.0, -1.0), math.inf, "t"),
        ((1.0, -1.0), math.nan, "t"),
        ((1.0, -1.0), "0", "t"),
    ],
)
def test_one_point_calls_check_the_point_and_the_time(field, point, t, name: str) -> None:
    for call in (field.at, field.derivatives_at):
        _raises(lambda call=call: call(point, t), name, "")


def test_one_point_calls_take_numbers_of_any_real_type(field) -> None:
    expected = field.at((1.0, -1.0))
    for point in ((1, -1), np.array([1.0, -1.0]), (np.float32(1.0), np.int64(-1))):
        np.testing.assert_array_equal(field.at(point, t=np.float64(0.0)), expected)


@pytest.mark.parametrize(
    "points", [[[1 + 1j, 0.0]], [["1", "2"]], [[True, False]], [[1.0, 2.0], [3.0]], "ab"]
)
def test_field_points_must_be_real_numbers(field, points) -> None:
    _raises(lambda: field(points), "points", "of real numbers")


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"robot": "x"}, "robot", "a robot model"),
        ({"stall_time": -1}, "stall_time", "positive"),
        ({"stall_time": math.inf}, "stall_time", "finite"),
        ({"stall_speed": math.nan}, "stall_speed", "finite"),
        ({"stall_speed": -1e-6}, "stall_speed", "≥ 0"),
        ({"max_steps": 0}, "max_steps", "an integer in [1, "),
        ({"max_steps": 1.5}, "max_steps", "an integer in [1, "),
        ({"max_steps": True}, "max_steps", "an integer in [1, "),
        ({"max_steps": 10**20}, "max_steps", "an integer in [1, 1e+15]"),
        ({"rtol": "1e-6"}, "rtol", "a real number"),
        ({"engine": np.array(["compiled", "python"])}, "engine", "one of"),
        ({"output_dt": 0.0}, "output_dt", "positive"),
    ],
)
def test_simulate_checks_its_options(field, kwargs: dict, name: str, rule: str) -> None:
    _raises(lambda: gv.simulate(field, (1.0, -1.0), 5.0, **kwargs), name, rule)


@pytest.mark.parametrize(
    ("x0", "t_final", "name", "rule"),
    [
        ("ab", 5.0, "x0", "real numbers"),
        ((1.0, "b"), 5.0, "x0", "real numbers"),
        ((1.0, -1.0, 0.0), 5.0, "x0", "a state of 2"),
        ((1.0, -1.0), 10**400, "t_final", "finite"),  # an int too large for a float: no OverflowError
        ((1.0, -1.0), 1e308, "t_final", "output samples"),  # refused up front, not run for minutes
        ((1.0, -1.0), 1e7, "t_final", "output samples"),
    ],
)
def test_simulate_checks_the_start_and_bounds_the_horizon(field, x0, t_final, name: str, rule: str) -> None:
    error = _raises(lambda: gv.simulate(field, x0, t_final), name, rule)
    if rule == "output samples":
        assert f"{MAX_SAMPLES:.0e}" in error.rule


def test_the_horizon_limit_follows_the_output_spacing(field) -> None:
    run = gv.simulate(field, (1.0, -1.0), 20.0, output_dt=1.0)
    assert run.status == "completed"
    _raises(lambda: gv.simulate(field, (1.0, -1.0), 1e7, output_dt=0.5), "t_final", "output samples")


def test_a_long_value_is_shown_on_one_short_line() -> None:
    error = ParameterError("x", "short", np.arange(10_000.0).reshape(100, 100))
    text = str(error)
    assert "\n" not in text and text.endswith("…") and len(text) <= len("x: must be short; got ") + SHOWN


# -- the NaN policy of the evaluation layer (item 11) -------------------------------------------------
@pytest.mark.parametrize(
    ("formula", "point", "method"),
    [
        ("log(x) + y", (-1.0, 0.0), "value"),
        ("sqrt(x) + y", (-1.0, 0.0), "value"),
        ("1/x + y", (0.0, 0.0), "value"),
        ("exp(1000*x) + y", (1.0, 0.0), "value"),
        ("atan2(y, x)", (0.0, 0.0), "gradient"),
        ("sqrt(x**2 + y**2)", (0.0, 0.0), "hessian"),
    ],
)
def test_implicit_outside_its_domain_raises_like_the_composite(formula: str, point, method: str) -> None:
    phi = gv.Implicit(formula)
    with pytest.raises(gv.EvaluationError, match=r"not finite at 1 point\(s\), first at"):
        getattr(phi, method)([point, (0.5, 0.5)])
    with gv.nonfinite_allowed():  # where the caller asks for them: NaN and ±inf, as numpy gives
        values = getattr(phi, method)([point, (0.5, 0.5)])
    assert not np.all(np.isfinite(values[0])) and np.all(np.isfinite(values[1]))


def test_a_primitive_far_from_the_origin_overflows_with_an_error() -> None:
    with pytest.raises(gv.EvaluationError, match="not finite"):
        gv.circle((1e200, 0.0), 1.0).value([[0.0, 0.0]])


def test_the_analyses_still_handle_formulas_with_a_domain() -> None:
    """The package's own algorithms take the non-finite values themselves (they run inside
    nonfinite_allowed): an obstacle whose φ is undefined on a small disc inside it is built and
    simulated (and the far-field sample of Assumption yuri, where exp(−x) overflows, is in
    tests/test_conditions.py)."""
    obstacle = gv.Obstacle("(x - 2)**2 + y**2 - 0.25 + 0.01*sqrt((x - 2.3)**2 + y**2 - 0.0025)", c=-0.1)
    field = gv.CompositeField(gv.circle((0.0, 0.0), 2.0), [obstacle])
    with pytest.raises(gv.EvaluationError):
        obstacle.reactive.value([2.3, 0.0])  # a user's own call: the error
    run = gv.simulate(field, (0.0, 2.5), 10.0)
    assert run.status == "completed" and np.all(np.isfinite(run.states))


# -- simulate_batch: bounded work, validated arguments -------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "t_final", "name", "rule"),
    [
        ({"dt": 0.01, "chunk": 0}, 1.0, "chunk", "an integer in [1, "),
        ({"dt": 0.01, "chunk": 2.5}, 1.0, "chunk", "an integer in [1, "),
        ({"dt": 0.01}, 1e308, "t_final", "RK4 steps"),  # was an OverflowError
        ({"dt": 1e-3}, 1e6, "t_final", "RK4 steps"),
        ({"method": "dop853"}, 1e7, "t_final", "method='dop853'"),
        ({"method": "rk5"}, 1.0, "method", "one of"),
    ],
)
def test_simulate_batch_bounds_its_work(field, kwargs: dict, t_final: float, name: str, rule: str) -> None:
    _raises(lambda: gv.simulate_batch(field, [[1.0, -1.0]], t_final, **kwargs), name, rule)

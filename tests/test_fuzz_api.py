"""Fuzzing the public API (issue 15): arbitrary values in one argument at a time — wrong types, NaN, ±inf,
huge and tiny numbers, integers too large for a float, complex numbers, strings, bytes, booleans, ragged
and nested lists, arrays of any dtype and shape — and every call either works (and then returns finite
numbers, or a Trajectory with a status) or raises a GvfieldError: never another exception, never a
silent NaN. The work of every call is bounded by the API's own limits (small horizons here; larger ones
are refused by MAX_SAMPLES / MAX_STEPS). ``HYPOTHESIS_PROFILE=nightly`` runs thousands of examples."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import gvfield as gv
from gvfield.errors import GvfieldError
from gvfield.paper.simulations import simulation1
from gvfield.simulation.simulator import STATUSES

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.integers(min_value=10**300, max_value=10**400),
    st.sampled_from([0, 1, -1, 0.0, -0.0, 1e-300, 5e-324, 1e308, -1e308, 0.5, 2, 3]),
)
SCALARS = st.one_of(
    NUMBERS,
    st.none(),
    st.booleans(),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.binary(max_size=4),
    st.sampled_from(["1", "nan", "inf", "x", "", "[1, 2]", "__import__('os')"]),
)
ARRAYS = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.float32, np.int64, np.bool_, np.complex128, np.dtype("U3")]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
)
JUNK = st.one_of(
    SCALARS,
    ARRAYS,
    st.lists(SCALARS, max_size=4),
    st.lists(st.lists(NUMBERS, max_size=3), max_size=3),  # ragged or not
    st.tuples(NUMBERS, NUMBERS),
    st.dictionaries(st.text(max_size=2), NUMBERS, max_size=2),
)


@pytest.fixture(scope="module")
def field() -> gv.CompositeField:
    return simulation1()


def _outcome(call) -> object:
    """The call's result, or None if it raised a GvfieldError; any other exception fails the test."""
    try:
        return call()
    except GvfieldError as error:
        assert "\n" not in str(error), str(error)  # one line
        return None


def _finite(result: object) -> None:
    """What an evaluation returned holds only finite numbers."""
    if result is None:
        return
    for part in result if isinstance(result, tuple) else (result,):
        assert np.all(np.isfinite(np.asarray(part, dtype=float)))


@given(points=JUNK, t=st.one_of(st.just(0.0), SCALARS))
def test_field_evaluations(field, points, t) -> None:
    _finite(_outcome(lambda: field(points, t)))
    _finite(_outcome(lambda: field.jacobian(points, t)))
    _finite(_outcome(lambda: field.at(points, t)))


@given(text=st.text(alphabet="xyzt0123456789.+-*/()e ,sincoqrtlgpa", max_size=40), points=JUNK)
def test_formulas_and_their_values(text: str, points) -> None:
    phi = _outcome(lambda: gv.Implicit(text))
    if phi is None:
        return
    _finite(_outcome(lambda: phi.value(points)))
    _finite(_outcome(lambda: phi.gradient([[0.5, 0.25], [2.0, -1.0]])))


@given(center=JUNK, radius=JUNK, c=JUNK, k=JUNK)
def test_primitives_and_obstacles(center, radius, c, k) -> None:
    circle = _outcome(lambda: gv.circle(center, radius))
    if circle is not None:
        _finite(_outcome(lambda: circle.value([[0.0, 0.0]])))
    disc = gv.circle((3.0, 0.0), 1.0)
    _outcome(lambda: gv.Obstacle(disc, c=c))
    _outcome(lambda: gv.Obstacle(disc, c=-0.5, k=k))


@given(path=st.one_of(JUNK, st.just("x**2 + y**2 - 4")), obstacles=JUNK, k=JUNK, l1=JUNK, normalized=JUNK)
def test_composite_construction(path, obstacles, k, l1, normalized) -> None:
    obstacle = gv.Obstacle(gv.circle((2.0, 0.0), 0.5), c=-0.2)
    _outcome(lambda: gv.CompositeField(path, [obstacle]))
    _outcome(lambda: gv.CompositeField("x**2 + y**2 - 4", obstacles))
    _outcome(lambda: gv.CompositeField("x**2 + y**2 - 4", [obstacle], k=k, l1=l1, normalized=normalized))


def _trajectory(run: object) -> None:
    if run is None:
        return
    assert run.status in STATUSES and np.all(np.isfinite(run.states)) and len(run.t) >= 1


@given(x0=JUNK, t_final=st.one_of(SCALARS, st.floats(0.01, 0.5)))
def test_simulate_start_and_horizon(field, x0, t_final) -> None:
    _trajectory(_outcome(lambda: gv.simulate(field, x0, 0.3)))
    _trajectory(_outcome(lambda: gv.simulate(field, (1.0, -1.0), t_final, max_steps=200)))


OPTIONS = (
    "rtol",
    "atol",
    "max_step",
    "max_steps",
    "stall_speed",
    "stall_time",
    "output_dt",
    "engine",
    "robot",
)


@given(name=st.sampled_from(OPTIONS), value=JUNK)
def test_simulate_options(field, name: str, value) -> None:
    _trajectory(_outcome(lambda: gv.simulate(field, (1.0, -1.0), 0.3, **{name: value})))


@given(
    x0=JUNK,
    t_final=st.one_of(SCALARS.filter(lambda v: not isinstance(v, int | float) or abs(v) < 5 or abs(v) > 1e9)),
    dt=JUNK,
    chunk=JUNK,
)
def test_simulate_batch_arguments(field, x0, t_final, dt, chunk) -> None:
    def result(batch: object) -> None:
        if batch is not None:
            assert np.all(np.isfinite(batch.final_states)) or np.any(batch.status == "diverged")

    result(_outcome(lambda: gv.simulate_batch(field, x0, 0.3, dt=0.05)))
    result(_outcome(lambda: gv.simulate_batch(field, [[1.0, -1.0]], t_final, dt=0.05)))
    result(_outcome(lambda: gv.simulate_batch(field, [[1.0, -1.0]], 0.3, dt=dt)))
    result(_outcome(lambda: gv.simulate_batch(field, [[1.0, -1.0]], 0.3, dt=0.05, chunk=chunk)))


# -- the analyses, the switching construction and the controller ---------------------------------------
#: Fewer examples for the slower constructions (each builds or traces something).
SLOW = settings(max_examples=max(8, settings.default.max_examples // 4))


@pytest.fixture(scope="module")
def alone() -> gv.CompositeField:
    """A path without obstacles: its check is quick."""
    return gv.CompositeField(gv.circle((0.0, 0.0), 2.0), [])


@SLOW
@given(x0=JUNK, bounds=JUNK, resolution=JUNK, level=JUNK)
def test_analyses(field, alone, x0, bounds, resolution, level) -> None:
    _outcome(lambda: gv.check(alone, x0=x0))
    _outcome(lambda: gv.find_equilibria(alone, bounds))
    _outcome(lambda: gv.find_equilibria(alone, [(-3, 3), (-3, 3)], resolution=resolution))
    _outcome(lambda: gv.trace_level(field.obstacles[1].reactive, level, [(0, 3), (-1.5, 1.5)]))
    _outcome(lambda: gv.trace_level(field.obstacles[1].reactive, 0.0, bounds))


@pytest.fixture(scope="module")
def deadlock() -> gv.CompositeField:
    from gvfield.paper.simulations import simulation2

    return simulation2()


@SLOW
@given(name=st.sampled_from(["epsilon", "delta", "k_delta", "eps_o", "normalized"]), value=JUNK)
def test_switching_construction(deadlock, name: str, value) -> None:
    switching = _outcome(lambda: gv.SwitchingField(deadlock, **{name: value}))
    if switching is not None:
        _finite(
            _outcome(
                lambda: switching.vector(
                    np.array([2.0, 0.0]), 0.0, switching.initial_mode(np.array([2.0, 0.0]), 0.0)
                )
            )
        )


@given(state=JUNK, t=JUNK, robot=st.one_of(JUNK, st.just(gv.Unicycle(1.0, 3.0))))
def test_controller(field, state, t, robot) -> None:
    controller = _outcome(lambda: gv.Controller(field, robot))
    if controller is None:
        controller = gv.Controller(field)
    _finite(_outcome(lambda: controller(state, t)))

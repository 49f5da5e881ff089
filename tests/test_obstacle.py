"""Obstacles: reactive boundary φᵢ = 0, repulsive boundary φᵢ = cᵢ (paper eq. eq_boundaries).

Sign convention (the paper's Assumption 1): φᵢ < 0 inside, cᵢ < 0, the repulsive area {φᵢ < cᵢ} is
non-empty and inside the bounded reactive area {φᵢ < 0}. Every validation message is checked.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from gvfield import ExpressionError, GuidingField, Implicit, Obstacle, ParameterError
from gvfield.model.primitives import cassini, circle, ellipse, superellipse

coordinate = st.floats(-5.0, 5.0)
size = st.floats(0.3, 3.0)


def test_the_papers_obstacles_are_accepted() -> None:
    obstacle = Obstacle(ellipse((0, -2), (1, 0.5)), c=-0.72)
    assert obstacle.c == -0.72 and obstacle.k == 1.0 and obstacle.direction == 1 and obstacle.dim == 2
    Obstacle(ellipse((2.0, 0.0), (1.0, 0.5), angle=math.pi / 4), c=-0.72)
    Obstacle(ellipse((-2.6, 0.0), (0.5, 1.0)), c=-0.2)
    Obstacle(cassini((0.9, 2.0), (-0.9, 2.0), 0.9), c=-0.23)
    # the Cassini oval's minimum −0.9 is at its foci (the origin seed sees the saddle, φ = −0.24)
    Obstacle(cassini((0.9, 2.0), (-0.9, 2.0), 0.9), c=-0.89)


def test_formula_strings_are_accepted() -> None:
    obstacle = Obstacle("x**2 + y**2 - 1", c=-0.5, k=0.4, direction=-1)
    assert isinstance(obstacle.reactive, Implicit)
    assert obstacle.reactive == Implicit("x**2 + y**2 - 1")
    assert obstacle == Obstacle(Implicit("x**2 + y**2 - 1"), c=-0.5, k=0.4, direction=-1)
    assert float(obstacle.reactive.value([0.0, 0.0])) == -1.0
    # the paper's unusual boundary of the switching example (Simulation II)
    Obstacle("2*x**4 + 2*(y + 1)**4 - 3*x**2*(y + 1)**2 - 2", c=-1.5, k=0.4)


def test_numbers_are_converted() -> None:
    obstacle = Obstacle(circle((0, 0), 1), c=-1 / 2, k=2, direction=-1)
    assert isinstance(obstacle.c, float) and isinstance(obstacle.k, float) and obstacle.k == 2.0
    assert obstacle.direction == -1 and isinstance(obstacle.direction, int)
    assert Obstacle(circle((0, 0), 1), c=np.float32(-0.5)).c == -0.5


def test_reactive_field() -> None:
    obstacle = Obstacle(circle((1, 0), 1), c=-0.5, k=0.3, direction=-1)
    field = obstacle.field
    assert isinstance(field, GuidingField)
    assert (field.phi, field.k, field.direction) == (obstacle.reactive, 0.3, -1)
    # χ_R = γ E∇φ − k φ ∇φ at (2, 0): φ = 0, ∇φ = (2, 0) → (0, −2)
    assert_allclose(field([2.0, 0.0]), [0.0, -2.0])


def test_obstacles_far_from_the_origin() -> None:
    # a bounded obstacle anywhere is fine: the minimizer walks a long way from the origin seed to the
    # minimum φ = −1 at the centre, so a c just above it is accepted, and one below it is refused naming it
    for centre in [(50.0, 0.0), (2000.0, 0.0), (-3e4, 1e5)]:
        obstacle = Obstacle(circle(centre, 1.0), c=-0.99)
        assert obstacle.c == -0.99 and obstacle.reactive.value(centre) == pytest.approx(-1.0)
        lowest = re.escape(f"the lowest φ found is -1 at {list(centre)}")
        with pytest.raises(ParameterError, match=f"^c: must be above the minimum of φ .*{lowest}"):
            Obstacle(circle(centre, 1.0), c=-1.5)


def test_three_dimensional_and_moving_obstacles() -> None:
    ball = Obstacle("x**2 + y**2 + z**2 - 1", c=-0.5, v=(1, 0, 0))
    assert ball.dim == 3
    assert ball.v == ((1.0, 0.0, 0.0),)
    assert Obstacle("x1**2 + x2**2 + x3**2 + x4**2 - 1", c=-0.5, v=[(1, 0, 0, 0), (0, 1, 0, 0)]).dim == 4
    moving = circle((0.0, 0.0), 1.0).moving((1.0, 0.0))
    assert Obstacle(moving, c=-0.5).reactive.time_varying


@pytest.mark.parametrize(
    ("reactive", "v", "rule"),
    [
        ("x**2 + y**2 + z**2 - 1", (), "1 finite constant vector"),
        ("x**2 + y**2 + z**2 - 1", (1, 0), "1 finite constant vector"),
        ("x**2 + y**2 + z**2 - 1", (1, math.nan, 0), "1 finite constant vector"),
        ("x**2 + y**2 + z**2 - 1", (0, 0, 0), "linearly independent"),
        ("x**2 + y**2 - 1", (1, 0), "empty in ℝ²"),
        ("x1**2 + x2**2 + x3**2 + x4**2 - 1", [(1, 0, 0, 0), (2, 0, 0, 0)], "linearly independent"),
        ("x1**2 + x2**2 + x3**2 + x4**2 - 1", (1, 0, 0, 0), "2 finite constant vector"),
    ],
)
def test_bypass_vectors_are_validated(reactive: str, v: object, rule: str) -> None:
    dim = 4 if "x4" in reactive else None
    with pytest.raises(ParameterError, match=f"^v: must be {rule}"):
        Obstacle(Implicit(reactive, dim=dim), c=-0.5, v=v)


@given(o=st.tuples(coordinate, coordinate), r=size, fraction=st.floats(0.01, 0.99))
def test_any_level_above_the_minimum(o: tuple, r: float, fraction: float) -> None:
    obstacle = Obstacle(circle(o, r), c=-fraction * r**2)
    assert obstacle.c == -fraction * r**2


# -- c ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("c", [0.0, -0.0, 0.5, 1e-300, 72])
def test_c_must_be_negative(c: float) -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle(circle((0, 0), 1), c=c)
    message = str(error.value)
    assert error.value.name == "c"
    assert message.startswith("c: must be negative")
    assert "inside the reactive boundary" in message
    assert "if your φ is positive inside the obstacle, pass -φ and -c" in message
    assert message.endswith(f"got {c!r}")


@pytest.mark.parametrize(("c", "rule"), [(math.nan, "finite"), (-math.inf, "finite"), (math.inf, "finite")])
def test_c_must_be_finite(c: float, rule: str) -> None:
    with pytest.raises(ParameterError, match=f"^c: must be a {rule} real number; got") as error:
        Obstacle(circle((0, 0), 1), c=c)
    assert error.value.name == "c"


@pytest.mark.parametrize("c", ["minus one", None, [-0.5]])
def test_c_must_be_a_number(c: object) -> None:
    with pytest.raises(ParameterError, match=r"^c: must be a real number") as error:
        Obstacle(circle((0, 0), 1), c=c)  # type: ignore[arg-type]
    assert error.value.name == "c"


@given(o=st.tuples(coordinate, coordinate), r=size, below=st.floats(1.0001, 3.0))
def test_c_below_the_minimum(o: tuple, r: float, below: float) -> None:
    # {φ < c} is empty: the message gives the lowest φ found (−r² at the centre) and the valid range
    c = -below * r**2
    with pytest.raises(ParameterError) as error:
        Obstacle(circle(o, r), c=c)
    message = str(error.value)
    assert error.value.name == "c"
    assert "above the minimum of φ so that the repulsive area {φ < c} is non-empty" in message
    found = re.search(r"the lowest φ found is (\S+) at \[(\S+), (\S+)\]; choose c in \((\S+), 0\)", message)
    assert found, message
    lowest, x, y, low = (float(g) for g in found.groups())
    assert lowest == pytest.approx(-(r**2), rel=1e-3) and low == lowest
    assert (x, y) == pytest.approx(o, abs=2e-4)
    assert "check that φ is negative inside the obstacle" in message
    assert message.endswith(f"got {c!r}")


def test_c_at_the_minimum_is_rejected() -> None:
    # {φ < c} must be non-empty: c = min φ is not enough
    with pytest.raises(ParameterError, match=r"lowest φ found is -1 at \[0.3, 0.7\]; choose c in \(-1, 0\)"):
        Obstacle(circle((0.3, 0.7), 1.0), c=-1.0)
    Obstacle(circle((0.3, 0.7), 1.0), c=-0.999999)
    with pytest.raises(ParameterError, match=r"lowest φ found is -0.9 at \[0.9, 2.0\]"):
        Obstacle(cassini((0.9, 2.0), (-0.9, 2.0), 0.9), c=-0.91)


# -- k and direction ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("k", "rule"), [(0.0, "positive"), (-1.0, "positive"), (math.nan, "a finite real number")]
)
def test_k_must_be_positive(k: float, rule: str) -> None:
    with pytest.raises(ParameterError, match=f"^k: must be {rule}; got") as error:
        Obstacle(circle((0, 0), 1), c=-0.5, k=k)
    assert error.value.name == "k"


@pytest.mark.parametrize("direction", [0, 2, -2, 0.5, True, "1", None])
def test_direction_must_be_plus_or_minus_one(direction: object) -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle(circle((0, 0), 1), c=-0.5, direction=direction)  # type: ignore[arg-type]
    assert error.value.name == "direction"
    assert str(error.value).startswith("direction: must be +1 or -1 (the direction of travel); got")


# -- the sign convention ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "reactive",
    [
        "1 - x**2 - y**2",
        "-(x**2/4 + y**2 - 1)",
        "1 - x**4 - y**4",
        -ellipse((0.0, -2.0), (1.0, 0.5)),
        -cassini((0.9, 2.0), (-0.9, 2.0), 0.9),
    ],
    ids=["disc", "ellipse", "quartic", "negated ellipse", "negated cassini"],
)
def test_reversed_sign_is_rejected_with_the_fix(reactive: object) -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle(reactive, c=-0.1)  # type: ignore[arg-type]
    message = str(error.value)
    assert error.value.name == "reactive"
    assert "negate it" in message
    assert "bounded" in message


def test_reversed_disc_message() -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle("1 - x**2 - y**2", c=-0.5)
    assert str(error.value) == (
        "reactive: must be positive far from the obstacle (the reactive area {φ < 0} must be bounded; if "
        "your φ is positive inside the obstacle, negate it); got 'φ = -1e+08 at [10000.0, 0.0]'"
    )


@given(o=st.tuples(coordinate, coordinate), axes=st.tuples(size, size), beta=st.floats(-3.0, 3.0))
def test_reversed_random_ellipses(o: tuple, axes: tuple, beta: float) -> None:
    good = ellipse(o, axes, angle=beta)
    Obstacle(good, c=-0.5)
    with pytest.raises(ParameterError, match="negate it") as error:
        Obstacle(-good, c=-0.5)
    assert error.value.name == "reactive"


@pytest.mark.parametrize("reactive", ["x - 1", "y - x**2", "x**2 - y**2 - 1"])
def test_unbounded_reactive_area_is_rejected(reactive: str) -> None:
    # a line, a parabola, a hyperbola: {φ < 0} is unbounded (and a minimizer runs away)
    with pytest.raises(ParameterError, match="negate it") as error:
        Obstacle(reactive, c=-0.5)
    assert error.value.name == "reactive"
    assert "bounded" in str(error.value)


def test_unbounded_descent_message() -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle("x - 1", c=-0.5)
    message = str(error.value)
    assert message.startswith(
        "reactive: must be negative only on a bounded area (φ < 0 inside the reactive boundary, φ > 0 "
        "outside); φ decreases without bound away from the obstacle — if your φ is positive inside, "
        "negate it (use -φ); got 'φ = "
    )


@given(
    o=st.tuples(coordinate, coordinate),
    axes=st.tuples(size, size),
    p=st.sampled_from([4.0, 2.5]),
    beta=st.floats(-3.0, 3.0),
)
def test_random_superellipses(o: tuple, axes: tuple, p: float, beta: float) -> None:
    shape = superellipse(o, axes, exponent=p, angle=beta)
    Obstacle(shape, c=-0.9)
    with pytest.raises(ParameterError, match="lowest φ found is -1"):
        Obstacle(shape, c=-1.1)


# -- reactive ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("reactive", [3, None, 1.5, [1.0, 2.0], lambda x, y: x**2 + y**2 - 1])
def test_reactive_must_be_an_implicit_function(reactive: object) -> None:
    with pytest.raises(ParameterError) as error:
        Obstacle(reactive, c=-0.5)  # type: ignore[arg-type]
    assert error.value.name == "reactive"
    assert str(error.value).startswith("reactive: must be an implicit function or a formula; got")


def test_bad_formula() -> None:
    with pytest.raises(ExpressionError):
        Obstacle("x**2 + y**2 - ", c=-0.5)
    with pytest.raises(ExpressionError):
        Obstacle("__import__('os')", c=-0.5)


def test_frozen() -> None:
    obstacle = Obstacle(circle((0, 0), 1), c=-0.5)
    with pytest.raises(AttributeError):
        obstacle.c = -0.1  # type: ignore[misc]

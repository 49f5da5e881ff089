"""The numpy-only solvers that keep scipy.optimize out of the checks: the Illinois root (zeros along a
curve), Brent's bounded minimum, Newton's descent (interior points of level sets) and the obstacle's
quick sign check; against exact answers, on steep and unscaled functions too."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gvfield import Implicit, Obstacle, ParameterError
from gvfield.geometry.curve_zeros import bounded_minimum, bracketed_root
from gvfield.geometry.level_surfaces import lowest_point, newton_descent


@pytest.mark.parametrize(
    ("g", "a", "b", "root"),
    [
        (math.cos, 0.0, 2.0, math.pi / 2),
        (lambda u: u**3 - 2.0, 0.0, 2.0, 2.0 ** (1 / 3)),
        (lambda u: math.tanh(1e6 * (u - 0.3)), -1.0, 1.0, 0.3),  # a step: regula falsi alone would stall
        (lambda u: 1e12 * (u + 0.25) ** 5, -1.0, 0.5, -0.25),  # a flat root, huge values
        (lambda u: u - 0.5, 0.5, 1.0, 0.5),  # a root at an end
    ],
)
def test_the_illinois_root_is_found_to_round_off(g, a: float, b: float, root: float) -> None:
    u = bracketed_root(g, a, b)
    assert a <= u <= b
    assert abs(u - root) <= 1e-12 or g(u) == 0.0


def test_a_bracket_without_a_sign_change_is_refused() -> None:
    with pytest.raises(ParameterError, match="opposite signs"):
        bracketed_root(lambda u: u * u + 1.0, -1.0, 1.0)


@pytest.mark.parametrize(
    ("f", "where"),
    [
        (lambda u: (u - 0.3) ** 2, 0.3),
        (lambda u: u, -1.0),
        (lambda u: -u, 1.0),
        (lambda u: abs(u + 0.7), -0.7),
    ],
)
def test_brents_minimum_is_found_to_the_tolerance(f, where: float) -> None:
    calls = []
    u, value = bounded_minimum(lambda u: calls.append(u) or f(u), -1.0, 1.0)
    assert abs(u - where) <= 1e-7  # √ε|u| + xatol/3 (a kink or an end: a few of them)
    assert value == f(u)
    assert len(calls) <= (12 if where == 0.3 else 80)  # parabolic steps on a smooth minimum


@pytest.mark.parametrize(
    ("formula", "minimum", "value"),
    [
        ("4*(x - 3)**2 + 0.25*(y + 1)**2 + (x - 3)*(y + 1) - 1", (3.0, -1.0), -1.0),  # a tilted ellipse
        ("1e6*((x - 40)**2 + (y + 25)**2) - 1e6", (40.0, -25.0), -1e6),  # steep, unscaled, far away
        ("(1 - x)**2 + 100*(y - x**2)**2", (1.0, 1.0), 0.0),  # Rosenbrock: H indefinite on the way
    ],
)
def test_newton_descent_reaches_the_minimum(formula: str, minimum: tuple, value: float) -> None:
    phi = Implicit(formula)
    point, low = newton_descent(phi, np.zeros(2))
    np.testing.assert_allclose(point, minimum, atol=1e-7)
    assert abs(low - value) <= 1e-9 * max(1.0, abs(value))
    np.testing.assert_allclose(lowest_point(phi), minimum, atol=1e-7)


def test_an_unbounded_descent_gives_minus_infinity() -> None:
    _, low = newton_descent(Implicit("-(x**2) - y**2 + x"), np.array([0.1, 0.2]))
    assert low == -math.inf


def test_the_quick_sign_check_passes_steep_far_obstacles_and_refuses_bad_ones() -> None:
    Obstacle(Implicit("1e6*((x - 40)**2 + (y + 25)**2) - 1e6"), c=-5e5)  # far from the origin, steep
    with pytest.raises(ParameterError, match="negate it"):
        Obstacle(Implicit("1 - (x - 3)**2 - y**2"), c=-0.5)  # positive inside
    with pytest.raises(ParameterError, match="above the minimum"):
        Obstacle(Implicit("(x - 3)**2 + y**2 - 1"), c=-2.0)

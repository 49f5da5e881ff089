"""Tests of the primitive implicit functions against their closed forms (paper, Simulations I and III)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import primitives
from gvfield.errors import ParameterError
from gvfield.implicit import Implicit
from gvfield.primitives import cassini, circle, ellipse, line, sinusoid, superellipse

E = np.array([[0.0, -1.0], [1.0, 0.0]])  # the paper's 90° rotation matrix

_real = st.floats(-5.0, 5.0, allow_nan=False, allow_infinity=False)
_positive = st.floats(0.2, 5.0, allow_nan=False, allow_infinity=False)
_angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False, allow_infinity=False)
_point = st.tuples(_real, _real)
_theta = st.floats(0.0, 2 * math.pi, allow_nan=False, allow_infinity=False)
_seed = st.integers(0, 2**32 - 1)


def _points(seed: int, count: int = 12, spread: float = 6.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-spread, spread, size=(count, 2))


def _close(actual, expected, scale: float = 1.0) -> None:
    assert_allclose(actual, expected, rtol=1e-12, atol=1e-12 * scale)


def _central(f, point: np.ndarray, h: float) -> np.ndarray:
    """Central differences of f along x and y, with Richardson extrapolation (error O(h⁴))."""

    def d(step: float) -> np.ndarray:
        return np.stack([(f(point + e) - f(point - e)) / (2 * step) for e in np.eye(2) * step], axis=-1)

    return (4 * d(h / 2) - d(h)) / 3


def _fd_check(phi: Implicit, point: np.ndarray, h: float = 1e-4) -> None:
    """Gradient and Hessian against finite differences of the value and of the gradient."""
    gradient, hessian = phi.gradient(point), phi.hessian(point)
    scale = 1.0 + abs(float(phi.value(point))) + np.max(np.abs(gradient)) + np.max(np.abs(hessian))
    assert_allclose(gradient, _central(phi.value, point, h), rtol=1e-6, atol=1e-7 * scale)
    assert_allclose(hessian, _central(phi.gradient, point, h), rtol=1e-6, atol=1e-7 * scale)


# -- line ----------------------------------------------------------------------------------------------


@given(p=_point, d=_point, seed=_seed)
def test_line_closed_form_zero_set_and_direction(p, d, seed) -> None:
    assume(math.hypot(*d) > 1e-3)
    phi = line(p, d)
    n = math.hypot(*d)
    ux, uy = d[0] / n, d[1] / n
    pts = _points(seed)
    x, y = pts.T
    _close(phi.value(pts), uy * (x - p[0]) - ux * (y - p[1]), scale=10)
    # zero set: p + s d
    s = np.linspace(-3, 3, 7)
    on = np.stack([p[0] + s * d[0], p[1] + s * d[1]], axis=-1)
    _close(phi.value(on), np.zeros(7), scale=30)
    # unit gradient normal to d, zero Hessian, and E∇φ = d/|d| (travel along +d)
    gradient = phi.gradient(pts)
    _close(gradient, np.broadcast_to([uy, -ux], (12, 2)))
    assert_array_equal(phi.hessian(pts), np.zeros((12, 2, 2)))
    _close(gradient @ E.T, np.broadcast_to([ux, uy], (12, 2)))
    _close(np.linalg.norm(gradient, axis=-1), np.ones(12))


def test_line_direction_is_normalized_and_oriented() -> None:
    assert line((0, 0), (2, 0)) == line((0, 0), (1, 0))
    pts = _points(1)
    _close(line((0, 0), (-1, 0)).value(pts), -line((0, 0), (1, 0)).value(pts), scale=10)
    # above a left-to-right line φ < 0 (φ = −y)
    assert line((0, 0), (1, 0)).value([0.0, 1.0]) == -1.0


# -- circle --------------------------------------------------------------------------------------------


@given(o=_point, r=_positive, seed=_seed, theta=_theta)
def test_circle_closed_form_and_zero_set(o, r, seed, theta) -> None:
    phi = circle(o, r)
    pts = _points(seed)
    x, y = pts.T
    _close(phi.value(pts), (x - o[0]) ** 2 + (y - o[1]) ** 2 - r**2, scale=200)
    on = np.array([o[0] + r * math.cos(theta), o[1] + r * math.sin(theta)])
    _close(phi.value(on), 0.0, scale=100)
    assert phi.value(o) == pytest.approx(-(r**2), rel=1e-14)  # negative inside
    _close(phi.gradient(pts), np.stack([2 * (x - o[0]), 2 * (y - o[1])], axis=-1), scale=10)
    assert_array_equal(phi.hessian(pts), np.broadcast_to(2 * np.eye(2), (12, 2, 2)))


# -- ellipse -------------------------------------------------------------------------------------------


def _paper_ellipse(x, y, o, a, b, beta):
    """Paper, Simulation I: ((x−oₓ)cosβ + (y−o_y)sinβ)²/a² + ((x−oₓ)sinβ − (y−o_y)cosβ)²/b² − 1."""
    u, v = x - o[0], y - o[1]
    c, s = np.cos(beta), np.sin(beta)
    return (u * c + v * s) ** 2 / a**2 + (u * s - v * c) ** 2 / b**2 - 1


@given(o=_point, a=_positive, b=_positive, beta=_angle, seed=_seed, theta=_theta)
def test_ellipse_matches_the_paper_formula(o, a, b, beta, seed, theta) -> None:
    phi = ellipse(o, (a, b), angle=beta)
    pts = _points(seed)
    x, y = pts.T
    expected = _paper_ellipse(x, y, o, a, b, beta)
    _close(phi.value(pts), expected, scale=1 + np.max(np.abs(expected)))
    # zero set: o + R(β) (a cos θ, b sin θ); centre: φ = −1
    c, s = math.cos(beta), math.sin(beta)
    ex, ey = a * math.cos(theta), b * math.sin(theta)
    on = np.array([o[0] + c * ex - s * ey, o[1] + s * ex + c * ey])
    _close(phi.value(on), 0.0, scale=10)
    assert phi.value(o) == pytest.approx(-1.0, abs=1e-14)
    # the semi-axis a lies along direction β
    tip = np.array([o[0] + a * c, o[1] + a * s])
    _close(phi.value(tip), 0.0, scale=10)
    assert phi.value(np.array([o[0] + 1.01 * a * c, o[1] + 1.01 * a * s])) > 0


def test_ellipse_default_angle_is_axis_aligned() -> None:
    phi = ellipse((1, -1), (3, 2))
    assert phi.value([4.0, -1.0]) == pytest.approx(0.0, abs=1e-15)
    assert phi.value([1.0, 1.0]) == pytest.approx(0.0, abs=1e-15)
    assert phi == ellipse((1, -1), (3, 2), angle=0.0)
    # the module docstring's example: an ellipse rotated by 45° has φ(centre) = −1
    assert float(ellipse((2, 0), (1, 0.5), angle=math.pi / 4).value([2.0, 0.0])) == -1.0


# -- Cassini oval --------------------------------------------------------------------------------------


@given(f1=_point, f2=_point, c=st.floats(0.01, 20.0), seed=_seed)
def test_cassini_closed_form_and_zero_set(f1, f2, c, seed) -> None:
    phi = cassini(f1, f2, c)
    pts = _points(seed, spread=4.0)
    x, y = pts.T
    expected = ((x - f1[0]) ** 2 + (y - f1[1]) ** 2) * ((x - f2[0]) ** 2 + (y - f2[1]) ** 2) - c
    _close(phi.value(pts), expected, scale=1 + np.max(np.abs(expected)))
    # at a focus φ = −C; on the focal axis at distance sqrt(h² + √C) from the midpoint φ = 0
    assert phi.value(f1) == pytest.approx(-c, rel=1e-12, abs=1e-12)
    assert phi.value(f2) == pytest.approx(-c, rel=1e-12, abs=1e-12)
    mid = (np.array(f1) + np.array(f2)) / 2
    half = np.array(f2) - mid
    h = float(np.linalg.norm(half))
    direction = half / h if h > 1e-9 else np.array([1.0, 0.0])
    distance = math.sqrt(h**2 + math.sqrt(c))
    for sign in (1, -1):
        on = mid + sign * distance * direction
        assert abs(phi.value(on)) <= 1e-9 * (1 + distance**4)


def test_cassini_paper_example() -> None:
    """Simulation I: [(x−0.9)² + (y−2)²][(x+0.9)² + (y−2)²] − 0.9."""
    phi = cassini((0.9, 2), (-0.9, 2), 0.9)
    x, y = _points(3).T
    expected = ((x - 0.9) ** 2 + (y - 2) ** 2) * ((x + 0.9) ** 2 + (y - 2) ** 2) - 0.9
    _close(phi.value(np.stack([x, y], -1)), expected, scale=1e4)
    # φ(0, 2) = 0.81² − 0.9 < 0: the two foci are enclosed by one curve
    assert phi.value([0.0, 2.0]) == pytest.approx(0.81**2 - 0.9, rel=1e-14)


# -- superellipse --------------------------------------------------------------------------------------


def _super_closed_form(x, y, o, a, b, p, beta):
    c, s = np.cos(beta), np.sin(beta)
    u = ((x - o[0]) * c + (y - o[1]) * s) / a
    v = (-(x - o[0]) * s + (y - o[1]) * c) / b
    return np.abs(u) ** p + np.abs(v) ** p - 1, u, v


_exponents = st.one_of(st.sampled_from([2.0, 4.0, 6.0, 3.0]), st.floats(2.0, 6.0))


@given(o=_point, a=_positive, b=_positive, p=_exponents, beta=_angle, seed=_seed, theta=_theta)
def test_superellipse_closed_form_and_zero_set(o, a, b, p, beta, seed, theta) -> None:
    phi = superellipse(o, (a, b), exponent=p, angle=beta)
    pts = _points(seed, spread=3.0)
    x, y = pts.T
    expected, _, _ = _super_closed_form(x, y, o, a, b, p, beta)
    assert_allclose(phi.value(pts), expected, rtol=1e-11, atol=1e-12 * (1 + np.max(np.abs(expected))))
    # zero set: o + R(β) (a sgn(cos θ)|cos θ|^(2/p), b sgn(sin θ)|sin θ|^(2/p))
    ct, st_ = math.cos(theta), math.sin(theta)
    eu = a * math.copysign(abs(ct) ** (2 / p), ct)
    ev = b * math.copysign(abs(st_) ** (2 / p), st_)
    c, s = math.cos(beta), math.sin(beta)
    on = np.array([o[0] + c * eu - s * ev, o[1] + s * eu + c * ev])
    assert abs(phi.value(on)) <= 1e-10
    assert phi.value(o) == pytest.approx(-1.0, abs=1e-14)


def test_superellipse_structure() -> None:
    even = superellipse((0, 0), (1, 2), exponent=4)
    assert not even.template.has(sp.Abs)  # an even exponent is a polynomial
    assert superellipse((0, 0), (1, 2), exponent=2.5).template.has(sp.Abs)
    assert superellipse((0, 0), (1, 2), exponent=3).template.has(sp.Abs)
    # the exponent is structure, the other numbers are parameters
    assert even.template == superellipse((1, 1), (3, 0.5), exponent=4.0, angle=1.0).template
    assert even.template != superellipse((0, 0), (1, 2), exponent=6).template
    # exponent 2 is the ellipse
    pts = _points(4)
    _close(
        superellipse((1, 2), (3, 0.5), 2, angle=0.4).value(pts),
        ellipse((1, 2), (3, 0.5), angle=0.4).value(pts),
        scale=1e3,
    )


def test_superellipse_non_integer_exponent_is_twice_differentiable_on_the_axes() -> None:
    phi = superellipse((0, 0), (1, 2), exponent=2.5)
    on_axis = np.array([[0.5, 0.0], [0.0, 1.0], [0.0, 0.0]])
    assert np.all(np.isfinite(phi.gradient(on_axis)))
    assert np.all(np.isfinite(phi.hessian(on_axis)))
    # at (0.5, 0): φ = 0.5^2.5 − 1, ∂φ/∂x = 2.5·0.5^1.5, ∂²φ/∂x² = 3.75·0.5^0.5, the rest 0
    assert_allclose(phi.value(on_axis[0]), 0.5**2.5 - 1, rtol=1e-14)
    assert_allclose(phi.gradient(on_axis[0]), [2.5 * 0.5**1.5, 0.0], rtol=1e-14, atol=1e-15)
    assert_allclose(phi.hessian(on_axis[0]), [[3.75 * 0.5**0.5, 0.0], [0.0, 0.0]], rtol=1e-14, atol=1e-15)


# -- sinusoid ------------------------------------------------------------------------------------------


@given(amp=_real, w=_real, ph=_real, off=_real, seed=_seed)
def test_sinusoid_closed_form_and_zero_set(amp, w, ph, off, seed) -> None:
    phi = sinusoid(amp, w, ph, off)
    pts = _points(seed)
    x, y = pts.T
    _close(phi.value(pts), y - amp * np.sin(w * x + ph) + off, scale=10)
    on = np.stack([x, amp * np.sin(w * x + ph) - off], axis=-1)
    _close(phi.value(on), np.zeros(12), scale=10)
    gradient = np.stack([-amp * w * np.cos(w * x + ph), np.ones(12)], axis=-1)
    _close(phi.gradient(pts), gradient, scale=30)
    hessian = np.zeros((12, 2, 2))
    hessian[:, 0, 0] = amp * w**2 * np.sin(w * x + ph)
    _close(phi.hessian(pts), hessian, scale=200)
    # E∇φ = (−1, −Aω cos(ωx + p)): the field travels along −x
    _close(phi.gradient(pts) @ E.T, np.stack([-np.ones(12), gradient[:, 0]], axis=-1), scale=30)


def test_sinusoid_defaults() -> None:
    phi = sinusoid()
    x = np.linspace(-3, 3, 9)
    _close(phi.value(np.stack([x, np.sin(x)], -1)), np.zeros(9))
    assert phi.value([0.0, 1.0]) == 1.0


# -- derivatives against finite differences, for every primitive ----------------------------------


_primitive = st.one_of(
    st.builds(lambda p, d: line(p, d), _point, _point.filter(lambda d: math.hypot(*d) > 1e-2)),
    st.builds(lambda o, r: circle(o, r), _point, _positive),
    st.builds(lambda o, a, b, t: ellipse(o, (a, b), angle=t), _point, _positive, _positive, _angle),
    st.builds(lambda f1, f2, c: cassini(f1, f2, c), _point, _point, _positive),
    st.builds(
        lambda o, a, b, p, t: superellipse(o, (a, b), p, t), _point, _positive, _positive, _exponents, _angle
    ),
    st.builds(lambda a, w, p, o: sinusoid(a, w, p, o), _real, _real, _real, _real),
)


@given(phi=_primitive, x=st.floats(-3, 3), y=st.floats(-3, 3))
def test_primitive_derivatives_match_finite_differences(phi: Implicit, x: float, y: float) -> None:
    point = np.array([x, y])
    if phi.template.has(sp.Abs):  # a non-even superellipse: keep away from the axes, where φ is C² only
        o = np.array(phi.params[:2])
        c, s, ia, ib = phi.params[2:]
        u = ((x - o[0]) * c + (y - o[1]) * s) * ia
        v = (-(x - o[0]) * s + (y - o[1]) * c) * ib
        assume(min(abs(u), abs(v)) > 1e-2)
    _fd_check(phi, point)
    hessian = phi.hessian(point)
    assert_allclose(hessian, hessian.T, rtol=1e-12, atol=1e-12)


def test_primitives_are_static_two_dimensional_implicits() -> None:
    made = [
        line((0, 0), (1, 1)),
        circle((0, 0), 1),
        ellipse((0, 0), (1, 2)),
        cassini((1, 0), (-1, 0), 2),
        superellipse((0, 0), (1, 1)),
        sinusoid(),
    ]
    for phi in made:
        assert isinstance(phi, Implicit)
        assert phi.dim == 2
        assert not phi.time_varying
        assert_array_equal(phi.time_derivative(_points(5)), np.zeros(12))
    # primitives of one kind share one structure (one compiled kernel)
    assert circle((0, 0), 1).template == circle((3, -2), 0.5).template
    assert ellipse((0, 0), (1, 2)).kernel_part().name == ellipse((5, 1), (0.3, 9), angle=2).kernel_part().name
    assert sorted(primitives.__all__) == ["cassini", "circle", "ellipse", "line", "sinusoid", "superellipse"]


# -- validation ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: line((0, 0, 0), (1, 0)), "point: must be a sequence of 2 numbers; got (0, 0, 0)"),
        (lambda: line((0, math.nan), (1, 0)), "point: must be finite; got (0, nan)"),
        (lambda: line((0, 0), (0, 0)), "direction: must be a non-zero vector; got (0, 0)"),
        (lambda: line((0, 0), (0.0, -0.0)), "direction: must be a non-zero vector; got (0.0, -0.0)"),
        (lambda: line((0, 0), (math.inf, 1)), "direction: must be finite; got (inf, 1)"),
        (lambda: line((0, 0), "ab"), "direction: must be a sequence of real numbers; got 'ab'"),
        (lambda: circle((0,), 1), "center: must be a sequence of 2 numbers; got (0,)"),
        (lambda: circle((0, 0, 1), 1), "center: must be a sequence of 2 numbers; got (0, 0, 1)"),
        (lambda: circle((math.inf, 0), 1), "center: must be finite; got (inf, 0)"),
        (lambda: circle((0, 0), 0), "radius: must be positive; got 0"),
        (lambda: circle((0, 0), -2.5), "radius: must be positive; got -2.5"),
        (lambda: circle((0, 0), math.nan), "radius: must be a finite real number; got nan"),
        (lambda: circle((0, 0), math.inf), "radius: must be a finite real number; got inf"),
        (lambda: circle((0, 0), True), "radius: must be a finite real number; got True"),
        (lambda: circle((0, 0), "r"), "radius: must be a real number; got 'r'"),
        (lambda: ellipse((0, 0, 0), (1, 1)), "center: must be a sequence of 2 numbers; got (0, 0, 0)"),
        (lambda: ellipse((0, 0), (1, 1, 1)), "axes: must be a sequence of 2 numbers; got (1, 1, 1)"),
        (lambda: ellipse((0, 0), (0, 1)), "axes[0]: must be positive; got 0.0"),
        (lambda: ellipse((0, 0), (1, -1)), "axes[1]: must be positive; got -1.0"),
        (lambda: ellipse((0, 0), (1, math.nan)), "axes: must be finite; got (1, nan)"),
        (lambda: ellipse((0, 0), (1, 1), angle=math.inf), "angle: must be a finite real number; got inf"),
        (lambda: cassini((0, 0, 0), (1, 0), 1), "focus1: must be a sequence of 2 numbers; got (0, 0, 0)"),
        (lambda: cassini((0, 0), (1,), 1), "focus2: must be a sequence of 2 numbers; got (1,)"),
        (lambda: cassini((0, 0), (1, math.nan), 1), "focus2: must be finite; got (1, nan)"),
        (lambda: cassini((0, 0), (1, 0), 0), "constant: must be positive; got 0"),
        (lambda: cassini((0, 0), (1, 0), -1), "constant: must be positive; got -1"),
        (lambda: cassini((0, 0), (1, 0), math.nan), "constant: must be a finite real number; got nan"),
        (lambda: superellipse((0,), (1, 1)), "center: must be a sequence of 2 numbers; got (0,)"),
        (lambda: superellipse((0, 0), (1, 0)), "axes[1]: must be positive; got 0.0"),
        (lambda: superellipse((0, 0), (-1, 1)), "axes[0]: must be positive; got -1.0"),
        (
            lambda: superellipse((0, 0), (1, 1), 1.5),
            "exponent: must be >= 2 (so that φ is twice differentiable); got 1.5",
        ),
        (
            lambda: superellipse((0, 0), (1, 1), 1),
            "exponent: must be >= 2 (so that φ is twice differentiable); got 1",
        ),
        (
            lambda: superellipse((0, 0), (1, 1), -4),
            "exponent: must be >= 2 (so that φ is twice differentiable); got -4",
        ),
        (lambda: superellipse((0, 0), (1, 1), math.nan), "exponent: must be a finite real number; got nan"),
        (lambda: superellipse((0, 0), (1, 1), math.inf), "exponent: must be a finite real number; got inf"),
        (lambda: superellipse((0, 0), (1, 1), 4, math.nan), "angle: must be a finite real number; got nan"),
        (lambda: sinusoid(amplitude=math.nan), "amplitude: must be a finite real number; got nan"),
        (lambda: sinusoid(frequency=math.inf), "frequency: must be a finite real number; got inf"),
        (lambda: sinusoid(phase=-math.inf), "phase: must be a finite real number; got -inf"),
        (lambda: sinusoid(offset="a"), "offset: must be a real number; got 'a'"),
    ],
)
def test_validation_errors_name_the_parameter_and_value(make, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        make()
    assert str(info.value) == message
    assert isinstance(info.value, ValueError)
    assert info.value.name == message.split(":")[0]

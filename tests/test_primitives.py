"""Tests of the primitive implicit functions against their closed forms (paper, Simulations I and III)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import primitives
from gvfield.errors import ParameterError
from gvfield.model.implicit import Implicit, default_coordinates
from gvfield.model.obstacle import Obstacle
from gvfield.model.primitives import (
    cassini,
    circle,
    cylinder,
    ellipse,
    ellipsoid,
    lift,
    line,
    plane,
    rotation_matrix,
    sinusoid,
    sphere,
    superellipse,
)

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
    """Central differences of f along each coordinate, with Richardson extrapolation (error O(h⁴))."""
    steps = np.eye(point.shape[-1])

    def d(step: float) -> np.ndarray:
        return np.stack([(f(point + e) - f(point - e)) / (2 * step) for e in steps * step], axis=-1)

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
    assert sorted(primitives.__all__) == [
        "cassini",
        "circle",
        "cylinder",
        "ellipse",
        "ellipsoid",
        "lift",
        "line",
        "plane",
        "polynomial",
        "polynomial_coefficients",
        "rotation_matrix",
        "sinusoid",
        "sphere",
        "superellipse",
    ]


# -- ℝ³ and ℝⁿ: helpers -------------------------------------------------------------------------------

_dims = st.integers(2, 4)


def _vector(n: int, low: float = -5.0, high: float = 5.0) -> st.SearchStrategy:
    return st.lists(st.floats(low, high, allow_nan=False, allow_infinity=False), min_size=n, max_size=n)


def _points_in(seed: int, n: int, count: int = 12, spread: float = 6.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-spread, spread, size=(count, n))


def _unit_vectors(seed: int, n: int, count: int = 8) -> np.ndarray:
    u = np.random.default_rng(seed + 1).normal(size=(count, n))
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def _random_rotation(seed: int, n: int) -> np.ndarray:
    """A random proper rotation of ℝⁿ (QR of a Gaussian matrix, signs fixed, det +1)."""
    q, r = np.linalg.qr(np.random.default_rng(seed + 2).normal(size=(n, n)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _derivatives_check(phi: Implicit, pts: np.ndarray, value, gradient, hessian, scale: float) -> None:
    """Value, gradient and Hessian at ``pts`` against closed forms, and the Hessian symmetric."""
    assert_allclose(phi.value(pts), value, rtol=1e-11, atol=1e-12 * scale)
    assert_allclose(phi.gradient(pts), gradient, rtol=1e-11, atol=1e-12 * scale)
    assert_allclose(phi.hessian(pts), hessian, rtol=1e-11, atol=1e-12 * scale)
    h = phi.hessian(pts)
    assert_allclose(h, np.swapaxes(h, -1, -2), rtol=1e-12, atol=1e-12 * scale)


# -- sphere --------------------------------------------------------------------------------------------


@given(n=_dims, data=st.data(), r=_positive, seed=_seed)
def test_sphere_closed_form_zero_set_and_sign(n, data, r, seed) -> None:
    o = np.array(data.draw(_vector(n)))
    phi = sphere(o, r)
    assert phi.dim == n
    assert phi.coordinates == tuple(sp.Symbol(c, real=True) for c in default_coordinates(n))
    pts = _points_in(seed, n)
    d = pts - o
    hessian = np.broadcast_to(2 * np.eye(n), (12, n, n))
    _derivatives_check(phi, pts, np.sum(d**2, -1) - r**2, 2 * d, hessian, scale=1e3)
    # surface o + R u (‖u‖ = 1); φ(o) = −R² < 0 inside; φ > 0 far away
    on = o + r * _unit_vectors(seed, n)
    assert_allclose(phi.value(on), 0.0, atol=1e-12 * (1 + (np.linalg.norm(o) + r) ** 2))
    assert phi.value(o) == pytest.approx(-(r**2), rel=1e-14)
    assert np.all(phi.value(o + 10 * (r + 1) * _unit_vectors(seed, n)) > 0)
    _fd_check(phi, pts[0] / 2)


def test_sphere_structure_and_the_paper_ball() -> None:
    # Simulation IV: (x + 2.8)² + y² + z² − 1
    ball = sphere((-2.8, 0, 0), 1.0)
    x, y, z = _points_in(6, 3).T
    _close(ball.value(np.stack([x, y, z], -1)), (x + 2.8) ** 2 + y**2 + z**2 - 1, scale=1e2)
    for n in (2, 3, 4, 6):
        assert sphere(np.zeros(n), 1).template == sphere(np.arange(n) - 2.5, 0.3).template
    assert sphere((0, 0, 0), 1).kernel_part().name == sphere((1, 2, 3), 4).kernel_part().name
    assert sphere((0, 0, 0), 1).template != sphere((0, 0, 0, 0), 1).template
    assert sphere((1, -2), 3) == circle((1, -2), 3)  # in the plane, the sphere is the circle
    assert sphere([0.0] * 5, 1).coordinates == tuple(sp.Symbol(f"x{j}", real=True) for j in range(1, 6))


# -- rotation matrices ---------------------------------------------------------------------------------


@given(axis=_vector(3).filter(lambda a: np.linalg.norm(a) > 1e-2), angle=_angle)
def test_rotation_matrix_is_rodrigues(axis, angle) -> None:
    from scipy.spatial.transform import Rotation

    matrix = rotation_matrix(axis, angle)
    unit = np.array(axis) / np.linalg.norm(axis)
    assert_allclose(matrix, Rotation.from_rotvec(angle * unit).as_matrix(), atol=1e-13)
    assert_allclose(matrix.T @ matrix, np.eye(3), atol=1e-14)
    assert np.linalg.det(matrix) == pytest.approx(1.0, abs=1e-13)
    assert_allclose(matrix @ unit, unit, atol=1e-14)  # the axis is fixed
    # right-hand rule: about +z, x turns towards y
    assert_allclose(rotation_matrix((0, 0, 2), math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)


def test_rotation_validation_tolerance() -> None:
    rotation = rotation_matrix((1, 2, 3), 0.7)
    ellipsoid((0, 0, 0), (1, 2, 3), rotation + 1e-11)  # within 1e-9: accepted
    for bad in (rotation + 1e-8, 2 * np.eye(3), np.array([[1, 0.1, 0], [0, 1, 0], [0, 0, 1]])):
        with pytest.raises(ParameterError, match=r"rotation: must be orthonormal"):
            ellipsoid((0, 0, 0), (1, 2, 3), bad)
    with pytest.raises(ParameterError, match=r"rotation: must be a rotation \(det \+1\), not a reflection"):
        ellipsoid((0, 0, 0), (1, 2, 3), rotation @ np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ParameterError, match=r"rotation: must be a 4×4 matrix"):
        ellipsoid((0, 0, 0, 0), (1, 2, 3, 4), rotation)


# -- ellipsoid -----------------------------------------------------------------------------------------


@given(n=_dims, data=st.data(), seed=_seed)
def test_ellipsoid_closed_form_zero_set_and_sign(n, data, seed) -> None:
    o = np.array(data.draw(_vector(n)))
    a = np.array(data.draw(_vector(n, 0.2, 5.0)))
    rotation = _random_rotation(seed, n)
    phi = ellipsoid(o, a, rotation)
    assert phi.dim == n
    pts = _points_in(seed, n, spread=4.0)
    w = (pts - o) @ rotation  # rows: Rᵀ(ξ − o)
    m = rotation @ np.diag(1 / a**2) @ rotation.T
    value = np.sum((w / a) ** 2, -1) - 1
    scale = 1 + np.max(np.abs(value)) + np.max(np.abs(m))
    _derivatives_check(phi, pts, value, 2 * (pts - o) @ m, np.broadcast_to(2 * m, (12, n, n)), scale)
    # surface o + R diag(a) u (‖u‖ = 1), with the semi-axis tips o ± aⱼ Reⱼ; φ(o) = −1
    on = o + _unit_vectors(seed, n) @ (rotation @ np.diag(a)).T
    tips = o + np.vstack([a[:, None] * rotation.T, -a[:, None] * rotation.T])
    tolerance = 1e-11 * (1 + np.linalg.norm(o)) / np.min(a) ** 2
    assert_allclose(phi.value(np.vstack([on, tips])), 0.0, atol=tolerance)
    assert phi.value(o) == pytest.approx(-1.0, abs=1e-13)
    assert np.all(phi.value(o + 1.01 * (tips - o)) > 0)
    assert np.all(phi.value(o + 0.99 * (tips - o)) < 0)
    _fd_check(phi, pts[0] / 2)


def test_ellipsoid_default_rotation_structure_and_the_2d_ellipse() -> None:
    phi = ellipsoid((1, 2, 3), (3, 2, 1))
    assert phi == ellipsoid((1, 2, 3), (3, 2, 1), np.eye(3))
    assert phi.value([4.0, 2.0, 3.0]) == pytest.approx(0.0, abs=1e-15)
    assert phi.value([1.0, 2.0, 2.0]) == pytest.approx(0.0, abs=1e-15)
    # rotated and axis-aligned ellipsoids of one dimension share one structure
    rotated = ellipsoid((0, 0, 0), (1, 2, 0.5), rotation_matrix((1, 1, 0), 1.0))
    assert rotated.template == phi.template
    assert rotated.kernel_part().name == phi.kernel_part().name
    assert ellipsoid((0,) * 4, (1,) * 4).template != phi.template
    # in the plane, with R = R(β), the ellipsoid is the paper's rotated ellipse
    beta = 0.8
    r2 = np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]])
    pts = _points(7)
    _close(ellipsoid((1, -1), (2, 0.5), r2).value(pts), ellipse((1, -1), (2, 0.5), beta).value(pts), 1e3)
    # a sphere is an ellipsoid with equal axes, in any orientation (up to the factor R²)
    rotation = _random_rotation(3, 4)
    pts4 = _points_in(8, 4)
    _close(
        4 * ellipsoid([1, 0, 0, 2], [2] * 4, rotation).value(pts4), sphere([1, 0, 0, 2], 2).value(pts4), 1e3
    )


# -- plane ---------------------------------------------------------------------------------------------


@given(n=_dims, data=st.data(), seed=_seed)
def test_plane_closed_form_zero_set_and_sign(n, data, seed) -> None:
    p = np.array(data.draw(_vector(n)))
    normal = np.array(data.draw(_vector(n).filter(lambda v: np.linalg.norm(v) > 1e-2)))
    phi = plane(p, normal)
    unit = normal / np.linalg.norm(normal)
    pts = _points_in(seed, n)
    _derivatives_check(phi, pts, (pts - p) @ unit, np.broadcast_to(unit, (12, n)), np.zeros((12, n, n)), 10)
    assert_array_equal(phi.hessian(pts), np.zeros((12, n, n)))
    # zero set: p + tangent vectors; φ is the signed distance along n̂
    tangents = _unit_vectors(seed, n) @ (np.eye(n) - np.outer(unit, unit))
    assert_allclose(phi.value(p + 3 * tangents), 0.0, atol=1e-13 * (1 + np.linalg.norm(p)))
    assert phi.value(p + 2 * unit) == pytest.approx(2.0, abs=1e-13)
    assert phi.value(p - 2 * unit) == pytest.approx(-2.0, abs=1e-13)
    _fd_check(phi, pts[0])


def test_plane_structure() -> None:
    assert plane((0, 0, 0), (0, 0, 5)) == plane((0, 0, 0), (0, 0, 1))
    assert plane((0, 0, 0), (0, 0, 1)).template == plane((1, 2, 3), (1, -1, 2)).template
    assert plane((0, 0, 0, 0), (1, 0, 0, 0)).dim == 4
    # huge and tiny normals are normalized without overflow or underflow
    assert_allclose(plane((0, 0), (1e300, 1e300)).gradient([0.0, 0.0]), [2**-0.5] * 2, rtol=1e-15)
    assert_allclose(plane((0, 0), (1e-310, 0)).gradient([0.0, 0.0]), [1.0, 0.0], rtol=1e-15)


# -- cylinder ------------------------------------------------------------------------------------------


@given(p=_vector(3), axis=_vector(3).filter(lambda a: np.linalg.norm(a) > 1e-2), r=_positive, seed=_seed)
def test_cylinder_closed_form_zero_set_and_sign(p, axis, r, seed) -> None:
    p, axis = np.array(p), np.array(axis)
    phi = cylinder(p, axis, r)
    unit = axis / np.linalg.norm(axis)
    projector = np.eye(3) - np.outer(unit, unit)
    pts = _points_in(seed, 3)
    w = (pts - p) @ projector
    hessian = np.broadcast_to(2 * projector, (12, 3, 3))
    _derivatives_check(phi, pts, np.sum(w**2, -1) - r**2, 2 * w, hessian, scale=1e3)
    # surface p + s â + R v (v ⟂ â, ‖v‖ = 1); on the axis φ = −R²; φ > 0 away from the axis
    v = _unit_vectors(seed, 3) @ projector
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    s = np.linspace(-4, 4, len(v))[:, None]
    tolerance = 1e-12 * (1 + (np.linalg.norm(p) + r + 4) ** 2)
    assert_allclose(phi.value(p + s * unit + r * v), 0.0, atol=tolerance)
    assert_allclose(phi.value(p + s * unit), -(r**2), rtol=1e-12, atol=tolerance)
    assert np.all(phi.value(p + s * unit + 1.01 * r * v) > 0)
    _fd_check(phi, pts[0] / 2)


def test_cylinder_structure() -> None:
    phi = cylinder((0, 0, 0), (0, 0, 1), 1)
    assert phi == cylinder((0, 0, 0), (0, 0, 3), 1)  # the axis is normalized
    pts = _points_in(12, 3)
    _close(phi.value(pts), cylinder((0, 0, 0), (0, 0, -3), 1).value(pts), scale=1e2)  # its sign is irrelevant
    assert phi != cylinder((0, 0, 0), (0, 0, 1), 2)
    assert phi.template == cylinder((1, 2, 3), (1, 1, 0), 0.5).template
    # the vertical cylinder is the lifted circle
    pts = _points_in(9, 3)
    _close(phi.value(pts), lift(circle((0, 0), 1)).value(pts), scale=1e2)


# -- lift ----------------------------------------------------------------------------------------------


@given(phi=_primitive, dim=st.integers(2, 5), seed=_seed)
def test_lift_is_independent_of_the_new_coordinates(phi: Implicit, dim: int, seed: int) -> None:
    lifted = lift(phi, dim)
    assert lifted.dim == dim
    assert lifted.coordinates == tuple(sp.Symbol(c, real=True) for c in default_coordinates(dim))
    assert lifted.params == phi.params
    base = _points_in(seed, 2, spread=3.0)
    extra = np.random.default_rng(seed + 3).uniform(-50, 50, size=(12, dim - 2))
    pts = np.hstack([base, extra])
    # equal to φ on the first coordinates (to rounding: renamed symbols may reorder the sums)
    same = {"rtol": 1e-13, "atol": 1e-13}
    assert_allclose(lifted.value(pts), phi.value(base), **same)
    gradient, hessian = lifted.gradient(pts), lifted.hessian(pts)
    assert_allclose(gradient[:, :2], phi.gradient(base), **same)
    assert_array_equal(gradient[:, 2:], 0.0)
    assert_allclose(hessian[:, :2, :2], phi.hessian(base), **same)
    assert_array_equal(hessian[:, 2:, :], 0.0)
    assert_array_equal(hessian[:, :, 2:], 0.0)
    # moving the new coordinates does not change anything
    shifted = pts.copy()
    shifted[:, 2:] += 7.0
    assert_array_equal(lifted.value(shifted), lifted.value(pts))


def test_lift_templates_and_names() -> None:
    phi = ellipse((1, 2), (3, 0.5), angle=0.4)
    assert lift(phi).template == phi.template  # x, y are the first coordinates of ℝ³
    assert lift(phi, 2) == phi
    assert lift(phi, 3).template == lift(ellipse((0, 0), (1, 1)), 3).template
    x, y, z = (sp.Symbol(c, real=True) for c in "xyz")
    x1, x2, x3 = (sp.Symbol(f"x{j}", real=True) for j in (1, 2, 3))
    assert lift(phi, 4).template == phi.template.xreplace({x: x1, y: x2})
    ball = sphere((1, 2, 3), 1)
    assert lift(ball, 3) == ball
    assert lift(ball, 5).template == ball.template.xreplace({x: x1, y: x2, z: x3})
    assert not lift(ball, 5).template.has(x, y, z)
    pts = _points_in(10, 5)
    _close(lift(ball, 5).value(pts), ball.value(pts[:, :3]), scale=1e2)
    # custom coordinate names are replaced, by position, by the default names of the new dimension
    q = Implicit("a**2 + b - 1", variables=("a", "b"))
    assert lift(q, 3).coordinates == (x, y, z)
    assert lift(q, 3).value([2.0, 3.0, 9.0]) == 6.0
    # a function of x1..x4 lifted to 6 keeps its names (x1..x4 are the first names of ℝ⁶)
    four = sphere((0, 0, 0, 0), 1)
    assert lift(four, 6).template == four.template


def test_lift_of_a_moving_curve_stays_time_varying() -> None:
    phi = circle((0, 0), 1).moving((0.5, -1.0))
    lifted = lift(phi, 3)
    assert lifted.time_varying
    pts = _points_in(11, 3)
    for t in (0.0, 1.7):
        assert_array_equal(lifted.value(pts, t), phi.value(pts[:, :2], t))
        assert_array_equal(lifted.time_derivative(pts, t), phi.time_derivative(pts[:, :2], t))
        assert_array_equal(lifted.time_gradient(pts, t)[:, :2], phi.time_gradient(pts[:, :2], t))
        assert_array_equal(lifted.time_gradient(pts, t)[:, 2], 0.0)


# -- derivatives against finite differences, for the ℝⁿ primitives ------------------------------------


@st.composite
def _nd_primitive(draw) -> Implicit:
    n = draw(_dims)
    kind = draw(st.sampled_from(["sphere", "ellipsoid", "plane", "cylinder", "lift"]))
    o = draw(_vector(n))
    if kind == "sphere":
        return sphere(o, draw(_positive))
    if kind == "ellipsoid":
        return ellipsoid(o, draw(_vector(n, 0.2, 5.0)), _random_rotation(draw(_seed), n))
    if kind == "plane":
        return plane(o, draw(_vector(n).filter(lambda v: np.linalg.norm(v) > 1e-2)))
    if kind == "cylinder":
        axis = draw(_vector(3).filter(lambda v: np.linalg.norm(v) > 1e-2))
        return cylinder(draw(_vector(3)), axis, draw(_positive))
    return lift(draw(_primitive.filter(lambda f: not f.template.has(sp.Abs))), n + 1)


@given(phi=_nd_primitive(), seed=_seed)
def test_nd_primitive_derivatives_match_finite_differences(phi: Implicit, seed: int) -> None:
    point = _points_in(seed, phi.dim, count=1, spread=3.0)[0]
    _fd_check(phi, point)
    assert not phi.time_varying
    assert_array_equal(phi.time_derivative(point), 0.0)


# -- obstacles in ℝ³ and ℝ⁴ ----------------------------------------------------------------------------


def test_nd_primitives_are_obstacles() -> None:
    """The sign convention holds, so the primitives are reactive surfaces directly (Simulation IV).

    In ℝⁿ an obstacle's reactive field needs n − 2 constant vectors v (the bypass directions).
    """
    ball = Obstacle(sphere((-2.8, 0, 0), 1.0), c=-0.72, v=(1, 0, 0))
    assert ball.dim == 3
    assert ball.field.dim == 3
    rotation = _random_rotation(5, 4)
    v4 = ((1, 0, 0, 0), (0, 0, 1, 0))
    blob = Obstacle(ellipsoid((0.5, -1, 2, 0.3), (1, 2, 0.5, 1.5), rotation), c=-0.5, v=v4)
    assert blob.dim == 4
    assert blob.field.dim == 4
    tilted = ellipsoid((1, 1, 1), (2, 1, 0.5), rotation_matrix((0, 1, 1), 0.3))
    assert Obstacle(tilted, c=-0.9, v=(0, 0, 1)).dim == 3
    # the sign convention is what the obstacle checks: a negated sphere is refused
    with pytest.raises(ParameterError, match="negate"):
        Obstacle(-sphere((0, 0, 0), 1.0), c=-0.5, v=(1, 0, 0))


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
        (lambda: circle((0, 0), True), "radius: must be a real number; got True"),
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


_ROTATION_RULE = "orthonormal (a rotation matrix: max |RᵀR − I| ≤ 1e-09)"


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (
            lambda: sphere((0,), 1),
            "center: must be a sequence of at least 2 numbers (one per coordinate); got (0,)",
        ),
        (lambda: sphere([[0, 0]], 1), "center: must be a sequence of real numbers; got [[0, 0]]"),
        (lambda: sphere("ab", 1), "center: must be a sequence of real numbers; got 'ab'"),
        (lambda: sphere((0, math.nan, 0), 1), "center: must be finite; got (0, nan, 0)"),
        (lambda: sphere((0, 0, 0), 0), "radius: must be positive; got 0"),
        (lambda: sphere((0, 0, 0, 0), -1), "radius: must be positive; got -1"),
        (lambda: sphere((0, 0, 0), math.inf), "radius: must be a finite real number; got inf"),
        (
            lambda: ellipsoid((0,), (1,)),
            "center: must be a sequence of at least 2 numbers (one per coordinate); got (0,)",
        ),
        (lambda: ellipsoid((0, 0, 0), (1, 1)), "axes: must be a sequence of 3 numbers; got (1, 1)"),
        (lambda: ellipsoid((0, 0, 0), (1, 0, 1)), "axes[1]: must be positive; got 0.0"),
        (lambda: ellipsoid((0, 0, 0, 0), (1, 1, 1, -2)), "axes[3]: must be positive; got -2.0"),
        (lambda: ellipsoid((0, 0, 0), (1, math.inf, 1)), "axes: must be finite; got (1, inf, 1)"),
        (
            lambda: ellipsoid((0, 0, 0), (1, 1, 1), np.eye(2)),
            "rotation: must be a 3×3 matrix (n = len(center)); got 'shape (2, 2)'",
        ),
        (
            lambda: ellipsoid((0, 0, 0), (1, 1, 1), [1, 0, 0]),
            "rotation: must be a 3×3 matrix (n = len(center)); got 'shape (3,)'",
        ),
        (
            lambda: ellipsoid((0, 0), (1, 1), "ab"),
            "rotation: must be a 2×2 array of real numbers; got 'ab'",
        ),
        (
            lambda: ellipsoid((0, 0), (1, 1), [[1, 0], [0, math.nan]]),
            "rotation: must be finite; got [[1.0, 0.0], [0.0, nan]]",
        ),
        (
            lambda: ellipsoid((0, 0, 0), (1, 1, 1), 2 * np.eye(3)),
            f"rotation: must be {_ROTATION_RULE}; got 'max |RᵀR − I| = 3'",
        ),
        (
            lambda: ellipsoid((0, 0), (1, 1), [[1, 1e-8], [0, 1]]),
            f"rotation: must be {_ROTATION_RULE}; got 'max |RᵀR − I| = 1e-08'",
        ),
        (
            lambda: ellipsoid((0, 0, 0), (1, 1, 1), np.diag([1.0, -1.0, 1.0])),
            "rotation: must be a rotation (det +1), not a reflection (det −1); got 'det = -1'",
        ),
        (
            lambda: plane((1,), (1,)),
            "point: must be a sequence of at least 2 numbers (one per coordinate); got (1,)",
        ),
        (lambda: plane((0, 0, 0), (0, 1)), "normal: must be a sequence of 3 numbers; got (0, 1)"),
        (lambda: plane((0, 0), (0, 0)), "normal: must be a non-zero vector; got (0, 0)"),
        (lambda: plane((0, 0, 0), (0, 0, -0.0)), "normal: must be a non-zero vector; got (0, 0, -0.0)"),
        (lambda: plane((0, math.nan), (0, 1)), "point: must be finite; got (0, nan)"),
        (lambda: plane((0, 0), (math.inf, 1)), "normal: must be finite; got (inf, 1)"),
        (lambda: cylinder((0, 0), (0, 0, 1), 1), "point: must be a sequence of 3 numbers; got (0, 0)"),
        (lambda: cylinder((0, 0, 0), (0, 1), 1), "axis: must be a sequence of 3 numbers; got (0, 1)"),
        (lambda: cylinder((0, 0, 0), (0, 0, 0), 1), "axis: must be a non-zero vector; got (0, 0, 0)"),
        (lambda: cylinder((0, 0, math.nan), (0, 0, 1), 1), "point: must be finite; got (0, 0, nan)"),
        (lambda: cylinder((0, 0, 0), (0, 0, 1), 0), "radius: must be positive; got 0"),
        (lambda: cylinder((0, 0, 0), (0, 0, 1), "r"), "radius: must be a real number; got 'r'"),
        (lambda: rotation_matrix((0, 1), 1.0), "axis: must be a sequence of 3 numbers; got (0, 1)"),
        (lambda: rotation_matrix((0, 0, 0), 1.0), "axis: must be a non-zero vector; got (0, 0, 0)"),
        (lambda: rotation_matrix((0, 0, 1), math.nan), "angle: must be a finite real number; got nan"),
        (
            lambda: lift("x**2 + y**2 - 1"),
            "phi: must be an Implicit (lift substitutes its coordinate symbols); got 'x**2 + y**2 - 1'",
        ),
        (
            lambda: lift(None),
            "phi: must be an Implicit (lift substitutes its coordinate symbols); got None",
        ),
        (lambda: lift(sphere((0, 0, 0), 1), 2), "dim: must be an integer ≥ phi.dim = 3; got 2"),
        (lambda: lift(circle((0, 0), 1), 1), "dim: must be an integer ≥ phi.dim = 2; got 1"),
        (lambda: lift(circle((0, 0), 1), 3.0), "dim: must be an integer ≥ phi.dim = 2; got 3.0"),
        (lambda: lift(circle((0, 0), 1), True), "dim: must be an integer ≥ phi.dim = 2; got True"),
    ],
)
def test_nd_validation_errors_name_the_parameter_rule_and_value(make, message: str) -> None:
    with pytest.raises(ParameterError) as info:
        make()
    assert str(info.value) == message
    assert info.value.name == message.split(":")[0]
    assert info.value.rule == message.split(": must be ")[1].rsplit("; got ", 1)[0]


# -- polynomial ----------------------------------------------------------------------------------------
def test_polynomials_of_one_degree_share_one_structure() -> None:
    from gvfield.model.primitives import polynomial, polynomial_coefficients

    shapes = [
        circle((0.5, -1.0), 2.0),
        ellipse((0.3, -2.0), (1.0, 0.5), angle=0.4),
        cassini((0.9, 2.0), (-0.9, 2.0), 0.9),
        superellipse((1.0, 1.0), (1.5, 0.7), exponent=4, angle=0.3),
        Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"),
    ]
    pts = np.random.default_rng(3).normal(size=(20, 2)) * 2
    quartics = [polynomial(polynomial_coefficients(phi, 4)) for phi in shapes]
    quartics[1] = polynomial(polynomial_coefficients(shapes[1], 4, (0.3, -2.0)), (0.3, -2.0))  # its centre
    for phi, quartic in zip(shapes, quartics, strict=True):
        assert np.allclose(quartic.value(pts), phi.value(pts), rtol=1e-12, atol=1e-12)
        assert np.allclose(quartic.gradient(pts), phi.gradient(pts), rtol=1e-12, atol=1e-11)
        assert np.allclose(quartic.hessian(pts), phi.hessian(pts), rtol=1e-12, atol=1e-10)
    assert len({q.template for q in quartics}) == 1
    a = polynomial_coefficients(Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"))
    assert a[4, 0] == 2.0 and a[0, 4] == 2.0 and a[2, 2] == -3.0 and a[0, 0] == 0.0
    about = polynomial_coefficients(Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"), 4, (0.0, -1.0))
    assert about[4, 0] == 2.0 and about[0, 4] == 2.0 and about[2, 2] == -3.0 and about[0, 0] == -2.0
    assert np.count_nonzero(about) == 4  # 2u⁴ + 2v⁴ − 3u²v² − 2 with v = y + 1
    # far from the origin the expansion about the centre keeps φ to round-off
    far = ellipse((12.3, -2.0), (1.0, 0.5), angle=0.4)
    near = polynomial(polynomial_coefficients(far, 4, (12.3, -2.0)), (12.3, -2.0))
    pts = np.array([12.0, -1.5]) + np.random.default_rng(1).normal(size=(10, 2))
    assert np.max(np.abs(near.value(pts) - far.value(pts))) < 1e-13


def test_polynomial_errors() -> None:
    from gvfield.model.primitives import polynomial, polynomial_coefficients

    with pytest.raises(ParameterError, match=r"^coefficients: must be zero where i \+ j > 2"):
        polynomial([[0, 0, 1], [0, 0, 0], [0, 0, 1]])
    with pytest.raises(ParameterError, match=r"^coefficients: must be a square"):
        polynomial([[1, 2, 3]])
    with pytest.raises(ParameterError, match=r"^coefficients: must be finite"):
        polynomial([[np.nan, 0], [1, 0]])
    with pytest.raises(ParameterError, match=r"^phi: must be a polynomial in x and y; got 'y - sin\(x\)'"):
        polynomial_coefficients(Implicit("y - sin(x)"))
    with pytest.raises(ParameterError, match=r"^degree: must be at least the total degree 4"):
        polynomial_coefficients(cassini((1, 0), (-1, 0), 2), 2)


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: primitives.ellipse((0, 0), (1e-200, 1)), "axes[0]"),
        (lambda: primitives.circle((0, 0), 1e200), "radius"),
        (lambda: primitives.superellipse((0, 0), (1, 5e-324)), "axes[1]"),
        (lambda: primitives.sphere((0, 0, 0), 1e-100), "radius"),
        (lambda: primitives.ellipsoid((0, 0, 0), (1, 1, 1e90)), "axes[2]"),
    ],
)
def test_sizes_whose_powers_overflow_are_refused(build, name) -> None:
    # 1/a² or R² would be 0 or ∞: a clear error instead of a ZeroDivisionError or an infinite parameter
    with pytest.raises(ParameterError, match=rf"^{re.escape(name)}: must be between 1e-75 and 1e\+75"):
        build()

"""The path-following and reactive vector fields χ = γ E∇φ − k φ ∇φ (paper eqs. eqpvf, eqrvf).

Properties checked on random circles, ellipses, superellipses and Cassini ovals: tangency on the path
(∇φᵀχ = 0 where φ = 0), ∇φᵀχ = −kφ‖∇φ‖² everywhere (so d/dt ½φ² = −kφ²‖∇φ‖² along χ), χ = 0 exactly at
the critical points of φ and only there, the exact Jacobian and the normalization.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import central_jacobian
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import GuidingField, Implicit, ParameterError
from gvfield.model.guiding import E, guiding_jacobian, guiding_vector, normalize
from gvfield.model.primitives import cassini, circle, ellipse, superellipse

coordinate = st.floats(-5.0, 5.0)
size = st.floats(0.3, 4.0)
angle = st.floats(-math.pi, math.pi)
gain = st.floats(0.05, 5.0)
direction = st.sampled_from([1, -1])


def rotation(beta: float) -> np.ndarray:
    return np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]])


@dataclass
class Curve:
    """An implicit function, a sampler of its zero level set and its critical points."""

    name: str
    phi: Implicit
    on_path: Callable[[np.ndarray], np.ndarray]  # angles (m,) -> points (m, 2) with φ = 0
    critical: np.ndarray  # (q, 2): points where ∇φ = 0 exactly
    centre: np.ndarray
    #: where finite differences of the Hessian converge (|u|^2.5 has a Hessian ∝ |u|^0.5, not Lipschitz
    #: at u = 0, so central differences there are only O(h^0.5) accurate)
    smooth_at: Callable[[np.ndarray], np.ndarray] = lambda points: np.ones(len(points), dtype=bool)


@st.composite
def circles(draw: st.DrawFn) -> Curve:
    o = np.array([draw(coordinate), draw(coordinate)])
    r = draw(size)
    return Curve(
        "circle",
        circle(o, r),
        lambda th: o + r * np.stack([np.cos(th), np.sin(th)], axis=-1),
        o[None, :],
        o,
    )


@st.composite
def ellipses(draw: st.DrawFn) -> Curve:
    o = np.array([draw(coordinate), draw(coordinate)])
    a, b, beta = draw(size), draw(size), draw(angle)
    # φ uses u = (ξ − o)·(cos β, sin β) and v = (ξ − o)·(sin β, −cos β): ξ = o + u(cβ, sβ) + v(sβ, −cβ)
    e1, e2 = np.array([math.cos(beta), math.sin(beta)]), np.array([math.sin(beta), -math.cos(beta)])

    def on_path(th: np.ndarray) -> np.ndarray:
        return o + (a * np.cos(th))[:, None] * e1 + (b * np.sin(th))[:, None] * e2

    return Curve("ellipse", ellipse(o, (a, b), angle=beta), on_path, o[None, :], o)


@st.composite
def superellipses(draw: st.DrawFn) -> Curve:
    o = np.array([draw(coordinate), draw(coordinate)])
    a, b, beta = draw(size), draw(size), draw(angle)
    p = draw(st.sampled_from([4.0, 2.5]))
    e1, e2 = np.array([math.cos(beta), math.sin(beta)]), np.array([-math.sin(beta), math.cos(beta)])

    def on_path(th: np.ndarray) -> np.ndarray:
        u = np.sign(np.cos(th)) * np.abs(np.cos(th)) ** (2 / p)
        v = np.sign(np.sin(th)) * np.abs(np.sin(th)) ** (2 / p)
        return o + (a * u)[:, None] * e1 + (b * v)[:, None] * e2

    def smooth_at(points: np.ndarray) -> np.ndarray:
        local = (points - o) @ np.stack([e1, e2], axis=-1)
        return bool(p == 4.0) | np.all(np.abs(local) > 1e-2, axis=-1)

    phi = superellipse(o, (a, b), exponent=p, angle=beta)
    return Curve("superellipse", phi, on_path, o[None, :], o, smooth_at)


@st.composite
def cassinis(draw: st.DrawFn) -> Curve:
    """One oval around both foci m ± f(cos α, sin α): constant C = κ f⁴ with κ > 1."""
    m = np.array([draw(coordinate), draw(coordinate)])
    f, alpha, kappa = draw(st.floats(0.3, 2.0)), draw(angle), draw(st.floats(1.2, 5.0))
    const = kappa * f**4
    d = np.array([math.cos(alpha), math.sin(alpha)])
    f1, f2 = m + f * d, m - f * d

    def on_path(th: np.ndarray) -> np.ndarray:
        # polar form about m: r⁴ − 2f²r² cos 2θ + f⁴ = C
        r2 = f**2 * np.cos(2 * th) + np.sqrt(const - f**4 * np.sin(2 * th) ** 2)
        local = np.sqrt(r2)[:, None] * np.stack([np.cos(th), np.sin(th)], axis=-1)
        return m + local @ rotation(alpha).T

    # the foci are exact critical points; the saddle m is only up to rounding here (see the dyadic test)
    return Curve("cassini", cassini(f1, f2, const), on_path, np.array([f1, f2]), m)


curves = st.one_of(circles(), ellipses(), superellipses(), cassinis())


# -- the field ---------------------------------------------------------------------------------------


def test_rotation_matrix() -> None:
    assert_array_equal(E, [[0.0, -1.0], [1.0, 0.0]])


@given(curve=curves, k=gain, gamma=direction, data=st.data())
def test_tangent_on_the_path(curve: Curve, k: float, gamma: int, data: st.DataObject) -> None:
    angles = np.array(data.draw(st.lists(angle, min_size=1, max_size=8)))
    points = curve.on_path(angles)
    phi, grad = curve.phi.value(points), curve.phi.gradient(points)
    assert np.all(np.abs(phi) <= 1e-11 * (1 + np.abs(points - curve.centre).max()) ** 4)  # on the path
    chi = GuidingField(curve.phi, k, gamma)(points)
    norm_grad = np.linalg.norm(grad, axis=-1)
    # ∇φᵀχ = 0 on φ = 0: χ is tangent to the path, and it is γE∇φ there (speed ‖∇φ‖)
    along_gradient = np.sum(grad * chi, axis=-1)
    assert np.all(np.abs(along_gradient) <= 1e-9 * norm_grad**2)
    assert_allclose(chi, gamma * grad @ E.T, atol=1e-9 * float(norm_grad.max()), rtol=0)
    assert np.all(np.linalg.norm(chi, axis=-1) >= 0.999 * norm_grad)


def test_direction_of_travel_on_a_circle() -> None:
    # γ = +1 travels counter-clockwise around a closed curve with φ < 0 inside
    phi = circle((0.0, 0.0), 2.0)
    assert_allclose(GuidingField(phi, 1.0, 1)([[2.0, 0.0], [0.0, 2.0]]), [[0.0, 4.0], [-4.0, 0.0]])
    assert_allclose(GuidingField(phi, 1.0, -1)([[2.0, 0.0]]), [[0.0, -4.0]])
    # inside the circle (φ < 0) the field points outwards, outside inwards: towards the path
    assert GuidingField(phi, 1.0)([1.0, 0.0])[0] > 0.0 and GuidingField(phi, 1.0)([3.0, 0.0])[0] < 0.0


@given(curve=curves, k=gain, gamma=direction, data=st.data())
def test_convergence_term_everywhere(curve: Curve, k: float, gamma: int, data: st.DataObject) -> None:
    xs = data.draw(st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8)), min_size=1, max_size=10))
    points = np.array(xs)
    phi, grad = curve.phi.value(points), curve.phi.gradient(points)
    chi = GuidingField(curve.phi, k, gamma)(points)
    g2 = np.sum(grad**2, axis=-1)
    # ∇φᵀχ = −k φ ‖∇φ‖², hence d/dt ½φ² = φ∇φᵀχ = −k φ² ‖∇φ‖² ≤ 0 along χ
    assert np.all(np.abs(np.sum(grad * chi, axis=-1) + k * phi * g2) <= 1e-12 * (1 + k * np.abs(phi)) * g2)
    # ‖χ‖² = (1 + k²φ²)‖∇φ‖²: the field vanishes exactly where ∇φ does
    assert_allclose(np.sum(chi**2, axis=-1), (1 + (k * phi) ** 2) * g2, rtol=1e-12, atol=0)


@given(curve=curves, k=gain, gamma=direction, x=st.floats(-6, 6), y=st.floats(-6, 6))
def test_lyapunov_decrease_along_the_flow(curve: Curve, k: float, gamma: int, x: float, y: float) -> None:
    field = GuidingField(curve.phi, k, gamma)
    xi = np.array([x, y])
    chi = field(xi)
    phi, grad = float(curve.phi.value(xi)), curve.phi.gradient(xi)
    speed = float(np.linalg.norm(chi))
    if speed == 0.0:
        return
    h = 1e-6 / speed
    v = lambda p: 0.5 * float(curve.phi.value(p)) ** 2  # noqa: E731
    derivative = (v(xi + h * chi) - v(xi - h * chi)) / (2 * h)
    expected = -k * phi**2 * float(grad @ grad)
    assert expected <= 0.0
    assert derivative == pytest.approx(expected, rel=1e-4, abs=1e-8 * (1 + abs(phi) * speed) ** 2)


@given(curve=curves, k=gain, gamma=direction)
def test_zero_exactly_at_critical_points(curve: Curve, k: float, gamma: int) -> None:
    field = GuidingField(curve.phi, k, gamma)
    assert_array_equal(curve.phi.gradient(curve.critical), 0.0)
    assert_array_equal(field(curve.critical), 0.0)


@st.composite
def dyadic_cassinis(draw: st.DrawFn) -> tuple[Implicit, np.ndarray, np.ndarray]:
    """Axis-aligned Cassini ovals with dyadic foci, so that the saddle (the midpoint) is exact."""
    mx, my = draw(st.integers(-40, 40)) / 8, draw(st.integers(-40, 40)) / 8
    f = draw(st.integers(2, 16)) / 8
    vertical = draw(st.booleans())
    d = np.array([0.0, f]) if vertical else np.array([f, 0.0])
    m = np.array([mx, my])
    const = draw(st.floats(0.2, 5.0)) * f**4  # one oval or two
    return cassini(m + d, m - d, const), np.array([m + d, m - d, m]), m


@given(curve=dyadic_cassinis(), k=gain, gamma=direction)
def test_zero_at_cassini_foci_and_saddle(curve: tuple, k: float, gamma: int) -> None:
    phi, critical, _ = curve
    assert_array_equal(phi.gradient(critical), 0.0)
    assert_array_equal(GuidingField(phi, k, gamma)(critical), 0.0)


def test_critical_points_of_the_papers_cassini_oval() -> None:
    # φ = ((x − 0.9)² + (y − 2)²)((x + 0.9)² + (y − 2)²) − 0.9: foci (±0.9, 2), saddle (0, 2)
    field = GuidingField(cassini((0.9, 2.0), (-0.9, 2.0), 0.9))
    assert_array_equal(field([[0.9, 2.0], [-0.9, 2.0], [0.0, 2.0]]), 0.0)
    assert np.all(np.linalg.norm(field([[0.9, 2.1], [0.0, 2.1], [0.1, 2.0]]), axis=-1) > 0.0)


@given(curve=curves, k=gain, gamma=direction, x=st.floats(-6, 6), y=st.floats(-6, 6))
def test_nonzero_away_from_critical_points(curve: Curve, k: float, gamma: int, x: float, y: float) -> None:
    xi = np.array([x, y])
    grad = curve.phi.gradient(xi)
    chi = GuidingField(curve.phi, k, gamma)(xi)
    assert np.any(chi != 0.0) == np.any(grad != 0.0)
    assert np.linalg.norm(chi) >= (1 - 1e-15) * np.linalg.norm(grad)


@given(curve=curves, k=gain, gamma=direction)
def test_direction_flips_the_tangential_part(curve: Curve, k: float, gamma: int) -> None:
    points = np.array([[0.3, -0.7], [2.0, 1.0], [-3.0, 4.0]])
    plus, minus = GuidingField(curve.phi, k, 1)(points), GuidingField(curve.phi, k, -1)(points)
    phi, grad = curve.phi.value(points), curve.phi.gradient(points)
    scale = np.abs(plus).max() + np.abs(minus).max() + 1.0
    assert np.all(np.abs(plus + minus + 2 * k * phi[:, None] * grad) <= 1e-13 * scale)
    assert np.all(np.abs(plus - minus - 2 * grad @ E.T) <= 1e-13 * scale)


# -- the Jacobian ------------------------------------------------------------------------------------


@given(curve=curves, k=gain, gamma=direction, data=st.data())
def test_jacobian_matches_finite_differences(curve: Curve, k: float, gamma: int, data: st.DataObject) -> None:
    xs = data.draw(st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), min_size=1, max_size=6))
    points = np.array(xs)
    points = points[curve.smooth_at(points)]
    field = GuidingField(curve.phi, k, gamma)
    exact = field.jacobian(points)
    assert exact.shape == (len(points), 2, 2)
    numeric = central_jacobian(field, points, 1e-5)
    scale = np.max(np.abs(exact), axis=(-2, -1), keepdims=True) + 1.0
    assert np.all(np.abs(exact - numeric) <= 1e-6 * scale)


def test_jacobian_by_hand() -> None:
    # circle φ = x² + y² − 4 at (1, 1): φ = −2, ∇φ = (2, 2), H = 2I
    # J = γEH − k(∇φ∇φᵀ + φH) = [[0, −2], [2, 0]] − ([[4, 4], [4, 4]] − 4I)
    field = GuidingField(circle((0, 0), 2), k=1.0)
    assert_allclose(field.jacobian([1.0, 1.0]), [[0.0, -6.0], [-2.0, 0.0]], atol=1e-15)
    assert_allclose(field([1.0, 1.0]), [-2 + 4, 2 + 4])


def test_functions_on_batches() -> None:
    rng = np.random.default_rng(3)
    value, gradient = rng.normal(size=(3, 4)), rng.normal(size=(3, 4, 2))
    hessian = rng.normal(size=(3, 4, 2, 2))
    chi = guiding_vector(value, gradient, 0.7, -1)
    jac = guiding_jacobian(value, gradient, hessian, 0.7, -1)
    assert chi.shape == (3, 4, 2) and jac.shape == (3, 4, 2, 2)
    i, j = 2, 1
    assert_allclose(chi[i, j], (-E - 0.7 * value[i, j] * np.eye(2)) @ gradient[i, j], rtol=1e-14)
    expected = -E @ hessian[i, j] - 0.7 * (
        np.outer(gradient[i, j], gradient[i, j]) + value[i, j] * hessian[i, j]
    )
    assert_allclose(jac[i, j], expected, rtol=1e-14)


# -- normalization -----------------------------------------------------------------------------------

component = st.floats(-1e300, 1e300)
vectors = st.lists(
    st.one_of(st.tuples(component, component), st.just((0.0, 0.0)), st.just((-0.0, 0.0))),
    min_size=1,
    max_size=12,
)


@given(vs=vectors)
def test_normalize_unit_vectors_and_mask(vs: list) -> None:
    v = np.array(vs)
    unit, jac, mask = normalize(v)
    assert jac is None
    zero = np.all(v == 0.0, axis=-1)
    assert_array_equal(mask, zero)
    assert_array_equal(unit[zero], 0.0)
    assert_allclose(np.linalg.norm(unit[~zero], axis=-1), 1.0, rtol=1e-15)
    # same direction: χ = ‖χ‖ χ̂
    length = np.hypot(v[~zero, 0], v[~zero, 1])[:, None]
    assert np.all(np.abs(unit[~zero] * length - v[~zero]) <= 1e-15 * length)


def test_normalize_tiny_and_huge_vectors() -> None:
    # ‖χ‖² underflows or overflows here, ‖χ‖ does not: only an exact zero is singular
    v = np.array([[3e-320, 4e-320], [5e-324, 0.0], [3e300, -4e300], [1e308, 1e308], [0.0, -0.0]])
    unit, _, mask = normalize(v)
    assert mask.tolist() == [False, False, False, False, True]
    assert_allclose(unit[:4], [[0.6, 0.8], [1.0, 0.0], [0.6, -0.8], [2**-0.5, 2**-0.5]], rtol=1e-4)


def test_normalize_keeps_batch_shapes_and_propagates_nan() -> None:
    v = np.zeros((2, 3, 2))
    v[0, 1] = (3.0, 4.0)
    v[1, 2] = (np.nan, 1.0)
    unit, jac, mask = normalize(v, np.ones((2, 3, 2, 2)))
    assert unit.shape == (2, 3, 2) and jac.shape == (2, 3, 2, 2) and mask.shape == (2, 3)
    assert_allclose(unit[0, 1], [0.6, 0.8])
    # a non-finite vector is not a zero vector: NaN comes out, so that the caller sees it
    assert not mask[1, 2] and np.all(np.isnan(unit[1, 2])) and np.all(np.isnan(jac[1, 2]))
    assert mask.sum() == 4 and np.all(jac[mask] == 0.0)


@given(curve=curves, k=gain, gamma=direction, data=st.data())
def test_normalized_jacobian_matches_finite_differences(
    curve: Curve, k: float, gamma: int, data: st.DataObject
) -> None:
    xs = data.draw(st.lists(st.tuples(st.floats(-6, 6), st.floats(-6, 6)), min_size=1, max_size=6))
    points = np.array(xs)
    field = GuidingField(curve.phi, k, gamma)
    chi = field(points)
    # stay away from the critical points, where χ̂ is undefined
    keep = (np.linalg.norm(chi, axis=-1) > 1e-2) & curve.smooth_at(points)
    points = points[keep]
    unit, jac, mask = normalize(field(points), field.jacobian(points))
    assert not mask.any()
    numeric = central_jacobian(lambda p: normalize(field(p))[0], points, 1e-6)
    scale = np.max(np.abs(jac), axis=(-2, -1), keepdims=True) + 1.0
    assert np.all(np.abs(jac - numeric) <= 1e-5 * scale)
    # the Jacobian of a unit field is orthogonal to it: χ̂ᵀ ∂χ̂/∂ξ = 0
    assert np.all(np.abs(np.einsum("ni,nij->nj", unit, jac)) <= 1e-12 * scale[:, 0])


def test_normalize_jacobian_formula() -> None:
    # (I − χ̂χ̂ᵀ) J / ‖χ‖ with χ = (3, 4), J = I: (I − [[.36, .48], [.48, .64]]) / 5
    unit, jac, mask = normalize(np.array([3.0, 4.0]), np.eye(2))
    assert_allclose(jac, [[0.64 / 5, -0.48 / 5], [-0.48 / 5, 0.36 / 5]], rtol=1e-14)
    assert not mask
    unit, jac, mask = normalize(np.zeros(2), np.eye(2))
    assert mask and np.all(unit == 0.0) and np.all(jac == 0.0)


# -- GuidingField --------------------------------------------------------------------------------------


def test_guiding_field_attributes_and_formula_strings() -> None:
    field = GuidingField(Implicit("x**2/9 + y**2 - 1"), k=2, direction=-1)
    assert field.k == 2.0 and isinstance(field.k, float) and field.direction == -1
    assert_allclose(field([3.0, 0.0]), [0.0, -2 / 3])
    assert field(np.zeros((4, 5, 2))).shape == (4, 5, 2)
    assert field.jacobian(np.zeros((4, 5, 2))).shape == (4, 5, 2, 2)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"k": 0.0}, "k"),
        ({"k": -1.0}, "k"),
        ({"k": math.nan}, "k"),
        ({"k": math.inf}, "k"),
        ({"direction": 0}, "direction"),
        ({"direction": 2}, "direction"),
        ({"direction": True}, "direction"),
        ({"direction": "1"}, "direction"),
    ],
)
def test_guiding_field_validation(kwargs: dict, name: str) -> None:
    with pytest.raises(ParameterError) as error:
        GuidingField(circle((0, 0), 1), **kwargs)
    assert error.value.name == name


@pytest.mark.parametrize("points", [[1.0], [[1.0, 2.0, 3.0]], 1.0, [[np.nan, 0.0]], [[np.inf, 0.0]]])
def test_guiding_field_rejects_bad_points(points: object) -> None:
    field = GuidingField(circle((0, 0), 1))
    with pytest.raises(ParameterError, match="points"):
        field(points)
    with pytest.raises(ParameterError, match="points"):
        field.jacobian(points)

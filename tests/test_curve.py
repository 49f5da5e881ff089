"""CurvePath: a path in ℝⁿ as the intersection of n − 1 hypersurfaces (paper eq. eq3dpvf, any n).

    χ_P = γ ⊗(∇φ₁, …, ∇φₙ₋₁) − Σᵢ kᵢ φᵢ ∇φᵢ,     d/dt ½Σφᵢ² along χ_P = −φᵀ G K φ.

Random curves whose points are known exactly (circles cut from spheres by n − 2 hyperplanes in random
orthonormal frames, ellipses cut from rotated ellipsoids by a principal plane, the 4D curve
x₁² + x₂² = 1, x₃ = 0, x₄ = x₁x₂): on the curve χ_P is tangent to it and non-zero; off it the Lyapunov rate
equals finite differences of φ along χ_P and is negative for equal gains or orthogonal gradients; the
Jacobian matches finite differences; in ℝ² a CurvePath is the planar GuidingField; and the validation
messages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import central_jacobian
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import Implicit, ParameterError
from gvfield.errors import ExpressionError
from gvfield.model.curve_path import CurvePath
from gvfield.model.guiding import GuidingField
from gvfield.model.primitives import circle, cylinder, ellipse, ellipsoid, lift, plane, sphere


@dataclass(frozen=True)
class Curve:
    """A CurvePath with an exact parametrization c(θ) of its curve and c′(θ)."""

    path: CurvePath
    point: Callable[[np.ndarray], np.ndarray]
    tangent: Callable[[np.ndarray], np.ndarray]


def _frame(entries: np.ndarray) -> np.ndarray:
    """An orthonormal n × n matrix with determinant +1 from arbitrary entries."""
    n = entries.shape[0]
    q, r = np.linalg.qr(entries + 5.0 * np.eye(n))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, -1] = -q[:, -1]
    return q


def _circle(centre: np.ndarray, radius: float, offsets: np.ndarray, frame: np.ndarray) -> tuple:
    """Sphere ‖ξ − o‖ = R cut by the planes through o + dⱼqⱼ₊₂ normal to qⱼ₊₂: a circle."""
    foot = centre + frame[:, 2:] @ offsets
    r = np.sqrt(radius**2 - offsets @ offsets)
    surfaces = [sphere(centre, radius)]
    surfaces += [plane(foot, frame[:, 2 + j]) for j in range(len(offsets))]

    def point(theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta)[..., None]
        return foot + r * (np.cos(theta) * frame[:, 0] + np.sin(theta) * frame[:, 1])

    def tangent(theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta)[..., None]
        return r * (-np.sin(theta) * frame[:, 0] + np.cos(theta) * frame[:, 1])

    return surfaces, point, tangent


def _ellipse(centre: np.ndarray, axes: np.ndarray, frame: np.ndarray) -> tuple:
    """A rotated ellipsoid cut by its principal plane through the first two axes (n = 3): an ellipse."""
    surfaces = [ellipsoid(centre, axes, frame), plane(centre, frame[:, 2])]

    def point(theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta)[..., None]
        return centre + axes[0] * np.cos(theta) * frame[:, 0] + axes[1] * np.sin(theta) * frame[:, 1]

    def tangent(theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta)[..., None]
        return -axes[0] * np.sin(theta) * frame[:, 0] + axes[1] * np.cos(theta) * frame[:, 1]

    return surfaces, point, tangent


def _saddle_curve() -> tuple:
    """x₁² + x₂² = 1, x₃ = 0, x₄ = x₁x₂ in ℝ⁴: c(θ) = (cos θ, sin θ, 0, cos θ sin θ)."""
    surfaces = [Implicit("x1**2 + x2**2 - 1", dim=4), Implicit("x3", dim=4), Implicit("x4 - x1*x2", dim=4)]

    def point(theta: np.ndarray) -> np.ndarray:
        c, s = np.cos(theta), np.sin(theta)
        return np.stack([c, s, 0.0 * c, c * s], axis=-1)

    def tangent(theta: np.ndarray) -> np.ndarray:
        c, s = np.cos(theta), np.sin(theta)
        return np.stack([-s, c, 0.0 * c, c * c - s * s], axis=-1)

    return surfaces, point, tangent


COORD = st.floats(-2.0, 2.0)
GAIN = st.floats(0.1, 5.0)
DIRECTION = st.sampled_from([1, -1])


@st.composite
def curves(draw: st.DrawFn, dims: tuple[int, ...] = (2, 3, 4), equal_gains: bool = False) -> Curve:
    n = draw(st.sampled_from(dims))
    frame = _frame(draw(arrays(float, (n, n), elements=st.floats(-1.0, 1.0))))
    centre = np.array(draw(st.lists(COORD, min_size=n, max_size=n)))
    kind = draw(st.sampled_from(["circle", "ellipse", "saddle"] if n >= 3 else ["circle"]))
    if kind == "ellipse" and n == 3:
        axes = np.array(draw(st.lists(st.floats(0.3, 2.0), min_size=3, max_size=3)))
        surfaces, point, tangent = _ellipse(centre, axes, frame)
    elif kind == "saddle" and n == 4:
        surfaces, point, tangent = _saddle_curve()
    else:
        radius = draw(st.floats(0.5, 2.0))
        offsets = np.array(draw(st.lists(st.floats(-0.7, 0.7), min_size=n - 2, max_size=n - 2)))
        offsets = offsets * radius / np.sqrt(n)  # Σdⱼ² < R²: the planes cut the sphere
        surfaces, point, tangent = _circle(centre, radius, offsets, frame)
    order = draw(st.permutations(range(n - 1)))
    surfaces = [surfaces[i] for i in order]
    gains = [draw(GAIN)] * (n - 1) if equal_gains else draw(st.lists(GAIN, min_size=n - 1, max_size=n - 1))
    return Curve(CurvePath(surfaces, k=tuple(gains), direction=draw(DIRECTION)), point, tangent)


def values_and_gradients(path: CurvePath, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    values = np.stack([s.value(points) for s in path.surfaces], axis=-1)
    gradients = np.stack([s.gradient(points) for s in path.surfaces], axis=-2)
    return values, gradients


THETAS = st.lists(st.floats(0.0, 2 * np.pi), min_size=1, max_size=8)


@given(curve=curves(), thetas=THETAS)
def test_on_the_curve_the_field_is_tangent_and_nonzero(curve: Curve, thetas: list) -> None:
    path, theta = curve.path, np.array(thetas)
    points = curve.point(theta)
    values, gradients = values_and_gradients(path, points)
    assert np.all(np.abs(values) <= 1e-12)  # the parametrization is exact
    chi = path(points)
    assert chi.shape == points.shape
    norms = np.linalg.norm(chi, axis=-1)
    # ‖χ_P‖² = det G (Lagrange/Cauchy–Binet): positive where the gradients are independent
    gram = gradients @ np.swapaxes(gradients, -1, -2)
    assert_allclose(norms**2, np.linalg.det(gram), rtol=1e-9)
    assert np.all(norms > 1e-3)
    # orthogonal to every gradient, and along the curve: χ_P ∥ c′(θ)
    dots = np.einsum("...ij,...j->...i", gradients, chi)
    assert np.all(np.abs(dots) <= 1e-10 * norms[..., None] * np.linalg.norm(gradients, axis=-1))
    tangent = curve.tangent(theta)
    unit_tangent = tangent / np.linalg.norm(tangent, axis=-1, keepdims=True)
    along = np.sum(chi * unit_tangent, axis=-1)
    assert_allclose(chi, along[..., None] * unit_tangent, atol=1e-10 * max(1.0, norms.max()))
    assert_allclose(np.abs(along), norms, rtol=1e-10)
    # the direction of travel is γ: reversing γ reverses χ_P on the curve
    reverse = CurvePath(path.surfaces, k=path.k, direction=-path.direction)
    assert_allclose(reverse(points), -chi, atol=1e-12 * max(1.0, norms.max()))
    assert_allclose(path.error(points), 0.0, atol=2e-12)


@given(curve=curves(dims=(3, 4)), thetas=THETAS)
def test_swapping_two_surfaces_reverses_the_direction_of_travel(curve: Curve, thetas: list) -> None:
    path = curve.path
    points = curve.point(np.array(thetas))
    surfaces, gains = list(path.surfaces), list(path.k)
    surfaces[0], surfaces[1] = surfaces[1], surfaces[0]
    gains[0], gains[1] = gains[1], gains[0]
    swapped = CurvePath(surfaces, k=tuple(gains), direction=path.direction)
    chi = path(points)
    assert_allclose(swapped(points), -chi, atol=1e-12 * max(1.0, np.abs(chi).max()))


def test_the_saddle_curve_by_hand() -> None:
    surfaces, point, tangent = _saddle_curve()
    path = CurvePath(surfaces)
    theta = np.linspace(0.0, 2 * np.pi, 13)
    # ⊗(∇φ₁, e₃, ∇φ₃) with ∇φ₁ = 2(x₁, x₂, 0, 0), ∇φ₃ = (−x₂, −x₁, 0, 1): its components are the
    # determinants det[∇φ₁; e₃; ∇φ₃; e_k] = 2(−x₂, x₁, 0, x₁² − x₂²) = 2c′(θ) on the curve
    assert_allclose(path(point(theta)), 2.0 * tangent(theta), atol=1e-14)
    assert path.dim == 4 and path.k == (1.0, 1.0, 1.0) and path.direction == 1


def test_by_hand_in_r3() -> None:
    path = CurvePath(["z", "x**2 + y**2 - 1"], k=(2.0, 5.0))
    # on the unit circle: ∇z × ∇φ₂ = (0, 0, 1) × (2, 0, 0) = (0, 2, 0)
    assert_array_equal(path([[1.0, 0.0, 0.0]]), [[0.0, 2.0, 0.0]])
    # above it: − k₁ z ∇z = −2·0.5·(0, 0, 1); at (2, 0, 0): − k₂·3·(4, 0, 0)
    assert_array_equal(path([[1.0, 0.0, 0.5]]), [[0.0, 2.0, -1.0]])
    assert_array_equal(path([[2.0, 0.0, 0.0]]), [[-60.0, 4.0, 0.0]])
    assert_array_equal(path.lyapunov_rate([[2.0, 0.0, 0.0]]), [-5.0 * 9.0 * 16.0])
    assert_array_equal(path.values([[2.0, 0.0, 0.5]]), [[0.5, 3.0]])
    assert_allclose(path.error([[2.0, 0.0, 0.5]]), [np.hypot(0.5, 3.0)])


def _off_the_curve(curve: Curve, data: st.DataObject, count: int = 6) -> np.ndarray:
    n = curve.path.dim
    theta = np.array(data.draw(st.lists(st.floats(0.0, 2 * np.pi), min_size=count, max_size=count)))
    offsets = data.draw(arrays(float, (count, n), elements=st.floats(-0.5, 0.5)))
    return curve.point(theta) + offsets


def finite_difference_rate(path: CurvePath, points: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """Σᵢ φᵢ (φᵢ(ξ + hχ) − φᵢ(ξ − hχ))/2h: d/dt ½Σφᵢ² along χ_P, from values of φ only."""
    chi = path(points)
    ahead, behind = path.values(points + h * chi), path.values(points - h * chi)
    return np.sum(path.values(points) * (ahead - behind) / (2 * h), axis=-1)


@given(curve=curves(), data=st.data())
def test_lyapunov_rate_is_the_derivative_along_the_field(curve: Curve, data: st.DataObject) -> None:
    path = curve.path
    points = _off_the_curve(curve, data)
    rate = path.lyapunov_rate(points)
    assert rate.shape == points.shape[:-1]
    # the surfaces are quadrics: the central difference is exact up to rounding
    numeric = finite_difference_rate(path, points)
    values, gradients = values_and_gradients(path, points)
    size = np.sum(np.abs(values) * np.linalg.norm(gradients, axis=-1), axis=-1)
    size = size * np.linalg.norm(path(points), axis=-1)
    assert np.all(np.abs(rate - numeric) <= 1e-8 * (1.0 + size))
    # −φᵀGKφ, written out
    gram = gradients @ np.swapaxes(gradients, -1, -2)
    expected = -np.einsum("...i,...ij,...j->...", values, gram, np.asarray(path.k) * values)
    assert_allclose(rate, expected, rtol=1e-12, atol=1e-12)


@given(curve=curves(equal_gains=True), data=st.data())
def test_equal_gains_decrease_the_path_error_off_the_curve(curve: Curve, data: st.DataObject) -> None:
    path = curve.path
    points = _off_the_curve(curve, data)
    values, gradients = values_and_gradients(path, points)
    # k φᵀGφ = k‖Σφᵢ∇φᵢ‖²: negative unless Σφᵢ∇φᵢ = 0
    pull = np.linalg.norm(np.einsum("...i,...ij->...j", values, gradients), axis=-1)
    assume(np.all(pull > 1e-3))
    rate = path.lyapunov_rate(points)
    assert np.all(rate < 0.0)
    assert_allclose(rate, -path.k[0] * pull**2, rtol=1e-10)
    assert np.all(finite_difference_rate(path, points) < 0.0)


@pytest.mark.parametrize("n", [3, 4])
@given(data=st.data())
def test_orthogonal_gradients_decrease_the_path_error_for_any_gains(n: int, data: st.DataObject) -> None:
    # planes x₃ = a (, x₄ = b) and the cylinder x₁² + x₂² = R² over them: gradients orthogonal everywhere
    radius = data.draw(st.floats(0.5, 2.0))
    heights = data.draw(st.lists(COORD, min_size=n - 2, max_size=n - 2))
    surfaces = [lift(circle((0.0, 0.0), radius), dim=n)]
    surfaces += [plane([0.0, 0.0, *heights], np.eye(n)[2 + j]) for j in range(n - 2)]
    gains = data.draw(st.lists(GAIN, min_size=n - 1, max_size=n - 1))
    path = CurvePath(surfaces, k=tuple(gains), direction=data.draw(DIRECTION))
    points = data.draw(arrays(float, (8, n), elements=st.floats(-3.0, 3.0)))
    values, gradients = values_and_gradients(path, points)
    gram = gradients @ np.swapaxes(gradients, -1, -2)
    off_diagonal = gram * (1 - np.eye(n - 1))
    assert_array_equal(off_diagonal, 0.0)
    rate = path.lyapunov_rate(points)
    expected = -np.sum(np.asarray(gains) * values**2 * np.sum(gradients**2, axis=-1), axis=-1)
    assert_allclose(rate, expected, rtol=1e-12, atol=1e-300)
    off = np.sum(values**2 * np.sum(gradients**2, axis=-1), axis=-1) > 0.0
    assert np.all(rate[off] < 0.0)
    numeric = finite_difference_rate(path, points)
    assert np.all(np.abs(numeric - rate) <= 1e-8 * (1.0 + np.abs(rate)))


def test_unequal_gains_and_oblique_gradients_can_increase_the_path_error() -> None:
    # the planes z = 0 and 0.6y + 0.8z = 0 (G = [[1, 0.8], [0.8, 1]]) with k = (1, 100): at φ = (1, −0.05)
    # φᵀGKφ = −2.79, so ½Σφᵢ² grows along χ_P — the two conditions of the docstring are needed
    path = CurvePath([plane((0, 0, 0), (0, 0, 1)), plane((0, 0, 0), (0, 0.6, 0.8))], k=(1.0, 100.0))
    y = (-0.05 - 0.8) / 0.6
    point = np.array([[0.3, y, 1.0]])
    assert_allclose(path.values(point), [[1.0, -0.05]], atol=1e-15)
    assert_allclose(path.lyapunov_rate(point), [2.79], rtol=1e-12)
    assert_allclose(finite_difference_rate(path, point), [2.79], rtol=1e-8)


@given(curve=curves(), data=st.data())
def test_jacobian_matches_finite_differences(curve: Curve, data: st.DataObject) -> None:
    path = curve.path
    points = _off_the_curve(curve, data)
    exact = path.jacobian(points)
    n = path.dim
    assert exact.shape == (len(points), n, n)
    numeric = central_jacobian(path, points)
    scale = np.maximum(1.0, np.max(np.abs(exact), axis=(-2, -1), keepdims=True))
    assert np.all(np.abs(exact - numeric) <= 1e-7 * scale)
    vector, jac, dt, singular = path.evaluate(points, 0.0, jacobian=True, time=True)
    assert_array_equal(vector, path(points))
    assert_array_equal(jac, exact)
    assert_array_equal(dt, 0.0)
    assert not singular.any()
    assert_array_equal(path.time_derivative(points, 2.5), np.zeros_like(points))
    assert not path.time_varying


@given(
    centre=st.tuples(COORD, COORD),
    axes=st.tuples(st.floats(0.3, 2.0), st.floats(0.3, 2.0)),
    angle=st.floats(-np.pi, np.pi),
    k=GAIN,
    gamma=DIRECTION,
    points=arrays(float, (6, 2), elements=st.floats(-3.0, 3.0)),
)
def test_in_the_plane_a_curve_path_is_the_guiding_field(
    centre: tuple, axes: tuple, angle: float, k: float, gamma: int, points: np.ndarray
) -> None:
    phi = ellipse(centre, axes, angle)
    path, guiding = CurvePath([phi], k=k, direction=gamma), GuidingField(phi, k, gamma)
    assert path.dim == 2 and path.k == (k,)
    assert_allclose(path(points), guiding(points), rtol=1e-14, atol=1e-14)
    assert_allclose(path.jacobian(points), guiding.jacobian(points), rtol=1e-14, atol=1e-14)
    value, gradient = phi.value(points), phi.gradient(points)
    expected = gamma * gradient @ np.array([[0.0, 1.0], [-1.0, 0.0]]) - k * value[:, None] * gradient
    assert_allclose(path(points), expected, rtol=1e-14, atol=1e-13)  # γE∇φ − kφ∇φ
    assert_allclose(path.lyapunov_rate(points), -k * value**2 * np.sum(gradient**2, axis=-1), rtol=1e-12)
    assert_allclose(path.error(points), np.abs(value), rtol=1e-15)


def test_shapes_of_batches() -> None:
    path = CurvePath(["z", "x**2 + y**2 - 1"], k=(2.0, 5.0))
    points = np.random.default_rng(1).normal(size=(2, 5, 3))
    assert path(points).shape == (2, 5, 3)
    assert path.jacobian(points).shape == (2, 5, 3, 3)
    assert path.values(points).shape == (2, 5, 2)
    assert path.error(points).shape == (2, 5)
    assert path.lyapunov_rate(points).shape == (2, 5)
    assert_allclose(path(points)[1, 3], path(points[1, 3]))
    with pytest.raises(ParameterError, match=r"points: must be an array of shape \(\.\.\., 3\)"):
        path(np.zeros((4, 2)))


def test_strings_are_read_in_the_dimension_given_by_the_count() -> None:
    two = CurvePath(["x**2 + y**2 - 1"])
    three = CurvePath(["z", "x**2 + y**2 - 1"])
    four = CurvePath(["x3", "x4", "x1**2 + x2**2 - 1"], k=2.0)
    assert (two.dim, three.dim, four.dim) == (2, 3, 4)
    assert [str(c) for c in three.surfaces[0].coordinates] == ["x", "y", "z"]
    assert [str(c) for c in four.surfaces[2].coordinates] == ["x1", "x2", "x3", "x4"]
    assert four.k == (2.0, 2.0, 2.0)
    assert_allclose(four([[1.0, 0.0, 0.0, 0.0]]), [[0.0, 2.0, 0.0, 0.0]])  # ⊗(e₃, e₄, 2e₁) = 2e₂
    # a mixed list of strings and functions
    mixed = CurvePath([plane((0, 0, 0), (0, 0, 1)), "x**2 + y**2 - 1"])
    assert_allclose(mixed([[1.0, 0.0, 0.0]]), three([[1.0, 0.0, 0.0]]))
    # a cylinder primitive as a surface
    vertical = CurvePath([plane((0, 0, 0), (0, 0, 1)), cylinder((0, 0, 0), (0, 0, 1), 1.0)])
    assert_allclose(vertical([[0.0, 1.0, 0.0]]), [[-2.0, 0.0, 0.0]])
    # names of another dimension are not coordinates there
    with pytest.raises(ExpressionError, match="unknown name 'z'"):
        CurvePath(["z"])
    with pytest.raises(ExpressionError, match="unknown name 'z'"):
        CurvePath(["x1", "x2", "z"])


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"surfaces": [sphere((0, 0, 0), 1.0)]}, "surfaces[0]", "a function on ℝ^2 (a curve in ℝⁿ"),
        ({"surfaces": [sphere((0, 0, 0), 1.0)] * 3}, "surfaces[0]", "a function on ℝ^4"),
        (
            {"surfaces": [plane((0, 0, 0), (0, 0, 1)), sphere((0, 0, 0, 0), 1.0)]},
            "surfaces[1]",
            "a function on ℝ^3 (a curve in ℝⁿ is the intersection of n − 1 surfaces; 2 surfaces were given)",
        ),
        (
            {"surfaces": [plane((0, 0, 0), (0, 0, 1)), sphere((0, 0, 0), 1.0).moving((1, 0, 0))]},
            "surfaces[1]",
            "a static function (the desired path does not move)",
        ),
        ({"surfaces": ["z", "x"], "k": (1.0, 2.0, 3.0)}, "k", "one number, or one gain per surface (2)"),
        ({"surfaces": ["z", "x"], "k": (1.0,)}, "k", "one number, or one gain per surface (2)"),
        ({"surfaces": ["z", "x"], "k": (1.0, -2.0)}, "k[1]", "positive"),
        ({"surfaces": ["z", "x"], "k": (0.0, 2.0)}, "k[0]", "positive"),
        ({"surfaces": ["z", "x"], "k": 0.0}, "k", "positive"),
        ({"surfaces": ["z", "x"], "k": float("inf")}, "k", "a finite real number"),
        ({"surfaces": ["z", "x"], "k": "two"}, "k", "a real number"),
        ({"surfaces": ["z", "x"], "direction": 0}, "direction", "+1 or -1"),
        ({"surfaces": []}, "surfaces", "a non-empty sequence of n − 1 implicit functions"),
        ({"surfaces": "z"}, "surfaces", "a non-empty sequence of n − 1 implicit functions"),
        ({"surfaces": ["z", 3.0]}, "surfaces[1]", "an implicit function or a formula"),
    ],
)
def test_validation_messages(kwargs: dict, name: str, rule: str) -> None:
    with pytest.raises(ParameterError) as info:
        CurvePath(**kwargs)
    assert info.value.name == name
    assert str(info.value).startswith(f"{name}: must be {rule}")


def test_a_curve_path_is_a_frozen_value() -> None:
    a = CurvePath(["z", "x**2 + y**2 - 1"], k=[2.0, 5.0])
    b = CurvePath(("z", "x**2 + y**2 - 1"), k=(2.0, 5.0))
    assert a == b and hash(a) == hash(b)
    assert isinstance(a.surfaces, tuple) and a.k == (2.0, 5.0)
    with pytest.raises(AttributeError):
        a.k = (1.0, 1.0)  # type: ignore[misc]


def test_gains_as_a_numpy_array() -> None:
    path = CurvePath(["z", "x**2 + y**2 - 1"], k=np.array([2.0, 5.0]))
    assert path.k == (2.0, 5.0)

"""Tests of :class:`gvfield.model.implicit.Implicit`: exact derivatives, shapes, parameters, transforms,
kernels."""

from __future__ import annotations

import copy
import math
import pickle
import re

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import primitives
from gvfield.errors import ExpressionError, ParameterError
from gvfield.model.expr import symbol
from gvfield.model.implicit import Implicit, ImplicitFunction

X, Y, Z, T = (symbol(n) for n in "xyzt")

# Formula text and the same function written directly in sympy (the independent reference).
FORMULAS_2D: list[tuple[str, sp.Expr]] = [
    ("x**2/9 + y**2 - 1", X**2 / 9 + Y**2 - 1),
    ("sin(x)*exp(y/2) + atan2(y, x + 3)", sp.sin(X) * sp.exp(Y / 2) + sp.atan2(Y, X + 3)),
    (
        "((x - 0.9)**2 + (y - 2)**2)*((x + 0.9)**2 + (y - 2)**2) - 0.9",
        ((X - 0.9) ** 2 + (Y - 2) ** 2) * ((X + 0.9) ** 2 + (Y - 2) ** 2) - 0.9,
    ),
    ("sqrt(x**2 + y**2 + 1) - 2", sp.sqrt(X**2 + Y**2 + 1) - 2),
    (
        "tanh(x*y) + cosh(x)/3 - sinh(y)**2 + log(x**2 + 1) + tan(x/4) - pi",
        sp.tanh(X * Y) + sp.cosh(X) / 3 - sp.sinh(Y) ** 2 + sp.log(X**2 + 1) + sp.tan(X / 4) - sp.pi,
    ),
    ("(x - cos(t))**2 + (y - 2*sin(t))**2 - 1", (X - sp.cos(T)) ** 2 + (Y - 2 * sp.sin(T)) ** 2 - 1),
    ("x*y**3 - t**2*x + exp(-t)*y", X * Y**3 - T**2 * X + sp.exp(-T) * Y),
]
FORMULAS_3D: list[tuple[str, sp.Expr]] = [
    ("x**2 + y**2/4 + z**2 - 4", X**2 + Y**2 / 4 + Z**2 - 4),
    ("x*y*z + sin(z) - t*x + cos(t*y)", X * Y * Z + sp.sin(Z) - T * X + sp.cos(T * Y)),
]
FORMULAS = FORMULAS_2D + FORMULAS_3D

_coord = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
_time = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)

#: Every evaluation method of the ImplicitFunction protocol.
EVALUATIONS = ("value", "gradient", "hessian", "time_derivative", "time_gradient", "time_second_derivative")


def _reference(expr: sp.Expr, dim: int) -> dict:
    """Value, gradient, Hessian and time derivatives by sympy's own diff, lambdified here."""
    coords = [X, Y, Z][:dim]
    args = [*coords, T]
    gradient = [sp.diff(expr, c) for c in coords]
    hessian = [[sp.diff(g, c) for c in coords] for g in gradient]
    dt = sp.diff(expr, T)
    dt_gradient = [sp.diff(g, T) for g in gradient]

    def make(e: object):
        return sp.lambdify(args, e, modules="numpy")

    return {
        "value": make(expr),
        "gradient": make(gradient),
        "hessian": make(hessian),
        "dt": make(dt),
        "dt_gradient": make(dt_gradient),
        "dt2": make(sp.diff(expr, T, 2)),
    }


def _fd_gradient(f, point: np.ndarray, t: float, h: float = 1e-5) -> np.ndarray:
    """Central differences of a scalar (or vector) function of the point."""
    columns = []
    for j in range(point.shape[-1]):
        e = np.zeros_like(point)
        e[j] = h
        columns.append((np.asarray(f(point + e, t)) - np.asarray(f(point - e, t))) / (2 * h))
    return np.stack(columns, axis=-1)


def _random_points(seed: int, shape: tuple[int, ...], low: float = -2.0, high: float = 2.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(low, high, size=shape)


# -- construction ------------------------------------------------------------------------------------


def test_constructors_agree() -> None:
    from_text = Implicit("x**2 + y**2 - 4")
    from_sympy = Implicit(X**2 + Y**2 - 4)
    plain = sp.Symbol("x") ** 2 + sp.Symbol("y") ** 2 - 4  # non-real symbols are mapped onto gvfield's
    from_plain = Implicit(plain)
    from_function = Implicit.from_function(lambda x, y: x**2 + y**2 - 4)
    assert from_text == from_sympy == from_plain == from_function
    assert from_text.expr == X**2 + Y**2 - 4.0  # the numbers come back as floats
    assert isinstance(from_text, ImplicitFunction)


def test_the_protocol_includes_the_second_time_derivative() -> None:
    # moving obstacles need ∂²φ/∂t² (the time derivative of ϖ): an implementation without it is not one
    class Partial:
        dim, time_varying = 2, False

        def value(self, points, t=0.0): ...
        def gradient(self, points, t=0.0): ...
        def hessian(self, points, t=0.0): ...
        def time_derivative(self, points, t=0.0): ...
        def time_gradient(self, points, t=0.0): ...
        def kernel_part(self): ...

    class Complete(Partial):
        def time_second_derivative(self, points, t=0.0): ...

    assert not isinstance(Partial(), ImplicitFunction)
    assert isinstance(Complete(), ImplicitFunction)


def test_from_function_names_and_time() -> None:
    moving = Implicit.from_function(lambda x, y, t: (x - t) ** 2 + y**2 - 1)
    assert moving.time_varying
    assert moving.dim == 2
    assert moving == Implicit("(x - t)**2 + y**2 - 1")
    # parameter names other than x, y, z are mapped onto x, y, z in order
    assert Implicit.from_function(lambda a, b: a**2 + b) == Implicit("x**2 + y")
    three = Implicit.from_function(lambda x, y, z: x * y * z)
    assert three.dim == 3
    assert three == Implicit("x*y*z")
    assert Implicit.from_function(lambda x, y: 3) == Implicit("3 + 0*x", dim=2)
    with pytest.raises(ParameterError, match=r"^dim: must be equal to the callable's number of coordinates"):
        Implicit.from_function(lambda x, y: x + y, dim=3)


def test_dim_inference() -> None:
    assert Implicit("x + y").dim == 2
    assert Implicit("x + y + z").dim == 3
    assert Implicit("z - 1").dim == 3
    assert Implicit("x + t").dim == 2
    assert Implicit("x").dim == 2
    assert Implicit(X + Z).dim == 3
    assert Implicit("x + y", dim=3).dim == 3
    assert Implicit("u*v*w", variables=("u", "v", "w")).dim == 3
    assert Implicit("a + b + c + d", variables="abcd").dim == 4
    names = tuple(sp.Symbol(f"x{j}", real=True) for j in (1, 2, 3, 4))
    assert Implicit("x1 + x4", dim=4).coordinates == names
    assert Implicit("x1 + x4").dim == 4
    assert Implicit("x2 + x5").dim == 5
    assert Implicit("x + y").coordinates == (X, Y)


@pytest.mark.parametrize(
    ("kwargs", "parts"),
    [
        ({"formula": "x", "dim": 1}, ["dim: must be an integer ≥ 2", "got 1"]),
        ({"formula": "x", "dim": True}, ["dim: must be an integer ≥ 2", "got True"]),
        ({"formula": "x", "dim": 2.0}, ["dim: must be an integer ≥ 2", "got 2.0"]),
        ({"formula": "u", "variables": ("u", "v"), "dim": 3}, ["dim: must be equal to len(variables) = 2"]),
        ({"formula": "u", "variables": ("u", "t")}, ["variables: must be distinct names other than 't'"]),
        ({"formula": "u", "variables": ("u", "u")}, ["variables: must be distinct names"]),
        ({"formula": "u", "variables": ()}, ["variables: must be distinct names"]),
        ({"formula": 5}, ["formula: must be a formula string or a sympy expression", "got 5"]),
        ({"formula": None}, ["formula: must be a formula string or a sympy expression", "got None"]),
    ],
)
def test_construction_errors(kwargs: dict, parts: list[str]) -> None:
    formula = kwargs.pop("formula")
    with pytest.raises(ParameterError) as info:
        Implicit(formula, **kwargs)
    for part in parts:
        assert part in str(info.value)


def test_formula_errors_are_expression_errors() -> None:
    with pytest.raises(ExpressionError, match=r"unknown name 'z' .* at position 4"):
        Implicit("x + z", dim=2)
    with pytest.raises(ExpressionError, match=r"unknown symbol 'w'"):
        Implicit(X + sp.Symbol("w"))
    with pytest.raises(ExpressionError, match=r"use \*\* for powers"):
        Implicit("x^2 + y^2 - 1")


@pytest.mark.parametrize(
    ("expr", "shown"),
    [
        (X * sp.oo + Y, "oo"),
        (X * sp.Float("inf") + Y, "oo"),
        (X + Y + sp.nan, "nan"),
        (X + sp.I * Y, "I"),
        (X + Y + sp.zoo, "zoo"),
        (X * sp.Integer(10) ** 400 + Y, "1.000e+400"),
    ],
)
def test_sympy_expressions_must_have_finite_real_numbers(expr: sp.Expr, shown: str) -> None:
    with pytest.raises(ExpressionError, match=f"^{re.escape(shown)} is not a finite real number"):
        Implicit(expr)


# -- shapes ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("text", "dim"), [("x**3*y + sin(y)*t", 2), ("x*y*z + t*z**2", 3)])
@pytest.mark.parametrize("batch", [(), (5,), (3, 4)])
def test_shapes_and_batching(text: str, dim: int, batch: tuple[int, ...]) -> None:
    phi = Implicit(text)
    points = _random_points(1, (*batch, dim))
    t = 0.7
    assert phi.value(points, t).shape == batch
    assert phi.gradient(points, t).shape == (*batch, dim)
    assert phi.hessian(points, t).shape == (*batch, dim, dim)
    assert phi.time_derivative(points, t).shape == batch
    assert phi.time_gradient(points, t).shape == (*batch, dim)
    assert phi.time_second_derivative(points, t).shape == batch
    # a batch is the stack of the single-point results
    flat = points.reshape(-1, dim)
    for method in EVALUATIONS:
        batched = getattr(phi, method)(points, t)
        single = np.array([getattr(phi, method)(p, t) for p in flat])
        assert_allclose(batched.reshape(single.shape), single, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("batch", [(), (4,), (2, 3)])
def test_constant_derivatives_are_broadcast(batch: tuple[int, ...]) -> None:
    phi = Implicit("2*x - 3*y + 1")
    points = _random_points(2, (*batch, 2))
    assert_allclose(phi.value(points), 2 * points[..., 0] - 3 * points[..., 1] + 1, rtol=1e-14)
    assert_array_equal(phi.gradient(points), np.broadcast_to([2.0, -3.0], (*batch, 2)))
    assert_array_equal(phi.hessian(points), np.zeros((*batch, 2, 2)))
    assert_array_equal(phi.time_derivative(points), np.zeros(batch))
    assert_array_equal(phi.time_gradient(points), np.zeros((*batch, 2)))
    assert_array_equal(phi.time_second_derivative(points), np.zeros(batch))
    circle = Implicit("x**2 + y**2 - 1")
    assert_array_equal(circle.hessian(points), np.broadcast_to(2 * np.eye(2), (*batch, 2, 2)))
    constant = Implicit("5 + 0*x")
    assert_array_equal(constant.value(points), np.full(batch, 5.0))
    # results are real arrays one can write to (not read-only broadcast views)
    gradient = phi.gradient(points)
    gradient[...] = 0.0


def test_points_accept_lists_and_integers() -> None:
    phi = Implicit("x**2 + y**2 - 4")
    assert phi.value([2, 0]) == 0.0
    assert_array_equal(phi.value([[2, 0], [0, 1]]), [0.0, -3.0])
    assert phi.value((1, 1)).dtype == np.float64


@pytest.mark.parametrize(
    "method", ["value", "gradient", "hessian", "time_derivative", "time_gradient", "time_second_derivative"]
)
def test_bad_points_raise_parameter_error(method: str) -> None:
    phi = Implicit("x**2 + y**2 - 4")
    call = getattr(phi, method)
    with pytest.raises(
        ParameterError, match=r"^points: must be an array of shape \(\.\.\., 2\); got 'shape \(3,\)'"
    ):
        call([1.0, 2.0, 3.0])
    with pytest.raises(
        ParameterError, match=r"^points: must be an array of shape \(\.\.\., 2\); got 'shape \(\)'"
    ):
        call(1.0)
    with pytest.raises(
        ParameterError, match=r"^points: must be an array of shape \(\.\.\., 2\); got 'shape \(2, 3\)'"
    ):
        call(np.zeros((2, 3)))
    with pytest.raises(
        ParameterError, match=r"^points: must be finite; got 'a non-finite point at index \(1,\)'"
    ):
        call([[0.0, 0.0], [np.nan, 0.0]])
    with pytest.raises(
        ParameterError, match=r"^points: must be finite; got 'a non-finite point at index \(0, 1\)'"
    ):
        call([[[0.0, 0.0], [0.0, np.inf]]])
    with pytest.raises(ParameterError, match=r"^points: must be an array of shape"):
        call("ab")
    with pytest.raises(ParameterError, match=r"^t: must be a finite real number"):
        call([0.0, 0.0], t=float("nan"))


# -- exact derivatives -------------------------------------------------------------------------------


@pytest.mark.parametrize(("text", "expr"), FORMULAS, ids=[f for f, _ in FORMULAS])
def test_derivatives_match_sympy_diff(text: str, expr: sp.Expr) -> None:
    phi = Implicit(text)
    dim = phi.dim
    reference = _reference(expr, dim)
    points = _random_points(3, (25, dim))
    for t in (0.0, 1.3):
        args = [*points.T, t]
        n = len(points)
        assert_allclose(
            phi.value(points, t), np.broadcast_to(reference["value"](*args), n), rtol=1e-12, atol=1e-12
        )
        expected_g = np.stack([np.broadcast_to(g, n) for g in reference["gradient"](*args)], axis=-1)
        assert_allclose(phi.gradient(points, t), expected_g, rtol=1e-12, atol=1e-12)
        expected_h = np.array(
            [[np.broadcast_to(h, n) for h in row] for row in reference["hessian"](*args)]
        ).transpose(2, 0, 1)
        assert_allclose(phi.hessian(points, t), expected_h, rtol=1e-12, atol=1e-12)
        assert_allclose(
            phi.time_derivative(points, t), np.broadcast_to(reference["dt"](*args), n), rtol=1e-12, atol=1e-12
        )
        expected_tg = np.stack([np.broadcast_to(g, n) for g in reference["dt_gradient"](*args)], axis=-1)
        assert_allclose(phi.time_gradient(points, t), expected_tg, rtol=1e-12, atol=1e-12)
        expected_tt = np.broadcast_to(reference["dt2"](*args), n)
        assert_allclose(phi.time_second_derivative(points, t), expected_tt, rtol=1e-12, atol=1e-12)


@given(index=st.integers(0, len(FORMULAS) - 1), coords=st.tuples(_coord, _coord, _coord), t=_time)
def test_derivatives_match_finite_differences(index: int, coords: tuple[float, ...], t: float) -> None:
    phi = Implicit(FORMULAS[index][0])
    point = np.array(coords[: phi.dim])
    gradient = phi.gradient(point, t)
    hessian = phi.hessian(point, t)
    scale = 1.0 + np.max(np.abs(gradient)) + np.max(np.abs(hessian))
    assert_allclose(gradient, _fd_gradient(phi.value, point, t), rtol=1e-6, atol=1e-6 * scale)
    assert_allclose(hessian, _fd_gradient(phi.gradient, point, t), rtol=1e-6, atol=1e-6 * scale)
    assert_allclose(hessian, hessian.T, rtol=1e-12, atol=1e-12 * scale)
    h = 1e-5
    fd_t = (phi.value(point, t + h) - phi.value(point, t - h)) / (2 * h)
    assert_allclose(phi.time_derivative(point, t), fd_t, rtol=1e-6, atol=1e-6 * scale)
    fd_tg = (phi.gradient(point, t + h) - phi.gradient(point, t - h)) / (2 * h)
    assert_allclose(phi.time_gradient(point, t), fd_tg, rtol=1e-6, atol=1e-6 * scale)
    fd_tt = (phi.time_derivative(point, t + h) - phi.time_derivative(point, t - h)) / (2 * h)
    assert_allclose(phi.time_second_derivative(point, t), fd_tt, rtol=1e-6, atol=1e-6 * scale)


def test_time_derivative_of_a_moving_circle() -> None:
    phi = Implicit("(x - cos(t))**2 + (y - sin(t))**2 - 1")
    assert phi.time_varying
    assert not Implicit("x**2 + y**2 - 1").time_varying
    points = _random_points(4, (10, 2))
    t = 0.4
    x, y = points.T
    expected = 2 * (x - math.cos(t)) * math.sin(t) - 2 * (y - math.sin(t)) * math.cos(t)
    assert_allclose(phi.time_derivative(points, t), expected, rtol=1e-13, atol=1e-13)
    expected_tg = np.broadcast_to([2 * math.sin(t), -2 * math.cos(t)], (10, 2))
    assert_allclose(phi.time_gradient(points, t), expected_tg, rtol=1e-13, atol=1e-13)
    # ∂²φ/∂t² = 2 (x cos t + y sin t) − 2 (cos²t + sin²t) + 2 = 2 (x cos t + y sin t)
    expected_tt = 2 * (x * math.cos(t) + y * math.sin(t))
    assert_allclose(phi.time_second_derivative(points, t), expected_tt, rtol=1e-13, atol=1e-13)
    # the zero set at time t is the unit circle centred at (cos t, sin t)
    on = np.array([math.cos(t) + math.cos(1.0), math.sin(t) + math.sin(1.0)])
    assert abs(phi.value(on, t)) < 1e-14
    assert abs(phi.value(on, t + 0.5)) > 1e-2


def test_abs_value_gradient_and_hessian() -> None:
    phi = Implicit("abs(x) + y**2")
    points = np.array([[1.5, 0.5], [-2.0, -1.0], [0.3, 2.0]])
    x, y = points.T
    assert_allclose(phi.value(points), np.abs(x) + y**2, rtol=1e-15)
    assert_allclose(phi.gradient(points), np.stack([np.sign(x), 2 * y], axis=-1), rtol=1e-15)
    expected_h = np.broadcast_to([[0.0, 0.0], [0.0, 2.0]], (3, 2, 2))
    assert_array_equal(phi.hessian(points), expected_h)  # DiracDelta(x) dropped: 0, not nan
    assert np.all(np.isfinite(phi.hessian([0.0, 0.0])))
    cubic = Implicit("abs(x)**3 + y")
    assert_allclose(cubic.gradient(points)[:, 0], 3 * x * np.abs(x), rtol=1e-14)
    assert_allclose(cubic.hessian(points)[:, 0, 0], 6 * np.abs(x), rtol=1e-14)
    assert "DiracDelta" not in phi.kernel_part().source


# -- numbers are parameters ------------------------------------------------------------------------


def test_numbers_are_parameters_of_one_structure() -> None:
    a = Implicit("x**2/9 + y**2 - 1")
    b = Implicit("x**2/4 + y**2 - 9")
    assert a.template == b.template
    assert a.params != b.params
    assert sorted(a.params) == pytest.approx(sorted([1 / 9, -1.0]), rel=1e-15)
    assert sorted(b.params) == pytest.approx(sorted([1 / 4, -9.0]), rel=1e-15)
    assert a != b
    params = {s.name for s in a.template.free_symbols} - {"x", "y"}
    assert params == {"_p0", "_p1"}
    # .expr has the numbers in place: no parameter symbols, and the same function
    assert a.expr.free_symbols == {X, Y}
    assert sp.simplify(a.expr - (X**2 / 9 + Y**2 - 1)) == 0
    assert a.value([3.0, 0.0]) == pytest.approx(0.0, abs=1e-15)
    assert b.value([2.0, 0.0]) == pytest.approx(-8.0, abs=1e-15)


def test_exponents_and_signs_are_structure() -> None:
    assert Implicit("x**3 + y**2").template != Implicit("x**2 + y**2").template
    assert Implicit("x - y").params == ()
    assert Implicit("x**2 + y**2").params == ()
    assert Implicit("sin(2*x) + y").template == Implicit("sin(3*x) + y").template


def test_kernel_name_depends_only_on_structure() -> None:
    c1, c2 = primitives.circle((0, 0), 1), primitives.circle((1.5, -2), 3)
    k1, k2 = c1.kernel_part(), c2.kernel_part()
    assert k1.name == k2.name
    assert k1.source == k2.source
    assert_array_equal(k1.params, c1.params)
    assert_array_equal(k2.params, c2.params)
    assert not np.array_equal(k1.params, k2.params)
    e = primitives.ellipse((0, 0), (2, 1))
    assert e.kernel_part().name != k1.name
    f1, f2 = Implicit("x**2/9 + y**2 - 1"), Implicit("x**2/4 + y**2 - 9")
    assert f1.kernel_part().name == f2.kernel_part().name
    assert f1.kernel_part().source == f2.kernel_part().source
    assert Implicit("x**3/9 + y**2 - 1").kernel_part().name != f1.kernel_part().name
    for suffix in ("_v", "_g", "_h", "_t", "_tt"):
        assert f"def {k1.name}{suffix}(x0, x1, t, p, o):" in k1.source
    # no number of the function leaks into the source
    assert "1.5" not in k2.source


# -- transforms --------------------------------------------------------------------------------------


def test_shift() -> None:
    phi = Implicit("x**2/4 + y**2 - 1 + sin(x*y)")
    d = np.array([1.5, -0.7])
    shifted = phi.shift(d)
    points = _random_points(5, (20, 2))
    assert_allclose(shifted.value(points), phi.value(points - d), rtol=1e-13, atol=1e-13)
    assert_allclose(shifted.gradient(points), phi.gradient(points - d), rtol=1e-13, atol=1e-13)
    assert_allclose(shifted.hessian(points), phi.hessian(points - d), rtol=1e-13, atol=1e-13)
    assert shifted.template != phi.template
    assert phi.shift((0.3, 0.1)).template == shifted.template
    with pytest.raises(ParameterError, match=r"^offset: must be a sequence of 2 numbers"):
        phi.shift((1.0, 2.0, 3.0))
    with pytest.raises(ParameterError, match=r"^offset: must be finite"):
        phi.shift((1.0, math.inf))


_beta = st.floats(-math.pi, math.pi, allow_nan=False)
_centre = st.tuples(st.floats(-3, 3, allow_nan=False), st.floats(-3, 3, allow_nan=False))
_axis = st.floats(0.2, 4.0, allow_nan=False)


@given(beta=_beta, centre=_centre, a=_axis, b=_axis)
def test_rotating_an_ellipse_about_its_centre_is_the_rotated_ellipse(
    beta: float, centre: tuple[float, float], a: float, b: float
) -> None:
    ox, oy = centre
    phi = Implicit(f"(x - {ox!r})**2/{a!r}**2 + (y - {oy!r})**2/{b!r}**2 - 1")
    rotated = phi.rotate(beta, about=centre)
    expected = primitives.ellipse(centre, (a, b), angle=beta)
    points = _random_points(6, (15, 2), -5, 5)
    scale = 1.0 + np.max(np.abs(expected.value(points)))
    assert_allclose(rotated.value(points), expected.value(points), rtol=1e-10, atol=1e-12 * scale)
    assert_allclose(rotated.gradient(points), expected.gradient(points), rtol=1e-10, atol=1e-12 * scale)
    assert_allclose(rotated.hessian(points), expected.hessian(points), rtol=1e-10, atol=1e-12 * scale)


def test_rotate_is_counter_clockwise_about_the_origin_by_default() -> None:
    phi = Implicit("(x - 2)**2 + y**2 - 0.01")  # a small circle around (2, 0)
    rotated = phi.rotate(math.pi / 2)
    assert rotated.value([0.0, 2.0]) == pytest.approx(-0.01, abs=1e-12)  # (2, 0) turned to (0, 2)
    assert rotated.value([2.0, 0.0]) > 1.0
    with pytest.raises(ParameterError, match=r"^rotate: must be used on a 2D function; got 'dim 3'"):
        Implicit("x + y + z").rotate(0.1)
    with pytest.raises(ParameterError, match=r"^angle: must be a finite real number; got nan"):
        phi.rotate(float("nan"))
    with pytest.raises(ParameterError, match=r"^about: must be a sequence of 2 numbers"):
        phi.rotate(0.1, about=(1.0,))


def test_moving() -> None:
    phi = Implicit("(x - 1)**2/4 + y**2 - 1")
    v = np.array([0.5, -1.25])
    moving = phi.moving(v)
    assert moving.time_varying
    assert not phi.time_varying
    points = _random_points(7, (12, 2))
    for t in (0.0, 0.8, -2.0):
        moved = points - v * t
        assert_allclose(moving.value(points, t), phi.value(moved), rtol=1e-13, atol=1e-13)
        assert_allclose(moving.gradient(points, t), phi.gradient(moved), rtol=1e-13, atol=1e-13)
        assert_allclose(moving.hessian(points, t), phi.hessian(moved), rtol=1e-13, atol=1e-13)
        # chain rule: ∂φ/∂t = −∇φ(ξ − vt)·v and ∂∇φ/∂t = −∇²φ(ξ − vt) v
        assert_allclose(moving.time_derivative(points, t), -phi.gradient(moved) @ v, rtol=1e-13, atol=1e-13)
        assert_allclose(moving.time_gradient(points, t), -phi.hessian(moved) @ v, rtol=1e-13, atol=1e-13)
        # ∂²φ/∂t² = vᵀ∇²φ(ξ − vt) v
        expected_tt = np.einsum("i,...ij,j->...", v, phi.hessian(moved), v)
        assert_allclose(moving.time_second_derivative(points, t), expected_tt, rtol=1e-13, atol=1e-13)
    with pytest.raises(ParameterError, match=r"^moving: must be applied to a static function"):
        moving.moving(v)
    with pytest.raises(ParameterError, match=r"^velocity: must be a sequence of 2 numbers"):
        phi.moving((1.0, 2.0, 3.0))


def test_negation() -> None:
    phi = Implicit("x**2 + y**3 - sin(x) + t*y - 1")
    neg = -phi
    points = _random_points(8, (10, 2))
    t = 0.3
    for method in EVALUATIONS:
        assert_allclose(getattr(neg, method)(points, t), -getattr(phi, method)(points, t), rtol=1e-15)
    assert neg.params == phi.params
    assert neg != phi
    assert -neg == phi


# -- value semantics ---------------------------------------------------------------------------------


def test_equality_and_hashing() -> None:
    a = Implicit("x**2 + y**2 - 1")
    assert a == Implicit("x**2 + y**2 - 1")
    assert a == Implicit("y**2 + x**2 - 1")
    assert hash(a) == hash(Implicit("x**2 + y**2 - 1"))
    assert a != Implicit("x**2 + y**2 - 2")
    assert a != Implicit("x**2 + y**2 - 1", dim=3)  # other coordinates
    assert a != "x**2 + y**2 - 1"
    assert len({a, Implicit("x**2 + y**2 - 1"), Implicit("x**2 + y**2 - 2")}) == 2
    assert {a: 1}[Implicit("x**2 + y**2 - 1")] == 1
    assert "x**2 + y**2 - 1" in repr(a)


def test_immutability() -> None:
    phi = Implicit("x**2 + y**2 - 1")
    with pytest.raises(AttributeError, match="immutable"):
        phi._params = (5.0,)  # type: ignore[misc]
    with pytest.raises(AttributeError, match="immutable"):
        phi.color = "red"  # type: ignore[attr-defined]
    with pytest.raises(AttributeError, match="immutable"):
        del phi._template
    with pytest.raises(AttributeError):
        phi.dim = 3  # type: ignore[misc]
    assert phi == Implicit("x**2 + y**2 - 1")
    assert phi.params == (-1.0,)


def test_copy_and_pickle_preserve_value() -> None:
    phi = primitives.ellipse((1, 2), (3, 1), angle=0.4).moving((0.1, 0.2))
    points = _random_points(9, (5, 2))
    for clone in (copy.copy(phi), copy.deepcopy(phi), pickle.loads(pickle.dumps(phi))):
        assert clone == phi
        assert hash(clone) == hash(phi)
        assert_array_equal(clone.value(points, 0.5), phi.value(points, 0.5))


# -- the compiled-kernel contract --------------------------------------------------------------------


def _exec_kernel(phi: Implicit) -> tuple[dict, np.ndarray, str]:
    part = phi.kernel_part()
    namespace = {
        "_jit": lambda f: f,
        "math": math,
        "_sign": lambda x: 0.0 if x == 0 else math.copysign(1.0, x),
    }
    exec(part.source, namespace)
    return namespace, part.params, part.name


KERNEL_CASES = [
    ("formula ellipse", lambda: Implicit("x**2/9 + y**2 - 1")),
    ("formula mixed", lambda: Implicit(FORMULAS_2D[4][0])),
    ("formula atan2", lambda: Implicit(FORMULAS_2D[1][0])),
    ("formula sqrt", lambda: Implicit(FORMULAS_2D[3][0])),
    ("formula abs", lambda: Implicit("abs(x)**3 + abs(y - 0.5) - 1")),
    ("formula time", lambda: Implicit(FORMULAS_2D[6][0])),
    ("formula 3d", lambda: Implicit(FORMULAS_3D[1][0])),
    ("formula 3d static", lambda: Implicit(FORMULAS_3D[0][0])),
    ("line", lambda: primitives.line((1, 2), (3, -1))),
    ("circle", lambda: primitives.circle((0.5, -1), 2)),
    ("ellipse", lambda: primitives.ellipse((1, 0.5), (2, 0.7), angle=0.9)),
    ("cassini", lambda: primitives.cassini((0.9, 2), (-0.9, 2), 0.9)),
    ("superellipse even", lambda: primitives.superellipse((0.2, 0.1), (1.5, 0.8), 4, angle=0.3)),
    ("superellipse 2.5", lambda: primitives.superellipse((0.2, 0.1), (1.5, 0.8), 2.5, angle=-0.6)),
    ("superellipse 3", lambda: primitives.superellipse((0, 0), (1, 2), 3)),
    ("sinusoid", lambda: primitives.sinusoid(1.5, 2.0, 0.3, -0.2)),
    ("moving ellipse", lambda: primitives.ellipse((1, 0), (2, 1), angle=0.5).moving((0.3, -0.4))),
    ("rotated shifted", lambda: Implicit("x**4 + y**2 - 1").shift((1, 2)).rotate(0.7, about=(0.5, 0.5))),
    ("negated", lambda: -primitives.circle((1, 1), 1.5)),
]


@pytest.mark.parametrize("make", [m for _, m in KERNEL_CASES], ids=[n for n, _ in KERNEL_CASES])
def test_kernel_source_reproduces_numpy_methods(make) -> None:
    phi = make()
    ns, params, name = _exec_kernel(phi)
    n = phi.dim
    v, g, h, dt, dtt = (ns[f"{name}{s}"] for s in ("_v", "_g", "_h", "_t", "_tt"))
    rng = np.random.default_rng(10)
    upper = [(a, b) for a in range(n) for b in range(a, n)]
    # the kernel reads its numbers at an offset o in a longer parameter vector
    junk = rng.uniform(-9, 9, size=3)
    for offset, p in ((0, params), (3, np.concatenate([junk, params, junk]))):
        for _ in range(8):
            point = rng.uniform(-2.0, 2.0, size=n)
            t = float(rng.uniform(-2.0, 2.0))
            args = (*point.tolist(), t, p, offset)
            value = phi.value(point, t)
            gradient = phi.gradient(point, t)
            hessian = phi.hessian(point, t)
            time_d = phi.time_derivative(point, t)
            time_g = phi.time_gradient(point, t)
            assert_allclose(v(*args), value, rtol=1e-12, atol=1e-12)
            got_g = g(*args)
            assert len(got_g) == 1 + n
            assert_allclose(got_g, [value, *gradient], rtol=1e-12, atol=1e-12)
            got_h = h(*args)
            assert len(got_h) == 1 + n + n * (n + 1) // 2
            expected_h = [value, *gradient, *(hessian[a, b] for a, b in upper)]
            assert_allclose(got_h, expected_h, rtol=1e-12, atol=1e-12)
            got_t = dt(*args)
            assert len(got_t) == 1 + n
            assert_allclose(got_t, [time_d, *time_g], rtol=1e-12, atol=1e-12)
            got_tt = dtt(*args)
            assert_allclose(got_tt, phi.time_second_derivative(point, t), rtol=1e-12, atol=1e-12)
            assert all(isinstance(r, float) for r in (v(*args), *got_g, *got_h, *got_t, got_tt))


def test_kernel_source_of_a_time_varying_function_uses_t() -> None:
    phi = primitives.circle((0, 0), 1).moving((1.0, 0.0))
    ns, params, name = _exec_kernel(phi)
    # at t = 2 the circle is centred at (2, 0)
    assert ns[f"{name}_v"](2.0, 1.0, 2.0, params, 0) == pytest.approx(0.0, abs=1e-14)
    assert ns[f"{name}_v"](2.0, 1.0, 0.0, params, 0) == pytest.approx(4.0, abs=1e-14)
    dphi, dgx, dgy = ns[f"{name}_t"](3.0, 0.0, 2.0, params, 0)
    assert (dphi, dgx, dgy) == pytest.approx((-2.0, -2.0, 0.0), abs=1e-14)
    # φ = (x − t)² + y² − 1: ∂²φ/∂t² = 2
    assert ns[f"{name}_tt"](3.0, 0.0, 2.0, params, 0) == pytest.approx(2.0, abs=1e-14)


def test_from_function_never_sympifies_text():
    with pytest.raises(ParameterError, match=r"function: must be a callable returning a sympy expression"):
        Implicit.from_function(lambda x, y: "__import__('os').system('true')")

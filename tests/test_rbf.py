"""Tests of :class:`gvfield.model.rbf.RBFImplicit`: the paper's interpolant, exact derivatives, errors,
kernels."""

from __future__ import annotations

import ast
import copy
import math
import pickle

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield.errors import ParameterError
from gvfield.kernels import shared
from gvfield.kernels.parts import KernelPart
from gvfield.model.implicit import Implicit, ImplicitFunction
from gvfield.model.rbf import MAX_UNROLLED, RBFImplicit
from gvfield.model.rbf_source import UNROLLED_ORDERS, rbf_kernel_source

#: Simulation IV: six sample points of the desired path in the plane z = 0, and the paper's weights.
PAPER_POINTS = np.array([(1.5, 0), (1.5, 2.6), (-0.75, 1.3), (-3, 0), (-0.75, -1.3), (1.5, -2.6)])
PAPER_WEIGHTS = (-0.048, 0.035, -0.048, 0.035, -0.048, 0.035)
KERNELS = ("r**2*log(r+1)", "exp(-r**2)", "sqrt(1+r**2)", "r**4")
#: (dim, coordinates, number of components of the sample points)
LAYOUTS = ((2, None, 2), (3, (0, 1), 2), (3, None, 3), (3, (0, 2), 3))


def _gaussian_reference(rbf: RBFImplicit, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """φ, ∇φ, ∇²φ of f(r) = exp(−r²) by hand: a = −2e^{−r²}, f″ − a = 4r²e^{−r²} (all coordinates used)."""
    d = q[..., None, :] - rbf.centres
    e = np.exp(-np.sum(d * d, axis=-1)) * rbf.weights
    value = -1.0 + e.sum(axis=-1)
    gradient = -2.0 * np.einsum("...k,...kj->...j", e, d)
    hessian = -2.0 * e.sum(axis=-1)[..., None, None] * np.eye(q.shape[-1])
    return value, gradient, hessian + 4.0 * np.einsum("...k,...ki,...kj->...ij", e, d, d)


def _central(function, q: np.ndarray, h: float) -> np.ndarray:
    """Central differences of ``function`` at the single point q: derivative along axis -1 last."""
    columns = []
    for j in range(q.shape[-1]):
        step = np.zeros_like(q)
        step[j] = h
        columns.append((function(q + step) - function(q - step)) / (2.0 * h))
    return np.stack(columns, axis=-1)


def _near(point: np.ndarray, distance: float, seed: int) -> np.ndarray:
    direction = np.random.default_rng(seed).normal(size=point.shape)
    return point + distance * direction / np.linalg.norm(direction)


# -- the paper ------------------------------------------------------------------------------------
def test_paper_weights_and_interpolation() -> None:
    rbf = Implicit.rbf(PAPER_POINTS)
    assert isinstance(rbf, RBFImplicit)
    assert isinstance(rbf, ImplicitFunction)
    assert_allclose(rbf.weights, PAPER_WEIGHTS, atol=5e-4)
    assert np.max(np.abs(rbf.value(PAPER_POINTS))) < 1e-12
    assert rbf.dim == 2 and not rbf.time_varying and rbf.kernel == "r**2*log(r+1)"


def test_paper_cylinder_is_independent_of_z() -> None:
    planar = Implicit.rbf(PAPER_POINTS)
    cylinder = Implicit.rbf(PAPER_POINTS, dim=3, coordinates=(0, 1))
    assert cylinder.dim == 3 and cylinder.coordinates == (0, 1)
    assert_array_equal(cylinder.weights, planar.weights)
    rng = np.random.default_rng(1)
    xy = rng.uniform(-3.5, 3.5, size=(20, 2))
    for z in (-2.0, 0.0, 0.7, 5.0):
        q = np.column_stack([xy, np.full(len(xy), z)])
        assert_allclose(cylinder.value(q), planar.value(xy), rtol=0, atol=1e-15)
        gradient, hessian = cylinder.gradient(q), cylinder.hessian(q)
        assert_array_equal(gradient[:, 2], 0.0)
        assert_allclose(gradient[:, :2], planar.gradient(xy), rtol=0, atol=1e-15)
        assert_array_equal(hessian[:, 2, :], 0.0)
        assert_array_equal(hessian[:, :, 2], 0.0)
        assert_allclose(hessian[:, :2, :2], planar.hessian(xy), rtol=0, atol=1e-15)
    on_path = np.column_stack([PAPER_POINTS, np.full(6, 3.0)])
    assert np.max(np.abs(cylinder.value(on_path))) < 1e-12
    # Full 3D sample points in z = 0: only x and y count, the same function.
    full = np.column_stack([PAPER_POINTS, np.zeros(6)])
    assert Implicit.rbf(full, dim=3, coordinates=(0, 1)) == cylinder


def test_coordinates_in_any_order() -> None:
    cylinder = Implicit.rbf(PAPER_POINTS, dim=3, coordinates=(0, 1))
    swapped = Implicit.rbf(PAPER_POINTS[:, ::-1], dim=3, coordinates=(1, 0))  # columns (y, x)
    assert swapped == cylinder and swapped.coordinates == (0, 1)
    full = np.column_stack([PAPER_POINTS, np.ones(6)])
    assert Implicit.rbf(full, coordinates=(1, 0)) == cylinder  # full points: k = dim
    xz = Implicit.rbf(PAPER_POINTS[:, ::-1], dim=3, coordinates=(2, 0))  # columns (z, x)
    q = np.array([[0.3, 5.0, -0.4], [1.0, -2.0, 2.0]])
    assert_allclose(xz.value(q), Implicit.rbf(PAPER_POINTS).value(q[:, [0, 2]]), rtol=1e-15)
    assert pickle.loads(pickle.dumps(xz)) == xz


def test_given_weights_are_used() -> None:
    rbf = Implicit.rbf(PAPER_POINTS, weights=PAPER_WEIGHTS)
    assert_array_equal(rbf.weights, PAPER_WEIGHTS)
    assert np.max(np.abs(rbf.value(PAPER_POINTS))) < 0.05  # the rounded weights nearly interpolate
    assert rbf != Implicit.rbf(PAPER_POINTS)


# -- exact derivatives ---------------------------------------------------------------------------
_cell = st.tuples(st.integers(0, 3), st.integers(0, 3), st.integers(0, 2))
_jitter = st.floats(-0.2, 0.2, allow_nan=False)
_coord = st.floats(-3.0, 3.0, allow_nan=False)


@st.composite
def _rbfs(draw: st.DrawFn) -> tuple[RBFImplicit, np.ndarray]:
    """An RBF with 2 to 6 well-separated centres (jittered grid cells) and a query point."""
    kernel = draw(st.sampled_from(KERNELS))
    dim, coordinates, k = draw(st.sampled_from(LAYOUTS))
    cells = draw(st.lists(_cell, min_size=2, max_size=6, unique=True))
    points = np.array([[c[j] + draw(_jitter) for j in range(k)] for c in cells]) - 1.5
    try:
        rbf = RBFImplicit(points, kernel, dim=dim, coordinates=coordinates)
    except ParameterError:  # a configuration with an ill-conditioned Gram matrix (r**4)
        assume(False)
    q = np.array([draw(_coord) for _ in range(dim)])
    return rbf, q


@given(_rbfs())
def test_derivatives_match_finite_differences(case: tuple[RBFImplicit, np.ndarray]) -> None:
    rbf, q = case
    scale = 1.0 + float(np.max(np.abs(rbf.weights))) * 100.0
    assert_allclose(rbf.gradient(q), _central(rbf.value, q, 1e-5), rtol=1e-6, atol=1e-7 * scale)
    hessian = rbf.hessian(q)
    assert_allclose(hessian, _central(rbf.gradient, q, 1e-5), rtol=1e-6, atol=1e-7 * scale)
    assert_allclose(hessian, hessian.T, rtol=1e-14, atol=1e-15 * scale)
    unused = [j for j in range(rbf.dim) if j not in rbf.coordinates]
    assert_array_equal(rbf.gradient(q)[unused], 0.0)
    assert_array_equal(hessian[unused], 0.0)
    assert_array_equal(hessian[:, unused], 0.0)


@pytest.mark.parametrize("kernel", KERNELS)
def test_derivatives_near_and_at_a_centre(kernel: str) -> None:
    rbf = Implicit.rbf(PAPER_POINTS, kernel) if kernel != "r**4" else Implicit.rbf(PAPER_POINTS[:5], kernel)
    for i, centre in enumerate(rbf.centres):
        near = _near(centre, 1e-7, seed=i)
        assert_allclose(rbf.gradient(near), _central(rbf.value, near, 1e-6), rtol=1e-6, atol=1e-8)
        assert_allclose(rbf.hessian(near), _central(rbf.gradient, near, 1e-6), rtol=1e-5, atol=1e-6)
        # at the centre, the centre's own term is its limit; the Hessian is continuous there
        assert_allclose(rbf.hessian(centre), rbf.hessian(near), rtol=1e-5, atol=1e-6)
        assert np.all(np.isfinite(rbf.hessian(centre)))


def test_gaussian_is_exact_everywhere() -> None:
    rbf = Implicit.rbf(PAPER_POINTS, "exp(-r**2)")
    rng = np.random.default_rng(3)
    near = np.array([_near(c, 1e-7, seed=i) for i, c in enumerate(PAPER_POINTS)])
    q = np.concatenate([PAPER_POINTS, near, rng.uniform(-4, 4, size=(30, 2))])
    value, gradient, hessian = _gaussian_reference(rbf, q)
    assert_allclose(rbf.value(q), value, rtol=1e-12, atol=1e-14)
    assert_allclose(rbf.gradient(q), gradient, rtol=1e-12, atol=1e-14)
    assert_allclose(rbf.hessian(q), hessian, rtol=1e-12, atol=1e-14)


def test_broadcasting_and_time_derivatives() -> None:
    rbf = Implicit.rbf(PAPER_POINTS, dim=3, coordinates=(0, 1))
    q = np.random.default_rng(4).uniform(-3, 3, size=(4, 5, 3))
    assert rbf.value(q).shape == (4, 5)
    assert rbf.gradient(q).shape == (4, 5, 3)
    assert rbf.hessian(q).shape == (4, 5, 3, 3)
    assert_allclose(rbf.value(q)[2, 3], rbf.value(q[2, 3]), rtol=1e-13, atol=1e-15)
    assert_allclose(rbf.gradient(q)[1, 4], rbf.gradient(q[1, 4]), rtol=1e-13, atol=1e-15)
    assert_allclose(rbf.hessian(q)[3, 0], rbf.hessian(q[3, 0]), rtol=1e-13, atol=1e-15)
    assert rbf.value(q[0, 0]).shape == ()
    assert_array_equal(rbf.time_derivative(q, 2.0), np.zeros((4, 5)))
    assert_array_equal(rbf.time_gradient(q, 2.0), np.zeros((4, 5, 3)))
    assert_array_equal(rbf.time_second_derivative(q), np.zeros((4, 5)))
    with pytest.raises(ParameterError, match="points"):
        rbf.value([1.0, 2.0])
    with pytest.raises(ParameterError, match="t: must be a finite"):
        rbf.gradient([1.0, 2.0, 0.0], math.inf)


# -- errors ---------------------------------------------------------------------------------------
def _error(*args, **kwargs) -> ParameterError:
    with pytest.raises(ParameterError) as info:
        RBFImplicit(*args, **kwargs)
    return info.value


@pytest.mark.parametrize("kernel", ["__import__('os')", "x**2", "r.real", "eval('r')"])
def test_kernel_outside_the_grammar(kernel: str) -> None:
    error = _error(PAPER_POINTS, kernel)
    assert error.name == "kernel" and "a formula in the variable r" in error.rule


def test_kernel_must_be_a_string() -> None:
    assert _error(PAPER_POINTS, 2.0).name == "kernel"


@pytest.mark.parametrize("kernel", ["r", "r**2*log(r)", "sqrt(r)", "abs(r)", "1/r", "r**1.5"])
def test_kernel_must_be_twice_differentiable_at_zero(kernel: str) -> None:
    error = _error(PAPER_POINTS, kernel)
    assert error.name == "kernel" and error.value == kernel
    assert "twice differentiable at r = 0" in error.rule and "f′(r)/r and f″(r)" in error.rule
    assert "f′(0) = 0" in error.rule and "'r**2*log(r+1)'" in error.rule


def test_kernel_must_be_finite_at_the_distances() -> None:
    error = _error(PAPER_POINTS, "sqrt(1 - r**2)")
    assert error.name == "kernel" and "finite at the distances" in error.rule


@pytest.mark.parametrize(
    ("points", "rule"),
    [
        ([[0.0, 0.0], [1.0, math.nan]], "finite"),
        ([[0.0, 0.0], [1.0]], "an (N, k) array"),
        ([0.0, 1.0, 2.0], "an (N, k) array"),
        ("abc", "an (N, k) array"),
        ([[0.0, 1.0]], "at least N = 2"),
    ],
)
def test_points_must_be_a_finite_array(points, rule: str) -> None:
    error = _error(points)
    assert error.name == "points" and rule in error.rule


def test_duplicate_points_are_named() -> None:
    points = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]
    error = _error(points)
    assert error.name == "points" and "distinct" in error.rule
    assert error.value == "points[0] and points[3] coincide; remove duplicates"
    # only the coordinates used count
    error = _error([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 2.0]], dim=3, coordinates=(0, 1))
    assert error.value == "points[1] and points[2] coincide; remove duplicates"


def test_points_whose_distances_overflow_are_refused() -> None:
    error = _error([[1e300, 0.0], [0.0, 1e300], [-1e300, 0.0]])
    assert error.name == "points" and "distances are finite" in error.rule


@pytest.mark.parametrize(
    ("points", "kernel"),
    [
        (PAPER_POINTS, "r**2"),  # rank ≤ n + 2: singular
        ([[0.0, 0.0], [1.0, 0.0], [1e-9, 0.0]], "exp(-r**2)"),  # nearly coincident points
    ],
)
def test_ill_conditioned_gram_matrix(points, kernel: str) -> None:
    error = _error(points, kernel)
    assert error.name == "points" and "Gram matrix" in error.rule and "well conditioned" in error.rule
    assert "fewer or better separated points, or another kernel" in error.rule
    assert "cond(G)" in error.value
    RBFImplicit(points, kernel, weights=np.ones(len(points)))  # explicit weights: no solve


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"coordinates": (0, 0)}, "coordinates", "distinct non-negative integer indices"),
        ({"coordinates": (-1, 0)}, "coordinates", "distinct non-negative integer indices"),
        ({"coordinates": ()}, "coordinates", "distinct non-negative integer indices"),
        ({"coordinates": (0.0, 1.0)}, "coordinates", "distinct non-negative integer indices"),
        ({"coordinates": (0, 2)}, "coordinates", "indices in range(2)"),
        ({"dim": 3, "coordinates": (0, 5)}, "dim", "at least 6, as coordinates uses index 5"),
        ({"dim": 1}, "dim", "an integer ≥ 2"),
        ({"dim": 2.0}, "dim", "an integer ≥ 2"),
        ({"dim": True}, "dim", "an integer ≥ 2"),
        ({"weights": (1.0, 2.0)}, "weights", "a sequence of 6 numbers"),
        ({"weights": (1.0, 2.0, 3.0, 4.0, 5.0, math.inf)}, "weights", "finite"),
    ],
)
def test_parameter_errors(kwargs: dict, name: str, rule: str) -> None:
    error = _error(PAPER_POINTS, **kwargs)
    assert error.name == name and rule in error.rule


def test_dim_smaller_than_the_points() -> None:
    error = _error(np.zeros((3, 3)) + np.eye(3), dim=2)
    assert error.name == "dim" and "at least the number of components of the sample points (3)" in error.rule
    error = _error(np.eye(4)[:, :3], dim=4, coordinates=(0, 1))
    assert error.name == "points" and "(N, 2) array" in error.rule and "(N, 4) array" in error.rule


# -- value semantics ------------------------------------------------------------------------------
def test_pickle_copy_equality_and_hash() -> None:
    rbf = Implicit.rbf(PAPER_POINTS, "exp(-r**2/2)", dim=3, coordinates=(0, 1))
    q = np.random.default_rng(5).uniform(-3, 3, size=(7, 3))
    for clone in (pickle.loads(pickle.dumps(rbf)), copy.copy(rbf), copy.deepcopy(rbf)):
        assert clone == rbf and hash(clone) == hash(rbf)
        assert_array_equal(clone.hessian(q), rbf.hessian(q))
    assert RBFImplicit(PAPER_POINTS, "r**2 * log(1 + r)") == RBFImplicit(PAPER_POINTS)
    assert len({RBFImplicit(PAPER_POINTS), RBFImplicit(PAPER_POINTS.tolist())}) == 1
    assert RBFImplicit(PAPER_POINTS, "exp(-r**2)") != RBFImplicit(PAPER_POINTS)
    assert RBFImplicit(PAPER_POINTS, dim=3, coordinates=(0, 1)) != RBFImplicit(PAPER_POINTS)
    assert rbf != "rbf"
    with pytest.raises(AttributeError, match="immutable"):
        rbf._dim = 2  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        rbf.weights[0] = 1.0
    assert "N=6" in repr(rbf) and "exp(-r**2/2)" in repr(rbf)


# -- the compiled-kernel part ---------------------------------------------------------------------
def _namespace(part: KernelPart) -> dict:
    """The part's compiled functions, from its shared, disk-cached module (the one the field kernels use)."""
    return vars(shared.part_module(part))


def _looped(part: KernelPart, rbf: RBFImplicit) -> KernelPart:
    """The same part with the loop over N centres (the source used above MAX_UNROLLED centres)."""
    name, source = rbf_kernel_source(rbf.kernel_expr, rbf.dim, rbf.coordinates)
    return KernelPart(name=name, source=source, params=part.params)


def test_kernel_part_shares_the_source_across_points() -> None:
    a = Implicit.rbf(PAPER_POINTS).kernel_part()
    b = Implicit.rbf(PAPER_POINTS * 2.0 + 1.0).kernel_part()
    assert a.name == b.name and a.source == b.source and a.name.startswith("rbf_")
    assert_allclose(a.params[:7], [6.0, *Implicit.rbf(PAPER_POINTS).weights])
    assert_array_equal(a.params[7:], PAPER_POINTS.ravel())
    four = Implicit.rbf(PAPER_POINTS[:4] * 2.0).kernel_part()
    assert len(four.params) == 1 + 4 + 8 and four.name != a.name  # N ≤ MAX_UNROLLED: unrolled, N counts
    assert Implicit.rbf(PAPER_POINTS, "exp(-r**2)").kernel_part().name != a.name
    assert Implicit.rbf(PAPER_POINTS, dim=3, coordinates=(0, 1)).kernel_part().name != a.name
    assert "eval" not in a.source and "import" not in a.source
    functions = {f.name[-2:]: ast.unparse(f) for f in ast.parse(a.source).body}
    assert "for " not in functions["_v"] + functions["_g"]  # straight-line: the field's loop inlines them
    assert ("for " in functions["_h"]) == (2 not in UNROLLED_ORDERS)
    many = [
        Implicit.rbf(np.random.default_rng(n).uniform(-5, 5, (n, 2)), "exp(-r**2)").kernel_part()
        for n in (MAX_UNROLLED + 1, MAX_UNROLLED + 2)
    ]
    assert many[0].source == many[1].source and "for k in range(nc)" in many[0].source


@pytest.mark.parametrize("unrolled", [True, False])
@pytest.mark.parametrize(
    ("kernel", "dim", "coordinates"), [("exp(-r**2)", 2, None), ("r**2*log(r+1)", 3, (0, 1))]
)
def test_kernel_part_matches_numpy(kernel: str, dim: int, coordinates, unrolled: bool) -> None:
    rbf = Implicit.rbf(PAPER_POINTS, kernel, dim=dim, coordinates=coordinates)
    part = rbf.kernel_part() if unrolled else _looped(rbf.kernel_part(), rbf)
    ns = _namespace(part)
    offset = 3
    p = np.concatenate([[9.0, 8.0, 7.0], part.params, [5.0]])
    rng = np.random.default_rng(6)
    centres = np.column_stack([PAPER_POINTS, rng.uniform(-1, 1, size=(6, dim - 2))])
    near = np.array([_near(c, 1e-7, seed=i) for i, c in enumerate(centres)])
    q = np.concatenate([centres, near, rng.uniform(-4, 4, size=(10, dim))])
    upper = np.triu_indices(dim)
    for point, value, gradient, hessian in zip(q, rbf.value(q), rbf.gradient(q), rbf.hessian(q), strict=True):
        args = (*point, 0.5, p, offset)
        v = ns[f"{part.name}_v"](*args)
        g = ns[f"{part.name}_g"](*args)
        h = ns[f"{part.name}_h"](*args)
        assert isinstance(v, float) and all(isinstance(x, float) for x in h)
        assert_allclose(v, value, rtol=1e-12, atol=1e-14)
        assert_allclose(g, [value, *gradient], rtol=1e-12, atol=1e-14)
        assert_allclose(h, [value, *gradient, *hessian[upper]], rtol=1e-12, atol=1e-14)
        assert ns[f"{part.name}_t"](*args) == (0.0,) * (dim + 1)
        assert ns[f"{part.name}_tt"](*args) == 0.0


@pytest.mark.parametrize("kernel", ["exp(-r**2)", "r**2*log(r+1)"])
def test_unrolled_part_equals_the_loop_bit_for_bit(kernel: str) -> None:
    """The unrolled sums (all three functions) are the loop's terms in the loop's order: the same floats, at
    and near a centre (the limits at rₖ = 0) and elsewhere."""
    rbf = Implicit.rbf(PAPER_POINTS, kernel, dim=3, coordinates=(0, 1))
    params = rbf.kernel_part().params
    sources = [
        rbf_kernel_source(rbf.kernel_expr, 3, (0, 1), len(PAPER_POINTS), unrolled=(0, 1, 2)),
        rbf_kernel_source(rbf.kernel_expr, 3, (0, 1)),
    ]
    (a, unrolled), (b, looped) = [(n, _namespace(KernelPart(n, s, params))) for n, s in sources]
    assert "for " not in sources[0][1] and "for k in range(nc)" in sources[1][1]
    rng = np.random.default_rng(8)
    near = np.array([_near(c, 1e-9, seed=i) for i, c in enumerate(PAPER_POINTS)])
    xy = np.concatenate([PAPER_POINTS, near, rng.uniform(-6, 6, size=(20, 2))])
    q = np.column_stack([xy, rng.uniform(-2, 2, len(xy))])
    for point in q:
        args = (*point, 0.0, params, 0)
        for suffix in ("_v", "_g", "_h"):
            assert_array_equal(unrolled[a + suffix](*args), looped[b + suffix](*args))

"""The generated scalar kernel functions (guiding fields, normalization, ϖ) against the NumPy reference."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gvfield.kernels import shared
from gvfield.kernels.formulas import upper
from gvfield.model.guiding import (
    curve_jacobian,
    curve_time_derivative,
    curve_vector,
    normalize,
    normalize_time_derivative,
)
from gvfield.model.moving import varpi, varpi_jacobian, varpi_time_derivative

SHAPES = [(2, 1), (3, 1), (3, 2), (4, 1), (4, 3)]  # (n, m): m surfaces, n − 1 − m constant vectors


@functools.cache
def generated(n: int, m: int) -> dict:
    """The generated functions of dimension n (m surfaces) as the kernels use them: the shared, disk-cached
    modules of :mod:`gvfield.kernels.shared` (the guiding field, with ∂/∂t for one surface; the
    normalization and ϖ)."""
    return {**vars(shared.guiding_module(n, m, time=m == 1)), **vars(shared.dimension_module(n))}


def upper_values(matrix: np.ndarray) -> list[float]:
    n = matrix.shape[0]
    return [float(matrix[a, b]) for a in range(n) for b in range(a, n)]


moderate = st.floats(-10.0, 10.0)


@pytest.mark.parametrize(("n", "m"), SHAPES)
@given(data=st.data(), gamma=st.sampled_from([1, -1]))
def test_guiding_functions_match_numpy(n: int, m: int, data: st.DataObject, gamma: int) -> None:
    def draw(shape: tuple[int, ...]) -> np.ndarray:
        size = int(np.prod(shape))
        return np.array(data.draw(st.lists(moderate, min_size=size, max_size=size))).reshape(shape)

    f, g, c = draw((m,)), draw((m, n)), draw((n - 1 - m, n))
    h = draw((m, n, n))
    h = h + np.swapaxes(h, -1, -2)
    k = np.abs(draw((m,))) + 0.1
    a, b = draw((m,)), draw((m, n))
    chi = curve_vector(f, g, k, gamma, c)
    jac = curve_jacobian(f, g, h, k, gamma, c)
    namespace = generated(n, m)
    tail = [*k, float(gamma), *c.ravel()]
    scale = 1.0 + np.abs(jac).max() + np.abs(chi).max()
    got = np.array(namespace[f"gvf_{n}_{m}"](*f, *g.ravel(), *tail))
    assert np.all(np.abs(got - chi) <= 1e-12 * scale)
    hessians = [v for i in range(m) for v in upper_values(h[i])]
    got = np.array(namespace[f"gvf_jac_{n}_{m}"](*f, *g.ravel(), *hessians, *tail))
    assert np.all(np.abs(got[:n] - chi) <= 1e-12 * scale)
    assert np.all(np.abs(got[n:].reshape(n, n) - jac) <= 1e-12 * scale)
    if m == 1:
        dt = curve_time_derivative(f, g, a, b, k, gamma, c)
        got = np.array(namespace[f"gvf_dt_{n}_1"](*f, *g.ravel(), *a, *b.ravel(), *tail))
        assert np.all(np.abs(got - dt) <= 1e-12 * (1.0 + np.abs(dt).max() + scale))


@pytest.mark.parametrize("n", [2, 3, 4])
@given(data=st.data())
def test_normalize_and_varpi_match_numpy(n: int, data: st.DataObject) -> None:
    values = st.lists(moderate, min_size=n, max_size=n)
    v, d, g, b = (np.array(data.draw(values)) for _ in range(4))
    j = np.array(data.draw(st.lists(moderate, min_size=n * n, max_size=n * n))).reshape(n, n)
    h = j + j.T
    w, wt = data.draw(moderate), data.draw(moderate)
    wg = np.array(data.draw(values))
    namespace = generated(n, 1)
    unit, unit_jac, mask = normalize(v, j)
    *u, norm = namespace[f"normalize_{n}"](*v)
    assert (norm == 0.0) == bool(mask)
    assert np.allclose(u, unit, rtol=0, atol=1e-14)
    *out, norm = namespace[f"normalize_jac_{n}"](*v, *j.ravel())
    assert np.allclose(out[:n], unit, rtol=0, atol=1e-14)
    assert np.allclose(
        np.reshape(out[n:], (n, n)), unit_jac, rtol=1e-12, atol=1e-12 * (1 + np.abs(unit_jac).max())
    )
    expected_dt = normalize_time_derivative(v, d)
    got = namespace[f"normalize_dt_{n}"](*unit, norm, *d)
    assert np.allclose(got, expected_dt, rtol=1e-12, atol=1e-12 * (1 + np.abs(expected_dt).max()))
    term, singular = varpi(g, np.array(w))
    *got, q = namespace[f"varpi_{n}"](*g, w)
    assert (q == 0.0) == bool(singular)
    scale = 1.0 + np.abs(term).max()
    assert np.allclose(got, term, rtol=1e-12, atol=1e-12 * scale)
    expected = varpi_jacobian(g, h, np.array(w), wg)
    *got, q = namespace[f"varpi_jac_{n}"](*g, *upper_values(h), w, *wg)
    assert np.allclose(got[:n], term, rtol=1e-12, atol=1e-12 * scale)
    assert np.allclose(
        np.reshape(got[n:], (n, n)), expected, rtol=1e-9, atol=1e-9 * (1 + np.abs(expected).max())
    )
    expected = varpi_time_derivative(g, np.array(w), np.array(wt), b)
    got = namespace[f"varpi_dt_{n}"](*g, w, wt, *b)
    assert np.allclose(got, expected, rtol=1e-9, atol=1e-9 * (1 + np.abs(expected).max()))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_normalize_zero_nan_and_extreme_norms(n: int) -> None:
    namespace = generated(n, 1)
    plain, jac = namespace[f"normalize_{n}"], namespace[f"normalize_jac_{n}"]
    assert plain(*([0.0] * n)) == (0.0,) * (n + 1)
    assert jac(*([0.0] * n), *range(n * n)) == (0.0,) * (n + n * n + 1)
    assert all(math.isnan(v) for v in plain(math.nan, *([1.0] * (n - 1))))
    assert all(math.isnan(v) for v in jac(1.0, math.nan, *([0.0] * (n - 2)), *([1.0] * n * n))[: n + n * n])
    tiny = [3e-320, 4e-320] + [0.0] * (n - 2)
    assert plain(*tiny)[:2] == pytest.approx((0.6, 0.8), rel=1e-3)
    huge = [3e300, 4e300] + [0.0] * (n - 2)
    assert plain(*huge)[:2] == pytest.approx((0.6, 0.8), rel=1e-12)
    assert plain(*huge)[-1] == pytest.approx(5e300, rel=1e-12)


def test_upper_triangle_names() -> None:
    assert upper(3, "h") == ["h0_0", "h0_1", "h0_2", "h1_1", "h1_2", "h2_2"]

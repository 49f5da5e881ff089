"""The generalized cross product ⊗ of n − 1 vectors in ℝⁿ (:mod:`gvfield.cross`).

⊗(a₁, …, aₙ₋₁) is defined by ⊗ · b = det[a₁; …; aₙ₋₁; b] for every b. Checked here for n = 2, …, 6:
orthogonality to every argument, E a in ℝ² and a₁ × a₂ in ℝ³, multilinearity, the alternating sign,
the determinant identity, ‖⊗‖² = det(AAᵀ) (so ⊗ = 0 exactly when the rows are dependent), the
orientation of the standard basis, and the matrices Cᵢ with ⊗ = Cᵢ aᵢ.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.testing import assert_allclose, assert_array_equal

from gvfield.model.cross_product import cross, cross_matrix

DIMS = (2, 3, 4, 5, 6)
E = np.array([[0.0, -1.0], [1.0, 0.0]])
ENTRIES = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


def rows_of(n: int) -> st.SearchStrategy[np.ndarray]:
    return arrays(float, (n - 1, n), elements=ENTRIES)


def vector_of(n: int) -> st.SearchStrategy[np.ndarray]:
    return arrays(float, (n,), elements=ENTRIES)


def scale(rows: np.ndarray, *more: np.ndarray) -> float:
    """∏ max(1, ‖aᵢ‖) over the rows and ``more``: bounds every minor (Hadamard) and its rounding."""
    norms = [np.linalg.norm(r) for r in rows] + [np.linalg.norm(m) for m in more]
    return float(np.prod(np.maximum(1.0, norms)))


def det(matrix: np.ndarray) -> float:
    with np.errstate(all="ignore"):  # LAPACK warns on the LU of a singular matrix
        return float(np.linalg.det(matrix))


def det_with(rows: np.ndarray, b: np.ndarray) -> float:
    return det(np.vstack([rows, b]))


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_orthogonal_to_every_argument(n: int, data: st.DataObject) -> None:
    rows = data.draw(rows_of(n))
    w = cross(rows)
    assert w.shape == (n,)
    for a in rows:
        assert abs(float(w @ a)) <= 1e-12 * scale(rows, a)


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_dot_product_is_the_determinant(n: int, data: st.DataObject) -> None:
    rows, b = data.draw(rows_of(n)), data.draw(vector_of(n))
    assert abs(float(cross(rows) @ b) - det_with(rows, b)) <= 1e-12 * scale(rows, b)
    # componentwise: the k-th component is det[A; e_k]
    expected = [det_with(rows, np.eye(n)[k]) for k in range(n)]
    assert_allclose(cross(rows), expected, rtol=0, atol=1e-12 * scale(rows))


@given(rows=rows_of(3))
def test_equals_numpy_cross_in_r3(rows: np.ndarray) -> None:
    assert_allclose(cross(rows), np.cross(rows[0], rows[1]), rtol=0, atol=1e-14 * scale(rows))


@given(rows=rows_of(2))
def test_is_the_rotation_e_in_r2(rows: np.ndarray) -> None:
    assert_array_equal(cross(rows), E @ rows[0])
    assert_array_equal(cross_matrix(rows, 0), E)


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_multilinear_in_each_row(n: int, data: st.DataObject) -> None:
    rows = data.draw(rows_of(n))
    i = data.draw(st.integers(0, n - 2))
    b = data.draw(vector_of(n))
    alpha, beta = data.draw(ENTRIES), data.draw(ENTRIES)
    combined, with_b = rows.copy(), rows.copy()
    combined[i] = alpha * rows[i] + beta * b
    with_b[i] = b
    expected = alpha * cross(rows) + beta * cross(with_b)
    tol = 1e-12 * scale(rows, b) * (1 + abs(alpha) + abs(beta)) ** 2
    assert_allclose(cross(combined), expected, rtol=0, atol=tol)


@pytest.mark.parametrize("n", [d for d in DIMS if d >= 3])
@given(data=st.data())
def test_alternating(n: int, data: st.DataObject) -> None:
    rows = data.draw(rows_of(n))
    i, j = data.draw(st.lists(st.integers(0, n - 2), min_size=2, max_size=2, unique=True))
    swapped = rows.copy()
    swapped[[i, j]] = rows[[j, i]]
    assert_allclose(cross(swapped), -cross(rows), rtol=0, atol=1e-12 * scale(rows))
    repeated = rows.copy()
    repeated[j] = rows[i]
    assert np.linalg.norm(cross(repeated)) <= 1e-12 * scale(repeated)


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_norm_is_the_gram_determinant(n: int, data: st.DataObject) -> None:
    # ‖⊗(A)‖² = det(A Aᵀ) (Cauchy–Binet): zero exactly when the rows are linearly dependent
    rows = data.draw(rows_of(n))
    w = cross(rows)
    gram = det(rows @ rows.T)
    assert abs(float(w @ w) - gram) <= 1e-11 * scale(rows) ** 2


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_zero_for_dependent_rows(n: int, data: st.DataObject) -> None:
    # integer rows, one an integer combination of the others: dependent exactly
    small = st.integers(-4, 4)
    rows = np.array(
        data.draw(st.lists(st.lists(small, min_size=n, max_size=n), min_size=n - 1, max_size=n - 1))
    )
    rows = rows.astype(float)
    coefficients = np.array(data.draw(st.lists(small, min_size=n - 1, max_size=n - 1)), dtype=float)
    k = data.draw(st.integers(0, n - 2))
    coefficients[k] = 0.0
    rows[k] = coefficients @ rows
    assert np.linalg.norm(cross(rows)) <= 1e-12 * scale(rows)


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_orthonormal_rows_complete_a_positive_orthonormal_basis(n: int, data: st.DataObject) -> None:
    m = data.draw(arrays(float, (n, n), elements=ENTRIES))
    q, _ = np.linalg.qr(m + 7.0 * np.eye(n))  # well conditioned; q orthonormal
    rows = q[: n - 1]
    w = cross(rows)
    assert abs(float(np.linalg.norm(w)) - 1.0) <= 1e-12
    assert_allclose(rows @ w, 0.0, atol=1e-12)
    assert abs(float(np.linalg.det(np.vstack([rows, w]))) - 1.0) <= 1e-12  # positively oriented
    assert_allclose(w, np.linalg.det(q) * q[n - 1], atol=1e-12)  # w · q[n−1] = det q = ±1


@pytest.mark.parametrize("n", DIMS)
def test_standard_basis(n: int) -> None:
    eye = np.eye(n)
    assert_allclose(cross(eye[: n - 1]), eye[n - 1], atol=0)
    # ⊗(e₂, …, eₙ) = det[e₂; …; eₙ; e₁] e₁ = (−1)^(n−1) e₁
    assert_allclose(cross(eye[1:]), (-1.0) ** (n - 1) * eye[0], atol=0)
    # every permutation of the rows multiplies ⊗ by its sign
    for perm in itertools.permutations(range(n - 1)):
        sign = np.linalg.det(np.eye(n - 1)[list(perm)])
        assert_allclose(cross(eye[list(perm)]), sign * eye[n - 1], atol=1e-15)


def test_by_hand() -> None:
    assert_array_equal(cross([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]), [-3.0, 6.0, -3.0])
    assert_array_equal(cross([[1.0, 2.0]]), [-2.0, 1.0])
    # ℝ⁴: the components of ⊗(e₁, e₂, (1, 1, 1, 1)) are det[e₁; e₂; (1, 1, 1, 1); e_k] = (0, 0, −1, 1)
    w = cross([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0]])
    assert_allclose(w, [0.0, 0.0, -1.0, 1.0], atol=1e-15)
    assert abs(np.linalg.det(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 1, 1], w])) - 2.0) < 1e-14


@pytest.mark.parametrize("n", DIMS)
@given(data=st.data())
def test_cross_matrix(n: int, data: st.DataObject) -> None:
    rows = data.draw(rows_of(n))
    original = rows.copy()
    other = data.draw(vector_of(n))
    w = cross(rows)
    for i in range(n - 1):
        c = cross_matrix(rows, i)
        assert c.shape == (n, n)
        tol = 1e-12 * scale(rows, other)
        assert_allclose(c @ rows[i], w, rtol=0, atol=tol)
        # Cᵢ does not depend on aᵢ, and Cᵢ b = ⊗ with row i replaced by b
        replaced = rows.copy()
        replaced[i] = other
        assert_allclose(cross_matrix(replaced, i), c, rtol=0, atol=tol)
        assert_allclose(c @ other, cross(replaced), rtol=0, atol=tol)
        # bᵀCᵢx = det[… x at i …; b] changes sign when x and b swap: Cᵢ is skew-symmetric
        assert_allclose(c, -c.T, rtol=0, atol=tol)
        # every column is a ⊗ with the rows j ≠ i kept: orthogonal to them
        for j in range(n - 1):
            if j != i:
                assert_allclose(rows[j] @ c, 0.0, atol=tol)
    assert_array_equal(rows, original)  # the rows are not modified


@pytest.mark.parametrize("n", DIMS)
def test_batches(n: int) -> None:
    rng = np.random.default_rng(n)
    rows = rng.normal(size=(4, 3, n - 1, n))
    w = cross(rows)
    assert w.shape == (4, 3, n)
    for index in np.ndindex(4, 3):
        assert_allclose(w[index], cross(rows[index]), atol=1e-14)
    for i in range(n - 1):
        c = cross_matrix(rows, i)
        assert c.shape == (4, 3, n, n)
        assert_allclose(np.einsum("...ij,...j->...i", c, rows[..., i, :]), w, atol=1e-12)
        assert_allclose(c[2, 1], cross_matrix(rows[2, 1], i), atol=1e-14)


@pytest.mark.parametrize("shape", [(3,), (3, 3), (2, 2), (1, 1), (4, 3, 5), (0, 1)])
def test_bad_shapes(shape: tuple) -> None:
    with pytest.raises(ValueError, match=r"cross: rows must have shape \(\.\.\., n - 1, n\)"):
        cross(np.ones(shape))

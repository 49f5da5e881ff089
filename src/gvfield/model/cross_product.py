"""The generalized cross product ⊗ of n − 1 vectors in ℝⁿ (the tangent term of the fields in any dimension).

⊗(a₁, …, aₙ₋₁) is the vector w with w · b = det[a₁; …; aₙ₋₁; b] for every b: its k-th component is the
signed minor (−1)^(n−1+k) det(A without column k), A the (n−1) × n matrix of rows aᵢ. It is orthogonal
to every aᵢ, vanishes exactly when the aᵢ are linearly dependent, and is

- E a = (−a_y, a_x) in ℝ² (one vector: the paper's 90° rotation E),
- a₁ × a₂ in ℝ³.

The path-following field of a curve φ₁ = … = φₙ₋₁ = 0 is γ⊗(∇φ₁, …, ∇φₙ₋₁) − Σ kᵢφᵢ∇φᵢ and the reactive
field of a hypersurface φ = 0 is γ⊗(∇φ, v₁, …, vₙ₋₂) − k φ∇φ with constant vᵢ (:mod:`gvfield.model.guiding`).

>>> cross(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
array([0., 0., 1.])
>>> cross(np.array([[1.0, 2.0]]))
array([-2.,  1.])
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "cross_matrix"]


def cross(rows: np.ndarray) -> np.ndarray:
    """⊗(a₁, …, aₙ₋₁) of the rows of ``rows``, shape ``(..., n − 1, n)``; returns ``(..., n)``."""
    rows = np.asarray(rows, dtype=float)
    n = rows.shape[-1]
    if rows.ndim < 2 or rows.shape[-2] != n - 1 or n < 2:
        raise ValueError(f"cross: rows must have shape (..., n - 1, n) with n ≥ 2; got {rows.shape}")
    if n == 2:
        return np.stack([-rows[..., 0, 1], rows[..., 0, 0]], axis=-1)
    if n == 3:
        return np.cross(rows[..., 0, :], rows[..., 1, :])
    with np.errstate(all="ignore"):  # LAPACK's LU of a singular minor warns; its determinant is still 0
        minors = [np.linalg.det(np.delete(rows, k, axis=-1)) for k in range(n)]
    return np.stack([(-1.0) ** (n - 1 + k) * m for k, m in enumerate(minors)], axis=-1)


def cross_matrix(rows: np.ndarray, i: int) -> np.ndarray:
    """The matrix Cᵢ with ⊗(a₁, …, aₙ₋₁) = Cᵢ aᵢ (⊗ is linear in each row), shape ``(..., n, n)``.

    Column j of Cᵢ is ⊗ with row i replaced by the unit vector e_j; Cᵢ does not depend on aᵢ. The
    Jacobian of ⊗(∇φ₁, …, ∇φₘ, v…) is Σᵢ Cᵢ ∇²φᵢ.
    """
    rows = np.asarray(rows, dtype=float)
    n = rows.shape[-1]
    if n == 2:  # ⊗(a) = E a
        return np.broadcast_to(np.array([[0.0, -1.0], [1.0, 0.0]]), (*rows.shape[:-2], 2, 2))
    columns = []
    for j in range(n):
        replaced = rows.copy()
        replaced[..., i, :] = 0.0
        replaced[..., i, j] = 1.0
        columns.append(cross(replaced))
    return np.stack(columns, axis=-1)

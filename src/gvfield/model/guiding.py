"""The path-following and reactive vector fields in any dimension (eqs. ``eqpvf``, ``eqrvf``, ``eq3dpvf``,
``eq3drvf``, ``eqnewvf``).

All have the form χ = γ ⊗(∇φ₁, …, ∇φₘ, v₁, …, v_{n−1−m}) − Σᵢ kᵢ φᵢ ∇φᵢ, with ⊗ the generalized cross
product (:mod:`gvfield.cross`), γ = ±1 the direction of travel and kᵢ > 0 the gains: the first term is
tangent to every level set of every φᵢ, the second pulls towards their common zero set.

- In ℝ² (m = 1, no v): χ = γ E∇φ − k φ∇φ, E the 90° rotation [[0, −1], [1, 0]] (the paper's fields).
- A path in ℝⁿ, the curve φ₁ = … = φₙ₋₁ = 0 (m = n − 1, no v): χ_P = γ⊗(∇φ₁, …, ∇φₙ₋₁) − Σ kᵢφᵢ∇φᵢ
  (in ℝ³, ∇φ₁ × ∇φ₂ − Σ kᵢφᵢ∇φᵢ, eq. eq3dpvf); see :class:`gvfield.model.curve_path.CurvePath`.
- A reactive hypersurface φ = 0 in ℝⁿ (m = 1, n − 2 constant vectors): χ_R = γ⊗(∇φ, v₁, …) − kφ∇φ
  (in ℝ³, ∇φ × v − kφ∇φ, eq. eq3drvf).

Along χ, d/dt ½φᵢ² = φᵢ∇φᵢᵀχ = −φᵢ Σⱼ kⱼ φⱼ ∇φᵢᵀ∇φⱼ, so d/dt ½Σφᵢ² = −φᵀ G K φ with G the Gram matrix of
the gradients and K = diag(k): −kφ²‖∇φ‖² for one function.

A moving obstacle's reactive field χ′_R = χ_R + ϖ is in :mod:`gvfield.model.moving`.

The functions here are the NumPy reference; compiled kernels (:mod:`gvfield.kernels.compiler`) are tested
against them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from .cross_product import cross, cross_matrix
from .implicit import ImplicitFunction

__all__ = [
    "GuidingField",
    "bypass_vectors",
    "curve_jacobian",
    "curve_time_derivative",
    "curve_vector",
    "guiding_jacobian",
    "guiding_time_derivative",
    "guiding_vector",
    "normalize",
    "normalize_time_derivative",
]

#: The 90° rotation matrix E of the paper (⊗ of one vector in ℝ²).
E = np.array([[0.0, -1.0], [1.0, 0.0]])


def _rows(gradients: np.ndarray, constants: np.ndarray) -> np.ndarray:
    """The rows (∇φ₁, …, ∇φₘ, v₁, …) of ⊗, shape ``(..., n − 1, n)``."""
    if len(constants) == 0:
        return gradients
    fixed = np.broadcast_to(constants, (*gradients.shape[:-2], *np.shape(constants)))
    return np.concatenate([gradients, fixed], axis=-2)


def _constants(constants: Any, n: int) -> np.ndarray:
    return np.asarray(constants, dtype=float).reshape(-1, n)


def curve_vector(
    values: np.ndarray, gradients: np.ndarray, gains: Any, direction: int, constants: Any = ()
) -> np.ndarray:
    """χ = γ ⊗(∇φ₁, …, ∇φₘ, v₁, …, v_{n−1−m}) − Σᵢ kᵢ φᵢ ∇φᵢ (eqs. eqpvf, eq3dpvf, eq3drvf).

    Parameters
    ----------
    values
        φᵢ, shape ``(..., m)``.
    gradients
        ∇φᵢ, shape ``(..., m, n)``.
    gains, direction
        The gains kᵢ > 0 ``(m,)`` and γ = ±1.
    constants
        The constant vectors vⱼ, shape ``(n − 1 − m, n)`` (empty for a path, m = n − 1).

    Returns
    -------
    numpy.ndarray
        χ, shape ``(..., n)``. In ℝ² with m = 1 this is γ E∇φ − k φ ∇φ.
    """
    n = gradients.shape[-1]
    k = np.asarray(gains, dtype=float)
    tangent = cross(_rows(gradients, _constants(constants, n)))
    return direction * tangent - np.einsum("...i,...ij->...j", k * values, gradients)


def curve_jacobian(
    values: np.ndarray,
    gradients: np.ndarray,
    hessians: np.ndarray,
    gains: Any,
    direction: int,
    constants: Any = (),
) -> np.ndarray:
    """∂χ/∂ξ = γ Σᵢ Cᵢ Hᵢ − Σᵢ kᵢ (∇φᵢ∇φᵢᵀ + φᵢ Hᵢ), shape ``(..., n, n)``.

    ``hessians`` Hᵢ = ∇²φᵢ is ``(..., m, n, n)``; Cᵢ is the matrix of ⊗ as a linear function of its
    i-th row (:func:`gvfield.model.cross_product.cross_matrix`; E in ℝ²).
    """
    n, m = gradients.shape[-1], gradients.shape[-2]
    rows = _rows(gradients, _constants(constants, n))
    result = np.zeros((*gradients.shape[:-2], n, n))
    for i, k in enumerate(np.asarray(gains, dtype=float).reshape(m)):
        g, h = gradients[..., i, :], hessians[..., i, :, :]
        result += direction * (cross_matrix(rows, i) @ h)
        result -= k * (g[..., :, None] * g[..., None, :] + values[..., i, None, None] * h)
    return result


def curve_time_derivative(
    values: np.ndarray,
    gradients: np.ndarray,
    dt: np.ndarray,
    dt_gradients: np.ndarray,
    gains: Any,
    direction: int,
    constants: Any = (),
) -> np.ndarray:
    """∂χ/∂t = γ Σᵢ Cᵢ ∂∇φᵢ/∂t − Σᵢ kᵢ (∂φᵢ/∂t ∇φᵢ + φᵢ ∂∇φᵢ/∂t), shape ``(..., n)``.

    ``dt`` is ∂φᵢ/∂t ``(..., m)``, ``dt_gradients`` ∂∇φᵢ/∂t ``(..., m, n)``.
    """
    n, m = gradients.shape[-1], gradients.shape[-2]
    rows = _rows(gradients, _constants(constants, n))
    result = np.zeros((*gradients.shape[:-2], n))
    for i, k in enumerate(np.asarray(gains, dtype=float).reshape(m)):
        b = dt_gradients[..., i, :]
        result += direction * np.einsum("...ij,...j->...i", cross_matrix(rows, i), b)
        result -= k * (dt[..., i, None] * gradients[..., i, :] + values[..., i, None] * b)
    return result


def guiding_vector(
    value: np.ndarray, gradient: np.ndarray, k: float, direction: int, constants: Any = ()
) -> np.ndarray:
    """χ = γ ⊗(∇φ, v₁, …, vₙ₋₂) − k φ ∇φ of one function (γ E∇φ − k φ ∇φ in ℝ²).

    Parameters
    ----------
    value
        φ, shape ``(...)``.
    gradient
        ∇φ, shape ``(..., n)``.
    k, direction
        The gain k > 0 and the direction γ = ±1.
    constants
        v₁, …, vₙ₋₂, shape ``(n − 2, n)`` (none in ℝ²; v of eq. eq3drvf in ℝ³).

    Returns
    -------
    numpy.ndarray
        χ, shape ``(..., n)``.
    """
    return curve_vector(value[..., None], gradient[..., None, :], (k,), direction, constants)


def guiding_jacobian(
    value: np.ndarray,
    gradient: np.ndarray,
    hessian: np.ndarray,
    k: float,
    direction: int,
    constants: Any = (),
) -> np.ndarray:
    """∂χ/∂ξ = γ C H − k (∇φ ∇φᵀ + φ H), shape ``(..., n, n)``; H the Hessian ``(..., n, n)``, C = E in ℝ²."""
    return curve_jacobian(
        value[..., None], gradient[..., None, :], hessian[..., None, :, :], (k,), direction, constants
    )


def guiding_time_derivative(
    value: np.ndarray,
    gradient: np.ndarray,
    dt: np.ndarray,
    dt_gradient: np.ndarray,
    k: float,
    direction: int,
    constants: Any = (),
) -> np.ndarray:
    """∂χ/∂t = γ C ∂∇φ/∂t − k (∂φ/∂t ∇φ + φ ∂∇φ/∂t), shape ``(..., n)``.

    ``dt`` is ∂φ/∂t ``(...)``, ``dt_gradient`` ∂∇φ/∂t ``(..., n)``.
    """
    return curve_time_derivative(
        value[..., None],
        gradient[..., None, :],
        dt[..., None],
        dt_gradient[..., None, :],
        (k,),
        direction,
        constants,
    )


def vector_norm(vectors: np.ndarray) -> np.ndarray:
    """‖χ‖ over the last axis without spurious under- or overflow (Σχᵢ² would take a tiny χ for 0 and
    a huge one for ∞): hypot in ℝ², else scaled by max |χᵢ|."""
    if vectors.shape[-1] == 2:
        return np.hypot(vectors[..., 0], vectors[..., 1])
    big = np.max(np.abs(vectors), axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        scaled = vectors / np.where((big > 0.0) & np.isfinite(big), big, 1.0)[..., None]
        norm = big * np.sqrt(np.sum(scaled * scaled, axis=-1))
    return np.where(np.isfinite(big), norm, np.where(np.isnan(big), np.nan, np.inf))


def normalize_time_derivative(vectors: np.ndarray, derivatives: np.ndarray) -> np.ndarray:
    """∂χ̂/∂t = (I − χ̂χ̂ᵀ)(∂χ/∂t)/‖χ‖ from χ and ∂χ/∂t ``(..., n)``; 0 where χ = 0."""
    unit, _, singular = normalize(vectors)
    safe = np.where(singular, 1.0, vector_norm(vectors))
    dot = np.sum(unit * derivatives, axis=-1)
    result = (derivatives - unit * dot[..., None]) / safe[..., None]
    return np.where(singular[..., None], 0.0, result)


def normalize(
    vectors: np.ndarray, jacobians: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """χ̂ = χ/‖χ‖ and its Jacobian (I − χ̂χ̂ᵀ) J/‖χ‖, with the mask of points where χ = 0.

    Where ‖χ‖ = 0 the returned vector and Jacobian are 0 and the mask is True: the caller decides
    what that means (see ``on_singular`` in :class:`~gvfield.model.composite.CompositeField`). A non-finite
    χ is not singular: it gives NaN, so that the caller sees it.
    """
    norm = vector_norm(vectors)
    singular = norm == 0.0
    safe = np.where(singular, 1.0, norm)
    unit = np.where(singular[..., None], 0.0, vectors / safe[..., None])
    if jacobians is None:
        return unit, None, singular
    eye = np.eye(vectors.shape[-1])
    projector = eye - unit[..., :, None] * unit[..., None, :]
    jac = projector @ jacobians / safe[..., None, None]
    return unit, np.where(singular[..., None, None], 0.0, jac), singular


def bypass_vectors(v: Any, n: int, name: str = "v") -> tuple[tuple[float, ...], ...]:
    """Validate the constant vectors v₁, …, vₙ₋₂ of a reactive field in ℝⁿ (eq. eq3drvf: v in ℝ³).

    Accepts a sequence of n − 2 vectors of length n, or in ℝ³ one vector. Returns them as a tuple of
    tuples (hashable, so that fields stay frozen values).
    """
    count = n - 2
    try:
        array = np.asarray(v if v is not None else (), dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is not None and count == 1 and array.shape == (n,):
        array = array[None, :]
    if array is not None and count == 0 and array.size == 0:
        return ()
    if array is None or array.shape != (count, n) or not np.all(np.isfinite(array)):
        rule = (
            "empty in ℝ² (the tangent is E∇φ)"
            if count == 0
            else f"{count} finite constant vector(s) of length {n} (the tangent is ⊗(∇φ, v…); in ℝ³ "
            "one vector v, e.g. (1, 0, 0), which says how to bypass the obstacle)"
        )
        raise ParameterError(name, rule, v)
    if count and np.linalg.matrix_rank(array) < count:
        raise ParameterError(name, "linearly independent vectors (else ⊗(∇φ, v…) ≡ 0)", v)
    return tuple(tuple(float(c) for c in row) for row in array)


@dataclass(frozen=True)
class GuidingField:
    """The guiding vector field χ = γ ⊗(∇φ, v₁, …, vₙ₋₂) − k φ ∇φ of one implicit function.

    In ℝ² this is γ E∇φ − k φ ∇φ (eqs. eqpvf, eqrvf); in ℝ³ γ ∇φ × v − k φ ∇φ (eq. eq3drvf, the
    reactive field of a surface, v saying how to go around it). Along χ, d/dt ½φ² = −kφ²‖∇φ‖².

    Attributes
    ----------
    phi
        The implicit function, ℝⁿ → ℝ.
    k
        The gain k > 0 (k_p for a path, k_r for a reactive boundary).
    direction
        γ = +1 (in ℝ², counter-clockwise around a closed curve with φ < 0 inside) or −1.
    v
        The n − 2 constant vectors (none in ℝ², one in ℝ³). The tangent term vanishes where ∇φ lies in
        their span (in ℝ³: ∇φ ∥ v), points of the reactive surface the planar theory does not have.
    """

    phi: ImplicitFunction
    k: float = 1.0
    direction: int = 1
    v: Any = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", validation.positive_float("k", self.k))
        object.__setattr__(self, "direction", validation.direction("direction", self.direction))
        object.__setattr__(self, "v", bypass_vectors(self.v, self.phi.dim))

    @property
    def dim(self) -> int:
        """The dimension n."""
        return self.phi.dim

    def evaluate(self, p: np.ndarray, t: float, jacobian: bool = False, time: bool = False) -> tuple:
        """(χ, ∂χ/∂ξ or None, ∂χ/∂t or None, mask of undefined points: none) at validated points."""
        phi = self.phi
        value, gradient = phi.value(p, t), phi.gradient(p, t)
        with np.errstate(all="ignore"):
            vector = guiding_vector(value, gradient, self.k, self.direction, self.v)
            jac = dvec = None
            if jacobian:
                jac = guiding_jacobian(value, gradient, phi.hessian(p, t), self.k, self.direction, self.v)
            if time:
                dt, dt_gradient = phi.time_derivative(p, t), phi.time_gradient(p, t)
                dvec = guiding_time_derivative(
                    value, gradient, dt, dt_gradient, self.k, self.direction, self.v
                )
        return vector, jac, dvec, np.zeros(value.shape, dtype=bool)

    def __call__(self, points: Any, t: float = 0.0) -> np.ndarray:
        """χ(ξ) at points ``(..., n)``; returns ``(..., n)``."""
        return self.evaluate(validation.points(points, self.dim), t)[0]

    def jacobian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ/∂ξ at points ``(..., n)``; returns ``(..., n, n)``."""
        return self.evaluate(validation.points(points, self.dim), t, jacobian=True)[1]

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ/∂t at points ``(..., n)``; returns ``(..., n)`` (zeros for a static φ)."""
        return self.evaluate(validation.points(points, self.dim), t, time=True)[2]

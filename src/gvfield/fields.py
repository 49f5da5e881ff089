"""The path-following and reactive vector fields (paper eqs. ``eqpvf`` and ``eqrvf``).

Both have the form χ = γ E∇φ − k φ ∇φ with E the 90° rotation [[0, −1], [1, 0]], γ = ±1 the direction
of travel and k > 0 the gain: the first term moves along the level sets of φ, the second pulls towards
the zero level set. Along χ, d/dt ½φ² = φ∇φᵀχ = −k φ² ‖∇φ‖², and χ vanishes exactly where ∇φ = 0.

The functions here are the NumPy reference; compiled kernels (:mod:`gvfield.compile`) are tested
against them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _validate
from .implicit import ImplicitFunction

__all__ = ["GuidingField", "guiding_jacobian", "guiding_vector", "normalize"]

#: The 90° rotation matrix E of the paper.
E = np.array([[0.0, -1.0], [1.0, 0.0]])


def guiding_vector(value: np.ndarray, gradient: np.ndarray, k: float, direction: int) -> np.ndarray:
    """χ = γ E∇φ − k φ ∇φ.

    Parameters
    ----------
    value
        φ, shape ``(...)``.
    gradient
        ∇φ, shape ``(..., 2)``.
    k, direction
        The gain k > 0 and the direction γ = ±1.

    Returns
    -------
    numpy.ndarray
        χ, shape ``(..., 2)``.
    """
    tangent = np.stack([-gradient[..., 1], gradient[..., 0]], axis=-1)
    return direction * tangent - k * value[..., None] * gradient


def guiding_jacobian(
    value: np.ndarray, gradient: np.ndarray, hessian: np.ndarray, k: float, direction: int
) -> np.ndarray:
    """∂χ/∂ξ = γ E H − k (∇φ ∇φᵀ + φ H), shape ``(..., 2, 2)`` (H the Hessian, ``(..., 2, 2)``)."""
    rotated = np.stack([-hessian[..., 1, :], hessian[..., 0, :]], axis=-2)
    outer = gradient[..., :, None] * gradient[..., None, :]
    return direction * rotated - k * (outer + value[..., None, None] * hessian)


def normalize(
    vectors: np.ndarray, jacobians: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """χ̂ = χ/‖χ‖ and its Jacobian (I − χ̂χ̂ᵀ) J/‖χ‖, with the mask of points where χ = 0.

    Where ‖χ‖ = 0 the returned vector and Jacobian are 0 and the mask is True: the caller decides
    what that means (see ``on_singular`` in :class:`~gvfield.composite.CompositeField`). A non-finite
    χ is not singular: it gives NaN, so that the caller sees it.
    """
    # hypot: ‖χ‖² would underflow (a tiny χ taken for 0) or overflow (a huge χ normalized to 0)
    if vectors.shape[-1] == 2:
        norm = np.hypot(vectors[..., 0], vectors[..., 1])
    else:
        norm = np.linalg.norm(vectors, axis=-1)
    singular = norm == 0.0
    safe = np.where(singular, 1.0, norm)
    unit = np.where(singular[..., None], 0.0, vectors / safe[..., None])
    if jacobians is None:
        return unit, None, singular
    eye = np.eye(vectors.shape[-1])
    projector = eye - unit[..., :, None] * unit[..., None, :]
    jac = projector @ jacobians / safe[..., None, None]
    return unit, np.where(singular[..., None, None], 0.0, jac), singular


@dataclass(frozen=True)
class GuidingField:
    """The guiding vector field χ = γ E∇φ − k φ ∇φ of one implicit function (eqs. eqpvf, eqrvf).

    Attributes
    ----------
    phi
        The implicit function (2D).
    k
        The gain k > 0 (k_p for a path, k_r for a reactive boundary).
    direction
        γ = +1 (counter-clockwise around a closed curve with φ < 0 inside) or −1.
    """

    phi: ImplicitFunction
    k: float = 1.0
    direction: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", _validate.positive_float("k", self.k))
        object.__setattr__(self, "direction", _validate.direction("direction", self.direction))

    def __call__(self, points: Any, t: float = 0.0) -> np.ndarray:
        """χ(ξ) at points ``(..., 2)``; returns ``(..., 2)``."""
        p = _validate.points(points, self.phi.dim)
        value, gradient = self.phi.value(p, t), self.phi.gradient(p, t)
        return guiding_vector(value, gradient, self.k, self.direction)

    def jacobian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ/∂ξ at points ``(..., 2)``; returns ``(..., 2, 2)``."""
        p = _validate.points(points, self.phi.dim)
        value, gradient, hessian = (f(p, t) for f in (self.phi.value, self.phi.gradient, self.phi.hessian))
        return guiding_jacobian(value, gradient, hessian, self.k, self.direction)

"""A desired path in ℝⁿ as the intersection of n − 1 hypersurfaces (paper eq. ``eq3dpvf``, contribution 4).

    𝓟 = {ξ ∈ ℝⁿ : φ₁(ξ) = … = φₙ₋₁(ξ) = 0},   χ_P = γ ⊗(∇φ₁, …, ∇φₙ₋₁) − Σᵢ kᵢ φᵢ ∇φᵢ,

⊗ the generalized cross product (:mod:`gvfield.cross`). On 𝓟 the field is γ⊗(…), tangent to the curve
(orthogonal to every ∇φᵢ); off it, ½Σφᵢ² decreases at the rate φᵀ G K φ (G the Gram matrix of the
gradients, K = diag(kᵢ)), which is positive for equal gains and for orthogonal gradients. χ_P vanishes
only where the gradients are linearly dependent and Σ kᵢφᵢ∇φᵢ = 0 (the singular set).

In ℝ² a CurvePath of one function is the planar path-following field γE∇φ − kφ∇φ. In ℝ³ the orientation
of the tangent is ∇φ₁ × ∇φ₂: swapping the two surfaces (or γ) reverses the direction of travel.

>>> path = CurvePath(["z", "x**2 + y**2 - 1"], k=(2.0, 5.0))
>>> path([[1.0, 0.0, 0.0]])
array([[0., 2., 0.]])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from .guiding import curve_jacobian, curve_vector
from .implicit import Implicit, ImplicitFunction

__all__ = ["CurvePath"]


@dataclass(frozen=True)
class CurvePath:
    """The curve φ₁ = … = φₙ₋₁ = 0 in ℝⁿ and its path-following field χ_P.

    Parameters
    ----------
    surfaces
        The n − 1 static implicit functions φᵢ: ℝⁿ → ℝ (or formula strings, read in ℝⁿ with
        n = len(surfaces) + 1).
    k
        The gains kᵢ > 0: one number for all, or one per surface, in the order of ``surfaces``.
    direction
        γ = ±1: travel along +⊗(∇φ₁, …, ∇φₙ₋₁) or against it.

    Examples
    --------
    >>> CurvePath(["z", "x**2 + y**2 - 1"]).dim
    3
    """

    surfaces: Sequence[ImplicitFunction]
    k: float | Sequence[float] = 1.0
    direction: int = 1

    def __post_init__(self) -> None:
        raw = list(self.surfaces) if isinstance(self.surfaces, Sequence) else None
        if not raw or isinstance(self.surfaces, str):
            raise ParameterError(
                "surfaces", "a non-empty sequence of n − 1 implicit functions", self.surfaces
            )
        n = len(raw) + 1
        surfaces = tuple(_surface(i, s, n) for i, s in enumerate(raw))
        object.__setattr__(self, "surfaces", surfaces)
        object.__setattr__(self, "k", _gains(self.k, len(surfaces)))
        object.__setattr__(self, "direction", validation.direction("direction", self.direction))

    @property
    def dim(self) -> int:
        """The dimension n."""
        return len(self.surfaces) + 1

    @property
    def time_varying(self) -> bool:
        """False: a desired path does not move."""
        return False

    def values(self, points: Any) -> np.ndarray:
        """(φ₁, …, φₙ₋₁) at points ``(..., n)``; returns ``(..., n − 1)``."""
        p = validation.points(points, self.dim)
        return np.stack([s.value(p) for s in self.surfaces], axis=-1)

    def error(self, points: Any) -> np.ndarray:
        """The path error ‖(φ₁, …, φₙ₋₁)‖ at points ``(..., n)``; returns ``(...)`` (|φ| in ℝ²), without
        overflowing where the φⱼ are huge (a reduction of ``hypot``)."""
        return np.hypot.reduce(self.values(points), axis=-1)

    def evaluate(self, p: np.ndarray, t: float, jacobian: bool = False, time: bool = False) -> tuple:
        """(χ_P, ∂χ_P/∂ξ or None, ∂χ_P/∂t = 0 or None, mask of undefined points: none) at validated points."""
        values = np.stack([s.value(p) for s in self.surfaces], axis=-1)
        gradients = np.stack([s.gradient(p) for s in self.surfaces], axis=-2)
        with np.errstate(all="ignore"):
            vector = curve_vector(values, gradients, self.k, self.direction)
            jac = None
            if jacobian:
                hessians = np.stack([s.hessian(p) for s in self.surfaces], axis=-3)
                jac = curve_jacobian(values, gradients, hessians, self.k, self.direction)
        dvec = np.zeros(p.shape) if time else None
        return vector, jac, dvec, np.zeros(p.shape[:-1], dtype=bool)

    def __call__(self, points: Any, t: float = 0.0) -> np.ndarray:
        """χ_P at points ``(..., n)``; returns ``(..., n)``."""
        return self.evaluate(validation.points(points, self.dim), t)[0]

    def jacobian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ_P/∂ξ = γ Σᵢ Cᵢ∇²φᵢ − Σᵢ kᵢ(∇φᵢ∇φᵢᵀ + φᵢ∇²φᵢ) at points ``(..., n)``; returns ``(..., n, n)``."""
        return self.evaluate(validation.points(points, self.dim), t, jacobian=True)[1]

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ_P/∂t: zeros ``(..., n)`` (the path is static)."""
        return np.zeros(validation.points(points, self.dim).shape)

    def lyapunov_rate(self, points: Any) -> np.ndarray:
        """d/dt ½Σφᵢ² along χ_P, −φᵀ G K φ (G = [∇φᵢᵀ∇φⱼ], K = diag(kᵢ)), at points ``(..., n)``."""
        p = validation.points(points, self.dim)
        values = np.stack([s.value(p) for s in self.surfaces], axis=-1)
        gradients = np.stack([s.gradient(p) for s in self.surfaces], axis=-2)
        gram = gradients @ np.swapaxes(gradients, -1, -2)
        weighted = np.asarray(self.k) * values
        return -np.einsum("...i,...ij,...j->...", values, gram, weighted)


def _surface(i: int, surface: Any, n: int) -> ImplicitFunction:
    phi = Implicit(surface, dim=n) if isinstance(surface, str) else surface
    if not isinstance(phi, ImplicitFunction):
        raise ParameterError(f"surfaces[{i}]", "an implicit function or a formula", surface)
    if phi.dim != n:
        raise ParameterError(
            f"surfaces[{i}]",
            f"a function on ℝ^{n} (a curve in ℝⁿ is the intersection of n − 1 surfaces; "
            f"{n - 1} surfaces were given)",
            f"a function of dimension {phi.dim}",
        )
    if phi.time_varying:
        raise ParameterError(f"surfaces[{i}]", "a static function (the desired path does not move)", phi)
    return phi


def _gains(k: Any, m: int) -> tuple[float, ...]:
    """One gain per surface from a number or a sequence (a list, a tuple or an array) of m numbers."""
    if isinstance(k, str) or np.ndim(k) == 0:
        return (validation.positive_float("k", k),) * m
    gains = list(np.asarray(k, dtype=object).ravel()) if np.ndim(k) == 1 else None
    if gains is None or len(gains) != m:
        raise ParameterError("k", f"one number, or one gain per surface ({m})", k)
    return tuple(validation.positive_float(f"k[{i}]", g) for i, g in enumerate(gains))

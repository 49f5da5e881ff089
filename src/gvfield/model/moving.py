"""The reactive field of a moving obstacle (paper Remark "Moving obstacles", eqs. ``eqnewvf``, ``eq14``).

χ′_R = γ⊗(∇φ, v…) − kφ∇φ + ϖ with ϖ = (−∂φ/∂t + ρ − lφ) ∇φ/‖∇φ‖² (ρ an optional error on ∂φ/∂t, Remark
"Robustness"), so that along χ′_R, d/dt ½φ² = φ(∇φᵀχ′_R + ∂φ/∂t) = −k φ²‖∇φ‖² − lφ² + ρφ (eq. ``eq22``
divided by the Lyapunov gain). ϖ is undefined where ∇φ = 0: the functions here set it to 0 there and
return the mask. NumPy reference; the kernels' ``varpi_{n}`` functions are tested against it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import SingularPointError
from .guiding import bypass_vectors, guiding_jacobian, guiding_time_derivative, guiding_vector
from .implicit import ImplicitFunction

__all__ = ["MovingReactiveField", "moving_reactive", "varpi", "varpi_jacobian", "varpi_time_derivative"]


def _inverse_square_norm(gradient: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(1/‖∇φ‖², with 0 where ∇φ = 0; the mask of ∇φ = 0)."""
    q = np.sum(gradient * gradient, axis=-1)
    singular = q == 0.0
    with np.errstate(divide="ignore", over="ignore"):
        return np.where(singular, 0.0, 1.0 / np.where(singular, 1.0, q)), singular


def varpi(gradient: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ϖ = w ∇φ/‖∇φ‖² (eq. eq14 with w = −∂φ/∂t − lφ, or −∂φ/∂t + ρ − lφ) and the mask where ∇φ = 0.

    ``gradient`` ∇φ ``(..., 2)``, ``w`` ``(...)``; ϖ is set to 0 where ∇φ = 0 (undefined there).
    """
    inv, singular = _inverse_square_norm(gradient)
    return (w * inv)[..., None] * gradient, singular


def varpi_jacobian(
    gradient: np.ndarray, hessian: np.ndarray, w: np.ndarray, w_gradient: np.ndarray
) -> np.ndarray:
    """∂ϖ/∂ξ = (∇φ ∇wᵀ + w H − (2w/‖∇φ‖²) ∇φ (H∇φ)ᵀ)/‖∇φ‖², shape ``(..., 2, 2)`` (0 where ∇φ = 0).

    ``w_gradient`` is ∇w = −∂∇φ/∂t + ∇ρ − l∇φ.
    """
    inv, _ = _inverse_square_norm(gradient)
    hg = np.einsum("...ij,...j->...i", hessian, gradient)
    c = 2.0 * w * inv
    outer = gradient[..., :, None] * (w_gradient - c[..., None] * hg)[..., None, :]
    return inv[..., None, None] * (outer + w[..., None, None] * hessian)


def varpi_time_derivative(
    gradient: np.ndarray, w: np.ndarray, w_dt: np.ndarray, dt_gradient: np.ndarray
) -> np.ndarray:
    """∂ϖ/∂t = (∇φ ∂w/∂t + w b − (2w/‖∇φ‖²)(∇φᵀb) ∇φ)/‖∇φ‖², b = ∂∇φ/∂t; shape ``(..., 2)``.

    ``w_dt`` is ∂w/∂t = −∂²φ/∂t² + ∂ρ/∂t − l ∂φ/∂t. Zeros where ∇φ = 0.
    """
    inv, _ = _inverse_square_norm(gradient)
    c = 2.0 * w * inv * np.sum(gradient * dt_gradient, axis=-1)
    return inv[..., None] * (gradient * (w_dt - c)[..., None] + w[..., None] * dt_gradient)


def moving_reactive(
    phi: ImplicitFunction,
    k: float,
    direction: int,
    l: float,  # noqa: E741 (the paper's name)
    dt_error: ImplicitFunction | None,
    points: np.ndarray,
    t: float,
    jacobian: bool = False,
    time: bool = False,
    constants: Any = (),
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray]:
    """χ′_R = γ⊗(∇φ, v…) − kφ∇φ + ϖ (eq. eqnewvf), its Jacobian and its time derivative, in one pass.

    Parameters
    ----------
    phi, k, direction
        φ(t, ξ), the gain k_r and γ.
    l, dt_error
        The gain l > 0 of ϖ (eq. eq14) and the error ρ(t, ξ) on ∂φ/∂t (or None).
    points, t
        Points ``(..., n)`` (validated) and the time.
    jacobian, time
        Whether to compute ∂χ′_R/∂ξ ``(..., n, n)`` and ∂χ′_R/∂t ``(..., n)`` (else None).
    constants
        The constant vectors v₁, …, vₙ₋₂ of the tangent term ``(n − 2, n)`` (none in ℝ²).

    Returns
    -------
    (vector, jacobian, time_derivative, singular)
        ``singular`` marks ∇φ = 0, where ϖ is undefined (set to 0 there).
    """
    value, gradient = phi.value(points, t), phi.gradient(points, t)
    dt, dt_gradient = phi.time_derivative(points, t), phi.time_gradient(points, t)
    w = -dt - l * value
    if dt_error is not None:
        w = w + dt_error.value(points, t)
    with np.errstate(all="ignore"):
        extra, singular = varpi(gradient, w)
        vector = guiding_vector(value, gradient, k, direction, constants) + extra
        jac = dvec = None
        if jacobian:
            w_gradient = -dt_gradient - l * gradient
            if dt_error is not None:
                w_gradient = w_gradient + dt_error.gradient(points, t)
            hessian = phi.hessian(points, t)
            jac = guiding_jacobian(value, gradient, hessian, k, direction, constants) + varpi_jacobian(
                gradient, hessian, w, w_gradient
            )
        if time:
            w_dt = -phi.time_second_derivative(points, t) - l * dt
            if dt_error is not None:
                w_dt = w_dt + dt_error.time_derivative(points, t)
            dvec = guiding_time_derivative(value, gradient, dt, dt_gradient, k, direction, constants)
            dvec = dvec + varpi_time_derivative(gradient, w, w_dt, dt_gradient)
    return vector, jac, dvec, singular


@dataclass(frozen=True)
class MovingReactiveField:
    """The reactive field of a moving obstacle, χ′_R = γ⊗(∇φ, v…) − kφ∇φ + ϖ (eqs. eqnewvf, eq14).

    ϖ = (−∂φ/∂t + ρ − lφ) ∇φ/‖∇φ‖², ρ the optional error on ∂φ/∂t (Remark "Robustness"). Along it,
    d/dt ½φ² = −k φ²‖∇φ‖² − lφ² + ρφ. Where ∇φ = 0 the field is undefined: the methods raise
    :class:`~gvfield.errors.SingularPointError` there (use :func:`moving_reactive` for the mask).

    Attributes
    ----------
    phi
        φ(t, ξ), ℝⁿ × ℝ → ℝ.
    k, direction
        The gain k_r > 0 and γ = ±1.
    l
        The gain l > 0 of ϖ.
    dt_error
        ρ(t, ξ), or None.
    v
        The n − 2 constant vectors of the tangent term (see :class:`GuidingField`).
    """

    phi: ImplicitFunction
    k: float = 1.0
    direction: int = 1
    l: float = 1.0  # noqa: E741 (the paper's name)
    dt_error: ImplicitFunction | None = None
    v: Any = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", validation.positive_float("k", self.k))
        object.__setattr__(self, "direction", validation.direction("direction", self.direction))
        object.__setattr__(self, "l", validation.positive_float("l", self.l))
        object.__setattr__(self, "v", bypass_vectors(self.v, self.phi.dim))

    @property
    def dim(self) -> int:
        """The dimension n."""
        return self.phi.dim

    def evaluate(self, p: np.ndarray, t: float, jacobian: bool = False, time: bool = False) -> tuple:
        """(χ′_R, ∂χ′_R/∂ξ or None, ∂χ′_R/∂t or None, mask of ∇φ = 0) at validated points."""
        return moving_reactive(
            self.phi,
            self.k,
            self.direction,
            self.l,
            self.dt_error,
            p,
            t,
            jacobian=jacobian,
            time=time,
            constants=self.v,
        )

    def _checked(self, points: Any, t: float, jacobian: bool, time: bool) -> tuple:
        p = validation.points(points, self.dim)
        result = self.evaluate(p, t, jacobian, time)
        singular = result[-1]
        if np.any(singular):
            first = p.reshape(-1, p.shape[-1])[np.flatnonzero(singular)[0]]
            raise SingularPointError(
                f"ϖ (a moving obstacle's reactive field) is undefined at {int(singular.sum())} point(s), "
                f"first at {first.tolist()}, where ∇φ = 0"
            )
        return result

    def __call__(self, points: Any, t: float = 0.0) -> np.ndarray:
        """χ′_R at points ``(..., n)``; returns ``(..., n)``."""
        return self._checked(points, t, False, False)[0]

    def jacobian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ′_R/∂ξ at points ``(..., n)``; returns ``(..., n, n)``."""
        return self._checked(points, t, True, False)[1]

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ′_R/∂t at points ``(..., n)``; returns ``(..., n)``."""
        return self._checked(points, t, False, True)[2]

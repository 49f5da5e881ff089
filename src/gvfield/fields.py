"""The path-following and reactive vector fields (paper eqs. ``eqpvf``, ``eqrvf`` and ``eqnewvf``).

Both have the form χ = γ E∇φ − k φ ∇φ with E the 90° rotation [[0, −1], [1, 0]], γ = ±1 the direction
of travel and k > 0 the gain: the first term moves along the level sets of φ, the second pulls towards
the zero level set. Along χ, d/dt ½φ² = φ∇φᵀχ = −k φ² ‖∇φ‖², and χ vanishes exactly where ∇φ = 0.

A moving obstacle (φ depends on t; Remark "Moving obstacles") uses χ′_R = γ E∇φ − k φ ∇φ + ϖ with
ϖ = (−∂φ/∂t + ρ − lφ) ∇φ/‖∇φ‖² (eq. ``eq14``; ρ an optional error on ∂φ/∂t, Remark "Robustness"), so
that along χ′_R, d/dt ½φ² = φ(∇φᵀχ′_R + ∂φ/∂t) = −k φ²‖∇φ‖² − lφ² + ρφ (eq. ``eq22`` divided by the
Lyapunov gain). ϖ is undefined where ∇φ = 0: the functions here set it to 0 there and return the mask.

The functions here are the NumPy reference; compiled kernels (:mod:`gvfield.compile`) are tested
against them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _validate
from .errors import SingularPointError
from .implicit import ImplicitFunction

__all__ = [
    "GuidingField",
    "MovingReactiveField",
    "guiding_jacobian",
    "guiding_time_derivative",
    "guiding_vector",
    "moving_reactive",
    "normalize",
    "normalize_time_derivative",
    "varpi",
    "varpi_jacobian",
    "varpi_time_derivative",
]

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


def guiding_time_derivative(
    value: np.ndarray,
    gradient: np.ndarray,
    dt: np.ndarray,
    dt_gradient: np.ndarray,
    k: float,
    direction: int,
) -> np.ndarray:
    """∂χ/∂t = γ E ∂∇φ/∂t − k (∂φ/∂t ∇φ + φ ∂∇φ/∂t), shape ``(..., 2)``.

    ``dt`` is ∂φ/∂t ``(...)``, ``dt_gradient`` ∂∇φ/∂t ``(..., 2)``.
    """
    rotated = np.stack([-dt_gradient[..., 1], dt_gradient[..., 0]], axis=-1)
    return direction * rotated - k * (dt[..., None] * gradient + value[..., None] * dt_gradient)


def _inverse_square_norm(gradient: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(1/‖∇φ‖², with 0 where ∇φ = 0; the mask of ∇φ = 0)."""
    q = gradient[..., 0] * gradient[..., 0] + gradient[..., 1] * gradient[..., 1]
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
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray]:
    """χ′_R = γE∇φ − kφ∇φ + ϖ (eq. eqnewvf), its Jacobian and its time derivative, in one pass.

    Parameters
    ----------
    phi, k, direction
        φ(t, ξ), the gain k_r and γ.
    l, dt_error
        The gain l > 0 of ϖ (eq. eq14) and the error ρ(t, ξ) on ∂φ/∂t (or None).
    points, t
        Points ``(..., 2)`` (validated) and the time.
    jacobian, time
        Whether to compute ∂χ′_R/∂ξ ``(..., 2, 2)`` and ∂χ′_R/∂t ``(..., 2)`` (else None).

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
        vector = guiding_vector(value, gradient, k, direction) + extra
        jac = dvec = None
        if jacobian:
            w_gradient = -dt_gradient - l * gradient
            if dt_error is not None:
                w_gradient = w_gradient + dt_error.gradient(points, t)
            hessian = phi.hessian(points, t)
            jac = guiding_jacobian(value, gradient, hessian, k, direction) + varpi_jacobian(
                gradient, hessian, w, w_gradient
            )
        if time:
            w_dt = -phi.time_second_derivative(points, t) - l * dt
            if dt_error is not None:
                w_dt = w_dt + dt_error.time_derivative(points, t)
            dvec = guiding_time_derivative(value, gradient, dt, dt_gradient, k, direction)
            dvec = dvec + varpi_time_derivative(gradient, w, w_dt, dt_gradient)
    return vector, jac, dvec, singular


def normalize_time_derivative(vectors: np.ndarray, derivatives: np.ndarray) -> np.ndarray:
    """∂χ̂/∂t = (I − χ̂χ̂ᵀ)(∂χ/∂t)/‖χ‖ from χ and ∂χ/∂t ``(..., n)``; 0 where χ = 0."""
    unit, _, singular = normalize(vectors)
    if vectors.shape[-1] == 2:
        norm = np.hypot(vectors[..., 0], vectors[..., 1])
    else:
        norm = np.linalg.norm(vectors, axis=-1)
    safe = np.where(singular, 1.0, norm)
    dot = np.sum(unit * derivatives, axis=-1)
    result = (derivatives - unit * dot[..., None]) / safe[..., None]
    return np.where(singular[..., None], 0.0, result)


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

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ/∂t at points ``(..., 2)``; returns ``(..., 2)`` (zeros for a static φ)."""
        p = _validate.points(points, self.phi.dim)
        phi = self.phi
        return guiding_time_derivative(
            phi.value(p, t),
            phi.gradient(p, t),
            phi.time_derivative(p, t),
            phi.time_gradient(p, t),
            self.k,
            self.direction,
        )


@dataclass(frozen=True)
class MovingReactiveField:
    """The reactive field of a moving obstacle, χ′_R = γE∇φ − kφ∇φ + ϖ (eqs. eqnewvf, eq14).

    ϖ = (−∂φ/∂t + ρ − lφ) ∇φ/‖∇φ‖², ρ the optional error on ∂φ/∂t (Remark "Robustness"). Along it,
    d/dt ½φ² = −k φ²‖∇φ‖² − lφ² + ρφ. Where ∇φ = 0 the field is undefined: the methods raise
    :class:`~gvfield.errors.SingularPointError` there (use :func:`moving_reactive` for the mask).

    Attributes
    ----------
    phi
        φ(t, ξ) (2D).
    k, direction
        The gain k_r > 0 and γ = ±1.
    l
        The gain l > 0 of ϖ.
    dt_error
        ρ(t, ξ), or None.
    """

    phi: ImplicitFunction
    k: float = 1.0
    direction: int = 1
    l: float = 1.0  # noqa: E741 (the paper's name)
    dt_error: ImplicitFunction | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", _validate.positive_float("k", self.k))
        object.__setattr__(self, "direction", _validate.direction("direction", self.direction))
        object.__setattr__(self, "l", _validate.positive_float("l", self.l))

    def _evaluate(self, points: Any, t: float, jacobian: bool, time: bool) -> tuple:
        p = _validate.points(points, self.phi.dim)
        result = moving_reactive(
            self.phi, self.k, self.direction, self.l, self.dt_error, p, t, jacobian=jacobian, time=time
        )
        singular = result[-1]
        if np.any(singular):
            first = p.reshape(-1, p.shape[-1])[np.flatnonzero(singular)[0]]
            raise SingularPointError(
                f"ϖ (a moving obstacle's reactive field) is undefined at {int(singular.sum())} point(s), "
                f"first at {first.tolist()}, where ∇φ = 0"
            )
        return result

    def __call__(self, points: Any, t: float = 0.0) -> np.ndarray:
        """χ′_R at points ``(..., 2)``; returns ``(..., 2)``."""
        return self._evaluate(points, t, False, False)[0]

    def jacobian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ′_R/∂ξ at points ``(..., 2)``; returns ``(..., 2, 2)``."""
        return self._evaluate(points, t, True, False)[1]

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ′_R/∂t at points ``(..., 2)``; returns ``(..., 2)``."""
        return self._evaluate(points, t, False, True)[2]

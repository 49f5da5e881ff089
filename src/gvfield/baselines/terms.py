"""The terms the baselines are built from, at points ``(N, n)``: the obstacles' functions φᵢ, ∇φᵢ, ∇²φᵢ
(from the compiled scalar kernel functions at a single point, NumPy otherwise), their clearances dᵢ, the
path term u_P = χ̂_P and the reactive terms u_Rᵢ = χ̂_Rᵢ.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.composite import CompositeField
from ..model.guiding import curve_jacobian, curve_vector, guiding_jacobian, guiding_vector, normalize

__all__ = [
    "DISTANCES",
    "FD_STEP",
    "Clearance",
    "ObstacleData",
    "PointFunctions",
    "clearance",
    "compiled_functions",
    "obstacle_data",
    "path_term",
    "reactive_term",
]

#: The clearance measures dᵢ of an obstacle (see :func:`clearance`).
DISTANCES = ("level", "first_order")
#: Relative step of the baselines' central differences, in NumPy and in their kernels (in ξ: times
#: max(1, |ξⱼ|); in t: times max(1, |t|)).
FD_STEP = 1e-6


@dataclass(frozen=True)
class ObstacleData:
    """The obstacles' functions at N points: φᵢ ``(N, m)``, ∇φᵢ ``(N, m, n)``, ∇²φᵢ ``(N, m, n, n)`` or
    None, and for moving obstacles ∂φᵢ/∂t ``(N, m)`` and ∂∇φᵢ/∂t ``(N, m, n)`` (zeros when static)."""

    values: np.ndarray
    gradients: np.ndarray
    hessians: np.ndarray | None
    dt: np.ndarray
    dt_gradients: np.ndarray


@dataclass(frozen=True)
class PointFunctions:
    """The compiled scalar functions of one implicit function, for evaluations at one point.

    They are the ``<name>_g``, ``<name>_h`` and ``<name>_t`` functions of the function's
    :class:`~gvfield.kernels.parts.KernelPart` in the composite's kernel module (see docs/architecture.md,
    "Compiled kernels"), called with the part's own numbers at offset 0: about 1 µs a call instead of
    the ~30 µs of a NumPy evaluation at one point.
    """

    gradient: Callable
    hessian: Callable
    time: Callable
    params: np.ndarray

    @classmethod
    def of(cls, module: Any, function: Any) -> PointFunctions | None:
        """The functions of ``function`` in ``module``, or None (no kernel part, or not in the module)."""
        try:
            part = function.kernel_part()
        except (AttributeError, NotImplementedError, TypeError):
            return None
        found = [getattr(module, f"{part.name}{suffix}", None) for suffix in ("_g", "_h", "_t")]
        if any(f is None for f in found):
            return None
        return cls(*found, np.ascontiguousarray(part.params, dtype=float))

    def evaluate(self, x: tuple[float, ...], t: float, hessian: bool, time: bool) -> tuple:
        """(φ, ∇φ ``(n,)``, ∇²φ ``(n, n)`` or None, ∂φ/∂t, ∂∇φ/∂t ``(n,)`` or None) at the point ``x``."""
        n = len(x)
        out = (self.hessian if hessian else self.gradient)(*x, t, self.params, 0)
        hess = None
        if hessian:
            hess = np.empty((n, n))
            rows, cols = np.triu_indices(n)
            hess[rows, cols] = hess[cols, rows] = out[1 + n :]
        dt = dt_gradient = None
        if time:
            rates = self.time(*x, t, self.params, 0)
            dt, dt_gradient = rates[0], np.array(rates[1:])
        return out[0], np.array(out[1 : 1 + n]), hess, dt, dt_gradient


def compiled_functions(composite: CompositeField) -> tuple | None:
    """(the path surfaces' :class:`PointFunctions`, the obstacles'), or None if one is not available."""
    try:
        module = composite.compiled.module
    except Exception:  # no kernels for this structure: the NumPy reference is used
        return None
    surfaces = tuple(PointFunctions.of(module, s) for s in composite.path_field.surfaces)
    obstacles = tuple(PointFunctions.of(module, o.reactive) for o in composite.obstacles)
    if any(f is None for f in (*surfaces, *obstacles)):
        return None
    return surfaces, obstacles


def obstacle_data(
    composite: CompositeField,
    moving: tuple[bool, ...],
    p: np.ndarray,
    t: float,
    hessians: bool,
    needed: Callable[[int, np.ndarray], np.ndarray] | None = None,
    compiled: tuple | None = None,
) -> ObstacleData:
    """φᵢ, ∇φᵢ (and ∇²φᵢ), ∂φᵢ/∂t, ∂∇φᵢ/∂t of every obstacle of ``composite`` at points ``(N, n)``.

    ``moving`` says which obstacles move; ``needed(i, φᵢ)``, if given, is the mask of the points where
    the derivatives of obstacle i are needed: where it holds nowhere they are left 0 (not evaluated).
    ``compiled`` (from :func:`compiled_functions`) is used for a single point.
    """
    count, n = len(p), p.shape[-1]
    m = len(composite.obstacles)
    values, gradients = np.empty((count, m)), np.zeros((count, m, n))
    hess = np.zeros((count, m, n, n)) if hessians else None
    dt, dt_gradients = np.zeros((count, m)), np.zeros((count, m, n))
    if compiled is not None and count == 1:
        x = tuple(float(v) for v in p[0])
        for i, functions in enumerate(compiled[1]):
            value, grad, h, rate, rate_grad = functions.evaluate(x, t, hessians, moving[i])
            values[0, i], gradients[0, i] = value, grad
            if hess is not None:
                hess[0, i] = h
            if moving[i]:
                dt[0, i], dt_gradients[0, i] = rate, rate_grad
        return ObstacleData(values, gradients, hess, dt, dt_gradients)
    for i, obstacle in enumerate(composite.obstacles):
        phi = obstacle.reactive
        values[:, i] = phi.value(p, t)
        if needed is not None and not np.any(needed(i, values[:, i])):
            continue
        gradients[:, i] = phi.gradient(p, t)
        if hess is not None:
            hess[:, i] = phi.hessian(p, t)
        if moving[i]:
            dt[:, i], dt_gradients[:, i] = phi.time_derivative(p, t), phi.time_gradient(p, t)
    return ObstacleData(values, gradients, hess, dt, dt_gradients)


@dataclass(frozen=True)
class Clearance:
    """dᵢ ``(N, m)`` and ∇dᵢ ``(N, m, n)`` of every obstacle (∇dᵢ None when not asked for)."""

    d: np.ndarray
    gradient: np.ndarray | None


def clearance(data: ObstacleData, levels: np.ndarray, kind: str, gradient: bool = True) -> Clearance:
    """The clearance dᵢ of each obstacle from its function, 0 on the repulsive boundary φᵢ = cᵢ.

    - ``"level"``: dᵢ = φᵢ − cᵢ (in the units of φᵢ), ∇dᵢ = ∇φᵢ.
    - ``"first_order"``: dᵢ = (φᵢ − cᵢ)/‖∇φᵢ‖, the first-order (Newton) estimate of the Euclidean
      distance to the repulsive boundary, ∇dᵢ = ∇φᵢ/‖∇φᵢ‖ − (φᵢ − cᵢ) ∇²φᵢ∇φᵢ/‖∇φᵢ‖³ (needs the
      Hessians). Where ∇φᵢ = 0 it is ±∞ (the sign of φᵢ − cᵢ) with ∇dᵢ = 0.
    """
    excess = data.values - levels
    if kind == "level":
        return Clearance(excess, data.gradients if gradient else None)
    norm = np.linalg.norm(data.gradients, axis=-1)
    flat = norm == 0.0
    safe = np.where(flat, 1.0, norm)
    d = np.where(flat, np.where(excess > 0.0, np.inf, -np.inf), excess / safe)
    if not gradient:
        return Clearance(d, None)
    curvature = np.einsum("...ij,...j->...i", data.hessians, data.gradients)
    grad = data.gradients / safe[..., None] - (excess / safe**3)[..., None] * curvature
    return Clearance(d, np.where(flat[..., None], 0.0, grad))


def path_term(
    composite: CompositeField, p: np.ndarray, jacobian: bool, normalized: bool, compiled: tuple | None = None
) -> tuple:
    """u_P = χ̂_P (``normalized``, as in eq. eqcompvf) or χ_P, its Jacobian (or None), and the mask of the
    points where χ̂_P is undefined (critical points of the path's functions, χ_P = 0).

    χ_P = γ₀⊗(∇φ₁, …, ∇φₙ₋₁) − Σⱼkⱼφⱼ∇φⱼ (γ₀E∇φ − k_pφ∇φ in ℝ², eq. eqpvf); ``compiled`` is used for a
    single point."""
    path = composite.path_field
    if compiled is not None and len(p) == 1:
        x = tuple(float(v) for v in p[0])
        parts = [f.evaluate(x, 0.0, jacobian, False) for f in compiled[0]]
        values = np.array([[q[0] for q in parts]])
        gradients = np.array([[q[1] for q in parts]])
        vector = curve_vector(values, gradients, path.k, path.direction)
        jac = None
        if jacobian:
            hessians = np.array([[q[2] for q in parts]])
            jac = curve_jacobian(values, gradients, hessians, path.k, path.direction)
    else:
        vector, jac, _, _ = path.evaluate(p, 0.0, jacobian=jacobian)
    if not normalized:
        return vector, jac, np.zeros(len(p), dtype=bool)
    unit, unit_jac, singular = normalize(vector, jac)
    return unit, unit_jac, singular


def reactive_term(
    composite: CompositeField,
    i: int,
    p: np.ndarray,
    t: float,
    jacobian: bool,
    normalized: bool,
    data: ObstacleData,
    moving: bool,
) -> tuple:
    """u_Rᵢ = χ̂_Rᵢ (``normalized``) or χ_Rᵢ = γᵢ⊗(∇φᵢ, vᵢ…) − k_rᵢφᵢ∇φᵢ (eq. eqrvf; from ``data`` for a
    static obstacle, χ′_Rᵢ of :mod:`gvfield.model.moving` for a moving one), its Jacobian or None, and the
    mask of the points where it is undefined."""
    obstacle = composite.obstacles[i]
    if moving:
        vector, jac, _, bad = obstacle.field.evaluate(p, t, jacobian=jacobian)
    else:
        value, gradient = data.values[:, i], data.gradients[:, i]
        k, direction, v = obstacle.k, obstacle.direction, obstacle.v
        vector = guiding_vector(value, gradient, k, direction, v)
        jac = guiding_jacobian(value, gradient, data.hessians[:, i], k, direction, v) if jacobian else None
        bad = np.zeros(len(p), dtype=bool)
    if not normalized:
        return vector, jac, bad
    unit, unit_jac, zero = normalize(vector, jac)
    return unit, unit_jac, bad | zero

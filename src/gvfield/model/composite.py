"""The composite vector field (paper eqs. ``eqcompvf``, ``eqcompvf_original`` and the Remark after Theorem 1).

    χ_c(ξ) = (∏ᵢ Sᵢ(ξ)) χ̂_P(ξ) + Σᵢ Zᵢ(ξ) χ̂_Rᵢ(ξ)          (normalized, eq. eqcompvf)
    χ_c(ξ) = (∏ᵢ Sᵢ(ξ)) χ_P(ξ) + Σᵢ Zᵢ(ξ) χ_Rᵢ(ξ)            (normalized=False)

with Sᵢ, Zᵢ the zero-in/zero-out functions of obstacle i (:mod:`gvfield.model.blending`). Under Assumption 3
(disjoint reactive areas) this is χ̂_Rᵢ on the closed repulsive area of i, Sᵢχ̂_P + Zᵢχ̂_Rᵢ on its
mixed area and χ̂_P outside every reactive area (eq. eqcompvf_detail).

With moving obstacles (φᵢ depends on t; Remark "Moving obstacles") the field is time-varying and the
reactive field of each moving obstacle is χ′_Rᵢ = χ_Rᵢ + ϖᵢ, ϖᵢ = (−∂φᵢ/∂t + ρᵢ − lᵢφᵢ)∇φᵢ/‖∇φᵢ‖²
(eqs. eqnewvf, eq14). The paper blends the *unnormalized* fields then (eq. eqcompvf_original), which is
the default (``normalized=None`` means False when an obstacle moves, True otherwise); the published run
of Simulation III normalized both, which ``normalized=True`` gives.

Singular points: a normalized field is undefined where the raw field it normalizes vanishes, i.e. at
the critical points of φ (needed wherever ∏Sᵢ > 0) and of φᵢ (needed wherever φᵢ < 0). There
``field(points)`` raises :class:`~gvfield.errors.SingularPointError`; ``on_singular="zero"`` returns 0
and ``on_singular="nan"`` returns NaN at those points instead, and :meth:`CompositeField.singular`
gives the mask. A point where the blend itself vanishes (an equilibrium in a mixed area) is not
singular: the field is 0 there. The term ϖᵢ of a moving obstacle divides by ‖∇φᵢ‖²: the critical
points of φᵢ in its reactive area are singular whether the field is normalized or not.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from functools import cached_property
from typing import Any

import numpy as np

from .. import validation
from ..errors import EvaluationError, ParameterError, SingularPointError
from ..kernels import background
from ..kernels.compiler import FLAG_BAD_INPUT, FLAG_NONFINITE, FLAG_SINGULAR, CompiledField
from .blending import equal_level, zero_in, zero_in_derivative, zero_out
from .composite_arguments import composite_obstacles, composite_path, same_gains
from .curve_path import CurvePath
from .guiding import normalize, normalize_time_derivative
from .implicit import ImplicitFunction, nonfinite_allowed
from .obstacle import Obstacle

__all__ = ["CompositeField", "Region", "Regions"]

_BACKENDS = ("compiled", "numpy", "auto")
_ON_SINGULAR = ("raise", "zero", "nan")


class Region(IntEnum):
    """Where a point lies with respect to the obstacles."""

    OUTSIDE = 0  #: outside every reactive area (φᵢ ≥ 0 for all i): χ_c = χ̂_P
    MIXED = 1  #: in a mixed area cᵢ < φᵢ < 0: χ_c = Sᵢχ̂_P + Zᵢχ̂_Rᵢ
    REPULSIVE = 2  #: in a closed repulsive area φᵢ ≤ cᵢ: χ_c = χ̂_Rᵢ


@dataclass(frozen=True)
class Regions:
    """Per point: the region (a :class:`Region` code) and the obstacle index (−1 when outside).

    If reactive areas overlap (Assumption 3 broken) a point is attributed to the first obstacle in
    which it is deepest: repulsive before mixed, then the lowest index.
    """

    kind: np.ndarray
    obstacle: np.ndarray

    def mask(self, region: Region, obstacle: int | None = None) -> np.ndarray:
        """Boolean mask of the points in ``region`` (of ``obstacle``, if given)."""
        selected = self.kind == region
        return selected if obstacle is None else selected & (self.obstacle == obstacle)


@dataclass(frozen=True)
class CompositeField:
    """The composite vector field of a path and obstacles (paper eq. eqcompvf).

    Parameters
    ----------
    path
        The desired path: in ℝ², φ with the path φ = 0 (an implicit function or a formula string); in
        ℝⁿ (also in ℝ²), a :class:`~gvfield.model.curve_path.CurvePath` φ₁ = … = φₙ₋₁ = 0 with its own gains
        and direction.
    obstacles
        The obstacles (reactive boundary φᵢ = 0, repulsive boundary φᵢ = cᵢ, gain, direction; in ℝⁿ
        the vectors vⱼ of the reactive field).
    k
        The path gain k_p > 0 (default 1). For a CurvePath leave it None: its gains are used (after
        construction ``k`` is then the CurvePath's tuple of gains).
    direction
        γ₀ = ±1, the direction of travel along the path (default +1). For a CurvePath leave it None.
    l1, l2
        The rates of the zero-in/zero-out functions (> 0).
    normalized
        True: eq. eqcompvf (unit fields blended); False: the unnormalized variant of the Remark after
        Theorem 1 and eq. eqcompvf_original. None (the default): False when an obstacle moves (as the
        paper's Remark "Moving obstacles" prescribes), True otherwise. After construction it is a bool.

    Examples
    --------
    >>> from gvfield import circle, ellipse
    >>> field = CompositeField(circle((0, 0), 2), [Obstacle(ellipse((0, -2), (1, 0.5)), c=-0.72)])
    >>> field([[2.0, 0.0]], backend="numpy")
    array([[0., 1.]])
    """

    path: ImplicitFunction
    obstacles: tuple[Obstacle, ...] = ()
    k: float | tuple[float, ...] | None = None
    direction: int | None = None
    l1: float = 0.1
    l2: float = 0.1
    normalized: bool | None = None

    def __post_init__(self) -> None:
        path = composite_path(self.path)
        object.__setattr__(self, "path", path)
        self._resolve_gains(path)
        obstacles = composite_obstacles(self.obstacles, path.dim)
        object.__setattr__(self, "obstacles", obstacles)
        for name in ("l1", "l2"):
            object.__setattr__(self, name, validation.positive_float(name, getattr(self, name)))
        if self.normalized is None:
            object.__setattr__(self, "normalized", not any(o.moving for o in obstacles))
        elif not isinstance(self.normalized, bool):
            rule = "True or False (or None: False when an obstacle moves, True otherwise)"
            raise ParameterError("normalized", rule, self.normalized)

    def _resolve_gains(self, path: ImplicitFunction | CurvePath) -> None:
        if isinstance(path, CurvePath):
            own = {"k": path.k, "direction": (float(path.direction),)}
            for name, numbers in own.items():
                given = getattr(self, name)
                if given is not None and not same_gains(given, numbers):
                    rule = f"None (the CurvePath path carries its own {name}: {getattr(path, name)})"
                    raise ParameterError(name, rule, given)
            object.__setattr__(self, "k", path.k)
            object.__setattr__(self, "direction", path.direction)
            return
        object.__setattr__(self, "k", validation.positive_float("k", 1.0 if self.k is None else self.k))
        direction = 1 if self.direction is None else self.direction
        object.__setattr__(self, "direction", validation.direction("direction", direction))

    # -- structure -------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """The dimension of the space."""
        return self.path.dim

    @property
    def moving(self) -> bool:
        """Whether an obstacle moves (φᵢ depends on t), so that χ_c depends on t."""
        return any(o.moving for o in self.obstacles)

    @cached_property
    def path_field(self) -> CurvePath:
        """The path-following field χ_P = γ₀⊗(∇φ₁, …, ∇φₙ₋₁) − Σ kᵢφᵢ∇φᵢ (γ₀E∇φ − k_pφ∇φ in ℝ², eq. eqpvf)."""
        if isinstance(self.path, CurvePath):
            return self.path
        return CurvePath((self.path,), self.k, self.direction)

    def path_error(self, points: Any) -> np.ndarray:
        """The path error at points ``(..., n)``: ‖(φ₁, …, φₙ₋₁)‖ (|φ| in ℝ²); returns ``(...)``."""
        return self.path_field.error(points)

    @property
    def equal_levels(self) -> tuple[float, ...]:
        """Per obstacle, the level l₂cᵢ/(l₁ + l₂) of φᵢ on which Sᵢ = Zᵢ (the set 𝓔ᵢ)."""
        return tuple(equal_level(o.c, self.l1, self.l2) for o in self.obstacles)

    @cached_property
    def compiled(self) -> CompiledField:
        """The compiled kernels (generated, or loaded from the cache, on first use)."""
        return CompiledField(self)

    # -- evaluation ------------------------------------------------------------------------
    def __call__(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "compiled"
    ) -> np.ndarray:
        """χ_c at points of shape ``(..., n)``; returns ``(..., n)``.

        ``on_singular`` says what to do at singular points (``"raise"``, ``"zero"``, ``"nan"``);
        ``backend`` is ``"compiled"`` (numba), ``"numpy"`` (the reference) or ``"auto"``: the compiled
        kernels once they are ready, compiled in a background thread that the first call starts, and the
        NumPy reference until then (:mod:`gvfield.kernels.background`; the same for :meth:`jacobian`,
        :meth:`value_and_jacobian` and :meth:`time_derivative`, each mode compiled on its own).
        """
        values, _, _, flags = self._evaluate(points, t, backend, "field")
        return self._finish(values, flags, on_singular, points)

    def jacobian(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "compiled"
    ) -> np.ndarray:
        """The exact Jacobian ∂χ_c/∂ξ at points ``(..., n)``; returns ``(..., n, n)``.

        J_c = P Ĵ_P + χ̂_P ∇Pᵀ + Σᵢ (Zᵢ Ĵ_Rᵢ − χ̂_Rᵢ Sᵢ′ ∇φᵢᵀ), with P = ∏Sᵢ, ∇P = Σᵢ (∏_{j≠i} Sⱼ) Sᵢ′ ∇φᵢ
        and Ĵ = (I − χ̂χ̂ᵀ) J/‖χ‖ for a normalized field. For a moving obstacle J_Rᵢ includes ∂ϖᵢ/∂ξ
        (which needs ∂∇φᵢ/∂t, ∇²φᵢ and ∇ρᵢ).
        """
        _, jac, _, flags = self._evaluate(points, t, backend, "jacobian")
        return self._finish(jac, flags, on_singular, points)

    def value_and_jacobian(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "compiled"
    ) -> tuple[np.ndarray, np.ndarray]:
        """χ_c and ∂χ_c/∂ξ in one pass; shapes ``(..., n)`` and ``(..., n, n)``."""
        values, jac, _, flags = self._evaluate(points, t, backend, "jacobian")
        finish = self._finish
        return finish(values, flags, on_singular, points), finish(jac, flags, on_singular, points)

    def time_derivative(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "compiled"
    ) -> np.ndarray:
        """The exact partial time derivative ∂χ_c/∂t at points ``(..., n)``; returns ``(..., n)``.

        ∂χ_c/∂t = (∂P/∂t) χ̂_P + Σᵢ (Zᵢ ∂χ̂_Rᵢ/∂t − χ̂_Rᵢ Sᵢ′ ∂φᵢ/∂t), with ∂P/∂t = Σᵢ (∏_{j≠i} Sⱼ) Sᵢ′
        ∂φᵢ/∂t, ∂χ̂/∂t = (I − χ̂χ̂ᵀ)(∂χ/∂t)/‖χ‖ for a normalized field, and ∂χ′_Rᵢ/∂t (which needs
        ∂²φᵢ/∂t² and ∂ρᵢ/∂t) for a moving obstacle. Zero for a static field. With ∂χ_c/∂ξ it gives
        the derivative along a trajectory, χ̇_c = (∂χ_c/∂ξ) ξ̇ + ∂χ_c/∂t (see :meth:`derivatives_at`).
        The evaluation computes the Jacobian too, so a point where it is not finite is an error here.
        """
        _, _, dt, flags = self._evaluate(points, t, backend, "derivatives")
        return self._finish(dt, flags, on_singular, points)

    def at(self, point: Any, t: float = 0.0) -> np.ndarray:
        """χ_c at one point (fast path for controllers); returns shape ``(n,)``.

        Raises :class:`SingularPointError` at a singular point.
        """
        *out, flag = self.compiled.point_field(
            *validation.point_scalars(point, t, self.dim), self.compiled.params
        )
        if flag:
            self._finish(np.array(out), np.array(flag), "raise", np.asarray(point, dtype=float))
        return np.array(out)

    def derivatives_at(self, point: Any, t: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """χ_c, ∂χ_c/∂ξ and ∂χ_c/∂t at one point, in one compiled call (for controllers).

        Returns arrays of shapes ``(n,)``, ``(n, n)`` and ``(n,)``; raises
        :class:`SingularPointError` at a singular point.
        """
        n = self.dim
        *out, flag = self.compiled.point_derivatives(
            *validation.point_scalars(point, t, self.dim), self.compiled.params
        )
        if flag:
            self._finish(np.array(out[:n]), np.array(flag), "raise", np.asarray(point, dtype=float))
        return np.array(out[:n]), np.array(out[n : n + n * n]).reshape(n, n), np.array(out[n + n * n :])

    def singular(self, points: Any, t: float = 0.0) -> np.ndarray:
        """Mask ``(...)`` of the points where χ_c is undefined: a normalized field that χ_c needs vanishes, or
        ∇φᵢ = 0 in the reactive area of a moving obstacle (where ϖᵢ is undefined)."""
        _, _, _, flags = self._evaluate(points, t, "compiled", "field")
        if np.any(flags & FLAG_BAD_INPUT):
            validation.raise_not_finite(np.asarray(points, dtype=float), (flags & FLAG_BAD_INPUT) != 0)
        return (flags & FLAG_SINGULAR) != 0

    def regions(self, points: Any, t: float = 0.0) -> Regions:
        """Which area each point ``(..., n)`` lies in (repulsive, mixed, outside) and of which obstacle."""
        p = validation.points(points, self.dim)
        kind = np.zeros(p.shape[:-1], dtype=np.int8)
        which = np.full(p.shape[:-1], -1, dtype=np.int64)
        for region in (Region.REPULSIVE, Region.MIXED):
            for i, obstacle in enumerate(self.obstacles):
                value = obstacle.reactive.value(p, t)
                inside = value <= obstacle.c if region is Region.REPULSIVE else value < 0.0
                new = inside & (kind == Region.OUTSIDE)
                kind[new], which[new] = region, i
        return Regions(kind, which)

    def _evaluate(self, points: Any, t: float, backend: str, mode: str) -> tuple:
        """(values, Jacobians or None, time derivatives or None, flags); ``mode`` is ``"field"``,
        ``"jacobian"`` or ``"derivatives"`` (all three)."""
        if validation.choice("backend", backend, _BACKENDS) == "auto":
            backend = "compiled" if background.ready(self, mode, lambda: self._warm(mode)) else "numpy"
        p = validation.points(points, self.dim, finite=backend == "numpy")
        time = validation.finite_float("t", t)
        if backend == "numpy":
            with nonfinite_allowed():  # the reference applies the policy of _finish, as the kernels' flags
                return self._reference(p, time, mode != "field", mode == "derivatives")
        flat = np.ascontiguousarray(p.reshape(-1, self.dim))
        shape, n = p.shape[:-1], self.dim
        if mode == "field":
            values, flags = self.compiled.field(flat, time)
            return values.reshape(p.shape), None, None, flags.reshape(shape)
        if mode == "jacobian":
            values, jac, flags = self.compiled.jacobian(flat, time)
            return values.reshape(p.shape), jac.reshape(*shape, n, n), None, flags.reshape(shape)
        values, jac, dt, flags = self.compiled.derivatives(flat, time)
        return values.reshape(p.shape), jac.reshape(*shape, n, n), dt.reshape(p.shape), flags.reshape(shape)

    def _warm(self, mode: str) -> None:
        """Build the compiled kernels and compile (or load) the loop of ``mode``: one point, at t = 0."""
        self._evaluate(np.zeros((1, self.dim)), 0.0, "compiled", mode)

    def _reference(self, p: np.ndarray, t: float, jacobian: bool, time: bool = False) -> tuple:
        """The NumPy reference evaluation of χ_c (and ∂χ_c/∂ξ, ∂χ_c/∂t), over all obstacles."""
        shape, n = p.shape[:-1], self.dim
        product, grad_product, dt_product = np.ones(shape), np.zeros((*shape, n)), np.zeros(shape)
        total, total_jac, total_dt = np.zeros((*shape, n)), np.zeros((*shape, n, n)), np.zeros((*shape, n))
        singular = np.zeros(shape, dtype=bool)
        for obstacle in self.obstacles:
            value = obstacle.reactive.value(p, t)
            active = value < 0.0
            s, z = (
                zero_in(value, obstacle.c, self.l1, self.l2),
                zero_out(value, obstacle.c, self.l1, self.l2),
            )
            ds = zero_in_derivative(value, obstacle.c, self.l1, self.l2)
            unit, unit_jac, unit_dt, bad = self._reactive(obstacle, p, t, jacobian, time)
            singular |= bad & active
            unit = np.where(active[..., None], unit, 0.0)
            grad = obstacle.reactive.gradient(p, t)
            total += z[..., None] * unit
            if jacobian:
                unit_jac = np.where(active[..., None, None], unit_jac, 0.0)
                total_jac += (
                    z[..., None, None] * unit_jac - unit[..., :, None] * (ds[..., None] * grad)[..., None, :]
                )
                grad_product = grad_product * s[..., None] + (product * ds)[..., None] * grad
            if time and obstacle.moving:
                # ∂Zᵢ/∂t = −Sᵢ′ ∂φᵢ/∂t, and ∂∏S/∂t by the product rule
                rate = obstacle.reactive.time_derivative(p, t)
                unit_dt = np.where(active[..., None], unit_dt, 0.0)
                total_dt += z[..., None] * unit_dt - unit * (ds * rate)[..., None]
                dt_product = dt_product * s + product * ds * rate
            elif time:
                dt_product = dt_product * s
            product = product * s
        unit, unit_jac, _, bad = self._unit(self.path_field, p, t, jacobian, False)
        needed = product > 0.0
        singular |= bad & needed
        unit = np.where(needed[..., None], unit, 0.0)
        values = product[..., None] * unit + total
        jac = dt = None
        if jacobian:
            unit_jac = np.where(needed[..., None, None], unit_jac, 0.0)
            jac = (
                product[..., None, None] * unit_jac
                + unit[..., :, None] * grad_product[..., None, :]
                + total_jac
            )
        if time:  # the path is static: only ∂∏S/∂t contributes to its term
            dt = dt_product[..., None] * unit + total_dt
        flags = np.where(singular, FLAG_SINGULAR, 0)
        finite = np.all(np.isfinite(values), axis=-1)
        if jac is not None:
            finite &= np.all(np.isfinite(jac), axis=(-2, -1))
        if dt is not None:
            finite &= np.all(np.isfinite(dt), axis=-1)
        return values, jac, dt, flags | np.where(finite, 0, FLAG_NONFINITE)

    def _reactive(self, obstacle: Obstacle, p: np.ndarray, t: float, jacobian: bool, time: bool) -> tuple:
        """(χ_R or χ̂_R, its Jacobian or None, its time derivative or None, singular mask) of an obstacle.

        A static obstacle's time derivative is 0 (returned as None: the caller skips it).
        """
        return self._unit(obstacle.field, p, t, jacobian, time and obstacle.moving)

    def _unit(self, field: Any, p: np.ndarray, t: float, jacobian: bool, time: bool) -> tuple:
        """(χ or χ̂, its Jacobian or None, its time derivative or None, singular mask) of one field."""
        vector, jac, dt, bad = field.evaluate(p, t, jacobian=jacobian, time=time)
        if not self.normalized:
            return vector, jac, dt, bad
        with np.errstate(all="ignore"):
            unit_dt = normalize_time_derivative(vector, dt) if time else None
            unit, unit_jac, zero = normalize(vector, jac)
        return unit, unit_jac, unit_dt, bad | zero

    def _finish(self, values: np.ndarray, flags: np.ndarray, on_singular: str, points: Any) -> np.ndarray:
        return _finish(values, flags, on_singular, points, moving=self.moving)


def _finish(
    values: np.ndarray, flags: np.ndarray, on_singular: str, points: Any, moving: bool = False
) -> np.ndarray:
    """Apply the ``on_singular`` policy; raise on non-finite results."""
    validation.choice("on_singular", on_singular, _ON_SINGULAR)
    flags = np.asarray(flags)
    if not flags.any():
        return values
    p = np.asarray(points, dtype=float)
    if np.any(flags & FLAG_BAD_INPUT):
        validation.raise_not_finite(p, (flags & FLAG_BAD_INPUT) != 0)
    nonfinite = (flags & FLAG_NONFINITE) != 0
    singular = (flags & FLAG_SINGULAR) != 0
    nonfinite &= ~singular
    if np.any(nonfinite):
        first = p.reshape(-1, p.shape[-1])[np.flatnonzero(nonfinite)[0]]
        raise EvaluationError(
            f"the field is not finite at {int(nonfinite.sum())} point(s), first at {first.tolist()}: "
            "a formula is evaluated outside its domain (log or sqrt of a negative number?) or overflows"
        )
    if not np.any(singular):
        return values
    if on_singular == "raise" and moving:
        first = p.reshape(-1, p.shape[-1])[np.flatnonzero(singular)[0]]
        raise SingularPointError(
            f"the field is undefined at {int(singular.sum())} point(s), first at {first.tolist()}, where "
            "the gradient of the path's or an obstacle's function vanishes (a critical point: the term ϖ "
            "of a moving obstacle divides by ‖∇φᵢ‖², a normalized field by its norm); pass "
            "on_singular='zero' or 'nan' to get 0 or NaN there"
        )
    if on_singular == "raise":
        first = p.reshape(-1, p.shape[-1])[np.flatnonzero(singular)[0]]
        raise SingularPointError(
            f"the normalized field is undefined at {int(singular.sum())} point(s), first at "
            f"{first.tolist()}, where the gradient of the path's or an obstacle's function vanishes "
            "(a critical point); pass on_singular='zero' or 'nan' to get 0 or NaN there, or use "
            "normalized=False"
        )
    values[singular] = 0.0 if on_singular == "zero" else np.nan  # values is a fresh array: fill in place
    return values

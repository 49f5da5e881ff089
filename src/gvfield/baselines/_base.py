"""What the three baselines share: the wrapped composite field, the one-mode HybridField protocol, the
path and reactive terms, the obstacles' functions and clearances, the output's speed, central differences.

A baseline evaluates, at points ξ of shape ``(N, n)``, a *raw* field v(ξ) (its formula, from the unit
fields χ̂_P, χ̂_Rᵢ when ``normalized``) with the mask of the points where an obstacle contributes; the
output is v scaled by ``speed`` (:data:`SPEEDS`). Where no obstacle contributes, v is the path term u_P
itself and the output is u_P without another rounding: far from every obstacle every baseline *is* the
(normalized) path-following field.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from .. import _validate
from ..composite import CompositeField
from ..errors import EvaluationError, ParameterError, SingularPointError
from ..fields import curve_jacobian, curve_vector, guiding_jacobian, guiding_vector, normalize, vector_norm
from ..hybrid import COMPOSITE, Guard, Mode

__all__ = [
    "DISTANCES",
    "SPEEDS",
    "Baseline",
    "Clearance",
    "ObstacleData",
    "PointFunctions",
    "clearance",
    "compiled_functions",
    "obstacle_data",
    "scale_speed",
]

#: The clearance measures dᵢ of an obstacle (see :func:`clearance`).
DISTANCES = ("level", "first_order")
#: How the raw field v becomes the velocity command (see :func:`scale_speed`).
SPEEDS = ("saturate", "unit", "raw")
_ON_SINGULAR = ("raise", "zero", "nan")
#: Relative step of the central differences (in ξ: times max(1, |ξⱼ|); in t: times max(1, |t|)).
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
    :class:`~gvfield.codegen.KernelPart` in the composite's kernel module (see docs/architecture.md,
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
    static obstacle, χ′_Rᵢ of :mod:`gvfield.moving` for a moving one), its Jacobian or None, and the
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


def scale_speed(vectors: np.ndarray, jacobians: np.ndarray | None, speed: str) -> tuple:
    """The velocity command from the raw field v ``(N, n)`` (and its Jacobian ``(N, n, n)`` or None).

    - ``"saturate"``: v min(1, 1/‖v‖) — speed ≤ 1, = 1 wherever ‖v‖ ≥ 1; continuous, so a zero of v stays
      an equilibrium (a trajectory stalls there); Jacobian (I − v̂v̂ᵀ)J/‖v‖ where ‖v‖ > 1, else J.
    - ``"unit"``: v/‖v‖ — unit speed; undefined where v = 0 (a constant-speed robot cannot stop: near a
      stable zero of v a single integrator chatters), Jacobian (I − v̂v̂ᵀ)J/‖v‖.
    - ``"raw"``: v.

    Returns (command, its Jacobian or None, mask of the points where the command is undefined).
    """
    if speed == "raw":
        return vectors, jacobians, np.zeros(len(vectors), dtype=bool)
    unit, unit_jac, zero = normalize(vectors, jacobians)
    if speed == "unit":
        return unit, unit_jac, zero
    fast = vector_norm(vectors) > 1.0
    values = np.where(fast[:, None], unit, vectors)
    jac = None if jacobians is None else np.where(fast[:, None, None], unit_jac, jacobians)
    return values, jac, np.zeros(len(vectors), dtype=bool)


def positive(name: str, value: Any) -> float:
    """A parameter that must be a finite number > 0."""
    return _validate.positive_float(name, value)


@dataclass(frozen=True)
class Baseline:
    """The common part of the baselines: a :class:`~gvfield.composite.CompositeField` wrapped, and the
    :class:`~gvfield.hybrid.HybridField` protocol with the one mode ``Mode(1)`` and no guards.

    Subclasses define ``normalized`` (whether the path and reactive terms are the unit fields χ̂_P,
    χ̂_Rᵢ), ``speed`` (one of :data:`SPEEDS`) and :meth:`_raw`, the raw field v at validated points
    ``(N, n)``.
    """

    composite: CompositeField = field(repr=False)

    #: A small grid of parameter values for fair tuning (the Cartesian product, :meth:`settings`).
    PARAMETER_GRID: ClassVar[dict[str, tuple]] = {}

    def _check_common(self) -> None:
        if not isinstance(self.composite, CompositeField):
            raise ParameterError("composite", "a CompositeField", type(self.composite).__name__)
        if not isinstance(self.normalized, bool):
            raise ParameterError("normalized", "True or False", self.normalized)
        _validate.choice("speed", self.speed, SPEEDS)

    @property
    def _analytic_jacobian(self) -> bool:
        """Whether :meth:`_raw` gives the Jacobian (else a central difference of the output is used)."""
        return True

    @classmethod
    def settings(cls) -> tuple[dict[str, Any], ...]:
        """Every combination of :attr:`PARAMETER_GRID` as keyword dictionaries (first parameter slowest)."""
        combos: list[dict[str, Any]] = [{}]
        for name, values in cls.PARAMETER_GRID.items():
            combos = [{**combo, name: value} for combo in combos for value in values]
        return tuple(combos)

    # -- what the wrapped composite gives ----------------------------------------------------
    @property
    def dim(self) -> int:
        """The dimension n of the space."""
        return self.composite.dim

    @cached_property
    def moving_obstacles(self) -> tuple[bool, ...]:
        """Per obstacle, whether it moves (φᵢ depends on t)."""
        return tuple(o.moving for o in self.composite.obstacles)

    @cached_property
    def _compiled(self) -> tuple | None:
        """The compiled point functions of the path's and the obstacles' functions (None: NumPy only)."""
        return compiled_functions(self.composite)

    def _point_compiled(self, p: np.ndarray) -> tuple | None:
        """The compiled functions when ``p`` is one point (a simulation's call), else None."""
        return self._compiled if len(p) == 1 else None

    @property
    def moving(self) -> bool:
        """Whether an obstacle moves (the field then depends on t)."""
        return any(self.moving_obstacles)

    def regions(self, points: Any, t: float = 0.0) -> Any:
        """The composite's regions of the points (:meth:`CompositeField.regions`)."""
        return self.composite.regions(points, t)

    def path_error(self, points: Any) -> np.ndarray:
        """The path error ‖(φ₁, …, φₙ₋₁)‖ (|φ| in ℝ²) at points ``(..., n)``."""
        return self.composite.path_error(points)

    # -- vectorized evaluation ---------------------------------------------------------------
    def __call__(self, points: Any, t: float = 0.0, *, on_singular: str = "raise") -> np.ndarray:
        """The baseline's field at points ``(..., n)``; returns ``(..., n)``.

        ``on_singular`` (``"raise"``, ``"zero"``, ``"nan"``): what to give where the field is undefined
        (a normalized field whose raw field vanishes there).
        """
        p, time = self._points(points, t)
        values, _, singular = self._evaluate(p.reshape(-1, self.dim), time, jacobian=False)
        return self._finish(values, singular, on_singular, p).reshape(p.shape)

    def value_and_jacobian(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise"
    ) -> tuple[np.ndarray, np.ndarray]:
        """The field ``(..., n)`` and its Jacobian ∂χ/∂ξ ``(..., n, n)`` at points ``(..., n)``."""
        p, time = self._points(points, t)
        values, jac, singular = self._evaluate(p.reshape(-1, self.dim), time, jacobian=True)
        n = self.dim
        values = self._finish(values, singular, on_singular, p).reshape(p.shape)
        jac = self._finish(jac, singular, on_singular, p).reshape(*p.shape[:-1], n, n)
        return values, jac

    def time_derivative_at(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂χ/∂t at points ``(..., n)``: zeros for static obstacles, else the central difference
        (χ(t + h) − χ(t − h))/2h with h = 10⁻⁶ max(1, |t|)."""
        p, time = self._points(points, t)
        if not self.moving:
            return np.zeros(p.shape)
        h = FD_STEP * max(1.0, abs(time))
        return (self(p, time + h) - self(p, time - h)) / (2.0 * h)

    # -- the HybridField protocol (one point, shape (n,)) ------------------------------------
    def initial_mode(self, t: float, x: np.ndarray) -> Mode:
        """Mode(1): a baseline has one mode."""
        return COMPOSITE

    def guards(self, mode: Mode) -> tuple[Guard, ...]:
        """No transitions."""
        self._mode(mode)
        return ()

    def vector(self, mode: Mode, t: float, x: np.ndarray) -> np.ndarray:
        """The field at one point ``(n,)``; :class:`SingularPointError` where it is undefined."""
        self._mode(mode)
        return self(x, t)

    def jacobian(self, mode: Mode, t: float, x: np.ndarray) -> np.ndarray:
        """∂χ/∂ξ at one point, ``(n, n)``."""
        self._mode(mode)
        return self.value_and_jacobian(x, t)[1]

    def time_derivative(self, mode: Mode, t: float, x: np.ndarray) -> np.ndarray:
        """∂χ/∂t at one point, ``(n,)`` (see :meth:`time_derivative_at`)."""
        self._mode(mode)
        return self.time_derivative_at(x, t)

    def derivatives(self, mode: Mode, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(χ, ∂χ/∂ξ, ∂χ/∂t) at one point (what a unicycle needs), one evaluation for the first two."""
        self._mode(mode)
        vector, jac = self.value_and_jacobian(x, t)
        return vector, jac, self.time_derivative_at(x, t)

    # -- internals ---------------------------------------------------------------------------
    def _raw(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        """(v ``(N, n)``, ∂v/∂ξ or None, mask of points where an obstacle contributes, mask of points
        where a term v needs is undefined, u_P, ∂u_P/∂ξ or None)."""
        raise NotImplementedError

    def _evaluate(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        """(output, Jacobian or None, singular mask) at validated points ``(N, n)``."""
        analytic = jacobian and self._analytic_jacobian
        with np.errstate(all="ignore"):
            raw, raw_jac, active, singular, u_path, path_jac = self._raw(p, t, analytic)
            values, jac, zero = scale_speed(raw, raw_jac, self.speed)
            singular = singular | zero
            if self.normalized:  # far from the obstacles: χ̂_P as it is, no second rounding
                values = np.where(active[:, None], values, u_path)
                if jac is not None:
                    jac = np.where(active[:, None, None], jac, path_jac)
        if jacobian and not analytic:
            jac = self._central_jacobian(p, t)
        return values, jac, singular

    def _central_jacobian(self, p: np.ndarray, t: float) -> np.ndarray:
        """∂χ/∂ξⱼ ≈ (χ(ξ + hⱼeⱼ) − χ(ξ − hⱼeⱼ))/2hⱼ, hⱼ = 10⁻⁶ max(1, |ξⱼ|): error O(hⱼ²) from the third
        derivatives plus round-off of about 10⁻¹⁰ relative."""
        n = self.dim
        columns = []
        for j in range(n):
            step = np.zeros_like(p)
            step[:, j] = FD_STEP * np.maximum(1.0, np.abs(p[:, j]))
            plus = self._evaluate(p + step, t, jacobian=False)
            minus = self._evaluate(p - step, t, jacobian=False)
            columns.append((plus[0] - minus[0]) / (2.0 * step[:, j : j + 1]))
        return np.stack(columns, axis=-1)

    def _points(self, points: Any, t: float) -> tuple[np.ndarray, float]:
        return _validate.points(points, self.dim), _validate.finite_float("t", t)

    def _mode(self, mode: Mode) -> None:
        if mode != COMPOSITE:
            raise ParameterError("mode", "Mode(1), the one mode of a baseline", mode)

    def _finish(self, values: np.ndarray, singular: np.ndarray, on_singular: str, points: Any) -> np.ndarray:
        """Apply the ``on_singular`` policy; raise :class:`EvaluationError` on a non-finite result."""
        _validate.choice("on_singular", on_singular, _ON_SINGULAR)
        flat = np.asarray(points, dtype=float).reshape(-1, self.dim)
        finite = np.all(np.isfinite(values.reshape(len(flat), -1)), axis=-1)
        bad = ~finite & ~singular
        if np.any(bad):
            raise EvaluationError(
                f"{type(self).__name__} is not finite at {int(bad.sum())} point(s), first at "
                f"{flat[np.flatnonzero(bad)[0]].tolist()}: a formula is evaluated outside its domain or "
                "overflows"
            )
        if not np.any(singular):
            return values
        if on_singular == "raise":
            raise SingularPointError(
                f"{type(self).__name__} is undefined at {int(singular.sum())} point(s), first at "
                f"{flat[np.flatnonzero(singular)[0]].tolist()}: a normalized field vanishes there (a "
                "critical point of the path's or an obstacle's function, or, with speed='unit', a zero of "
                "the baseline's raw field — a deadlock); pass on_singular='zero' or 'nan', "
                "speed='saturate' or normalized=False"
            )
        values = np.array(values)
        values[singular] = 0.0 if on_singular == "zero" else np.nan
        return values

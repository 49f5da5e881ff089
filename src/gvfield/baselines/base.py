"""What the three baselines share: the wrapped composite field, the one-mode HybridField protocol, the
output's speed, central differences (the terms they are built from are in :mod:`.terms`, their compiled
kernels are assembled by :mod:`.kernels`).

A baseline evaluates, at points ξ of shape ``(N, n)``, a *raw* field v(ξ) (its formula, from the unit
fields χ̂_P, χ̂_Rᵢ when ``normalized``) with the mask of the points where an obstacle contributes; the
output is v scaled by ``speed`` (:data:`SPEEDS`). Where no obstacle contributes, v is the path term u_P
itself and the output is u_P without another rounding: far from every obstacle every baseline *is* the
(normalized) path-following field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from .. import validation
from ..errors import EvaluationError, ParameterError, SingularPointError
from ..kernels.compiler import FLAG_NONFINITE, FLAG_SINGULAR, CompiledField
from ..model.composite import CompositeField
from ..model.guiding import normalize, vector_norm
from ..model.hybrid import COMPOSITE, Guard, Mode
from .kernels import compiled_baseline
from .terms import FD_STEP, compiled_functions

__all__ = ["SPEEDS", "Baseline", "positive", "scale_speed"]

#: How the raw field v becomes the velocity command (see :func:`scale_speed`).
SPEEDS = ("saturate", "unit", "raw")
_ON_SINGULAR = ("raise", "zero", "nan")
_BACKENDS = ("numpy", "compiled")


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


def _choose_backend(backend: str) -> bool:
    """Whether ``backend`` (``"numpy"`` or ``"compiled"``) is the compiled one."""
    return validation.choice("backend", backend, _BACKENDS) == "compiled"


def positive(name: str, value: Any) -> float:
    """A parameter that must be a finite number > 0."""
    return validation.positive_float(name, value)


@dataclass(frozen=True)
class Baseline:
    """The common part of the baselines: a :class:`~gvfield.model.composite.CompositeField` wrapped, and the
    :class:`~gvfield.model.hybrid.HybridField` protocol with the one mode ``Mode(1)`` and no guards.

    Subclasses define ``normalized`` (whether the path and reactive terms are the unit fields χ̂_P,
    χ̂_Rᵢ), ``speed`` (one of :data:`SPEEDS`) and :meth:`_raw`, the raw field v at validated points
    ``(N, n)``; for the compiled backend also ``kernel_lines`` and ``kernel_numbers``, the same formula
    as generated source (:class:`~gvfield.baselines.kernels.KernelBaseline`).
    """

    composite: CompositeField = field(repr=False)

    #: A small grid of parameter values for fair tuning (the Cartesian product, :meth:`settings`).
    PARAMETER_GRID: ClassVar[dict[str, tuple]] = {}

    def _check_common(self) -> None:
        if not isinstance(self.composite, CompositeField):
            raise ParameterError("composite", "a CompositeField", type(self.composite).__name__)
        if not isinstance(self.normalized, bool):
            raise ParameterError("normalized", "True or False", self.normalized)
        validation.choice("speed", self.speed, SPEEDS)

    @property
    def analytic_jacobian(self) -> bool:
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
    def compiled(self) -> CompiledField:
        """The baseline's compiled kernels (:mod:`gvfield.baselines.kernels`; generated, or loaded from the
        cache, on first use): ``point_field``, ``point_jacobian``, ``point_derivatives`` and the loops over
        points, with a composite field's signatures (what ``simulate_batch`` and ``Controller`` run)."""
        return compiled_baseline(self)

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
    def __call__(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "numpy"
    ) -> np.ndarray:
        """The baseline's field at points ``(..., n)``; returns ``(..., n)``.

        ``on_singular`` (``"raise"``, ``"zero"``, ``"nan"``): what to give where the field is undefined
        (a normalized field whose raw field vanishes there). ``backend``: ``"numpy"`` (the reference,
        default) or ``"compiled"`` (the generated kernels of :attr:`compiled`, equal to rounding).
        """
        p, time = self._points(points, t)
        evaluate = self._evaluate_compiled if _choose_backend(backend) else self._evaluate
        values, _, singular = evaluate(p.reshape(-1, self.dim), time, jacobian=False)
        return self._finish(values, singular, on_singular, p).reshape(p.shape)

    def value_and_jacobian(
        self, points: Any, t: float = 0.0, *, on_singular: str = "raise", backend: str = "numpy"
    ) -> tuple[np.ndarray, np.ndarray]:
        """The field ``(..., n)`` and its Jacobian ∂χ/∂ξ ``(..., n, n)`` at points ``(..., n)`` (``backend``
        as for :meth:`__call__`)."""
        p, time = self._points(points, t)
        evaluate = self._evaluate_compiled if _choose_backend(backend) else self._evaluate
        values, jac, singular = evaluate(p.reshape(-1, self.dim), time, jacobian=True)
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
    def initial_mode(self, x: np.ndarray, t: float) -> Mode:
        """Mode(1): a baseline has one mode."""
        return COMPOSITE

    def guards(self, mode: Mode) -> tuple[Guard, ...]:
        """No transitions."""
        self._mode(mode)
        return ()

    def vector(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """The field at one point ``(n,)``; :class:`SingularPointError` where it is undefined."""
        self._mode(mode)
        return self(x, t)

    def jacobian(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """∂χ/∂ξ at one point, ``(n, n)``."""
        self._mode(mode)
        return self.value_and_jacobian(x, t)[1]

    def time_derivative(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """∂χ/∂t at one point, ``(n,)`` (see :meth:`time_derivative_at`)."""
        self._mode(mode)
        return self.time_derivative_at(x, t)

    def derivatives(self, x: np.ndarray, t: float, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        analytic = jacobian and self.analytic_jacobian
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

    def _evaluate_compiled(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        """(output, Jacobian or None, singular mask) at validated points ``(N, n)`` from the kernels; a
        point flagged non-finite (and not singular) gets NaN, which :meth:`_finish` reports."""
        flat = np.ascontiguousarray(p, dtype=float)
        if jacobian:
            values, jac, flags = self.compiled.jacobian(flat, t)
        else:
            (values, flags), jac = self.compiled.field(flat, t), None
        singular = (flags & FLAG_SINGULAR) != 0
        broken = ((flags & FLAG_NONFINITE) != 0) & ~singular
        if np.any(broken):
            values = np.where(broken[:, None], np.nan, values)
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
        return validation.points(points, self.dim), validation.finite_float("t", t)

    def _mode(self, mode: Mode) -> None:
        if mode != COMPOSITE:
            raise ParameterError("mode", "Mode(1), the one mode of a baseline", mode)

    def _finish(self, values: np.ndarray, singular: np.ndarray, on_singular: str, points: Any) -> np.ndarray:
        """Apply the ``on_singular`` policy; raise :class:`EvaluationError` on a non-finite result."""
        validation.choice("on_singular", on_singular, _ON_SINGULAR)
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

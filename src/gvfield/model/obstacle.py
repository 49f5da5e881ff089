"""Obstacles: a reactive boundary φᵢ = 0 and a repulsive boundary φᵢ = cᵢ (paper eq. ``eq_boundaries``).

Sign convention (the paper's): φᵢ < 0 inside the reactive area, and cᵢ < 0, so the repulsive area
{φᵢ < cᵢ} lies inside the reactive area {φᵢ < 0}. :class:`Obstacle` checks this numerically on
construction — it looks for a point with φᵢ < cᵢ by minimizing φᵢ from a few seeds, and checks that φᵢ
is positive far away (a bounded reactive area) — and says how to fix a reversed sign. For a moving
obstacle (φᵢ depends on t) the check is made at t = 0.

A moving obstacle's reactive field is χ′_Rᵢ = γᵢE∇φᵢ − k_rᵢφᵢ∇φᵢ + ϖᵢ with
ϖᵢ = (−∂φᵢ/∂t + ρᵢ − lᵢφᵢ)∇φᵢ/‖∇φᵢ‖² (Remark "Moving obstacles", eqs. eqnewvf and eq14; ρᵢ the optional
error on ∂φᵢ/∂t of Remark "Robustness").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from .guiding import GuidingField, bypass_vectors
from .implicit import Implicit, ImplicitFunction, nonfinite_allowed
from .moving import MovingReactiveField

__all__ = ["Obstacle"]

_UNBOUNDED = -1e12
_FAR = 1e4


@dataclass(frozen=True)
class Obstacle:
    """An obstacle enclosed by a reactive boundary φᵢ = 0 and a repulsive boundary φᵢ = cᵢ.

    Parameters
    ----------
    reactive
        φᵢ, an implicit function (or a formula string), negative inside the reactive area.
    c
        The level cᵢ < 0 of the repulsive boundary.
    k
        The gain k_rᵢ > 0 of the reactive field χ_Rᵢ = γᵢ E∇φᵢ − k_rᵢ φᵢ ∇φᵢ (eq. eqrvf).
    direction
        γᵢ = +1 (bypass counter-clockwise) or −1.
    l
        The gain lᵢ > 0 of the term ϖᵢ = (−∂φᵢ/∂t + ρᵢ − lᵢφᵢ)∇φᵢ/‖∇φᵢ‖² of a moving obstacle (eq. eq14):
        along χ′_Rᵢ, ½φᵢ² decreases at least at the rate 2lᵢ. Validated, but ignored for a static
        obstacle (φᵢ independent of t), whose reactive field has no ϖᵢ.
    v
        The constant vectors v₁, …, vₙ₋₂ of the reactive field χ_Rᵢ = γᵢ⊗(∇φᵢ, v₁, …) − k_rᵢφᵢ∇φᵢ in
        ℝⁿ: none in ℝ² (⊗(∇φ) = E∇φ), one vector in ℝ³ (χ_R = γ∇φ × v − k_rφ∇φ, eq. eq3drvf: v says
        how to go around the reactive surface, e.g. (1, 0, 0)). The tangential part vanishes where ∇φᵢ
        lies in their span (∇φᵢ ∥ v in ℝ³): two poles of a sphere, points the planar theory does not
        have (see :func:`gvfield.geometry.tangent_zeros.tangent_zeros`).
    dt_error
        An additive error ρᵢ(t, ξ) on ∂φᵢ/∂t (an implicit function or a formula in ``x, y, t``), for
        the robustness study of Remark "Robustness": ϖᵢ = (−∂φᵢ/∂t + ρᵢ − lᵢφᵢ)∇φᵢ/‖∇φᵢ‖². Only for
        a moving obstacle; default None (ρᵢ = 0).

    Examples
    --------
    >>> from gvfield import ellipse
    >>> Obstacle(ellipse((0, -2), (1, 0.5)), c=-0.72).c
    -0.72
    >>> Obstacle("(x + 5 - 0.5*t)**2/4 + y**2 - 1", c=-0.72, k=1.0, l=10.0).moving
    True
    """

    reactive: ImplicitFunction
    c: float
    k: float = 1.0
    direction: int = 1
    l: float = 1.0  # noqa: E741 (the paper's name)
    dt_error: ImplicitFunction | None = None
    v: Any = ()

    def __post_init__(self) -> None:
        reactive = Implicit(self.reactive) if isinstance(self.reactive, str) else self.reactive
        if not isinstance(reactive, ImplicitFunction):
            raise ParameterError("reactive", "an implicit function or a formula", self.reactive)
        object.__setattr__(self, "reactive", reactive)
        c = validation.finite_float("c", self.c)
        if c >= 0.0:
            raise ParameterError(
                "c",
                "negative (the repulsive boundary φ = c lies inside the reactive boundary φ = 0; "
                "if your φ is positive inside the obstacle, pass -φ and -c)",
                self.c,
            )
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "k", validation.positive_float("k", self.k))
        object.__setattr__(self, "direction", validation.direction("direction", self.direction))
        object.__setattr__(self, "l", validation.positive_float("l", self.l))
        object.__setattr__(self, "dt_error", _dt_error(self.dt_error, reactive))
        object.__setattr__(self, "v", bypass_vectors(self.v, reactive.dim))
        with nonfinite_allowed():  # the descents handle non-finite values themselves
            _check_sign_convention(reactive, c)

    @property
    def dim(self) -> int:
        """The dimension of the space."""
        return self.reactive.dim

    @property
    def moving(self) -> bool:
        """Whether φᵢ depends on t (then the reactive field carries the term ϖᵢ)."""
        return bool(self.reactive.time_varying)

    @property
    def field(self) -> GuidingField | MovingReactiveField:
        """The reactive field χ_Rᵢ = γᵢ⊗(∇φᵢ, v…) − k_rᵢφᵢ∇φᵢ, or χ′_Rᵢ = χ_Rᵢ + ϖᵢ for a moving obstacle."""
        if self.moving:
            return MovingReactiveField(self.reactive, self.k, self.direction, self.l, self.dt_error, self.v)
        return GuidingField(self.reactive, self.k, self.direction, self.v)


def _dt_error(value: object, reactive: ImplicitFunction) -> ImplicitFunction | None:
    """Validate the error ρ on ∂φ/∂t: None, or an implicit function of the obstacle's dimension."""
    if value is None:
        return None
    rho = Implicit(value, dim=reactive.dim) if isinstance(value, str) else value
    if not isinstance(rho, ImplicitFunction):
        raise ParameterError("dt_error", "None, an implicit function or a formula in x, y and t", value)
    if rho.dim != reactive.dim:
        raise ParameterError("dt_error", f"a function of the obstacle's dimension {reactive.dim}", rho.dim)
    if not reactive.time_varying:
        raise ParameterError(
            "dt_error",
            "None for a static obstacle (ρ perturbs ∂φ/∂t in the term ϖ, which only a moving "
            "obstacle, whose φ depends on t, has)",
            value if isinstance(value, str) else rho,
        )
    return rho


def _check_sign_convention(phi: ImplicitFunction, c: float) -> None:
    """Check that {φ < c} is non-empty and {φ < 0} bounded (at t = 0), with messages that say how.

    First the quick way: a descent from the origin (:func:`_descend_below`) stopped at the first point where
    φ < c, and φ positive far around that point — an obstacle as it should be passes here. Anything else
    goes the full way: BFGS descents run to their minima (from the seeds of :func:`_seeds`), which find an
    unbounded descent and the lowest φ that the messages report.
    """
    quick = _descend_below(phi, np.zeros(phi.dim), c)
    if quick is not None and _positive_far(phi, quick)[0]:
        return
    lowest = None
    for seed in _seeds(phi.dim):
        point, value = _minimize(phi, seed)
        if value < _UNBOUNDED:
            raise ParameterError(
                "reactive",
                "negative only on a bounded area (φ < 0 inside the reactive boundary, φ > 0 outside); "
                "φ decreases without bound away from the obstacle — if your φ is positive inside, "
                "negate it (use -φ)",
                f"φ = {value:.3g} at {validation.rounded(point, 3)}",
            )
        _check_positive_far(phi, point)
        if lowest is None or value < lowest[1]:
            lowest = (point, value)
        if value < c:
            return
    point, value = lowest
    raise ParameterError(
        "c",
        f"above the minimum of φ so that the repulsive area {{φ < c}} is non-empty (the lowest φ "
        f"found is {value:.4g} at {validation.rounded(point, 4)}; choose c in ({value:.4g}, 0), "
        "and check that φ is negative inside the obstacle)",
        c,
    )


def _seeds(dim: int) -> list[np.ndarray]:
    """The origin, then a coarse spread of starting points for the minimization."""
    spread = [np.zeros(dim)]
    for scale in (1.0, 5.0):
        for axis in range(dim):
            for sign in (1.0, -1.0):
                seed = np.zeros(dim)
                seed[axis] = sign * scale
                spread.append(seed)
    return spread


class _Unbounded(Exception):
    """The minimization left the finite numbers or went below ``_UNBOUNDED``."""


def _descend_below(
    phi: ImplicitFunction, seed: np.ndarray, c: float, iterations: int = 60
) -> np.ndarray | None:
    """A point where −10¹² ≤ φ < c, reached from ``seed``, or None.

    Damped Newton steps on φ(x) = c − 1 along the gradient, x ← x − α (φ(x) − c + 1) ∇φ/‖∇φ‖², α halved
    (up to 30 times) until φ decreases; None when no step decreases φ, ∇φ vanishes or is not finite, φ
    drops below −10¹² (unbounded: the full check says so), or after ``iterations`` steps. A heuristic
    that only has to find *a* point below c quickly (numpy only, no scipy import); the full check decides
    the rest.
    """
    x = np.asarray(seed, dtype=float)
    with np.errstate(all="ignore"):
        f = float(phi.value(x))
        for _ in range(iterations):
            if not np.isfinite(f) or f < _UNBOUNDED:
                return None
            if f < c:
                return x
            g = np.asarray(phi.gradient(x), dtype=float)
            gg = float(g @ g)
            if not (np.isfinite(gg) and gg > 0.0):
                return None
            step = (f - c + 1.0) / gg * g
            for _ in range(30):
                y = x - step
                fy = float(phi.value(y))
                if fy < f:
                    break
                step = 0.5 * step
            else:
                return None
            x, f = y, fy
    return None


def _minimize(phi: ImplicitFunction, seed: np.ndarray) -> tuple[np.ndarray, float]:
    """A local minimum of φ from ``seed`` by BFGS; on an unbounded descent, the lowest point visited."""
    from scipy.optimize import minimize  # imported here: the quick check (_descend_below) needs no scipy

    lowest = [np.asarray(seed, dtype=float), float(phi.value(seed))]

    def objective(x: np.ndarray) -> float:
        if not np.all(np.isfinite(x)):
            raise _Unbounded
        value = float(phi.value(x))
        if value < lowest[1]:
            lowest[:] = [np.array(x, dtype=float), value]
        if value < _UNBOUNDED:
            raise _Unbounded
        return value

    def gradient(x: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(x)):
            raise _Unbounded
        return phi.gradient(x)

    try:
        with np.errstate(all="ignore"):
            result = minimize(
                objective, seed, jac=gradient, method="BFGS", options={"gtol": 1e-10, "maxiter": 200}
            )
    except _Unbounded:
        return lowest[0], lowest[1]
    return np.asarray(result.x, dtype=float), float(result.fun)


def _positive_far(phi: ImplicitFunction, centre: np.ndarray) -> tuple[bool, np.ndarray, np.ndarray]:
    """Whether φ is positive on a large sphere around ``centre`` (16 points on a circle of radius
    :data:`_FAR` in the plane, the ±axes at that distance in ℝⁿ); the points and φ there."""
    angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    if phi.dim == 2:
        ring = centre + _FAR * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    else:
        ring = centre + _FAR * np.vstack([np.eye(phi.dim), -np.eye(phi.dim)])
    values = phi.value(ring)
    with np.errstate(invalid="ignore"):
        return bool(np.all(values > 0.0)), ring, values


def _check_positive_far(phi: ImplicitFunction, centre: np.ndarray) -> None:
    """φ must be positive on a large sphere around a point of the obstacle."""
    positive, ring, values = _positive_far(phi, centre)
    with np.errstate(invalid="ignore"):
        bad = ~(values > 0.0)
    if not positive:
        where = ring[np.argmax(bad)]
        raise ParameterError(
            "reactive",
            "positive far from the obstacle (the reactive area {φ < 0} must be bounded; if your φ "
            "is positive inside the obstacle, negate it)",
            f"φ = {values[np.argmax(bad)]:.3g} at {validation.rounded(where, 1)}",
        )

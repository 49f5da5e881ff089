"""Tangent zeros of reactive fields in ℝⁿ (n ≥ 3): where ⊗(∇φ, v₁, …, vₙ₋₂) vanishes on a level surface.

In ℝⁿ the reactive field of an obstacle is χ_R = γ⊗(∇φ, v₁, …, vₙ₋₂) − kφ∇φ (eq. eq3drvf in ℝ³:
∇φ × v − kφ∇φ). On a level surface S = {φ = ℓ} (ℓ = 0 the reactive surface, ℓ = c the repulsive one)
the second term is normal, so the motion along S is driven by the tangential part ⊗(∇φ, v…) alone, and
that vanishes exactly where ∇φ lies in V = span(v₁, …, vₙ₋₂) (in ℝ³: ∇φ ∥ v). In ℝ² there are no such
points (⊗(∇φ) = E∇φ ≠ 0 wherever ∇φ ≠ 0); in ℝⁿ, n ≥ 3, there always are some on a closed surface.

Equivalent descriptions of the zero set Z = {ξ ∈ S : ∇φ(ξ) ∈ V}:

- ξ is a stationary point of φ restricted to the affine 2-plane ξ + V^⊥ (Qᵀ∇φ(ξ) = 0, Q an orthonormal
  basis of V^⊥, shape (n, 2));
- ξ is a critical point of the projection S → V, ξ ↦ (v₁ᵀξ, …, vₙ₋₂ᵀξ): in ℝ³ the critical points of
  the height h = vᵀξ on S (for a sphere and v = (1, 0, 0): its two poles, the highest and the lowest
  point along v). Near an extremum of h the tangential flow ∇φ × v circles around the point (a centre);
  near a saddle of h it is a hyperbolic saddle. On a closed connected surface of genus g with only
  nondegenerate points, #min + #max − #saddle = 2 − 2g (Morse).

Z is the zero set of F(ξ) = [φ(ξ) − ℓ; Qᵀ∇φ(ξ)]: 3 equations in n unknowns, with Jacobian
J = [∇φᵀ; Qᵀ∇²φ] (3 × n). Where J has rank 3, Z is locally a manifold of dimension n − 3: isolated
points in ℝ³, curves in ℝ⁴ (a hypersphere and a plane V through its centre: the great circle S ∩ (o + V)),
and so on. Degenerate surfaces give non-isolated zeros in ℝ³ too (a torus with v along its axis: two
circles).

>>> from gvfield import sphere
>>> ball = Obstacle(sphere((-2.8, 0, 0), 1.0), c=-0.72, v=(1, 0, 0))  # Simulation IV's ball
>>> zeros = tangent_zeros(ball)
>>> np.round(zeros.points, 12) + 0.0, zeros.kinds, zeros.isolated
(array([[-3.8,  0. ,  0. ],
       [-1.8,  0. ,  0. ]]), ('min', 'max'), True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.cross_product import cross
from ..model.implicit import ImplicitFunction, nonfinite_allowed
from ..model.obstacle import Obstacle
from .level_surfaces import fibonacci_sphere, interior_points, ray_crossings
from .points import unique_indices

__all__ = ["TangentZeros", "tangent_zeros"]

#: Points closer than this times the size of the level surface are one zero.
DEDUPLICATION = 1e-7
#: In ℝ³, an eigenvalue of the Hessian of h = vᵀξ on the surface below this times |μ| ‖∇²φ‖ counts as zero.
DEGENERACY = 1e-7

_ITERATIONS = 80
_HALVINGS = 30
_PROGRESS = 1e-3
_MAX_INTERIOR = 8


@dataclass(frozen=True)
class TangentZeros:
    """The points of a level surface φ = ℓ where the tangent term ⊗(∇φ, v₁, …, vₙ₋₂) vanishes.

    Attributes
    ----------
    points
        The zeros ξ, shape ``(m, n)`` (read-only), sorted lexicographically. When ``isolated`` is False
        they are a sample (one point per converged seed, distinct to 1e-7 × the surface's size) of a
        zero set that may be a curve or a surface, not all of it.
    residuals
        ‖(φ(ξ) − ℓ, ⊗(∇φ(ξ), v…))‖ at each point, shape ``(m,)``; all below the ``tol`` asked for.
    level
        ℓ: 0 for the reactive surface, c for the repulsive surface.
    t
        The time at which φ was evaluated (for a moving obstacle).
    isolated
        True when every point is a nondegenerate, hence isolated, zero (J = [∇φᵀ; Qᵀ∇²φ] has rank n;
        possible only in ℝ³). False when some point is degenerate (``kinds``: a curve of zeros, or a
        higher-order isolated zero, which then shows as a tight cluster of points), and always (with
        m > 0) in ℝⁿ, n ≥ 4, where the zero set is (n − 3)-dimensional near a point where J has rank 3
        and sampled here. True when there are no points.
    kinds
        In ℝ³, for each point, what it is for the height h = vᵀξ on the surface: ``"min"``, ``"max"``,
        ``"saddle"`` or ``"degenerate"`` (a singular Hessian of h: non-isolated or higher order). Empty
        in other dimensions.
    """

    points: np.ndarray
    residuals: np.ndarray
    level: float
    t: float
    isolated: bool
    kinds: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.points)

    @property
    def dim(self) -> int:
        """The dimension n of the space."""
        return int(self.points.shape[1])

    @property
    def morse_sum(self) -> int | None:
        """#min + #max − #saddle in ℝ³ when ``isolated`` (else None): a completeness check.

        If every zero was found it is the Euler characteristic Σ(2 − 2gₖ) of the surface's components
        (2 for a sphere-like surface, 0 for a torus); a different value means zeros were missed.
        """
        if self.dim != 3 or not self.isolated:
            return None
        return self.kinds.count("min") + self.kinds.count("max") - self.kinds.count("saddle")

    def summary(self) -> str:
        """One line: how many zeros, on which level, of which kind, and the largest residual.

        >>> TangentZeros(np.zeros((0, 2)), np.zeros(0), 0.0, 0.0, True, ()).summary()
        'no tangent zeros on φ = 0 in ℝ2: ⊗(∇φ) = E∇φ ≠ 0 wherever ∇φ ≠ 0'
        """
        where = f"φ = {self.level:g}" + (f" at t = {self.t:g}" if self.t else "")
        if self.dim == 2:
            return f"no tangent zeros on {where} in ℝ2: ⊗(∇φ) = E∇φ ≠ 0 wherever ∇φ ≠ 0"
        if not len(self):
            return f"no tangent zeros of ⊗(∇φ, v…) found on {where} in ℝ{self.dim}"
        worst = f"max residual {float(np.max(self.residuals)):.1e}"
        if not self.isolated:
            return f"{len(self)} sampled points of a non-isolated zero set of ⊗(∇φ, v…) on {where}; {worst}"
        counts = ", ".join(f"{self.kinds.count(k)} {k}" for k in ("min", "max", "saddle") if k in self.kinds)
        shown = "; ".join(str(validation.rounded(p)) for p in self.points[:4])
        more = ", …" if len(self) > 4 else ""
        return (
            f"{len(self)} isolated tangent zeros on {where} ({counts} of vᵀξ, Morse sum "
            f"{self.morse_sum}): {shown}{more}; {worst}"
        )


@nonfinite_allowed()
def tangent_zeros(
    obstacle: Obstacle,
    level: float = 0.0,
    *,
    t: float = 0.0,
    seeds: Any = None,
    rays: int | None = None,
    tol: float = 1e-10,
) -> TangentZeros:
    """All points of the level surface φ = ℓ of an obstacle where ⊗(∇φ, v₁, …, vₙ₋₂) = 0.

    These are the singular points of the tangential part of the reactive field χ_R = γ⊗(∇φ, v…) − kφ∇φ
    on the surface (in ℝ³: where ∇φ ∥ v, e.g. the two poles of a ball), where ∇φ ∈ V = span(vᵢ). On
    the reactive surface (ℓ = 0) they are zeros of χ_R itself: equilibria of the reactive field.

    Method: the zeros of F(ξ) = [φ(ξ) − ℓ; Qᵀ∇φ(ξ)] (Q an orthonormal basis of V^⊥, n × 2; Qᵀ∇φ = 0 ⇔
    ⊗(∇φ, v…) = 0), from many seeds on the surface: rays in ``rays`` directions from each interior local
    minimum of φ (found by BFGS) cut the surface, crossings refined by bisection, plus the given
    ``seeds``. From each seed, damped Gauss–Newton steps δ = −J⁺F (J = [∇φᵀ; Qᵀ∇²φ], the minimum-norm
    step when n > 3, capped at the surface's size, halved until ‖F‖ decreases). Converged points with
    residual < ``tol`` are kept and deduplicated. The search is thorough, not a proof: zeros on a part of
    the surface that no seed reaches can be missed (pass ``seeds`` near it).

    Parameters
    ----------
    obstacle
        A static or moving :class:`~gvfield.model.obstacle.Obstacle` in ℝⁿ with its bypass vectors
        ``obstacle.v`` (in ℝ² the result is empty: there are no such points).
    level
        ℓ ∈ [c, 0]: 0 for the reactive surface, ``obstacle.c`` for the repulsive surface.
    t
        The time at which a moving obstacle's φ(·, t) is taken.
    seeds
        Extra starting points, shape ``(k, n)`` or ``(n,)`` (near zeros the automatic seeds might miss).
    rays
        The number of ray directions per interior point (default 256 in ℝ³, 128 (n − 2) in ℝⁿ).
    tol
        The largest accepted residual ‖(φ − ℓ, ⊗(∇φ, v…))‖ (absolute).

    Returns
    -------
    TangentZeros
        ``points (m, n)``, ``residuals (m,)``, ``level``, ``t``, ``isolated``, ``kinds``, ``morse_sum``
        and ``summary()``.

    Raises
    ------
    ParameterError
        For an argument that is not an obstacle, a level outside [c, 0], a non-finite t, seeds of the
        wrong shape, rays < 1, a tolerance ≤ 0, or (for a moving obstacle) no point with φ(·, t) < ℓ.

    Examples
    --------
    The repulsive surface of Simulation IV's ball, radius √0.28:

    >>> from gvfield import sphere
    >>> ball = Obstacle(sphere((-2.8, 0, 0), 1.0), c=-0.72, v=(1, 0, 0))
    >>> np.round(tangent_zeros(ball, level=-0.72).points[:, 0] + 2.8, 6)
    array([-0.52915,  0.52915])
    """
    phi, n, level, t, tol, rays, extra = _check(obstacle, level, t, seeds, rays, tol)
    if n == 2:
        return TangentZeros(_frozen(np.zeros((0, 2))), _frozen(np.zeros(0)), level, t, True, ())
    system = _System(phi, level, t, np.asarray(obstacle.v, dtype=float))
    starts, scale = _surface_seeds(system, rays)
    points = _solve(system, np.vstack([starts, extra]), scale, tol)
    residuals = system.residual(points)
    keep = residuals < tol
    points, residuals = _best_of_clusters(points[keep], residuals[keep], DEDUPLICATION * scale)
    order = np.lexsort(np.round(points / scale, 9).T[::-1])
    points, residuals = points[order], residuals[order]
    kinds = tuple(system.kind(p) for p in points) if n == 3 else ()
    isolated = n == 3 and "degenerate" not in kinds
    return TangentZeros(_frozen(points), _frozen(residuals), level, t, isolated or not len(points), kinds)


# -- validation -------------------------------------------------------------------------------------
def _check(obstacle: Any, level: Any, t: Any, seeds: Any, rays: Any, tol: Any) -> tuple:
    """The validated (φ, n, ℓ, t, tol, rays, seeds (k, n))."""
    if not isinstance(obstacle, Obstacle):
        raise ParameterError("obstacle", "an Obstacle (gvfield.Obstacle)", obstacle)
    n = obstacle.dim
    if n < 2:
        raise ParameterError("obstacle", "an obstacle in ℝⁿ with n ≥ 2", f"dim {n}")
    value = validation.finite_float("level", level)
    if not obstacle.c <= value <= 0.0:
        rule = (
            f"in [c, 0] = [{obstacle.c:g}, 0] (0 for the reactive surface, c for the repulsive "
            "surface, or a level between them)"
        )
        raise ParameterError("level", rule, level)
    time = validation.finite_float("t", t)
    tolerance = validation.positive_float("tol", tol)
    count = _check_rays(rays, n)
    extra = np.zeros((0, n)) if seeds is None else validation.points(seeds, n, name="seeds").reshape(-1, n)
    return obstacle.reactive, n, value, time, tolerance, count, extra


def _check_rays(rays: Any, n: int) -> int:
    if rays is None:
        return 256 if n == 3 else 128 * (n - 2)
    if isinstance(rays, bool) or not isinstance(rays, (int, np.integer)) or rays < 1:
        raise ParameterError("rays", "a positive integer (the number of ray directions)", rays)
    return int(rays)


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array, dtype=float)
    array.setflags(write=False)
    return array


# -- the system F(ξ) = [φ − ℓ; Qᵀ∇φ] ------------------------------------------------------------------
class _System:
    """φ at the time t, the level ℓ, the bypass vectors V (n − 2, n) and the basis Q of V^⊥ (n, 2)."""

    def __init__(self, phi: ImplicitFunction, level: float, t: float, v: np.ndarray) -> None:
        self.phi, self.level, self.t, self.v = phi, level, t, v
        self.q = np.linalg.svd(v)[2][len(v) :].T
        # ‖⊗(a, v…)‖ = vol(v) ‖Qᵀa‖, vol(v) = √det(VVᵀ): with vol(v) Q in F, ‖F‖ is the residual
        self.scaled_q = np.sqrt(np.linalg.det(v @ v.T)) * self.q

    def value(self, x: np.ndarray) -> np.ndarray:
        """φ(ξ, t) − ℓ, shape ``(m,)``."""
        with np.errstate(all="ignore"):
            return self.phi.value(x, self.t) - self.level

    def f(self, x: np.ndarray) -> np.ndarray:
        """F(ξ) = [φ − ℓ; vol(v) Qᵀ∇φ], shape ``(m, 3)``: ‖F‖ = ‖(φ − ℓ, ⊗(∇φ, v…))‖."""
        with np.errstate(all="ignore"):
            gradient = self.phi.gradient(x, self.t)
            return np.concatenate([self.value(x)[:, None], gradient @ self.scaled_q], axis=1)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """J = [∇φᵀ; vol(v) Qᵀ∇²φ], shape ``(m, 3, n)``."""
        with np.errstate(all="ignore"):
            gradient, hessian = self.phi.gradient(x, self.t), self.phi.hessian(x, self.t)
        tangential = np.einsum("ji,mjk->mik", self.scaled_q, hessian)
        return np.concatenate([gradient[:, None, :], tangential], axis=1)

    def residual(self, x: np.ndarray) -> np.ndarray:
        """‖(φ − ℓ, ⊗(∇φ, v…))‖, shape ``(m,)`` (infinite where not finite)."""
        with np.errstate(all="ignore"):
            gradient = self.phi.gradient(x, self.t)
            rows = np.concatenate([gradient[:, None, :], np.broadcast_to(self.v, (len(x), *self.v.shape))], 1)
            norm = np.hypot(self.value(x), np.linalg.norm(cross(rows), axis=1))
        return np.where(np.isfinite(norm), norm, np.inf)

    def kind(self, point: np.ndarray) -> str:
        """In ℝ³: ``"min"``, ``"max"``, ``"saddle"`` or ``"degenerate"`` for h = vᵀξ on the surface.

        At a zero v = μ∇φ (μ = vᵀ∇φ/‖∇φ‖²), and the Hessian of h on the tangent plane span(Q) is that
        of the Lagrangian vᵀξ − μ(φ − ℓ): −μ Qᵀ∇²φ Q (2 × 2). J is singular exactly when it is.
        """
        gradient, hessian = self.phi.gradient(point, self.t), self.phi.hessian(point, self.t)
        mu = float(self.v[0] @ gradient) / float(gradient @ gradient)
        eigenvalues = np.linalg.eigvalsh(-mu * (self.q.T @ hessian @ self.q))
        if np.min(np.abs(eigenvalues)) <= DEGENERACY * abs(mu) * np.linalg.norm(hessian):
            return "degenerate"
        return "min" if eigenvalues[0] > 0 else "max" if eigenvalues[1] < 0 else "saddle"


# -- seeds on the level surface ----------------------------------------------------------------------------
def _surface_seeds(system: _System, rays: int) -> tuple[np.ndarray, float]:
    """Points of φ = ℓ on rays from interior points, shape ``(k, n)``, and the surface's size."""
    units = _directions(system.phi.dim, rays, system)
    crossings = np.vstack([ray_crossings(system.value, p, units) for p in _interior_points(system)])
    if not len(crossings):
        return crossings, 1.0
    size = float(np.linalg.norm(np.ptp(crossings, axis=0)))
    return crossings, max(size, np.finfo(float).eps * (1.0 + float(np.max(np.abs(crossings)))))


def _interior_points(system: _System) -> list[np.ndarray]:
    """Interior points of {φ(·, t) < ℓ} to cast rays from (:func:`~.level_surfaces.interior_points`)."""

    def gradient(x: np.ndarray) -> np.ndarray:
        return system.phi.gradient(x, system.t)

    found, lowest = interior_points(system.value, gradient, system.phi.dim, _MAX_INTERIOR)
    if not found:
        rule = f"above the minimum of φ(·, t = {system.t:g}) (the lowest φ − ℓ found is {lowest:.4g})"
        raise ParameterError("level", rule, system.level)
    return found


def _directions(n: int, count: int, system: _System) -> np.ndarray:
    """``count`` unit directions spread over S^(n−1) (a Fibonacci sphere in ℝ³), plus ±eⱼ, ±vᵢ, ±qᵢ."""
    spread = fibonacci_sphere(count) if n == 3 else np.random.default_rng(0).standard_normal((count, n))
    special = np.vstack([np.eye(n), system.v, system.q.T])
    units = np.vstack([spread, special, -special])
    return units / np.linalg.norm(units, axis=1, keepdims=True)


# -- Gauss–Newton ----------------------------------------------------------------------------------------
def _solve(system: _System, x: np.ndarray, scale: float, tol: float) -> np.ndarray:
    """Damped Gauss–Newton on F from every row of ``x`` ``(k, n)``, until no step decreases ‖F‖."""
    x = np.array(x, dtype=float)
    active = np.ones(len(x), dtype=bool)
    for _ in range(_ITERATIONS):
        index = np.flatnonzero(active)
        if not len(index):
            break
        f, jac = system.f(x[index]), system.jacobian(x[index])
        finite = np.all(np.isfinite(f), axis=1) & np.all(np.isfinite(jac), axis=(1, 2))
        active[index[~finite]] = False
        index, f, jac = index[finite], f[finite], jac[finite]
        step = -np.einsum("mij,mj->mi", np.linalg.pinv(jac, rcond=1e-12), f)
        step *= np.minimum(1.0, scale / np.maximum(np.linalg.norm(step, axis=1), 1e-300))[:, None]
        x[index], moved = _backtrack(system, x[index], f, step, tol)
        active[index[~moved]] = False
    return x


def _backtrack(
    system: _System, x: np.ndarray, f: np.ndarray, step: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """x + αδ with the first α = 1, ½, ¼, … that decreases ‖F‖ sufficiently; and whether x moved.

    A point already within ``tol`` gets one try (α = 1): it is converged when the full step stops helping.
    A point outside ``tol`` whose ‖F‖ decreases by less than 0.1 % has stalled (a local minimum of ‖F‖
    with F ≠ 0, e.g. at an interior critical point of φ): it counts as not moved.
    """
    start = np.linalg.norm(f, axis=1)
    alpha, out = np.ones(len(x)), x.copy()
    moved, done = np.zeros(len(x), dtype=bool), np.zeros(len(x), dtype=bool)
    for _ in range(_HALVINGS):
        todo = np.flatnonzero(~done)
        if not len(todo):
            break
        trial = x[todo] + alpha[todo, None] * step[todo]
        better = np.linalg.norm(system.f(trial), axis=1) < (1.0 - 1e-4 * alpha[todo]) * start[todo]
        out[todo[better]], moved[todo[better]] = trial[better], True
        done[todo[better | (start[todo] < tol)]] = True
        alpha[todo[~better]] *= 0.5
    stalled = np.linalg.norm(system.f(out), axis=1) > (1.0 - _PROGRESS) * start
    return out, moved & ~(stalled & (start >= tol))


def _best_of_clusters(
    points: np.ndarray, residuals: np.ndarray, distance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Greedy deduplication in order of residual: the best point of every cluster of radius ``distance``."""
    order = np.argsort(residuals, kind="stable")
    kept = order[unique_indices(points[order], distance)]
    return points[kept].reshape(-1, points.shape[1]), residuals[kept]

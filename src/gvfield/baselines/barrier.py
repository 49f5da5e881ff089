"""The control-barrier-function safety filter on the path-following field, with an exact QP solution.

    u*(ξ) = argmin_u ‖u − u_ref(ξ)‖²   s.t.   ∇hᵢ(ξ)ᵀu ≥ −α hᵢ(ξ) − ∂hᵢ/∂t   for every obstacle i,

with u_ref = χ̂_P (χ_P when ``normalized=False``) and the barrier hᵢ = φᵢ − cᵢ (− an optional margin),
positive outside the closed repulsive area, 0 on its boundary (∂hᵢ/∂t = ∂φᵢ/∂t for a moving obstacle,
else 0). Along a
trajectory of ξ̇ = u*, ḣᵢ ≥ −αhᵢ, so hᵢ(t) ≥ hᵢ(0)e^{−αt} > 0: a trajectory that starts outside every
closed repulsive area never enters one (Ames et al. 2017).

The QP is solved exactly at each point by its KKT conditions (:func:`solve_qp`).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from typing import ClassVar

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..kernels import library
from ..kernels.compiler import FLAG_SINGULAR
from ..kernels.formulas import symmetric_names
from .base import Baseline, positive
from .kernels import KernelStructure, indented, obstacle_lines, path_lines, summed
from .terms import ObstacleData, obstacle_data, path_term

__all__ = ["BarrierFilter", "solve_qp"]

#: Scaled KKT residual accepted as exact (primal feasibility and λ ≥ 0).
KKT_TOLERANCE = 1e-10
#: A set of constraints is used only if det G / ∏Gᵢᵢ exceeds this (G the Gram matrix of their normals).
_INDEPENDENT = 1e-12


def _residual(u_ref: np.ndarray, u: np.ndarray, A: np.ndarray, b: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """The scaled KKT violation of candidates u ``(N, P, n)`` with multipliers λ ``(N, P, m)``: the
    largest of (bⱼ − aⱼᵀu)/(1 + |bⱼ| + ‖aⱼ‖‖u‖) (primal) and −λⱼ‖aⱼ‖/(1 + ‖u_ref‖) (dual), ``(N, P)``;
    ≤ 0 when the KKT conditions hold exactly (stationarity and complementarity hold by construction)."""
    norms = np.linalg.norm(A, axis=-1)[:, None, :]
    slack = (b[:, None, :] - np.einsum("nmj,npj->npm", A, u)) / (
        1.0 + np.abs(b)[:, None, :] + norms * np.linalg.norm(u, axis=-1)[..., None]
    )
    dual = -lam * norms / (1.0 + np.linalg.norm(u_ref, axis=-1))[:, None, None]
    return np.maximum(slack.max(axis=-1), dual.max(axis=-1))


def _candidates(u_ref: np.ndarray, A: np.ndarray, b: np.ndarray, subsets: np.ndarray) -> tuple:
    """Each set S of ``subsets`` ``(P, k)`` taken as equalities, at every point: λ_S = G_S⁻¹(b_S − A_S u_ref)
    (G_S = A_S A_Sᵀ; closed form for k = 1), u = u_ref + A_Sᵀλ_S.

    Returns (u ``(N, P, n)``, λ ``(N, P, m)`` with zeros off S, mask ``(N, P)`` of independent normals)."""
    count, m = b.shape
    k = subsets.shape[1]
    normals = A[:, subsets]  # (N, P, k, n)
    gram = normals @ np.swapaxes(normals, -1, -2)
    rhs = b[:, subsets] - np.einsum("npkj,nj->npk", normals, u_ref)
    diagonal = np.prod(np.diagonal(gram, axis1=-2, axis2=-1), axis=-1)
    regular = diagonal > 0.0
    if k == 1:
        lam_s = rhs / np.where(regular, gram[..., 0, 0], 1.0)[..., None]
    else:
        regular &= np.linalg.det(gram) > _INDEPENDENT * diagonal
        safe = np.where(regular[..., None, None], gram, np.eye(k))
        lam_s = np.linalg.solve(safe, rhs[..., None])[..., 0]
    lam_s = np.where(regular[..., None], lam_s, 0.0)
    u = u_ref[:, None, :] + np.einsum("npkj,npk->npj", normals, lam_s)
    lam = np.zeros((count, len(subsets), m))
    rows, sets = np.arange(count)[:, None, None], np.arange(len(subsets))[None, :, None]
    lam[rows, sets, subsets[None]] = lam_s
    return u, lam, regular


def solve_qp(u_ref: np.ndarray, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min ‖u − u_ref‖² s.t. Au ≥ b, exactly, at N points at once, by the KKT conditions.

    Parameters
    ----------
    u_ref
        The reference vectors, ``(N, n)``.
    A, b
        The constraints aⱼᵀu ≥ bⱼ, ``(N, m, n)`` and ``(N, m)``.

    Returns
    -------
    u, multipliers
        The minimizer ``(N, n)`` and the Lagrange multipliers λ ``(N, m)``: u = u_ref + Aᵀλ, λ ≥ 0,
        Au ≥ b, λⱼ(aⱼᵀu − bⱼ) = 0.

    Notes
    -----
    Where u_ref is feasible, u = u_ref (λ = 0). Elsewhere the active sets S of 1, then 2, … up to
    min(n, m) constraints with independent normals are tried, all sets of one size at once: the
    equalities a_Sᵀu = b_S give λ_S = G_S⁻¹(b_S − A_S u_ref) (G_S = A_S A_Sᵀ; closed form for one
    constraint) and u = u_ref + A_Sᵀλ_S, which satisfies stationarity and complementary slackness; it
    is accepted when λ_S ≥ 0 and Au ≥ b (scaled residual ≤ 10⁻¹⁰, the first such set). The objective
    is strictly convex, so the KKT conditions identify the unique minimizer, and by Carathéodory's
    theorem some set of at most n independent active normals reproduces it: the search is exact. It
    solves Σ_{k≤n} C(m, k) small systems at worst (21 for six obstacles in the plane), and stops at
    the first size that serves every point (almost always one constraint). Where no set passes —
    the constraints are infeasible (overlapping repulsive areas, or ∇hᵢ = 0 inside one) — the set of
    smallest residual is returned.
    """
    u_ref, A, b = np.asarray(u_ref, dtype=float), np.asarray(A, dtype=float), np.asarray(b, dtype=float)
    count, m, n = A.shape
    u, lam = u_ref.copy(), np.zeros((count, m))
    todo = np.flatnonzero(~np.all(np.einsum("nmj,nj->nm", A, u_ref) >= b, axis=-1))
    best = np.full(count, np.inf)
    for size in range(1, min(n, m) + 1):
        if len(todo) == 0:
            break
        subsets = np.array(list(combinations(range(m), size)), dtype=np.intp)
        trial, multipliers, regular = _candidates(u_ref[todo], A[todo], b[todo], subsets)
        score = np.where(regular, _residual(u_ref[todo], trial, A[todo], b[todo], multipliers), np.inf)
        passed = score <= KKT_TOLERANCE
        pick = np.where(np.any(passed, axis=-1), np.argmax(passed, axis=-1), np.argmin(score, axis=-1))
        chosen = score[np.arange(len(todo)), pick]
        better = chosen < best[todo]
        kept = todo[better]
        u[kept] = trial[better, pick[better]]
        lam[kept] = multipliers[better, pick[better]]
        best[kept] = chosen[better]
        todo = todo[~np.any(passed, axis=-1)]
    return u, lam


@dataclass(frozen=True)
class BarrierFilter(Baseline):
    """A control-barrier-function (CBF) safety filter of the path-following field.

    .. math:: u* = argmin ‖u − χ̂_P‖²  s.t.  ∇φᵢᵀu ≥ −α(φᵢ − cᵢ − m) − ∂φᵢ/∂t  (every obstacle i),

    the barrier hᵢ = φᵢ − cᵢ − m (its gradient ∇φᵢ; the margin m = 0 by default), u_ref = χ̂_P = χ_P/‖χ_P‖
    (χ_P = γ₀E∇φ − k_pφ∇φ, eq. eqpvf, or its n-D form; χ_P itself when ``normalized=False``) and the field
    u* with its speed saturated at 1 (``speed="saturate"``: u* itself outside the repulsive areas, where
    ‖u*‖ ≤ ‖u_ref‖ because 0 is feasible and the projection is non-expansive), u*/‖u*‖ or u*. Where u_ref
    satisfies every constraint the field is u_ref (χ̂_P) exactly.

    Parameters
    ----------
    composite
        The composite field whose path, obstacles (φᵢ, cᵢ) and path gains are used.
    alpha
        The class-𝒦 gain α > 0 of ḣᵢ ≥ −αhᵢ (1/time): small α brakes early, large α lets the robot come
        close at full speed.
    normalized
        True: u_ref = χ̂_P (undefined at the critical points of the path's functions); False: χ_P.
    speed
        ``"saturate"`` (default), ``"unit"`` (u*/‖u*‖, undefined at a zero of u*, a deadlock) or
        ``"raw"``.
    margin
        m ≥ 0, in the units of φᵢ: the filter keeps φᵢ − cᵢ ≥ m (default 0, h = φᵢ − cᵢ as issue 7
        asks). While a constraint is active ḣᵢ = −αhᵢ, so a trajectory sliding along a repulsive
        boundary (or stopped at a deadlock, which lies on it) approaches hᵢ = 0 like e^{−αt}: within
        ~30/α time units it is at the integration error, where a *numerical* trajectory may cross.
        Measured on Simulation I over 20 s: at simulate's default tolerances α ≤ 3 stays clear (down
        to 10⁻⁹) and α = 10 crosses by up to 10⁻⁸; at rtol = 10⁻⁶ α ≥ 3 crosses by up to 5·10⁻⁴. With
        m = 10⁻⁶ and the default tolerances every α of the grid stays clear.

    Notes
    -----
    Safety by construction: along ξ̇ = u*, ḣᵢ ≥ −αhᵢ; along ξ̇ = su* (s > 0 the speed scaling), ḣᵢ ≥ −sαhᵢ —
    either way hᵢ stays positive, so no trajectory of a single integrator enters a closed repulsive area from
    outside. The Jacobian is analytic for the active set S = {j : λⱼ > 0} (exact wherever S is locally
    constant, i.e. off the switching surfaces of the QP): with M = Σ_{j∈S} λⱼ∇²φⱼ, R = Ḃ − [∇²φⱼ u*]ⱼ −
    A_S(J_ref + M), Ḃ = −αA_S − [∂∇φⱼ/∂t]ⱼ, the Jacobian is J = J_ref + M + A_Sᵀ G_S⁻¹ R (then
    (I − ûûᵀ)J/‖u*‖ where the speed is scaled).

    Known to fail: deadlock. The equilibria of the filtered field are where some hᵢ = 0 and
    u_ref = −λ∇hᵢ: on the repulsive boundary, at the point where the path runs into the obstacle
    head-on. For a disc of repulsive radius r centred on a straight path with gain k_p that point is
    stable when k_p r > 1 (the path's pull back to the line beats the slide along the boundary), so
    every trajectory near the path stops in front of the obstacle. It also hugs the repulsive boundary
    (clearances near 0 by design) and ignores the reactive boundary φᵢ = 0.
    """

    alpha: float = 1.0
    normalized: bool = True
    speed: str = "saturate"
    margin: float = 0.0

    #: Tuning grid (issue 7): α from braking early to braking at the boundary.
    PARAMETER_GRID: ClassVar[dict[str, tuple]] = {"alpha": (0.3, 1.0, 3.0, 10.0)}

    def __post_init__(self) -> None:
        self._check_common()
        object.__setattr__(self, "alpha", positive("alpha", self.alpha))
        margin = validation.finite_float("margin", self.margin)
        if margin < 0.0:
            raise ParameterError("margin", "non-negative (the filter keeps φᵢ − cᵢ ≥ margin)", self.margin)
        object.__setattr__(self, "margin", margin)

    def filter(self, points: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The QP's solution u* ``(..., n)`` and its multipliers λ ``(..., m)`` at points ``(..., n)``."""
        p, time = self._points(points, t)
        flat = p.reshape(-1, self.dim)
        u_ref, _, _ = path_term(self.composite, flat, False, self.normalized)
        data = obstacle_data(self.composite, self.moving_obstacles, flat, time, hessians=False)
        u, lam = solve_qp(u_ref, *self._constraints(data))
        return u.reshape(p.shape), lam.reshape(*p.shape[:-1], -1)

    def _constraints(self, data: ObstacleData) -> tuple[np.ndarray, np.ndarray]:
        levels = np.array([o.c for o in self.composite.obstacles])
        return data.gradients, -self.alpha * (data.values - levels - self.margin) - data.dt

    def _raw(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        compiled = self._point_compiled(p)
        u_ref, ref_jac, singular = path_term(self.composite, p, jacobian, self.normalized, compiled)
        data = obstacle_data(self.composite, self.moving_obstacles, p, t, jacobian, compiled=compiled)
        u, lam = solve_qp(u_ref, *self._constraints(data))
        active = np.any(lam > 0.0, axis=-1)
        jac = self._jacobian(u, lam, ref_jac, data) if jacobian else None
        return u, jac, active, singular, u_ref, ref_jac

    def _jacobian(
        self, u: np.ndarray, lam: np.ndarray, ref_jac: np.ndarray, data: ObstacleData
    ) -> np.ndarray:
        """J = J_ref + M + A_Sᵀ G_S⁻¹ R per active set S (see the class notes), J_ref where none is active."""
        jac = ref_jac.copy()
        on = lam > 0.0
        patterns = np.unique(on[np.any(on, axis=-1)], axis=0)
        for pattern in patterns:
            rows = np.flatnonzero(np.all(on == pattern, axis=-1))
            cols = np.flatnonzero(pattern)
            A = data.gradients[rows][:, cols]
            H = data.hessians[rows][:, cols]
            weights = lam[rows][:, cols]
            M = np.einsum("nk,nkij->nij", weights, H)
            b_dot = -self.alpha * A - data.dt_gradients[rows][:, cols]
            R = b_dot - np.einsum("nkij,nj->nki", H, u[rows]) - A @ (ref_jac[rows] + M)
            lam_dot = np.linalg.solve(A @ np.swapaxes(A, -1, -2), R)
            jac[rows] = ref_jac[rows] + M + np.einsum("nki,nkj->nij", A, lam_dot)
        return jac

    # -- the compiled kernel (gvfield.baselines.kernels) ------------------------------------------------
    def kernel_numbers(self) -> list[float]:
        """[α, m], read by the kernel lines as ``p[…]``."""
        return [self.alpha, self.margin]

    def kernel_lines(self, s: KernelStructure, jac: bool) -> list[str]:
        """v = u* = argmin ‖u − u_P‖² s.t. ∇φᵢᵀu ≥ −α(φᵢ − cᵢ − m) − ∂φᵢ/∂t, by ``qp_solve`` (the kernel
        library's :func:`solve_qp` at one point) where u_P is not feasible; the Jacobian by ``qp_jacobian``
        (J_P where no constraint is active), as :meth:`_jacobian`."""
        n, m, alpha, margin = s.n, len(s.slots), s.number(0), s.number(1)
        lines = [*path_lines(s, self.normalized, jac), "if pbad:", f"    flag |= {FLAG_SINGULAR}", "act = 0"]
        lines += [f"v{a} = u{a}" for a in range(n)]
        lines += [f"vj{a}_{b} = uj{a}_{b}" for a in range(n) for b in range(n)] if jac else []
        if not m:
            return lines
        for i, slot in enumerate(s.slots):
            lines += obstacle_lines(slot, i, s, "h" if jac else "g", time=True)
            rate = f" - ft{i}" if slot.moving else ""
            lines.append(f"b{i} = -{alpha} * (f{i} - p[{slot.offset}] - {margin}){rate}")
        feasible = [f"{summed([f'g{i}_{a} * u{a}' for a in range(n)])} >= b{i}" for i in range(m)]
        solve = _qp_lines(s, jac, alpha)
        return [*lines, f"if not ({' and '.join(feasible)}):", *indented(solve)]


def _qp_lines(s: KernelStructure, jac: bool, alpha: str) -> list[str]:
    """The kernel lines filling the QP's work array (A = ∇φᵢ ``g{i}_a``, b ``b{i}``, u_ref ``u{a}``),
    solving it into v (and, with ``jac``, its Jacobian ``vj``, from the Hessians and ∂∇φᵢ/∂t)."""
    n, m = s.n, len(s.slots)
    b, ref, u = library.qp_offsets.py_func(m, n)[:3]
    solve = [f"qw = np.empty({library.qp_size.py_func(m, n)})"]
    solve += [f"qw[{i * n + a}] = g{i}_{a}" for i in range(m) for a in range(n)]
    solve += [f"qw[{b + i}] = b{i}" for i in range(m)] + [f"qw[{ref + a}] = u{a}" for a in range(n)]
    solve += [f"act = qp_solve(qw, {m}, {n})"] + [f"v{a} = qw[{u + a}]" for a in range(n)]
    if jac:
        solve += [f"qh = np.empty(({m}, {n}, {n}))", f"qt = np.zeros(({m}, {n}))"]
        solve.append(f"qj = np.empty(({n}, {n}))")
        for i, slot in enumerate(s.slots):
            h = symmetric_names(n, f"h{i}_")
            solve += [f"qh[{i}, {a}, {c}] = {h[a][c]}" for a in range(n) for c in range(n)]
            solve += [f"qt[{i}, {a}] = fb{i}_{a}" for a in range(n)] if slot.moving else []
        solve += [f"qj[{a}, {c}] = uj{a}_{c}" for a in range(n) for c in range(n)]
        solve.append(f"qp_jacobian(qw, {m}, {n}, qh, qt, {alpha}, qj)")
        solve += [f"vj{a}_{c} = qj[{a}, {c}]" for a in range(n) for c in range(n)]
    return solve

"""The artificial-potential-field path follower: the path-following field plus Khatib's repulsion.

    v(ξ) = u_P(ξ) + Σᵢ η ρ(dᵢ(ξ)) ∇dᵢ(ξ),    ρ(d) = (1/d − 1/ρ₀)/d² for d < ρ₀, 0 for d ≥ ρ₀,

with u_P = χ̂_P (χ_P when ``normalized=False``), dᵢ a clearance of obstacle i (0 on the repulsive
boundary φᵢ = cᵢ) and the output v with its speed saturated at 1 (``speed="saturate"``), v/‖v‖ or v.
The repulsion is −∇Uᵢ of Khatib's potential Uᵢ = ½η(1/dᵢ − 1/ρ₀)² (Khatib 1986, "FIRAS"), which is 0
beyond the influence distance ρ₀.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import validation
from ..kernels.compiler import FLAG_SINGULAR
from ..kernels.formulas import symmetric_names
from ..kernels.source import numbered
from .base import Baseline, positive
from .kernels import KernelStructure, clearance_lines, indented, obstacle_lines, path_lines
from .terms import DISTANCES, clearance, obstacle_data, path_term

__all__ = ["PotentialFieldFollower"]

#: dᵢ is clamped below at this fraction of ρ₀ (the repulsion stays finite and points along +∇dᵢ, out of
#: the obstacle, at and inside the repulsive boundary).
D_MIN_FRACTION = 1e-6


@dataclass(frozen=True)
class PotentialFieldFollower(Baseline):
    """An artificial-potential-field path follower (Khatib's repulsion added to the path-following field).

    .. math:: v = u_P + Σᵢ η (1/dᵢ − 1/ρ₀)(1/dᵢ²) ∇dᵢ   (terms with dᵢ ≥ ρ₀ are 0),

    u_P = χ̂_P = χ_P/‖χ_P‖ with χ_P = γ₀E∇φ − k_pφ∇φ (eq. eqpvf; its n-D form γ₀⊗(∇φ₁, …) − Σkⱼφⱼ∇φⱼ), or
    χ_P itself (``normalized=False``). The field is the velocity command of ``speed``
    (:func:`~gvfield.baselines.base.scale_speed`): v min(1, 1/‖v‖) by default, v/‖v‖ or v. Where every
    dᵢ ≥ ρ₀ it is u_P (χ̂_P) exactly.

    Parameters
    ----------
    composite
        The composite field whose path, obstacles (φᵢ, cᵢ) and path gains are used.
    eta
        The repulsion gain η > 0 (units of dᵢ³ per unit speed: ‖repulsion‖ = η‖∇dᵢ‖(1/dᵢ − 1/ρ₀)/dᵢ²).
    rho0
        The influence distance ρ₀ > 0, in the units of dᵢ: the repulsion acts where dᵢ < ρ₀. With
        ``distance="level"`` ρ₀ = |cᵢ| is the reactive boundary φᵢ = 0.
    normalized
        True: the path term is the unit field χ̂_P (undefined at the critical points of the path's
        functions); False: χ_P.
    speed
        ``"saturate"`` (speed ≤ 1: the repulsion, unbounded at the boundary, is a velocity command),
        ``"unit"`` (v/‖v‖, undefined where v = 0) or ``"raw"``.
    distance
        ``"level"`` (default): dᵢ = φᵢ − cᵢ, ∇dᵢ = ∇φᵢ; ``"first_order"``: dᵢ = (φᵢ − cᵢ)/‖∇φᵢ‖, the
        first-order estimate of the Euclidean distance to the repulsive boundary (its Jacobian is then
        a central difference: ∇²dᵢ would need third derivatives of φᵢ).

    Notes
    -----
    dᵢ is clamped below at 10⁻⁶ρ₀, so the field stays finite at and inside the repulsive boundary and
    points out of the obstacle there. The Jacobian (``distance="level"``) is analytic:
    J = J_P + Σᵢ η (ρ′(dᵢ)∇dᵢ∇dᵢᵀ + ρ(dᵢ)∇²φᵢ), ρ′(d) = −3/d⁴ + 2/(ρ₀d³), then (I − v̂v̂ᵀ)J/‖v‖ where the
    speed is scaled. The repulsion is continuous at dᵢ = ρ₀ but its derivative jumps there (ρ′(ρ₀) = −1/ρ₀⁴).

    Known to fail: local minima where the path term and the repulsions cancel (a zero of v: a trajectory
    stalls there; with ``speed="unit"`` it chatters around it); oscillation in narrow passages (two opposed
    repulsions); no bypass direction (the repulsion is along ∇dᵢ only, so a head-on obstacle is passed on
    whichever side the path term tips towards); and no guarantee of safety beyond the unbounded repulsion at
    the boundary.
    """

    eta: float = 0.05
    rho0: float = 0.5
    normalized: bool = True
    speed: str = "saturate"
    distance: str = "level"

    #: Tuning grid (issue 7): η spans two decades, ρ₀ from inside the reactive areas to beyond them.
    PARAMETER_GRID: ClassVar[dict[str, tuple]] = {
        "eta": (0.01, 0.03, 0.1, 0.3),
        "rho0": (0.25, 0.5, 1.0),
    }

    def __post_init__(self) -> None:
        self._check_common()
        object.__setattr__(self, "eta", positive("eta", self.eta))
        object.__setattr__(self, "rho0", positive("rho0", self.rho0))
        validation.choice("distance", self.distance, DISTANCES)

    @property
    def analytic_jacobian(self) -> bool:
        """Analytic with ``distance="level"``; the first-order distance's would need third derivatives of φᵢ
        (a central difference of the output is used then)."""
        return self.distance == "level"

    def repulsion_coefficient(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """η ρ(d) and η ρ′(d) for clearances ``d`` (any shape), with d clamped at 10⁻⁶ρ₀ (ρ′ = 0 below)."""
        floor = D_MIN_FRACTION * self.rho0
        clamped = np.maximum(d, floor)
        inside = d < self.rho0
        with np.errstate(all="ignore"):
            rho = np.where(inside, (1.0 / clamped - 1.0 / self.rho0) / clamped**2, 0.0)
            slope = np.where(inside & (d > floor), -3.0 / clamped**4 + 2.0 / (self.rho0 * clamped**3), 0.0)
        return self.eta * rho, self.eta * slope

    def _raw(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        composite = self.composite
        compiled = self._point_compiled(p)
        u_path, path_jac, singular = path_term(composite, p, jacobian, self.normalized, compiled)
        levels = np.array([o.c for o in composite.obstacles])
        first_order = self.distance == "first_order"
        near = None if first_order else (lambda i, phi: phi - levels[i] < self.rho0)
        data = obstacle_data(composite, self.moving_obstacles, p, t, jacobian or first_order, near, compiled)
        dist = clearance(data, levels, self.distance)
        coefficient, slope = self.repulsion_coefficient(dist.d)
        raw = u_path + np.einsum("nm,nmj->nj", coefficient, dist.gradient)
        jac = None
        if jacobian:  # distance == "level": ∇dᵢ = ∇φᵢ, ∇²dᵢ = ∇²φᵢ
            g = dist.gradient
            jac = path_jac + np.einsum("nm,nmi,nmj->nij", slope, g, g)
            jac = jac + np.einsum("nm,nmij->nij", coefficient, data.hessians)
        active = np.any(dist.d < self.rho0, axis=-1)
        return raw, jac, active, singular, u_path, path_jac

    # -- the compiled kernel (gvfield.baselines.kernels) ------------------------------------------------
    def kernel_numbers(self) -> list[float]:
        """[η, ρ₀], read by the kernel lines as ``p[…]``."""
        return [self.eta, self.rho0]

    def kernel_lines(self, s: KernelStructure, jac: bool) -> list[str]:
        """v = u_P + Σᵢ η(1/dᵢ − 1/ρ₀)(1/dᵢ²)∇dᵢ over dᵢ < ρ₀ (dᵢ clamped at 10⁻⁶ρ₀), as :meth:`_raw`; the
        Jacobian (level distance) J_P + Σᵢ η(ρ′(dᵢ)∇φᵢ∇φᵢᵀ + ρ(dᵢ)∇²φᵢ)."""
        n, eta, r0 = s.n, s.number(0), s.number(1)
        first = self.distance == "first_order"
        floor = f"{D_MIN_FRACTION!r} * {r0}"
        lines = [*path_lines(s, self.normalized, jac), "if pbad:", f"    flag |= {FLAG_SINGULAR}", "act = 0"]
        lines += [f"s{a} = 0.0" for a in range(n)]
        lines += [f"s{g}{a}_{b} = 0.0" for g in "gh" for a in range(n) for b in range(n)] if jac else []
        for i, slot in enumerate(s.slots):
            lines += clearance_lines(slot, i, s, first, "h")
            grad = numbered(f"gd{i}_" if first else f"g{i}_", n)
            branch = [] if first else obstacle_lines(slot, i, s, "h" if jac else "g")
            branch += ["act = 1", f"cl = max(cd{i}, {floor})"]
            branch.append(f"co = {eta} * ((1.0 / cl - 1.0 / {r0}) / (cl * cl))")
            branch += [f"s{a} += co * {grad[a]}" for a in range(n)]
            if jac:
                slope = f"{eta} * (-3.0 / (cl * cl * cl * cl) + 2.0 / ({r0} * (cl * cl * cl)))"
                branch.append(f"sl = {slope} if cd{i} > {floor} else 0.0")
                h = symmetric_names(n, f"h{i}_")
                branch += [f"sg{a}_{b} += sl * {grad[a]} * {grad[b]}" for a in range(n) for b in range(n)]
                branch += [f"sh{a}_{b} += co * {h[a][b]}" for a in range(n) for b in range(n)]
            lines += [f"if cd{i} < {r0}:", *indented(branch)]
        lines += [f"v{a} = u{a} + s{a}" for a in range(n)]
        if jac:
            lines += [f"vj{a}_{b} = uj{a}_{b} + sg{a}_{b} + sh{a}_{b}" for a in range(n) for b in range(n)]
        return lines

"""The weighted-sum blend of the path-following and reactive fields with distance-decay weights.

    v(ξ) = ∏ᵢ(1 − wᵢ(ξ)) u_P(ξ) + Σᵢ wᵢ(ξ) u_Rᵢ(ξ),    wᵢ = exp(−max(dᵢ, 0)/λ),

the kind of blend (Zhu et al. 2019, Wilhelm and Clem 2019) that the paper's introduction contrasts its
composite field with: the same structure as eq. eqcompvf, ∏Sᵢχ̂_P + ΣZᵢχ̂_Rᵢ, but with the exponential
decays 1 − wᵢ and wᵢ in place of the zero-in/zero-out bump functions Sᵢ and Zᵢ, which are exactly 0 or 1
outside the mixed area. Here every reactive field leaks into the whole plane and the path field into
the whole reactive area.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import validation
from ..kernels.compiler import FLAG_SINGULAR, moving_lines
from ..kernels.formulas import upper
from ..kernels.layout import Slot
from ..kernels.source import joined, numbered, numbered_matrix
from .base import Baseline, positive
from .kernels import KernelStructure, clearance_lines, indented, obstacle_lines, path_lines
from .terms import DISTANCES, clearance, obstacle_data, path_term, reactive_term

__all__ = ["WeightedBlend"]

#: wᵢ is set to exactly 0 where dᵢ/λ exceeds this (e^{−40} ≈ 4·10⁻¹⁸, far below any tolerance), so that
#: far from every obstacle the blend is u_P exactly.
CUTOFF = 40.0


@dataclass(frozen=True)
class WeightedBlend(Baseline):
    """A weighted sum of the path-following and reactive fields with a distance-decay weight.

    .. math:: v = ∏ᵢ(1 − wᵢ) u_P + Σᵢ wᵢ u_Rᵢ,   wᵢ = exp(−max(dᵢ, 0)/λ)  (0 where dᵢ > 40λ),

    u_P = χ̂_P and u_Rᵢ = χ̂_Rᵢ (χ_Rᵢ = γᵢE∇φᵢ − k_rᵢφᵢ∇φᵢ, eq. eqrvf; χ′_Rᵢ for a moving obstacle;
    χ_P, χ_Rᵢ when ``normalized=False``), dᵢ the clearance of obstacle i (0 on the repulsive boundary)
    and the field v with its speed saturated at 1 (``speed="saturate"``; with unit fields ‖v‖ ≤ 1
    unless several weights overlap), v/‖v‖ or v. With one obstacle this is
    (1 − w)χ̂_P + wχ̂_R. The total obstacle weight W = 1 − ∏(1 − wᵢ) is the probabilistic "or" of the wᵢ
    (≈ max wᵢ where one obstacle is near, 1 on and inside any repulsive area, where v = Σwᵢu_Rᵢ);
    each reactive field keeps its own weight wᵢ, so two nearby obstacles add their fields as the
    paper's ΣZᵢχ̂_Rᵢ does. Where every dᵢ > 40λ the field is u_P (χ̂_P) exactly.

    Parameters
    ----------
    composite
        The composite field whose path, obstacles (φᵢ, cᵢ, reactive gains and directions) are used.
    decay
        The decay length λ > 0, in the units of dᵢ: wᵢ = 1/e at dᵢ = λ.
    normalized
        True: the unit fields χ̂_P, χ̂_Rᵢ are blended (as eq. eqcompvf); False: χ_P, χ_Rᵢ.
    speed
        ``"saturate"`` (default), ``"unit"`` (v/‖v‖, undefined where v = 0) or ``"raw"``.
    distance
        ``"level"`` (default): dᵢ = φᵢ − cᵢ; ``"first_order"``: dᵢ = (φᵢ − cᵢ)/‖∇φᵢ‖ (see
        :func:`~gvfield.baselines.clearance`).

    Notes
    -----
    The Jacobian is analytic: J = P J_P + u_P∇Pᵀ + Σᵢ (wᵢJ_Rᵢ + u_Rᵢ∇wᵢᵀ) with P = ∏(1 − wᵢ),
    ∇P = −Σᵢ ∏_{j≠i}(1 − wⱼ)∇wᵢ, ∇wᵢ = −(wᵢ/λ)∇dᵢ for 0 < dᵢ < 40λ (0 elsewhere; wᵢ has a kink at
    dᵢ = 0 and a jump of e^{−40} at dᵢ = 40λ), then (I − v̂v̂ᵀ)J/‖v‖ where the speed is scaled.

    Known to fail: the path field is never switched off near an obstacle (only inside the repulsive
    area), so where χ̂_P points into the obstacle and the weights balance, v has zeros — stable
    equilibria outside the repulsive area, or a slow crawl along it; the reactive fields perturb the
    path far from the obstacles (the path error does not decrease monotonically outside the reactive
    areas, Objective 3); overlapping weights of nearby obstacles add up (Lemma "A common limitation"
    holds whatever the decay function).
    """

    decay: float = 0.1
    normalized: bool = True
    speed: str = "saturate"
    distance: str = "level"

    #: Tuning grid (issue 7): the decay length λ from well inside to beyond the reactive areas.
    PARAMETER_GRID: ClassVar[dict[str, tuple]] = {"decay": (0.03, 0.1, 0.3, 1.0)}

    def __post_init__(self) -> None:
        self._check_common()
        object.__setattr__(self, "decay", positive("decay", self.decay))
        validation.choice("distance", self.distance, DISTANCES)

    def weights(self, d: np.ndarray) -> np.ndarray:
        """wᵢ = exp(−max(dᵢ, 0)/λ), exactly 0 where dᵢ > 40λ, for clearances ``d`` (any shape)."""
        scaled = np.maximum(d, 0.0) / self.decay
        with np.errstate(over="ignore", invalid="ignore"):
            return np.where(scaled > CUTOFF, 0.0, np.exp(-np.minimum(scaled, CUTOFF)))

    def _raw(self, p: np.ndarray, t: float, jacobian: bool) -> tuple:
        composite = self.composite
        compiled = self._point_compiled(p)
        u_path, path_jac, bad_path = path_term(composite, p, jacobian, self.normalized, compiled)
        levels = np.array([o.c for o in composite.obstacles])
        near = (
            None
            if self.distance == "first_order"
            else (lambda i, phi: phi - levels[i] <= CUTOFF * self.decay)
        )
        data = obstacle_data(composite, self.moving_obstacles, p, t, jacobian, near, compiled)
        dist = clearance(data, levels, self.distance, gradient=jacobian)
        w = self.weights(dist.d)
        product = np.prod(1.0 - w, axis=-1)
        singular = bad_path & (product > 0.0)
        raw = product[:, None] * u_path
        jac = product[:, None, None] * path_jac if jacobian else None
        for i in range(len(composite.obstacles)):
            near = w[:, i] > 0.0
            if not np.any(near):
                continue
            u_r, r_jac, bad = reactive_term(
                composite, i, p, t, jacobian, self.normalized, data, self.moving_obstacles[i]
            )
            singular |= bad & near
            u_r = np.where(near[:, None], u_r, 0.0)
            raw = raw + w[:, i, None] * u_r
            if jacobian:
                inside = near & (dist.d[:, i] > 0.0)
                rate = np.where(inside, -w[:, i] / self.decay, 0.0)
                grad_w = rate[:, None] * dist.gradient[:, i]
                others = np.prod(np.delete(1.0 - w, i, axis=-1), axis=-1)
                r_jac = np.where(near[:, None, None], r_jac, 0.0)
                jac = jac + w[:, i, None, None] * r_jac + u_r[:, :, None] * grad_w[:, None, :]
                jac = jac - others[:, None, None] * u_path[:, :, None] * grad_w[:, None, :]
        active = np.any(w > 0.0, axis=-1)
        return raw, jac, active, singular, u_path, path_jac

    # -- the compiled kernel (gvfield.baselines.kernels) ------------------------------------------------
    def kernel_numbers(self) -> list[float]:
        """[λ], read by the kernel lines as ``p[…]``."""
        return [self.decay]

    def kernel_lines(self, s: KernelStructure, jac: bool) -> list[str]:
        """v = ∏(1 − wᵢ)u_P + Σwᵢu_Rᵢ, wᵢ = exp(−max(dᵢ, 0)/λ) (0 beyond 40λ), as :meth:`_raw`; the Jacobian
        P J_P + Σᵢ(wᵢJ_Rᵢ + u_Rᵢ∇wᵢᵀ − ∏_{j≠i}(1 − wⱼ) u_P∇wᵢᵀ)."""
        n, decay, first = s.n, s.number(0), self.distance == "first_order"
        lines = [*path_lines(s, self.normalized, jac), "act = 0"]
        for i, slot in enumerate(s.slots):
            lines += clearance_lines(slot, i, s, first, "h" if jac else "g")
            lines += [f"bw{i} = 0.0"] + [f"ur{i}_{a} = 0.0" for a in range(n)]
            lines += [f"sc = max(cd{i}, 0.0) / {decay}", f"if not sc > {CUTOFF!r}:"]
            lines.append(f"    bw{i} = math.exp(-sc)")
            lines += [f"    if bw{i} > 0.0:", *indented(self._reactive_kernel_lines(slot, i, s, jac), 2)]
        weights = [f"(1.0 - bw{i})" for i in range(len(s.slots))]
        lines.append(f"pr = {' * '.join(weights) or '1.0'}")
        lines += ["if pbad and pr > 0.0:", f"    flag |= {FLAG_SINGULAR}"]
        lines += [f"v{a} = pr * u{a}" for a in range(n)]
        lines += [f"v{a} = v{a} + bw{i} * ur{i}_{a}" for i in range(len(s.slots)) for a in range(n)]
        return lines + _jacobian_kernel_lines(n, weights) if jac else lines

    def _reactive_kernel_lines(self, slot: Slot, i: int, s: KernelStructure, jac: bool) -> list[str]:
        """Where wᵢ > 0: u_Rᵢ = χ̂_Rᵢ ``ur{i}_a`` (χ′_Rᵢ for a moving obstacle; ∂u_Rᵢ/∂ξ ``urj{i}_a_b``) and
        ∇wᵢ = −(wᵢ/λ)∇dᵢ ``gw{i}_a`` (0 where dᵢ ≤ 0)."""
        n, first = s.n, self.distance == "first_order"
        k, gamma, decay = f"p[{slot.offset + 1}]", f"p[{slot.offset + 2}]", s.number(0)
        kind = "h" if jac else "g"
        lines = ["act = 1"] + ([] if first else obstacle_lines(slot, i, s, kind))
        lines += [f"f = f{i}"] + [f"g{a} = g{i}_{a}" for a in range(n)]
        hess = upper(n, "h")
        lines += [f"{h} = h{i}_{h[1:]}" for h in hess] if jac else []
        out = numbered("v", n) + (numbered_matrix("j", n) if jac else [])
        args = joined(["f", *numbered("g", n), *(hess if jac else [])])
        suffix = "_jac" if jac else ""
        lines.append(f"{joined(out)} = gvf{suffix}_{n}_1({args}, {k}, {gamma}{slot.constant_args()})")
        if slot.moving:
            lines += moving_lines(slot, "jacobian" if jac else "field", n, s.x)
        if self.normalized:
            lines.append(f"{joined(out)}, nrm = normalize{suffix}_{n}({joined(out)})")
            lines += ["if nrm == 0.0:", f"    flag |= {FLAG_SINGULAR}"]
        lines += [f"ur{i}_{a} = v{a}" for a in range(n)]
        if jac:
            grad = numbered(f"gd{i}_" if first else f"g{i}_", n)
            lines += [f"urj{i}_{a}_{b} = j{a}_{b}" for a in range(n) for b in range(n)]
            lines.append(f"rate = -bw{i} / {decay} if cd{i} > 0.0 else 0.0")
            lines += [f"gw{i}_{a} = rate * {grad[a]}" for a in range(n)]
        return lines


def _jacobian_kernel_lines(n: int, weights: list[str]) -> list[str]:
    """The kernel lines of ∂v/∂ξ ``vj`` = P J_P + Σᵢ(wᵢJ_Rᵢ + u_Rᵢ∇wᵢᵀ − ∏_{j≠i}(1 − wⱼ) u_P∇wᵢᵀ), from the
    obstacles' factors ``weights`` (1 − wᵢ)."""
    pairs = [(a, b) for a in range(n) for b in range(n)]
    lines = [f"vj{a}_{b} = pr * uj{a}_{b}" for a, b in pairs]
    for i in range(len(weights)):
        others = " * ".join(w for j, w in enumerate(weights) if j != i) or "1.0"
        block = [f"ot = {others}"]
        block += [f"vj{a}_{b} = vj{a}_{b} + bw{i} * urj{i}_{a}_{b} + ur{i}_{a} * gw{i}_{b}" for a, b in pairs]
        block += [f"vj{a}_{b} = vj{a}_{b} - ot * u{a} * gw{i}_{b}" for a, b in pairs]
        lines += [f"if bw{i} > 0.0:", *indented(block)]
    return lines

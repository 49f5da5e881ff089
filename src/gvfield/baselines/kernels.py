"""The baselines' compiled kernels: generated numba modules with the point functions and loops of a
composite field's (:mod:`gvfield.kernels.compiler`), for the baseline's velocity command.

A baseline's module is built from the same pieces as its composite field's: the kernel library, the
guiding fields ``gvf_{n}_{m}`` / ``gvf_{n}_1`` and normalizations of :mod:`gvfield.kernels.formulas`, the
:class:`~gvfield.kernels.parts.KernelPart` of every distinct path and obstacle function (φᵢ, ∇φᵢ, ∇²φᵢ,
∂φᵢ/∂t) and, for the barrier filter, the exact QP of the kernel library's baseline section (``qp_solve``,
``qp_jacobian``). Its point functions have the composite's signatures —
``point_field(x0, …, x{n-1}, t, p) -> (r0, …, flag)``, ``point_jacobian`` (+ J row-major) and
``point_derivatives`` (+ ∂χ/∂t) — so the batch loops (:mod:`gvfield.batch.simulator`,
:mod:`gvfield.batch.cars`) and :class:`~gvfield.control.controller.Controller` run them unchanged.

The parameter vector is the composite's (:func:`gvfield.kernels.compiler.parameter_layout`) followed by the
baseline's own numbers — [η, ρ₀] (APF), [α, m] (CBF), [λ] (blend) — so the source depends on the structure
only (the composite's structure, the class and its ``normalized``, ``speed`` and ``distance``): all scenarios
of one structure and every setting of a tuning grid share one compiled module.

The lines follow the NumPy reference (:mod:`gvfield.baselines`) operation by operation, so the two agree
to rounding: u_P = χ̂_P; per obstacle φᵢ alone first, its gradient (Hessian) only where it contributes
(dᵢ < ρ₀ for the APF, wᵢ > 0 for the blend; always for the CBF's constraints); the raw field v; the
speed scaling; χ̂_P itself where no obstacle contributes (``normalized``). Where the reference takes a
central difference — the Jacobian of the APF with ``distance="first_order"`` and ∂χ/∂t with a moving
obstacle — the kernel takes the same one of its ``point_field``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..kernels import library
from ..kernels.compiler import (
    FLAG_BAD_INPUT,
    FLAG_NONFINITE,
    FLAG_SINGULAR,
    CompiledField,
    Layout,
    Slot,
    evaluation_functions,
    inline_module,
    joined,
    library_functions,
    library_source,
    moving_lines,
    not_finite_test,
    numbered,
    numbered_matrix,
    obstacle_slots,
    output_names,
)
from ..kernels.formulas import symmetric_names, upper
from ..kernels.parts import KernelPart
from .barrier import BarrierFilter
from .base import FD_STEP
from .blend import CUTOFF, WeightedBlend
from .potential import D_MIN_FRACTION, PotentialFieldFollower

__all__ = ["compiled_baseline", "kernel_source"]


@dataclass(frozen=True)
class _Structure:
    """What the generated lines need: the dimension, the path's parts, the obstacles' slots, the layout
    and the offset of the baseline's own numbers in the parameter vector."""

    n: int
    surfaces: list[KernelPart]
    slots: list[Slot]
    layout: Layout
    own: int

    @property
    def x(self) -> str:
        return joined(numbered("x", self.n))

    def number(self, k: int) -> str:
        """The baseline's k-th number, ``p[…]``."""
        return f"p[{self.own + k}]"


def _indent(lines: list[str], depth: int = 1) -> list[str]:
    return [" " * (4 * depth) + line for line in lines]


def _sum(terms: list[str]) -> str:
    return " + ".join(terms)


# -- the terms ----------------------------------------------------------------------------------------
def _path_lines(s: _Structure, normalized: bool, jac: bool) -> list[str]:
    """u = χ̂_P (or χ_P) ``u0…`` (and ∂u/∂ξ ``uj0_0…``), ``pbad`` where χ̂_P is undefined (χ_P = 0)."""
    n, m = s.n, len(s.surfaces)
    lines = []
    for i, (part, offset) in enumerate(zip(s.surfaces, s.layout.surface_offsets, strict=True)):
        own = numbered(f"pg{i + 1}_", n) + (upper(n, f"ph{i + 1}_") if jac else [])
        kind = "h" if jac else "g"
        lines.append(f"pf{i + 1}, {joined(own)} = {part.name}_{kind}({s.x}, t, p, {offset})")
    values = [f"pf{i + 1}" for i in range(m)]
    grads = [g for i in range(m) for g in numbered(f"pg{i + 1}_", n)]
    tail = joined([f"p[{2 + i}]" for i in range(m)] + [f"p[{2 + m}]"])
    out = numbered("u", n) + (numbered_matrix("uj", n) if jac else [])
    if jac:
        hess = [h for i in range(m) for h in upper(n, f"ph{i + 1}_")]
        lines.append(f"{joined(out)} = gvf_jac_{n}_{m}({joined(values + grads + hess)}, {tail})")
    else:
        lines.append(f"{joined(out)} = gvf_{n}_{m}({joined(values + grads)}, {tail})")
    if not normalized:
        return [*lines, "pbad = False"]
    suffix = "_jac" if jac else ""
    return [*lines, f"{joined(out)}, unrm = normalize{suffix}_{n}({joined(out)})", "pbad = unrm == 0.0"]


def _obstacle_lines(slot: Slot, i: int, s: _Structure, kind: str, time: bool = False) -> list[str]:
    """φᵢ ``f{i}`` (kind ``"v"``), with ∇φᵢ ``g{i}_a`` (``"g"``), with ∇²φᵢ ``h{i}_a_b`` (``"h"``, upper
    triangle); with ``time`` and a moving obstacle also ∂φᵢ/∂t ``ft{i}`` and ∂∇φᵢ/∂t ``fb{i}_a``."""
    n, name = s.n, slot.part.name
    names = [f"f{i}"]
    if kind != "v":
        names += numbered(f"g{i}_", n) + (upper(n, f"h{i}_") if kind == "h" else [])
    lines = [f"{joined(names)} = {name}_{kind}({s.x}, t, p, {slot.numbers})"]
    if time and slot.moving:
        lines.append(f"ft{i}, {joined(numbered(f'fb{i}_', n))} = {name}_t({s.x}, t, p, {slot.numbers})")
    return lines


def _first_order_lines(i: int, n: int, c: str, gradient: bool) -> list[str]:
    """dᵢ = (φᵢ − cᵢ)/‖∇φᵢ‖ ``cd{i}`` (±∞ where ∇φᵢ = 0) and, with ``gradient``, ∇dᵢ ``gd{i}_a`` =
    ∇φᵢ/‖∇φᵢ‖ − (φᵢ − cᵢ)∇²φᵢ∇φᵢ/‖∇φᵢ‖³ (0 where ∇φᵢ = 0); see :func:`~gvfield.baselines.clearance`."""
    g, gd = numbered(f"g{i}_", n), numbered(f"gd{i}_", n)
    lines = [f"ex{i} = f{i} - {c}", f"gn{i} = math.sqrt({_sum([f'{v} * {v}' for v in g])})"]
    lines += [f"if gn{i} == 0.0:", f"    cd{i} = math.inf if ex{i} > 0.0 else -math.inf"]
    lines += _indent([f"{v} = 0.0" for v in gd]) if gradient else []
    lines += ["else:", f"    cd{i} = ex{i} / gn{i}"]
    if gradient:
        h = symmetric_names(n, f"h{i}_")
        lines += _indent([f"cu{a} = {_sum([f'{h[a][b]} * {g[b]}' for b in range(n)])}" for a in range(n)])
        cube = f"(gn{i} * gn{i} * gn{i})"
        lines += _indent([f"{gd[a]} = {g[a]} / gn{i} - ex{i} / {cube} * cu{a}" for a in range(n)])
    return lines


def _clearance_lines(slot: Slot, i: int, s: _Structure, first_order: bool, kind: str) -> list[str]:
    """dᵢ ``cd{i}``: φᵢ − cᵢ from φᵢ alone, or the first-order distance from φᵢ, ∇φᵢ (∇²φᵢ for ``"h"``)."""
    c = f"p[{slot.offset}]"
    if not first_order:
        return [*_obstacle_lines(slot, i, s, "v"), f"cd{i} = f{i} - {c}"]
    return _obstacle_lines(slot, i, s, kind) + _first_order_lines(i, s.n, c, kind == "h")


# -- the three formulas: lines computing the raw field v (∂v/∂ξ ``vj``), ``act`` and flags -----------------
def _potential_lines(baseline: PotentialFieldFollower, s: _Structure, jac: bool) -> list[str]:
    """v = u_P + Σᵢ η(1/dᵢ − 1/ρ₀)(1/dᵢ²)∇dᵢ over dᵢ < ρ₀ (dᵢ clamped at 10⁻⁶ρ₀); the Jacobian (level
    distance) J_P + Σᵢ η(ρ′(dᵢ)∇φᵢ∇φᵢᵀ + ρ(dᵢ)∇²φᵢ)."""
    n, eta, r0 = s.n, s.number(0), s.number(1)
    first = baseline.distance == "first_order"
    floor = f"{D_MIN_FRACTION!r} * {r0}"
    lines = [*_path_lines(s, baseline.normalized, jac), "if pbad:", f"    flag |= {FLAG_SINGULAR}", "act = 0"]
    lines += [f"s{a} = 0.0" for a in range(n)]
    lines += [f"s{g}{a}_{b} = 0.0" for g in "gh" for a in range(n) for b in range(n)] if jac else []
    for i, slot in enumerate(s.slots):
        lines += _clearance_lines(slot, i, s, first, "h")
        grad = numbered(f"gd{i}_" if first else f"g{i}_", n)
        branch = [] if first else _obstacle_lines(slot, i, s, "h" if jac else "g")
        branch += ["act = 1", f"cl = max(cd{i}, {floor})"]
        branch.append(f"co = {eta} * ((1.0 / cl - 1.0 / {r0}) / (cl * cl))")
        branch += [f"s{a} += co * {grad[a]}" for a in range(n)]
        if jac:
            slope = f"{eta} * (-3.0 / (cl * cl * cl * cl) + 2.0 / ({r0} * (cl * cl * cl)))"
            branch.append(f"sl = {slope} if cd{i} > {floor} else 0.0")
            h = symmetric_names(n, f"h{i}_")
            branch += [f"sg{a}_{b} += sl * {grad[a]} * {grad[b]}" for a in range(n) for b in range(n)]
            branch += [f"sh{a}_{b} += co * {h[a][b]}" for a in range(n) for b in range(n)]
        lines += [f"if cd{i} < {r0}:", *_indent(branch)]
    lines += [f"v{a} = u{a} + s{a}" for a in range(n)]
    if jac:
        lines += [f"vj{a}_{b} = uj{a}_{b} + sg{a}_{b} + sh{a}_{b}" for a in range(n) for b in range(n)]
    return lines


def _barrier_lines(baseline: BarrierFilter, s: _Structure, jac: bool) -> list[str]:
    """v = u* = argmin ‖u − u_P‖² s.t. ∇φᵢᵀu ≥ −α(φᵢ − cᵢ − m) − ∂φᵢ/∂t, by ``qp_solve`` where u_P is not
    feasible; the Jacobian by ``qp_jacobian`` (J_P where no constraint is active)."""
    n, m, alpha, margin = s.n, len(s.slots), s.number(0), s.number(1)
    lines = [*_path_lines(s, baseline.normalized, jac), "if pbad:", f"    flag |= {FLAG_SINGULAR}", "act = 0"]
    lines += [f"v{a} = u{a}" for a in range(n)]
    lines += [f"vj{a}_{b} = uj{a}_{b}" for a in range(n) for b in range(n)] if jac else []
    if not m:
        return lines
    for i, slot in enumerate(s.slots):
        lines += _obstacle_lines(slot, i, s, "h" if jac else "g", time=True)
        rate = f" - ft{i}" if slot.moving else ""
        lines.append(f"b{i} = -{alpha} * (f{i} - p[{slot.offset}] - {margin}){rate}")
    feasible = [f"{_sum([f'g{i}_{a} * u{a}' for a in range(n)])} >= b{i}" for i in range(m)]
    b, ref, u = library._qp_offsets.py_func(m, n)[:3]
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
    return [*lines, f"if not ({' and '.join(feasible)}):", *_indent(solve)]


def _reactive_lines(baseline: WeightedBlend, slot: Slot, i: int, s: _Structure, jac: bool) -> list[str]:
    """Where wᵢ > 0: u_Rᵢ = χ̂_Rᵢ ``ur{i}_a`` (χ′_Rᵢ for a moving obstacle; ∂u_Rᵢ/∂ξ ``urj{i}_a_b``) and
    ∇wᵢ = −(wᵢ/λ)∇dᵢ ``gw{i}_a`` (0 where dᵢ ≤ 0)."""
    n, first = s.n, baseline.distance == "first_order"
    k, gamma, decay = f"p[{slot.offset + 1}]", f"p[{slot.offset + 2}]", s.number(0)
    kind = "h" if jac else "g"
    lines = ["act = 1"] + ([] if first else _obstacle_lines(slot, i, s, kind))
    lines += [f"f = f{i}"] + [f"g{a} = g{i}_{a}" for a in range(n)]
    hess = upper(n, "h")
    lines += [f"{h} = h{i}_{h[1:]}" for h in hess] if jac else []
    constants = "".join(f", p[{slot.offset + 3 + int(slot.moving) + j}]" for j in range(slot.constants * n))
    out = numbered("v", n) + (numbered_matrix("j", n) if jac else [])
    args = joined(["f", *numbered("g", n), *(hess if jac else [])])
    lines.append(f"{joined(out)} = gvf{'_jac' if jac else ''}_{n}_1({args}, {k}, {gamma}{constants})")
    if slot.moving:
        lines += moving_lines(slot, "jacobian" if jac else "field", n, s.x)
    if baseline.normalized:
        lines.append(f"{joined(out)}, nrm = normalize{'_jac' if jac else ''}_{n}({joined(out)})")
        lines += ["if nrm == 0.0:", f"    flag |= {FLAG_SINGULAR}"]
    lines += [f"ur{i}_{a} = v{a}" for a in range(n)]
    if jac:
        grad = numbered(f"gd{i}_" if first else f"g{i}_", n)
        lines += [f"urj{i}_{a}_{b} = j{a}_{b}" for a in range(n) for b in range(n)]
        lines.append(f"rate = -bw{i} / {decay} if cd{i} > 0.0 else 0.0")
        lines += [f"gw{i}_{a} = rate * {grad[a]}" for a in range(n)]
    return lines


def _blend_lines(baseline: WeightedBlend, s: _Structure, jac: bool) -> list[str]:
    """v = ∏(1 − wᵢ)u_P + Σwᵢu_Rᵢ, wᵢ = exp(−max(dᵢ, 0)/λ) (0 beyond 40λ); the Jacobian
    P J_P + Σᵢ(wᵢJ_Rᵢ + u_Rᵢ∇wᵢᵀ − ∏_{j≠i}(1 − wⱼ) u_P∇wᵢᵀ)."""
    n, decay, first = s.n, s.number(0), baseline.distance == "first_order"
    lines = [*_path_lines(s, baseline.normalized, jac), "act = 0"]
    for i, slot in enumerate(s.slots):
        lines += _clearance_lines(slot, i, s, first, "h" if jac else "g")
        lines += [f"bw{i} = 0.0"] + [f"ur{i}_{a} = 0.0" for a in range(n)]
        lines += [f"sc = max(cd{i}, 0.0) / {decay}", f"if not sc > {CUTOFF!r}:", f"    bw{i} = math.exp(-sc)"]
        lines += [f"    if bw{i} > 0.0:", *_indent(_reactive_lines(baseline, slot, i, s, jac), 2)]
    weights = [f"(1.0 - bw{i})" for i in range(len(s.slots))]
    lines.append(f"pr = {' * '.join(weights) or '1.0'}")
    lines += ["if pbad and pr > 0.0:", f"    flag |= {FLAG_SINGULAR}"]
    lines += [f"v{a} = pr * u{a}" for a in range(n)]
    lines += [f"v{a} = v{a} + bw{i} * ur{i}_{a}" for i in range(len(s.slots)) for a in range(n)]
    if not jac:
        return lines
    pairs = [(a, b) for a in range(n) for b in range(n)]
    lines += [f"vj{a}_{b} = pr * uj{a}_{b}" for a, b in pairs]
    for i in range(len(s.slots)):
        others = " * ".join(w for j, w in enumerate(weights) if j != i) or "1.0"
        block = [f"ot = {others}"]
        block += [f"vj{a}_{b} = vj{a}_{b} + bw{i} * urj{i}_{a}_{b} + ur{i}_{a} * gw{i}_{b}" for a, b in pairs]
        block += [f"vj{a}_{b} = vj{a}_{b} - ot * u{a} * gw{i}_{b}" for a, b in pairs]
        lines += [f"if bw{i} > 0.0:", *_indent(block)]
    return lines


_FORMULAS = {
    PotentialFieldFollower: (_potential_lines, lambda b: [b.eta, b.rho0]),
    BarrierFilter: (_barrier_lines, lambda b: [b.alpha, b.margin]),
    WeightedBlend: (_blend_lines, lambda b: [b.decay]),
}


# -- the point functions --------------------------------------------------------------------------------
def _speed_lines(speed: str, n: int, jac: bool) -> list[str]:
    """The command ``r`` (``a``) from v (``vj``): v, v/‖v‖ (singular where v = 0) or v min(1, 1/‖v‖)."""
    raw = numbered("v", n) + (numbered_matrix("vj", n) if jac else [])
    out = numbered("r", n) + (numbered_matrix("a", n) if jac else [])
    copy = [f"{o} = {v}" for o, v in zip(out, raw, strict=True)]
    if speed == "raw":
        return copy
    lines = [f"{joined(out)}, snrm = normalize{'_jac' if jac else ''}_{n}({joined(raw)})"]
    if speed == "unit":
        return [*lines, "if snrm == 0.0:", f"    flag |= {FLAG_SINGULAR}"]
    return [*lines, "if not snrm > 1.0:", *_indent(copy)]


def _command_body(baseline: Any, s: _Structure, mode: str) -> list[str]:
    """The outputs of ``mode`` (``"field"`` or an analytic ``"jacobian"``) and ``flag`` at ``x``."""
    jac, n = mode == "jacobian", s.n
    formula, _ = _FORMULAS[type(baseline)]
    body = ["flag = 0", *formula(baseline, s, jac)]
    speed = _speed_lines(baseline.speed, n, jac)
    if baseline.normalized:  # no obstacle contributes: χ̂_P itself
        path = numbered("u", n) + (numbered_matrix("uj", n) if jac else [])
        out = output_names(mode, n)
        copy = [f"{o} = {u}" for o, u in zip(out, path, strict=True)]
        body += ["if act:", *_indent(speed), "else:", *_indent(copy)]
    else:
        body += speed
    checked = output_names(mode, n) + [f"f{i}" for i in range(len(s.slots))]
    body += [f"if {not_finite_test(checked)}:", f"    flag |= {FLAG_NONFINITE}"]
    guard = [f"if {not_finite_test(numbered('x', n))}:"]
    guard += [f"    {v} = 0.0" for v in output_names(mode, n)] + [f"    flag = {FLAG_BAD_INPUT}"]
    return [*guard, "else:", *_indent(body)]


def _central_jacobian_body(n: int) -> list[str]:
    """χ from ``point_field`` and ∂χ/∂ξⱼ ≈ (χ(ξ + hⱼeⱼ) − χ(ξ − hⱼeⱼ))/2hⱼ, hⱼ = 10⁻⁶ max(1, |ξⱼ|)."""
    x = numbered("x", n)
    lines = [f"{joined(numbered('r', n))}, flag = point_field({joined(x)}, t, p)"]
    for j in range(n):
        lines.append(f"hx = {FD_STEP!r} * max(1.0, abs(x{j}))")
        for sign, name in (("+", "cp"), ("-", "cm")):
            moved = [f"x{k} {sign} hx" if k == j else x[k] for k in range(n)]
            lines.append(f"{joined(numbered(name, n))}, fl = point_field({joined(moved)}, t, p)")
        lines += [f"a{a}_{j} = (cp{a} - cm{a}) / (2.0 * hx)" for a in range(n)]
    return [*lines, f"if {not_finite_test(numbered_matrix('a', n))}:", f"    flag |= {FLAG_NONFINITE}"]


def _derivatives_body(n: int, moving: bool) -> list[str]:
    """χ and ∂χ/∂ξ from ``point_jacobian``; ∂χ/∂t = 0 (static obstacles) or the central difference
    (χ(t + h) − χ(t − h))/2h, h = 10⁻⁶ max(1, |t|), of ``point_field``."""
    x = joined(numbered("x", n))
    lines = [f"{joined(output_names('jacobian', n))}, flag = point_jacobian({x}, t, p)"]
    if not moving:
        return lines + [f"d{a} = 0.0" for a in range(n)]
    lines.append(f"ht = {FD_STEP!r} * max(1.0, abs(t))")
    lines.append(f"{joined(numbered('cp', n))}, fl = point_field({x}, t + ht, p)")
    lines.append(f"{joined(numbered('cm', n))}, fl = point_field({x}, t - ht, p)")
    lines += [f"d{a} = (cp{a} - cm{a}) / (2.0 * ht)" for a in range(n)]
    return [*lines, f"if {not_finite_test(numbered('d', n))}:", f"    flag |= {FLAG_NONFINITE}"]


def _point_body(baseline: Any, s: _Structure, mode: str) -> list[str]:
    if mode == "derivatives":
        return _derivatives_body(s.n, baseline.moving)
    if mode == "jacobian" and not baseline._analytic_jacobian:
        return _central_jacobian_body(s.n)
    return _command_body(baseline, s, mode)


def kernel_source(baseline: Any) -> tuple[str, np.ndarray]:
    """The kernel module's source of a baseline (structure only) and its parameter vector."""
    if type(baseline) not in _FORMULAS:
        raise TypeError(f"no kernel generator for {type(baseline).__name__}")
    composite = baseline.composite
    surfaces, slots, layout = obstacle_slots(composite)
    n = composite.dim
    s = _Structure(n, surfaces, slots, layout, len(layout.params))
    distinct = {part.name: part.source for part in surfaces}
    for slot in slots:
        distinct[slot.part.name] = slot.part.source
        if slot.error is not None:
            distinct[slot.error.name] = slot.error.source
    options = f"normalized={baseline.normalized}, speed={baseline.speed!r}"
    options += f", distance={baseline.distance!r}" if hasattr(baseline, "distance") else ""
    pieces = [
        f"# Generated by gvfield.baselines for {type(baseline).__name__}({options}): do not edit.",
        library_source(),
        library_source("baseline"),
        *library_functions(n, len(surfaces), slots),
        *distinct.values(),
        *evaluation_functions(lambda mode: _point_body(baseline, s, mode), n),
    ]
    numbers = np.array(_FORMULAS[type(baseline)][1](baseline), dtype=float)
    return inline_module(pieces), np.concatenate([layout.params, numbers])


def compiled_baseline(baseline: Any) -> CompiledField:
    """The compiled evaluation of a baseline (its module generated, or loaded from the cache)."""
    return CompiledField.from_source(*kernel_source(baseline))

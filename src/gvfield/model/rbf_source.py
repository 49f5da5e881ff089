"""The compiled-kernel source of an RBF interpolant φ(q) = −1 + Σₖ ωₖ f(‖q − q⁽ᵏ⁾‖) (see :mod:`.rbf`).

Five numba functions per structure (kernel f, dimension n, coordinates used): ``NAME_v`` (φ), ``NAME_g``
(φ, ∇φ), ``NAME_h`` (φ, ∇φ, the upper triangle of ∇²φ), each a loop over the N centres with
∇φ = Σₖ ωₖ a(rₖ) dₖ and ∇²φ = Σₖ ωₖ [a(rₖ) I_S + b(rₖ) uₖuₖᵀ] (a = f′/r, b = f″ − f′/r, the limits at
rₖ = 0), and ``NAME_t``, ``NAME_tt`` (zeros: φ is static). Given the number of centres, the sums are
unrolled instead (the same terms in the same order, so the same values bit for bit): straight-line
functions, which the composite field's loop and its Jacobian's point function inline
(:mod:`gvfield.kernels.inline`). Where the closed forms of f, a and b already evaluate to their limits
at r = 0.0 (checked in floating point when the source is written: e.g. r² ln(r + 1), exp(−r²)), the
branch or the selects that substitute the limits at rₖ = 0 are left out.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import sympy as sp

from ..kernels.parts import KernelPrinter, structure_hash
from .radial_kernels import RADIUS, RadialKernel, radial_kernel

__all__ = ["UNROLLED_ORDERS", "rbf_kernel_source"]

#: The functions unrolled when the number of centres is given: ``NAME_v`` (0) and ``NAME_g`` (1), which the
#: field's loop inlines, and ``NAME_h`` (2), which the Jacobian's point function inlines (Simulation IV's
#: Jacobian: 1.4× the throughput of the loop it replaced, which was called, at about the same compile time).
UNROLLED_ORDERS = (0, 1, 2)


def _kernel_lines(
    exprs: Sequence[sp.Expr], names: Sequence[str], indent: str, radius: str = "r", prefix: str = "z"
) -> list[str]:
    """Assignments ``name = expr`` (in the local ``radius``), with common subexpressions shared (locals
    ``prefix0``, ``prefix1``, ...)."""
    printer = KernelPrinter()
    r = sp.Symbol(radius, real=True)
    renamed = [e.xreplace({RADIUS: r}) for e in exprs]
    replacements, reduced = sp.cse(renamed, symbols=sp.numbered_symbols(prefix), optimizations="basic")
    lines = [f"{indent}{printer.doprint(s)} = {printer.doprint(v)}" for s, v in replacements]
    lines += [f"{indent}{n} = float({printer.doprint(e)})" for n, e in zip(names, reduced, strict=True)]
    return lines


@functools.lru_cache(maxsize=128)
def _limits_needed(kernel: RadialKernel, order: int) -> bool:
    """Whether f, a, b (those of ``order``) need their limits substituted at r = 0: False when the lines
    of :func:`_kernel_lines`, run at r = 0.0 in Python (IEEE arithmetic, as the compiled code without
    fastmath; an exception — a division by zero, a log of zero — counts as needed), give every limit."""
    exprs, names = [kernel.f, kernel.a, kernel.b][: order + 1], ["fk", "ak", "bk"][: order + 1]
    limits = [kernel.f0, kernel.a0, 0.0][: order + 1]
    scope = {"math": math, "r": 0.0}
    try:
        exec("\n".join(_kernel_lines(exprs, names, "")), scope)
    except Exception:
        return True
    return not all(scope[v] == limit for v, limit in zip(names, limits, strict=True))


def _function(name: str, n: int, used: tuple[int, ...], kernel: RadialKernel, order: int) -> str:
    """``NAME_v`` (order 0), ``NAME_g`` (1) or ``NAME_h`` (2): a loop over the N centres."""
    m = len(used)
    args = ", ".join([*(f"x{j}" for j in range(n)), "t", "p", "o"])
    lines = [f"@_jit\ndef {name}({args}):", "    nc = int(p[o])", "    s = -1.0"]
    lines += [f"    g{i} = 0.0" for i in range(m)] if order >= 1 else []
    pairs = [(i, j) for i in range(m) for j in range(i, m)]
    lines += ["    sa = 0.0", *(f"    h{i}_{j} = 0.0" for i, j in pairs)] if order == 2 else []
    lines += ["    for k in range(nc):", "        c = o + 1 + nc + k * " + str(m), "        w = p[o + 1 + k]"]
    lines += [f"        d{i} = x{used[i]} - p[c + {i}]" for i in range(m)]
    lines.append("        r = math.sqrt(" + " + ".join(f"d{i} * d{i}" for i in range(m)) + ")")
    exprs, names = [kernel.f, kernel.a, kernel.b][: order + 1], ["fk", "ak", "bk"][: order + 1]
    limits = [repr(kernel.f0), repr(kernel.a0), "0.0"][: order + 1]
    if _limits_needed(kernel, order):
        lines.append("        if r == 0.0:")
        lines += [f"            {v} = {limit}" for v, limit in zip(names, limits, strict=True)]
        lines += ["        else:", *_kernel_lines(exprs, names, " " * 12)]
    else:
        lines += _kernel_lines(exprs, names, " " * 8)
    lines.append("        s += w * fk")
    lines += [f"        g{i} += w * ak * d{i}" for i in range(m)] if order >= 1 else []
    if order == 2:
        lines += ["        sa += w * ak", "        wb = w * bk", "        inv = 1.0 / r if r != 0.0 else 0.0"]
        lines += [f"        h{i}_{j} += wb * (d{i} * inv) * (d{j} * inv)" for i, j in pairs]
    return "\n".join([*lines, f"    return {_outputs(n, used, order)}"]) + "\n"


def _centre_lines(k: int, count: int, used: tuple[int, ...], kernel: RadialKernel, order: int) -> list[str]:
    """Centre k's terms of an unrolled sum: its weight, dₖ, rₖ and fₖ, aₖ, bₖ (the limits at rₖ = 0)."""
    m = len(used)
    lines = [f"    w_{k} = p[o + {1 + k}]"]
    lines += [f"    d{i}_{k} = x{used[i]} - p[o + {1 + count + k * m + i}]" for i in range(m)]
    lines.append(f"    r_{k} = math.sqrt(" + " + ".join(f"d{i}_{k} * d{i}_{k}" for i in range(m)) + ")")
    exprs, names = [kernel.f, kernel.a, kernel.b][: order + 1], ["fk", "ak", "bk"][: order + 1]
    limits = [repr(kernel.f0), repr(kernel.a0), "0.0"][: order + 1]
    body = _kernel_lines(exprs, [f"{v}_{k}" for v in names], "    ", radius=f"r_{k}", prefix=f"z{k}_")
    guarded = [f"{v}_{k}" for v in names] if _limits_needed(kernel, order) else []
    for i, line in enumerate(body):
        target, _, value = line.strip().partition(" = ")
        if target in guarded:
            limit = limits[guarded.index(target)]
            body[i] = f"    {target} = {value} if r_{k} != 0.0 else {limit}"
    lines += body
    if order == 2:
        lines += [f"    wb_{k} = w_{k} * bk_{k}", f"    inv_{k} = 1.0 / r_{k} if r_{k} != 0.0 else 0.0"]
        lines += [f"    e{i}_{k} = d{i}_{k} * inv_{k}" for i in range(m)]
    return lines


def _unrolled(name: str, n: int, used: tuple[int, ...], kernel: RadialKernel, order: int, count: int) -> str:
    """As :func:`_function` for exactly ``count`` centres, unrolled: straight-line code (the same sums in
    the same order, so the same values bit for bit), which the field's loop inlines."""
    m = len(used)
    args = ", ".join([*(f"x{j}" for j in range(n)), "t", "p", "o"])
    lines = [f"@_jit\ndef {name}({args}):"]
    for k in range(count):
        lines += _centre_lines(k, count, used, kernel, order)
    ks = range(count)
    lines.append("    s = -1.0 + " + " + ".join(f"w_{k} * fk_{k}" for k in ks))
    if order >= 1:
        lines += [f"    g{i} = " + " + ".join(f"w_{k} * ak_{k} * d{i}_{k}" for k in ks) for i in range(m)]
    if order == 2:
        lines.append("    sa = " + " + ".join(f"w_{k} * ak_{k}" for k in ks))
        pairs = [(i, j) for i in range(m) for j in range(i, m)]
        lines += [
            f"    h{i}_{j} = " + " + ".join(f"wb_{k} * e{i}_{k} * e{j}_{k}" for k in ks) for i, j in pairs
        ]
    return "\n".join([*lines, f"    return {_outputs(n, used, order)}"]) + "\n"


def _outputs(n: int, used: tuple[int, ...], order: int) -> str:
    """The returned tuple: φ, ∇φ (zeros off the coordinates used), the Hessian's upper triangle."""
    if order == 0:
        return "float(s)"
    where = {c: i for i, c in enumerate(used)}
    values = ["float(s)", *(f"float(g{where[j]})" if j in where else "0.0" for j in range(n))]
    if order == 2:
        for a in range(n):
            for b in range(a, n):
                if a in where and b in where:
                    i, j = where[a], where[b]
                    diagonal = " + sa" if i == j else ""
                    values.append(f"float(h{i}_{j}{diagonal})")
                else:
                    values.append("0.0")
    return "(" + ", ".join(values) + ",)"


def _static_functions(name: str, n: int) -> str:
    args = ", ".join([*(f"x{j}" for j in range(n)), "t", "p", "o"])
    zeros = "(" + ", ".join(["0.0"] * (n + 1)) + ",)"
    first = f"@_jit\ndef {name}_t({args}):\n    return {zeros}\n"
    return first + f"\n\n@_jit\ndef {name}_tt({args}):\n    return 0.0\n"


@functools.lru_cache(maxsize=128)
def rbf_kernel_source(
    f: sp.Expr,
    n: int,
    used: tuple[int, ...],
    count: int | None = None,
    unrolled: tuple[int, ...] = UNROLLED_ORDERS,
) -> tuple[str, str]:
    """(name, source) of the five kernel functions of an RBF interpolant with kernel f in ℝⁿ.

    The source depends on f (an expression in :data:`~gvfield.model.radial_kernels.RADIUS`), n, the
    coordinates ``used`` and ``count`` only (cached); ω, the centres and (without ``count``) N are read
    from the parameter vector ``p`` at the offset ``o``: ``[N, ω₁..ω_N, centres (N·m, row-major)]``.
    With ``count`` = N the functions of the orders ``unrolled`` (0: ``_v``, 1: ``_g``, 2: ``_h``; default
    :data:`UNROLLED_ORDERS`) are unrolled over the N centres (straight-line code), the others and all
    without ``count`` loop over them.
    """
    kernel = radial_kernel(f, str(f))  # cached: checked when the object was built
    pieces = [
        _function(f"NAME{s}", n, used, kernel, order)
        if count is None or order not in unrolled
        else _unrolled(f"NAME{s}", n, used, kernel, order, count)
        for order, s in enumerate(("_v", "_g", "_h"))
    ]
    template = "\n\n".join([*pieces, _static_functions("NAME", n)])
    name = "rbf_" + structure_hash(template)
    return name, template.replace("NAME", name)

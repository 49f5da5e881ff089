"""Straight-line scalar functions of the compiled kernels in ℝⁿ, written for each dimension (internal).

The guiding fields χ = γ⊗(∇φ₁, …, ∇φₘ, v₁, …) − Σᵢ kᵢφᵢ∇φᵢ, their Jacobians and time derivatives are
expanded symbolically (sympy: ⊗ as signed minors, the Jacobian by the chain rule through the Hessians)
and printed as scalar code, common subexpressions shared; normalization and the term ϖ of a moving
obstacle are written from templates. Every function is straight-line (assignments and one return), so
:mod:`gvfield.kernels.inline` can inline it (into the field's loop). Formulas:
:mod:`gvfield.model.guiding`.

Names and arguments (``m`` surfaces, ``c = n − 1 − m`` constant vectors; ``H`` upper triangles row by
row, the order of :class:`~gvfield.kernels.parts.KernelPart`'s ``_h``):

- ``gvf_{n}_{m}(f1..fm, g1_0..gm_{n-1}, k1..km, gam, c1_0..)`` → χ (n values);
- ``gvf_jac_{n}_{m}(f.., g.., h1_0_0.., k.., gam, c..)`` → χ, ∂χ/∂ξ row-major (n + n² values);
- ``gvf_dt_{n}_1(f1, g.., a, b0.., k1, gam, c..)`` → ∂χ/∂t for a = ∂φ/∂t, b = ∂∇φ/∂t;
- ``normalize_{n}``, ``normalize_jac_{n}``, ``normalize_dt_{n}``, ``varpi_{n}``, ``varpi_jac_{n}``,
  ``varpi_dt_{n}``: as the NumPy functions of :mod:`gvfield.model.guiding`.
"""

from __future__ import annotations

import functools

import sympy as sp

from .parts import KernelPrinter
from .source import joined

__all__ = ["guiding_source", "normalize_source", "upper", "varpi_source"]


def upper(n: int, prefix: str) -> list[str]:
    """Names of the upper triangle of a symmetric n × n matrix, row by row: ``{prefix}{a}_{b}``, a ≤ b."""
    return [f"{prefix}{a}_{b}" for a in range(n) for b in range(a, n)]


def symmetric_names(n: int, prefix: str) -> list[list[str]]:
    """The full symmetric matrix of names (``{prefix}{min}_{max}``)."""
    return [[f"{prefix}{min(a, b)}_{max(a, b)}" for b in range(n)] for a in range(n)]


def _cross(rows: sp.Matrix) -> list[sp.Expr]:
    n = rows.shape[1]
    out = []
    for k in range(n):
        minor = rows[:, [j for j in range(n) if j != k]]
        out.append(sp.expand((-1) ** (n - 1 + k) * minor.det(method="berkowitz")))
    return out


def _function(name: str, args: list[str], outputs: list[sp.Expr]) -> str:
    printer = KernelPrinter()
    replacements, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("w"), optimizations="basic")
    lines = [f"@_jit\ndef {name}({', '.join(args)}):"]
    lines += [f"    {printer.doprint(s)} = {printer.doprint(v)}" for s, v in replacements]
    lines.append("    return (" + ", ".join(f"float({printer.doprint(e)})" for e in reduced) + ",)")
    return "\n".join(lines) + "\n"


@functools.lru_cache(maxsize=64)
def guiding_source(n: int, m: int, time: bool = False) -> str:
    """Source of ``gvf_{n}_{m}``, ``gvf_jac_{n}_{m}`` (and ``gvf_dt_{n}_{m}`` if ``time``)."""
    S = sp.Symbol
    f = [S(f"f{i + 1}") for i in range(m)]
    g = [[S(f"g{i + 1}_{a}") for a in range(n)] for i in range(m)]
    c = [[S(f"c{j + 1}_{a}") for a in range(n)] for j in range(n - 1 - m)]
    k = [S(f"k{i + 1}") for i in range(m)]
    gam = S("gam")
    tangent = _cross(sp.Matrix(g + c))
    chi = [gam * tangent[a] - sum(k[i] * f[i] * g[i][a] for i in range(m)) for a in range(n)]
    names = [str(s) for s in f] + [str(s) for row in g for s in row]
    tail = [str(s) for s in k] + ["gam"] + [str(s) for row in c for s in row]
    pieces = [_function(f"gvf_{n}_{m}", names + tail, chi)]
    h = [[[S(name) for name in row] for row in symmetric_names(n, f"h{i + 1}_")] for i in range(m)]
    jac = []
    for a in range(n):
        for b in range(n):
            term = sum(sp.diff(tangent[a], g[i][q]) * h[i][q][b] for i in range(m) for q in range(n))
            pull = sum(k[i] * (g[i][a] * g[i][b] + f[i] * h[i][a][b]) for i in range(m))
            jac.append(gam * term - pull)
    hessians = [name for i in range(m) for name in upper(n, f"h{i + 1}_")]
    pieces.append(_function(f"gvf_jac_{n}_{m}", names + hessians + tail, chi + jac))
    if time:
        a_ = [S(f"a{i + 1}") for i in range(m)]
        bb = [[S(f"b{i + 1}_{q}") for q in range(n)] for i in range(m)]
        dt = [
            gam * sum(sp.diff(tangent[a], g[i][q]) * bb[i][q] for i in range(m) for q in range(n))
            - sum(k[i] * (a_[i] * g[i][a] + f[i] * bb[i][a]) for i in range(m))
            for a in range(n)
        ]
        extra = [str(s) for s in a_] + [str(s) for row in bb for s in row]
        pieces.append(_function(f"gvf_dt_{n}_{m}", names + extra + tail, dt))
    return "\n\n".join(pieces)


def _norm_lines(n: int, v: list[str]) -> list[str]:
    """Lines computing ``nrm`` = ‖v‖ without spurious underflow or overflow."""
    s = " + ".join(f"{x} * {x}" for x in v)
    fallback = f"math.hypot({v[0]}, {v[1]})" if n == 2 else f"_norm_{n}({joined(v)})"
    return [f"    s = {s}", f"    nrm = math.sqrt(s) if 1e-290 < s < 1e290 else {fallback}"]


def _scaled_norm(n: int) -> str:
    """``_norm_{n}``: ‖v‖ scaled by max |vᵢ| (only reached when Σvᵢ² under- or overflows)."""
    v = [f"v{a}" for a in range(n)]
    lines = [f"@_jit\ndef _norm_{n}({joined(v)}):", "    big = 0.0"]
    for x in v:
        lines += [
            f"    e = abs({x})",
            "    if e != e:",
            "        return e",
            "    if e > big:",
            "        big = e",
        ]
    lines += ["    if big == 0.0 or big == math.inf:", "        return big"]
    scaled = " + ".join(f"({x} / big) * ({x} / big)" for x in v)
    lines.append(f"    return big * math.sqrt({scaled})")
    return "\n".join(lines) + "\n"


@functools.lru_cache(maxsize=16)
def normalize_source(n: int) -> str:
    """Source of ``normalize_{n}``, ``normalize_jac_{n}``, ``normalize_dt_{n}`` (and ``_norm_{n}``)."""
    v = [f"v{a}" for a in range(n)]
    u = [f"u{a}" for a in range(n)]
    j = [f"j{a}_{b}" for a in range(n) for b in range(n)]
    units = [f"    u{a} = v{a} / nrm if nrm != 0.0 else 0.0" for a in range(n)]
    plain = [f"@_jit\ndef normalize_{n}({joined(v)}):", *_norm_lines(n, v), *units]
    plain.append(f"    return {joined(u)}, nrm")
    jac = [f"@_jit\ndef normalize_jac_{n}({joined(v + j)}):", *_norm_lines(n, v), *units]
    jac.append("    inv = 1.0 / nrm if nrm != 0.0 else 0.0")
    for b in range(n):
        jac.append(f"    t{b} = " + " + ".join(f"u{a} * j{a}_{b}" for a in range(n)))
    out = [f"a{a}_{b}" for a in range(n) for b in range(n)]
    jac += [f"    a{a}_{b} = (j{a}_{b} - u{a} * t{b}) * inv" for a in range(n) for b in range(n)]
    jac.append(f"    return {joined(u + out)}, nrm")
    d = [f"d{a}" for a in range(n)]
    dt = [f"@_jit\ndef normalize_dt_{n}({joined(u)}, nrm, {joined(d)}):"]
    dt += [
        "    inv = 1.0 / nrm if nrm != 0.0 else 0.0",
        "    dot = " + " + ".join(f"u{a} * d{a}" for a in range(n)),
    ]
    dt.append("    return " + joined([f"(d{a} - u{a} * dot) * inv" for a in range(n)]))
    pieces = ["\n".join(plain) + "\n", "\n".join(jac) + "\n", "\n".join(dt) + "\n"]
    return "\n\n".join(pieces + ([] if n == 2 else [_scaled_norm(n)]))


@functools.lru_cache(maxsize=16)
def varpi_source(n: int) -> str:
    """Source of ``varpi_{n}``, ``varpi_jac_{n}``, ``varpi_dt_{n}`` (ϖ = w∇φ/‖∇φ‖² and its derivatives)."""
    g = [f"g{a}" for a in range(n)]
    head = ["    q = " + " + ".join(f"{x} * {x}" for x in g), "    inv = 1.0 / q if q != 0.0 else 0.0"]
    plain = [f"@_jit\ndef varpi_{n}({joined(g)}, w):", *head]
    plain.append("    return " + joined([f"w * inv * {x}" for x in g]) + ", q")
    h, wg = symmetric_names(n, "h"), [f"wg{a}" for a in range(n)]
    jac = [f"@_jit\ndef varpi_jac_{n}({joined(g + upper(n, 'h'))}, w, {joined(wg)}):", *head]
    jac += [f"    m{b} = " + " + ".join(f"{h[b][c]} * g{c}" for c in range(n)) for b in range(n)]
    jac.append("    c = 2.0 * w * inv")
    jac += [
        f"    e{a}_{b} = inv * (g{a} * wg{b} + w * {h[a][b]} - c * g{a} * m{b})"
        for a in range(n)
        for b in range(n)
    ]
    jac.append(
        "    return "
        + joined([f"w * inv * {x}" for x in g] + [f"e{a}_{b}" for a in range(n) for b in range(n)])
        + ", q"
    )
    b = [f"b{a}" for a in range(n)]
    dt = [f"@_jit\ndef varpi_dt_{n}({joined(g)}, w, wt, {joined(b)}):", *head]
    dt.append("    c = 2.0 * w * inv * (" + " + ".join(f"g{a} * b{a}" for a in range(n)) + ")")
    dt.append("    return " + joined([f"inv * (g{a} * wt + w * b{a} - c * g{a})" for a in range(n)]))
    return "\n\n".join("\n".join(p) + "\n" for p in (plain, jac, dt))

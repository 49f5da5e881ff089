"""How an implicit function contributes to a compiled kernel.

A :class:`KernelPart` is Python source (valid numba ``njit`` code) that defines five scalar functions
of one point, all with the signature ``(x0, ..., x{n-1}, t, p, o)`` where ``p`` is the kernel's flat
parameter vector and ``o`` the offset of this function's numbers in it::

    <name>_v(...) -> φ
    <name>_g(...) -> (φ, ∂φ/∂x0, ..., ∂φ/∂x{n-1})
    <name>_h(...) -> (φ, ∇φ..., H00, H01, ..., H0{n-1}, H11, ...)     # upper triangle, row by row
    <name>_t(...) -> (∂φ/∂t, ∂²φ/∂t∂x0, ..., ∂²φ/∂t∂x{n-1})
    <name>_tt(...) -> ∂²φ/∂t²

``<name>_tt`` is called only for a time-varying reactive function (the time derivative of the term ϖ
of a moving obstacle, Remark "Moving obstacles", needs it); a hand-written part of a static function
may leave it out. ``<name>_t`` of a static function returns zeros; it is only called for moving
obstacles and for an error term ρ on ∂φ/∂t.

The source depends only on the *structure* of the function (never on its numbers), so scenarios that
differ only in centres, axes or gains share one compiled kernel. Any class that can write such source —
the sympy-backed :class:`~gvfield.model.implicit.Implicit`, or a numeric RBF with its own exact derivatives —
plugs into the fields, the blending and the simulation without changes there.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["KernelPart", "scalar_functions_source", "structure_hash"]


def structure_hash(text: str) -> str:
    """A short, stable hash of a piece of source text."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True, eq=False)
class KernelPart:
    """Source of the scalar numba functions for one implicit function, and its numbers.

    Attributes
    ----------
    name
        The prefix of the functions the source defines (``<name>_v`` etc.), derived from the
        structure so that equal structures give equal names.
    source
        Python source defining the five functions (decorated with ``@_jit``, which the kernel module
        provides).
    params
        The numbers, shape ``(m,)``: they are read from ``p[o:o+m]`` at run time.
    """

    name: str
    source: str
    params: np.ndarray = field(repr=False)


class KernelPrinter(PythonCodePrinter):
    """Prints scalar math for numba: ``math.*`` calls and cheap integer powers."""

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True, "strict": True})

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, exponent = expr.as_base_exp()
        if exponent.is_Integer and 2 <= abs(int(exponent)) <= 4:
            factor = self.parenthesize(base, 1000)
            product = "*".join([factor] * abs(int(exponent)))
            return f"({product})" if exponent > 0 else f"(1.0/({product}))"
        if exponent == -1:
            return f"(1.0/{self.parenthesize(base, 1000)})"
        if exponent == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if exponent == -sp.Rational(1, 2):
            return f"(1.0/math.sqrt({self._print(base)}))"
        return super()._print_Pow(expr, rational=rational)

    def _print_sign(self, expr: sp.Expr) -> str:
        arg = self._print(expr.args[0])
        return f"_sign({arg})"


def _drop_distributions(expr: sp.Expr) -> sp.Expr:
    """Replace Dirac deltas (from differentiating ``abs`` or ``sign``) by 0: they vanish a.e."""
    return expr.replace(lambda e: isinstance(e, sp.DiracDelta), lambda e: sp.Integer(0))


def _function_source(
    name: str,
    outputs: Sequence[sp.Expr],
    coords: Sequence[sp.Symbol],
    time: sp.Symbol,
    params: Sequence[sp.Symbol],
) -> str:
    """Source of one ``@_jit`` function returning ``outputs`` (a float or a tuple of floats)."""
    printer = KernelPrinter()
    arg_names = [f"x{j}" for j in range(len(coords))]
    renames = {s: sp.Symbol(a, real=True) for s, a in zip(coords, arg_names, strict=True)}
    renames[time] = sp.Symbol("t", real=True)
    renames.update({s: sp.Symbol(f"q{k}", real=True) for k, s in enumerate(params)})
    exprs = [_drop_distributions(sp.sympify(e).xreplace(renames)) for e in outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("w"), optimizations="basic")
    used = set().union(*(e.free_symbols for e in [*exprs]))
    lines = [f"@_jit\ndef {name}({', '.join([*arg_names, 't', 'p', 'o'])}):"]
    lines += [f"    q{k} = p[o + {k}]" for k in range(len(params)) if sp.Symbol(f"q{k}", real=True) in used]
    lines += [f"    {printer.doprint(sym)} = {printer.doprint(val)}" for sym, val in replacements]
    values = [f"float({printer.doprint(e)})" for e in reduced]
    body = values[0] if len(values) == 1 else "(" + ", ".join(values) + ",)"
    lines.append(f"    return {body}")
    return "\n".join(lines) + "\n"


def scalar_functions_source(
    expr: sp.Expr,
    coords: Sequence[sp.Symbol],
    time: sp.Symbol,
    params: Sequence[sp.Symbol],
    derivatives: tuple,
) -> tuple[str, str]:
    """Write the five kernel functions of a sympy-backed implicit function.

    Parameters
    ----------
    expr
        φ, in the coordinate symbols, the time symbol and the parameter symbols.
    coords, time, params
        The symbols, in argument order.
    derivatives
        ``(gradient, hessian, time_derivatives[, second_time_derivative])`` where
        ``time_derivatives`` is ``(∂φ/∂t, ∂²φ/∂t∂x0, ...)`` and ``second_time_derivative`` ∂²φ/∂t²
        (differentiated here when it is not given).

    Returns
    -------
    (name, source)
        The function-name prefix (a hash of the structure) and the source.
    """
    gradient, hessian, time_derivatives = derivatives[:3]
    second = derivatives[3] if len(derivatives) > 3 else sp.diff(time_derivatives[0], time)
    n = len(coords)
    upper = [hessian[a][b] for a in range(n) for b in range(a, n)]
    pieces = [
        ("_v", [expr]),
        ("_g", [expr, *gradient]),
        ("_h", [expr, *gradient, *upper]),
        ("_t", list(time_derivatives)),
        ("_tt", [second]),
    ]
    template = "".join(_function_source("NAME" + s, o, coords, time, params) for s, o in pieces)
    name = "imp_" + structure_hash(template)
    return name, template.replace("NAME", name)

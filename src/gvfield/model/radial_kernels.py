"""Radial kernels f(r) of RBF interpolants (:mod:`gvfield.model.rbf`): parsed, derived and checked.

A kernel is a formula in ``r`` (whitelist parser). Its derivatives are exact (sympy): the RBF's gradient
and Hessian use a(r) = f′(r)/r and b(r) = f″(r) − f′(r)/r, and at r = 0 the limits f(0⁺), a(0⁺) (and
b(0) = 0, as f″(0) = a(0) for a C² radial function). :func:`radial_kernel` derives them once per
kernel (cached) and refuses a kernel that is not twice differentiable at r = 0 with f′(0) = 0;
:func:`evaluate_kernel` evaluates (f, a, b) with those limits.

>>> text, f = parse_kernel("exp(-r**2)")
>>> kernel = radial_kernel(f, text)
>>> kernel.a, kernel.a0
(-2*exp(-r**2), -2.0)
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..errors import ExpressionError, ParameterError
from .expr import parse, symbol

__all__ = ["RADIUS", "RadialKernel", "evaluate_kernel", "parse_kernel", "radial_kernel"]

#: The distance symbol r of a kernel, positive: sqrt(r**2) and abs(r) simplify to r.
RADIUS = sp.Symbol("r", positive=True)
_WORKING = "'r**2*log(r+1)' (the paper's), 'exp(-r**2)' or 'sqrt(1+r**2)'"


@dataclass(frozen=True)
class RadialKernel:
    """A kernel f(r) and what the RBF needs of it: a = f′/r, b = f″ − f′/r, the limits f(0⁺), a(0⁺).

    ``f``, ``a``, ``b`` are sympy expressions in :data:`RADIUS`; ``numpy`` maps distances ``r`` to
    ``(f, a, b)``, each broadcastable to ``r`` (use :func:`evaluate_kernel`, which applies the limits).
    """

    f: sp.Expr
    a: sp.Expr
    b: sp.Expr
    f0: float
    a0: float
    numpy: Callable[..., Any]  # r -> (f, a, b), each broadcastable to r


def _limit(expr: sp.Expr) -> sp.Expr:
    """lim_{r → 0⁺} expr (unevaluated or failed limits come back as ``nan``)."""
    try:
        value = sp.limit(expr, RADIUS, 0, "+")
    except (NotImplementedError, ValueError, TypeError):
        return sp.nan
    return value if value.is_number else sp.nan


def _finite(value: sp.Expr) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def _tidy(expr: sp.Expr, at_zero: sp.Expr) -> sp.Expr:
    """A form of ``expr`` that is finite at r = 0 (no removable 0/0), if a cheap rewrite finds one."""
    for rewrite in (sp.expand, sp.cancel, sp.simplify):
        candidate = rewrite(expr)
        value = candidate.subs(RADIUS, 0)
        if _finite(value) and abs(float(value) - float(at_zero)) <= 1e-14 * (1.0 + abs(float(at_zero))):
            return candidate
    return sp.expand(expr)


def _kernel_error(detail: str, text: str) -> ParameterError:
    rule = (
        "a kernel f(r) twice differentiable at r = 0 with f′(0) = 0 (f′(r)/r and f″(r) need finite "
        f"limits as r → 0; {detail}); e.g. {_WORKING} work"
    )
    return ParameterError("kernel", rule, text)


def radial_kernel(f: sp.Expr, text: str) -> RadialKernel:
    """The derived kernel of f (an expression in :data:`RADIUS`), cached per expression.

    Raises :class:`~gvfield.errors.ParameterError` naming ``text`` (the kernel as the user wrote it) if
    f is not twice differentiable at r = 0 with f′(0) = 0 (f′(r)/r and f″(r) need finite limits).
    """
    derived = _derive(f)
    if isinstance(derived, str):
        raise _kernel_error(derived, text)
    return derived


@functools.lru_cache(maxsize=128)
def _derive(f: sp.Expr) -> RadialKernel | str:
    """Derive and check a kernel once per expression; a string says why it is not C² at r = 0."""
    f0 = _limit(f)
    if not _finite(f0):
        return f"f(r) → {f0} here"
    fp = sp.diff(f, RADIUS)
    fpp = sp.diff(fp, RADIUS)
    a0, fpp0, fp0 = _limit(fp / RADIUS), _limit(fpp), _limit(fp)
    if not _finite(a0):
        return f"f′(r)/r → {a0} here"
    if not _finite(fpp0):
        return f"f″(r) → {fpp0} here"
    if not _finite(fp0) or abs(float(fp0)) > 1e-12:
        return f"f′(0) = {fp0} here"
    a = _tidy(fp / RADIUS, a0)
    b = _tidy(fpp - fp / RADIUS, fpp0 - a0)
    numpy = sp.lambdify([RADIUS], [f, a, b], modules="numpy")
    return RadialKernel(f=f, a=a, b=b, f0=float(f0), a0=float(a0), numpy=numpy)


def parse_kernel(kernel: Any) -> tuple[str, sp.Expr]:
    """(the text, f as a sympy expression in :data:`RADIUS`) of a kernel formula in ``r``; raises
    :class:`~gvfield.errors.ParameterError` for anything else."""
    if not isinstance(kernel, str):
        raise ParameterError("kernel", "a formula string in the variable r, e.g. 'r**2*log(r+1)'", kernel)
    try:
        expr = parse(kernel, variables=("r",))
    except ExpressionError as error:
        raise ParameterError("kernel", f"a formula in the variable r ({error})", kernel) from None
    return kernel, expr.xreplace({symbol("r"): RADIUS})


def evaluate_kernel(kernel: RadialKernel, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(f(r), a(r), b(r)) at distances ``r`` (any shape, each result that shape), with the limits at
    r = 0: f(0⁺), a(0⁺) and b(0) = 0."""
    with np.errstate(all="ignore"):
        values = [np.broadcast_to(np.asarray(v, dtype=float), r.shape) for v in kernel.numpy(r)]
    zero = r == 0.0
    f, a, b = (np.where(zero, limit, v) for v, limit in zip(values, (kernel.f0, kernel.a0, 0.0), strict=True))
    return f, a, b

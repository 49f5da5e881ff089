"""Implicit functions φ(ξ, t): the protocol every field uses, and its sympy-backed implementation.

A desired path is the zero level set of φ (paper eq. ``path``); a reactive boundary is the zero level
set of φᵢ and a repulsive boundary its cᵢ level set (eqs. ``reactive``, ``repulsive``). The fields only
ever ask an implicit function for its value, gradient ∇φ, Hessian ∇²φ, time derivatives (∂φ/∂t, ∂∇φ/∂t,
∂²φ/∂t²), and for the source of its compiled kernel functions: that is :class:`ImplicitFunction`.
:class:`Implicit` holds one sympy expression and derives all of these exactly.

The numbers of an expression are kept apart from its structure: every number that is not an exponent
becomes a parameter (``x**2/9 + y**2 - 1`` has the structure ``_p0 + _p1*x**2 + y**2`` and the numbers
``(-1, 1/9)``). Two functions that differ only in their numbers share lambdified NumPy functions and
compiled kernels (:mod:`gvfield.model.templates` derives them, cached by structure).

>>> phi = Implicit("x**2/9 + y**2 - 1")
>>> phi.value([[3.0, 0.0], [0.0, 0.0]])
array([ 0., -1.])
>>> phi.gradient([3.0, 0.0])
array([0.66666667, 0.        ])
"""

from __future__ import annotations

import contextlib
import contextvars
import inspect
import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
import sympy as sp

from .. import validation
from ..errors import EvaluationError, ExpressionError, ParameterError
from ..kernels.parts import KernelPart
from .expr import parse, symbol
from .rbf import RBFImplicit
from .templates import TIME, kernel_source, numpy_functions, param_symbols, parametrize, stack_results

__all__ = ["COORDINATES", "Implicit", "ImplicitFunction", "default_coordinates", "nonfinite_allowed"]

#: Default coordinate names by position: x, y, z.
COORDINATES: tuple[str, ...] = ("x", "y", "z")


@runtime_checkable
class ImplicitFunction(Protocol):
    """What the fields need of an implicit function φ: ℝⁿ × ℝ → ℝ (twice differentiable).

    Shapes: ``points`` is ``(..., n)``; values are ``(...)``, gradients ``(..., n)``, Hessians
    ``(..., n, n)``. Implementations must give *exact* derivatives. ``time_derivative`` is ∂φ/∂t,
    ``time_gradient`` ∂∇φ/∂t and ``time_second_derivative`` ∂²φ/∂t² (zeros for a static function; the
    last two are used by moving obstacles only, for the Jacobian and the time derivative of ϖ).
    """

    @property
    def dim(self) -> int: ...

    @property
    def time_varying(self) -> bool: ...

    def value(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def gradient(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def hessian(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def time_gradient(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def time_second_derivative(self, points: Any, t: float = 0.0) -> np.ndarray: ...

    def kernel_part(self) -> KernelPart: ...


class Implicit:
    """A scalar function φ(ξ, t) of the point ξ ∈ ℝⁿ, held as a sympy expression.

    Parameters
    ----------
    formula
        A formula string (parsed by the whitelist parser, :func:`gvfield.model.expr.parse`) or a sympy
        expression in the symbols ``x, y[, z]`` and optionally ``t``.
    dim
        The dimension n ≥ 2. Default: n if the formula uses ``x1, ..., xn`` (n ≥ 4, the largest index),
        else 3 if it uses ``z``, else 2.
    variables
        Coordinate names, in order (default ``x, y`` for n = 2, ``x, y, z`` for n = 3 and
        ``x1, ..., xn`` for n ≥ 4, e.g. the joints of an arm).

    Examples
    --------
    >>> Implicit("x**2 + y**2 - 4").value([2.0, 0.0])
    array(0.)
    >>> Implicit.from_function(lambda x, y: x**2 + y**2 - 4).hessian([0.0, 0.0])
    array([[2., 0.],
           [0., 2.]])
    """

    __slots__ = ("_coords", "_hash", "_params", "_template", "_time_varying")

    def __init__(
        self,
        formula: str | sp.Expr,
        *,
        dim: int | None = None,
        variables: Sequence[str] | None = None,
    ) -> None:
        names = _coordinate_names(formula, dim, variables)
        if isinstance(formula, str):
            expr = parse(formula, variables=(*names, "t"))
        elif isinstance(formula, sp.Basic):
            expr = _check_sympy(formula, names)
        else:
            raise ParameterError("formula", "a formula string or a sympy expression", formula)
        template, params = parametrize(expr)
        self._init(template, params, tuple(symbol(n) for n in names))

    def _init(self, template: sp.Expr, params: Sequence[float], coords: tuple) -> None:
        object.__setattr__(self, "_template", template)
        object.__setattr__(self, "_params", tuple(float(p) for p in params))
        object.__setattr__(self, "_coords", coords)
        object.__setattr__(self, "_hash", hash((template, self._params, coords)))
        object.__setattr__(self, "_time_varying", TIME in template.free_symbols)  # asked in hot loops

    @classmethod
    def from_template(
        cls, template: sp.Expr, params: Sequence[float], coords: Sequence[sp.Symbol]
    ) -> Implicit:
        """Build from a template in ``coords``, ``t`` and ``_p0, _p1, ...`` and its numbers."""
        obj = cls.__new__(cls)
        obj._init(template, params, tuple(coords))
        return obj

    @classmethod
    def from_function(cls, function: Callable[..., Any], *, dim: int | None = None) -> Implicit:
        """Build from a Python callable applied to symbols: ``from_function(lambda x, y: x**2 + y**2 - 4)``.

        The callable receives one sympy symbol per coordinate (its parameter names are used as the
        variable names when they are single letters ``x, y, z``) and, if it takes one more
        parameter named ``t``, the time symbol.
        """
        names = list(inspect.signature(function).parameters)
        time = bool(names) and names[-1] == "t"
        coords = names[:-1] if time else names
        n = dim if dim is not None else len(coords)
        use = coords if all(c in COORDINATES for c in coords) else list(default_coordinates(n))
        if len(use) != n:
            raise ParameterError("dim", f"equal to the callable's number of coordinates ({len(use)})", dim)
        args = [symbol(c) for c in use] + ([TIME] if time else [])
        result = function(*args)
        if isinstance(result, bool) or not isinstance(result, (sp.Basic, int, float)):
            # never sympify text: a string would bypass the whitelist parser
            raise ParameterError("function", "a callable returning a sympy expression or a number", result)
        expr = result if isinstance(result, sp.Basic) else sp.Float(result)
        return cls(expr, dim=n, variables=use)

    @staticmethod
    def rbf(
        points: Any,
        kernel: str = "r**2*log(r+1)",
        *,
        dim: int | None = None,
        coordinates: Sequence[int] | None = None,
        weights: Sequence[float] | None = None,
    ) -> ImplicitFunction:
        """A radial-basis-function interpolant φ(q) = −1 + Σₖ ωₖ f(‖q − q⁽ᵏ⁾‖) through sample points.

        ω = G⁻¹1 with G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)] (or the given ``weights``), so φ vanishes at each of the
        N > 1 ``points`` (paper, Simulation IV). See :class:`gvfield.model.rbf.RBFImplicit` for the
        parameters.
        """
        return RBFImplicit(points, kernel, dim=dim, coordinates=coordinates, weights=weights)

    # -- the protocol ------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """The dimension n of the points."""
        return len(self._coords)

    @property
    def time_varying(self) -> bool:
        """Whether φ depends on time."""
        return self._time_varying

    def value(self, points: Any, t: float = 0.0) -> np.ndarray:
        """φ(ξ, t) at points of shape ``(..., n)``; returns shape ``(...)``."""
        p = validation.points(points, self.dim)
        if p.ndim == 1:  # one point (the level-set tracers): scalars, without broadcasting
            return np.asarray(float(self._call("value", p, t)[0]))
        return stack_results(self._call("value", p, t), p.shape[:-1])[..., 0]

    def gradient(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇φ(ξ, t) = ∂φ/∂ξ at points ``(..., n)``; returns ``(..., n)``."""
        p = validation.points(points, self.dim)
        if p.ndim == 1:
            return np.array(self._call("gradient", p, t), dtype=float)
        return stack_results(self._call("gradient", p, t), p.shape[:-1])

    def hessian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇²φ(ξ, t) at points ``(..., n)``; returns ``(..., n, n)`` (symmetric)."""
        p = validation.points(points, self.dim)
        flat = stack_results(self._call("hessian", p, t), p.shape[:-1])
        return flat.reshape(*p.shape[:-1], self.dim, self.dim)

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂φ/∂t at points ``(..., n)``; returns ``(...)`` (zeros for a static function)."""
        p = validation.points(points, self.dim)
        return stack_results(self._call("dt", p, t), p.shape[:-1])[..., 0]

    def time_gradient(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂∇φ/∂t at points ``(..., n)``; returns ``(..., n)``."""
        p = validation.points(points, self.dim)
        return stack_results(self._call("dt_gradient", p, t), p.shape[:-1])

    def time_second_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂²φ/∂t² at points ``(..., n)``; returns ``(...)`` (zeros for a static function).

        Needed by the time derivative ∂χ′_R/∂t of a moving obstacle's reactive field (the term ϖ
        contains ∂φ/∂t).
        """
        p = validation.points(points, self.dim)
        return stack_results(self._call("dt2", p, t), p.shape[:-1])[..., 0]

    def kernel_part(self) -> KernelPart:
        """The compiled-kernel functions of this structure and this function's numbers."""
        name, source = kernel_source(self._template, self._coords, len(self._params))
        return KernelPart(name=name, source=source, params=np.array(self._params, dtype=float))

    def _call(self, which: str, p: np.ndarray, t: float) -> list:
        functions = numpy_functions(self._template, self._coords, len(self._params))
        time = validation.finite_float("t", t)
        coords = tuple(p) if p.ndim == 1 else np.moveaxis(p, -1, 0)  # numpy scalars: IEEE semantics
        with np.errstate(all="ignore"):
            results = functions[which](*coords, time, *self._params)
        _raise_nonfinite(self, which, p, results)
        return results

    # -- the model ---------------------------------------------------------------------------
    @property
    def expr(self) -> sp.Expr:
        """The sympy expression with its numbers in place."""
        return self._template.xreplace(dict(zip(param_symbols(len(self._params)), self._params, strict=True)))

    @property
    def template(self) -> sp.Expr:
        """The structure: the expression with parameter symbols ``_p0, _p1, ...`` for its numbers."""
        return self._template

    @property
    def params(self) -> tuple[float, ...]:
        """The numbers of the expression, in the order of the parameter symbols."""
        return self._params

    @property
    def coordinates(self) -> tuple[sp.Symbol, ...]:
        """The coordinate symbols, in order."""
        return self._coords

    def substitute(self, mapping: dict[sp.Symbol, sp.Expr], new_params: Sequence[float]) -> Implicit:
        """φ with coordinates replaced by expressions in new parameters ``_p{m}, _p{m+1}, ...``.

        ``mapping`` may use :func:`param_symbols(len(new_params), start=len(self.params))`.
        """
        template = self._template.xreplace(mapping)
        return Implicit.from_template(template, (*self._params, *new_params), self._coords)

    def new_params(self, count: int) -> tuple[sp.Symbol, ...]:
        """Fresh parameter symbols for a transform of this function."""
        return param_symbols(count, start=len(self._params))

    def shift(self, offset: Sequence[float]) -> Implicit:
        """φ(ξ − d): the zero set translated by ``offset`` d."""
        d = validation.vector("offset", offset, self.dim)
        p = self.new_params(self.dim)
        return self.substitute({c: c - s for c, s in zip(self._coords, p, strict=True)}, d)

    def rotate(self, angle: float, about: Sequence[float] | None = None) -> Implicit:
        """φ(R(−β)(ξ − o) + o): the zero set rotated by β (counter-clockwise) about ``o`` (2D)."""
        if self.dim != 2:
            raise ParameterError("rotate", "used on a 2D function", f"dim {self.dim}")
        beta = validation.finite_float("angle", angle)
        o = validation.vector("about", (0.0, 0.0) if about is None else about, 2)
        cb, sb, ox, oy = self.new_params(4)
        x, y = self._coords
        u, v = x - ox, y - oy
        mapping = {x: ox + cb * u + sb * v, y: oy - sb * u + cb * v}
        return self.substitute(mapping, (np.cos(beta), np.sin(beta), *o))

    def moving(self, velocity: Sequence[float]) -> Implicit:
        """φ(ξ − v t): the zero set translating with the constant ``velocity`` v."""
        if self.time_varying:
            raise ParameterError("moving", "applied to a static function", str(self.expr))
        v = validation.vector("velocity", velocity, self.dim)
        p = self.new_params(self.dim)
        return self.substitute({c: c - s * TIME for c, s in zip(self._coords, p, strict=True)}, v)

    def __neg__(self) -> Implicit:
        return Implicit.from_template(-self._template, self._params, self._coords)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Implicit):
            return NotImplemented
        return (self._template, self._params, self._coords) == (
            other._template,
            other._params,
            other._coords,
        )

    def __hash__(self) -> int:
        return self._hash

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Implicit is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("Implicit is immutable")

    def __reduce__(self) -> tuple:
        # copy, deepcopy and pickle would otherwise restore the slots through the blocked __setattr__.
        return (type(self).from_template, (self._template, self._params, self._coords))

    def __repr__(self) -> str:
        return f"Implicit({str(self.expr)!r})"


def _coordinate_names(formula: Any, dim: int | None, variables: Sequence[str] | None) -> list[str]:
    if variables is not None:
        names = list(variables)
        if dim is not None and dim != len(names):
            raise ParameterError("dim", f"equal to len(variables) = {len(names)}", dim)
        if not names or len(set(names)) != len(names) or "t" in names:
            raise ParameterError("variables", "distinct names other than 't'", variables)
        return names
    if dim is None:
        dim = _implied_dimension(formula)
    if isinstance(dim, bool) or not isinstance(dim, int) or dim < 2:
        raise ParameterError("dim", "an integer ≥ 2", dim)
    return list(default_coordinates(dim))


def default_coordinates(dim: int) -> tuple[str, ...]:
    """The default coordinate names: ``x, y`` (n = 2), ``x, y, z`` (n = 3), ``x1, ..., xn`` (n ≥ 4)."""
    return COORDINATES[:dim] if dim <= 3 else tuple(f"x{j + 1}" for j in range(dim))


def _implied_dimension(formula: Any) -> int:
    """n ≥ 4 if the formula uses ``x1, ..., xn`` (the largest index), else 3 if it uses ``z``, else 2."""
    if isinstance(formula, str):
        names = _names_in(formula)
    elif isinstance(formula, sp.Basic):
        names = {s.name for s in formula.free_symbols}
    else:
        names = set()
    indices = [int(name[1:]) for name in names if name[:1] == "x" and name[1:].isdigit()]
    if indices and max(indices) >= 4:
        return max(indices)
    return 3 if "z" in names else 2


def _names_in(text: str) -> set[str]:
    return set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", text))


def _check_sympy(expr: sp.Basic, names: Sequence[str]) -> sp.Expr:
    """Map a user's sympy symbols onto gvfield's real symbols; reject anything else."""
    allowed = {*names, "t"}
    unknown = sorted(s.name for s in expr.free_symbols if s.name not in allowed)
    if unknown:
        raise ExpressionError(
            f"unknown symbol {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})",
            str(expr),
            None,
        )
    # A formula string cannot carry these (the parser rejects them); a sympy expression can.
    bad = [n for n in expr.atoms(sp.Number) if not np.isfinite(float(n))]
    bad += [c for c in (sp.I, sp.zoo) if expr.has(c)]
    if bad:
        shown = str(sp.N(bad[0], 4) if bad[0].is_Number else bad[0])[:40]
        raise ExpressionError(f"{shown} is not a finite real number", str(expr)[:80], None)
    return expr.xreplace({s: symbol(s.name) for s in expr.free_symbols})


#: What each evaluation of :meth:`Implicit._call` computes, for the messages.
_QUANTITIES = {
    "value": "φ",
    "gradient": "∇φ",
    "hessian": "∇²φ",
    "dt": "∂φ/∂t",
    "dt_gradient": "∂∇φ/∂t",
    "dt2": "∂²φ/∂t²",
}


def _raise_nonfinite(phi: Implicit, which: str, p: np.ndarray, results: list) -> None:
    """Raise :class:`EvaluationError` where a result is not finite (outside the formula's domain, a pole,
    an overflow), unless the caller asked for the non-finite values (:func:`nonfinite_allowed`): the
    NaN policy of the evaluation layer."""
    if _ALLOWED.get():
        return
    bad = np.zeros(p.shape[:-1], dtype=bool)
    for r in results:
        bad |= ~np.isfinite(np.asarray(r, dtype=float))
    if not bad.any():
        return
    first = p[tuple(np.argwhere(bad)[0])] if bad.ndim else p
    formula = str(phi.expr)
    formula = formula if len(formula) <= 80 else formula[:79] + "…"
    raise EvaluationError(
        f"{_QUANTITIES[which]} of {formula!r} is not finite at {int(bad.sum())} point(s), first at "
        f"{validation.rounded(first)}: outside the formula's domain, at a pole, or an overflow"
    )


_ALLOWED: contextvars.ContextVar[bool] = contextvars.ContextVar("nonfinite_allowed", default=False)


@contextlib.contextmanager
def nonfinite_allowed() -> Iterator[None]:
    """Inside this block :class:`Implicit` returns NaN and ±inf where its formula is not finite, instead
    of raising :class:`~gvfield.errors.EvaluationError` (for callers that handle them: the NumPy
    reference of the composite field applies its own policy, a contour plot leaves such points out, a
    far-field sample skips them). Per thread and per task (a context variable)."""
    token = _ALLOWED.set(True)
    try:
        yield
    finally:
        _ALLOWED.reset(token)

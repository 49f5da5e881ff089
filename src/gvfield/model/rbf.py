"""Radial-basis-function implicit functions: a path through sample points (paper, Simulation IV).

φ(q) = −1 + Σₖ ωₖ f(‖q − q⁽ᵏ⁾‖) with the weights ω = G⁻¹1 of the Gram matrix G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)], so
that φ vanishes at each of the N > 1 sample points q⁽ᵏ⁾ (the paper interpolates six points with
f(r) = r² ln(r + 1)). The distance may be measured in some of the coordinates only: sample points in
the plane z = 0 with ``coordinates=(0, 1)`` give a vertical cylinder φ(x, y, z) = φ(x, y) in ℝ³.

The kernel f(r) is a formula in ``r`` (whitelist parser); its derivatives are exact (sympy), and so
are ∇φ and ∇²φ: with dₖ = q − q⁽ᵏ⁾ restricted to the coordinates used, rₖ = ‖dₖ‖, uₖ = dₖ/rₖ and
a(r) = f′(r)/r,

    ∇φ = Σₖ ωₖ a(rₖ) dₖ,        ∇²φ = Σₖ ωₖ [a(rₖ) I_S + (f″(rₖ) − a(rₖ)) uₖuₖᵀ],

where I_S is the identity on the coordinates used (zero elsewhere). At rₖ = 0 the limits of a and f″
are used (they are equal for a C² radial function, so the uₖuₖᵀ term vanishes there).

>>> rbf = RBFImplicit([(1.5, 0), (1.5, 2.6), (-0.75, 1.3), (-3, 0), (-0.75, -1.3), (1.5, -2.6)])
>>> np.round(rbf.weights, 3)
array([-0.048,  0.035, -0.048,  0.035, -0.048,  0.035])
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from .. import validation
from ..errors import ExpressionError, ParameterError
from ..kernels.parts import KernelPart, KernelPrinter, structure_hash
from .expr import parse, symbol

__all__ = ["DEFAULT_KERNEL", "MAX_CONDITION", "RBFImplicit"]

#: The paper's kernel f(r) = r² ln(r + 1).
DEFAULT_KERNEL = "r**2*log(r+1)"
#: Largest condition number of the Gram matrix G accepted when the weights are solved for.
MAX_CONDITION = 1e12

_R = sp.Symbol("r", positive=True)  # distances are ≥ 0: sqrt(r**2) and abs(r) simplify to r
_WORKING = "'r**2*log(r+1)' (the paper's), 'exp(-r**2)' or 'sqrt(1+r**2)'"


# -- the kernel f(r) ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Kernel:
    """f, a = f′/r and b = f″ − f′/r of one kernel, their values at r = 0 and NumPy functions."""

    f: sp.Expr
    a: sp.Expr
    b: sp.Expr
    f0: float
    a0: float
    numpy: Callable[..., Any]  # r -> (f, a, b), each broadcastable to r


def _limit(expr: sp.Expr) -> sp.Expr:
    """lim_{r → 0⁺} expr (unevaluated or failed limits come back as ``nan``)."""
    try:
        value = sp.limit(expr, _R, 0, "+")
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
        value = candidate.subs(_R, 0)
        if _finite(value) and abs(float(value) - float(at_zero)) <= 1e-14 * (1.0 + abs(float(at_zero))):
            return candidate
    return sp.expand(expr)


def _kernel_error(detail: str, text: str) -> ParameterError:
    rule = (
        "a kernel f(r) twice differentiable at r = 0 with f′(0) = 0 (f′(r)/r and f″(r) need finite "
        f"limits as r → 0; {detail}); e.g. {_WORKING} work"
    )
    return ParameterError("kernel", rule, text)


def _kernel(f: sp.Expr, text: str) -> _Kernel:
    """The derived kernel f, or raise :class:`ParameterError` naming ``text`` if f is not C² at 0."""
    derived = _derive(f)
    if isinstance(derived, str):
        raise _kernel_error(derived, text)
    return derived


@functools.lru_cache(maxsize=128)
def _derive(f: sp.Expr) -> _Kernel | str:
    """Derive and check a kernel once per expression; a string says why it is not C² at r = 0."""
    f0 = _limit(f)
    if not _finite(f0):
        return f"f(r) → {f0} here"
    fp = sp.diff(f, _R)
    fpp = sp.diff(fp, _R)
    a0, fpp0, fp0 = _limit(fp / _R), _limit(fpp), _limit(fp)
    if not _finite(a0):
        return f"f′(r)/r → {a0} here"
    if not _finite(fpp0):
        return f"f″(r) → {fpp0} here"
    if not _finite(fp0) or abs(float(fp0)) > 1e-12:
        return f"f′(0) = {fp0} here"
    a = _tidy(fp / _R, a0)
    b = _tidy(fpp - fp / _R, fpp0 - a0)
    numpy = sp.lambdify([_R], [f, a, b], modules="numpy")
    return _Kernel(f=f, a=a, b=b, f0=float(f0), a0=float(a0), numpy=numpy)


def _parse_kernel(kernel: Any) -> tuple[str, sp.Expr]:
    if not isinstance(kernel, str):
        raise ParameterError("kernel", "a formula string in the variable r, e.g. 'r**2*log(r+1)'", kernel)
    try:
        expr = parse(kernel, variables=("r",))
    except ExpressionError as error:
        raise ParameterError("kernel", f"a formula in the variable r ({error})", kernel) from None
    return kernel, expr.xreplace({symbol("r"): _R})


# -- validation of the sample points -------------------------------------------------------------
def _sample_points(points: Any) -> np.ndarray:
    try:
        array = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("points", "an (N, k) array of sample points", points) from None
    if array.ndim != 2 or array.shape[1] < 1:
        raise ParameterError("points", "an (N, k) array of sample points", f"shape {array.shape}")
    if not np.all(np.isfinite(array)):
        validation.raise_not_finite(array, ~np.all(np.isfinite(array), axis=-1))
    if array.shape[0] < 2:
        raise ParameterError("points", "at least N = 2 sample points", f"{array.shape[0]} point")
    return array


def _dimension(dim: Any, k: int) -> int:
    n = k if dim is None else dim
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ParameterError("dim", "an integer ≥ 2 (the dimension n; default points.shape[1])", dim)
    return int(n)


def _coordinates(coordinates: Any, n: int, dim_given: bool) -> tuple[int, ...]:
    if coordinates is None:
        return tuple(range(n))
    try:
        values = list(coordinates)
    except TypeError:
        values = None
    ok = values and all(isinstance(c, (int, np.integer)) and not isinstance(c, bool) for c in values)
    if not ok or min(values) < 0 or len(set(values)) != len(values):
        raise ParameterError("coordinates", "distinct non-negative integer indices, e.g. (0, 1)", coordinates)
    used = tuple(int(c) for c in values)
    if max(used) >= n:
        if dim_given:
            raise ParameterError("dim", f"at least {max(used) + 1}, as coordinates uses index {max(used)}", n)
        rule = f"indices in range({n}) (dim defaults to points.shape[1] = {n}; pass dim)"
        raise ParameterError("coordinates", rule, coordinates)
    return used


def _centres(array: np.ndarray, n: int, used: tuple[int, ...]) -> tuple[np.ndarray, tuple[int, ...]]:
    """The centres (N, m) and the coordinates used, both in increasing coordinate order.

    ``array`` holds full (N, n) points, or (N, m) columns in the order of ``used``. The distance does not
    depend on the order of the coordinates, so they are sorted.
    """
    m, k = len(used), array.shape[1]
    order = sorted(range(m), key=lambda i: used[i])
    ordered = tuple(used[i] for i in order)
    if k == n:
        return array[:, list(ordered)], ordered
    if k == m:
        return array[:, order], ordered
    if k > n:
        raise ParameterError("dim", f"at least the number of components of the sample points ({k})", n)
    rule = f"an (N, {m}) array (the coordinates used) or an (N, {n}) array (full points)"
    raise ParameterError("points", rule, f"shape {array.shape}")


def _distances(centres: np.ndarray) -> np.ndarray:
    with np.errstate(over="ignore", invalid="ignore"):
        distances = np.linalg.norm(centres[:, None, :] - centres[None, :, :], axis=-1)
    if not np.all(np.isfinite(distances)):
        raise ParameterError(
            "points", "points whose distances are finite (coordinates of a usable size)", "overflow"
        )
    i, j = np.nonzero(np.triu(distances == 0.0, k=1))
    if i.size:
        detail = f"points[{i[0]}] and points[{j[0]}] coincide; remove duplicates"
        raise ParameterError("points", "distinct sample points (in the coordinates used)", detail)
    return distances


def _solve_weights(kernel: _Kernel, distances: np.ndarray, text: str) -> np.ndarray:
    """ω = G⁻¹1 with G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)], or raise if G is not finite or ill-conditioned."""
    gram = _evaluate(kernel, distances)[0]
    if not np.all(np.isfinite(gram)):
        rule = "a kernel finite at the distances between the sample points"
        raise ParameterError("kernel", rule, text)
    condition = np.linalg.cond(gram)
    if not condition <= MAX_CONDITION:
        limit = f"{MAX_CONDITION:.0e}".replace("e+", "e")
        rule = (
            f"sample points whose Gram matrix G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)] is non-singular and well conditioned "
            f"(cond(G) ≤ {limit}): use fewer or better separated points, or another kernel"
        )
        raise ParameterError("points", rule, f"cond(G) = {condition:.3g} with kernel {text!r}")
    return np.linalg.solve(gram, np.ones(len(gram)))


def _evaluate(kernel: _Kernel, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(f(r), a(r), b(r)) with the limits at r = 0 (b(0) = 0)."""
    with np.errstate(all="ignore"):
        values = [np.broadcast_to(np.asarray(v, dtype=float), r.shape) for v in kernel.numpy(r)]
    zero = r == 0.0
    f, a, b = (np.where(zero, limit, v) for v, limit in zip(values, (kernel.f0, kernel.a0, 0.0), strict=True))
    return f, a, b


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


class RBFImplicit:
    """φ(q) = −1 + Σₖ ωₖ f(‖q − q⁽ᵏ⁾‖): a radial-basis-function interpolant through N > 1 points.

    The weights ω = G⁻¹1, G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)] ∈ ℝᴺˣᴺ, make φ vanish at every sample point q⁽ᵏ⁾, so
    the zero level set is a closed path through them (paper, Simulation IV). Derivatives are exact::

        ∇φ  = Σₖ ωₖ a(rₖ) dₖ
        ∇²φ = Σₖ ωₖ [a(rₖ) I_S + (f″(rₖ) − a(rₖ)) uₖuₖᵀ]

    with dₖ = q − q⁽ᵏ⁾ in the coordinates used (zero in the others), rₖ = ‖dₖ‖, uₖ = dₖ/rₖ,
    a(r) = f′(r)/r, I_S the identity on the coordinates used, and the limits r → 0 of a and f″ at a
    centre. Also reached as :meth:`gvfield.model.implicit.Implicit.rbf`.

    Parameters
    ----------
    points
        The sample points, shape ``(N, k)``, finite and distinct (in the coordinates used), N ≥ 2. Either
        ``k = dim`` (full points, of which only the coordinates used count) or ``k = len(coordinates)``
        (the points' components in the coordinates used, in the order of ``coordinates``).
    kernel
        f(r), a formula in ``r`` (whitelist parser, :func:`gvfield.model.expr.parse`). f must be twice
        differentiable at r = 0 with f′(0) = 0 (f′(r)/r and f″(r) need finite limits), e.g.
        ``"r**2*log(r+1)"`` (default, the paper's), ``"exp(-r**2)"``, ``"sqrt(1+r**2)"``, ``"r**4"``;
        not ``"r"`` or the thin-plate ``"r**2*log(r)"``.
    dim
        The dimension n ≥ 2 of the space (default ``k``).
    coordinates
        The distinct indices of the coordinates the distance is measured in (default all n; kept sorted).
        With 2D points, ``dim=3`` and ``coordinates=(0, 1)``, φ(x, y, z) does not depend on z (a vertical
        cylinder).
    weights
        ω, length N, instead of solving G ω = 1 (e.g. the paper's rounded weights).

    Raises
    ------
    ParameterError
        For points that are not a finite (N, k) array, N < 2, duplicate points, an ill-conditioned
        Gram matrix (cond(G) > 1e12), a kernel outside the grammar or not C² at 0, bad coordinates,
        a dim smaller than the coordinates used, or weights that are not N finite numbers.

    Notes
    -----
    Shapes: ``points`` of the methods ``(..., n)``; values ``(...)``, gradients ``(..., n)``, Hessians
    ``(..., n, n)``. φ is static: the time derivatives are zeros. The compiled-kernel source depends on
    the kernel, n and the coordinates only; N, ω and the centres are parameters.

    a(r) and f″(r) − a(r) are evaluated in closed form (after a symbolic rewrite that removes a 0/0 at
    r = 0 where one is found); a kernel whose f′(r)/r cancels numerically near 0 (e.g. ``r - sin(r)``)
    gives Hessian errors of order ε/r there.

    Examples
    --------
    >>> square = RBFImplicit([(1, 0), (0, 1), (-1, 0), (0, -1)], "exp(-r**2)")
    >>> bool(np.allclose(square.value(square.centres), 0.0))
    True
    >>> cylinder = RBFImplicit([(1, 0), (0, 1), (-1, 0), (0, -1)], dim=3, coordinates=(0, 1))
    >>> cylinder.gradient([[0.5, 0.2, 7.0]]).shape
    (1, 3)
    >>> float(cylinder.gradient([0.5, 0.2, 7.0])[2])
    0.0
    """

    __slots__ = ("_centres", "_coordinates", "_dim", "_hash", "_kernel", "_text", "_weights")

    def __init__(
        self,
        points: Any,
        kernel: str = DEFAULT_KERNEL,
        *,
        dim: int | None = None,
        coordinates: Sequence[int] | None = None,
        weights: Sequence[float] | None = None,
    ) -> None:
        text, expr = _parse_kernel(kernel)
        derived = _kernel(expr, text)
        array = _sample_points(points)
        n = _dimension(dim, array.shape[1])
        used = _coordinates(coordinates, n, dim is not None)
        centres, used = _centres(array, n, used)
        distances = _distances(centres)
        if weights is None:
            omega = _solve_weights(derived, distances, text)
        else:
            omega = np.array(validation.vector("weights", weights, len(centres)))
        for name, value in (
            ("_text", text),
            ("_kernel", derived),
            ("_dim", n),
            ("_coordinates", used),
            ("_centres", _read_only(centres)),
            ("_weights", _read_only(omega)),
        ):
            object.__setattr__(self, name, value)
        key = (expr, n, used, self._centres.tobytes(), self._weights.tobytes())
        object.__setattr__(self, "_hash", hash(key))

    # -- the model ---------------------------------------------------------------------------
    @property
    def centres(self) -> np.ndarray:
        """The sample points q⁽ᵏ⁾ in the coordinates used (columns in their order), ``(N, m)``, read-only."""
        return self._centres

    @property
    def weights(self) -> np.ndarray:
        """The weights ω, shape ``(N,)`` (read-only)."""
        return self._weights

    @property
    def coordinates(self) -> tuple[int, ...]:
        """The indices of the coordinates the distance is measured in, increasing."""
        return self._coordinates

    @property
    def kernel(self) -> str:
        """The kernel formula f(r), as given."""
        return self._text

    @property
    def kernel_expr(self) -> sp.Expr:
        """The kernel f(r) as a sympy expression in the positive symbol ``r``."""
        return self._kernel.f

    # -- the protocol ------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """The dimension n of the points."""
        return self._dim

    @property
    def time_varying(self) -> bool:
        """False: an RBF interpolant is static."""
        return False

    def value(self, points: Any, t: float = 0.0) -> np.ndarray:
        """φ(q) = −1 + Σₖ ωₖ f(rₖ) at points ``(..., n)``; returns ``(...)``."""
        _, r = self._differences(points, t)
        f = _evaluate(self._kernel, r)[0]
        return np.asarray(-1.0 + f @ self._weights)

    def gradient(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇φ = Σₖ ωₖ a(rₖ) dₖ at points ``(..., n)``; returns ``(..., n)``."""
        d, r = self._differences(points, t)
        a = _evaluate(self._kernel, r)[1]
        return self._scatter(np.einsum("...k,...kj->...j", a * self._weights, d), d.shape[:-2])

    def hessian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇²φ = Σₖ ωₖ [a I_S + (f″ − a) uₖuₖᵀ] at points ``(..., n)``; returns ``(..., n, n)``."""
        d, r = self._differences(points, t)
        _, a, b = _evaluate(self._kernel, r)
        with np.errstate(all="ignore"):
            u = np.where(r[..., None] > 0.0, d / r[..., None], 0.0)
        outer = np.einsum("...k,...ki,...kj->...ij", b * self._weights, u, u)
        selected = outer + (a @ self._weights)[..., None, None] * np.eye(len(self._coordinates))
        shape = d.shape[:-2]
        full = np.zeros((*shape, self._dim, self._dim))
        rows, cols = np.ix_(self._coordinates, self._coordinates)
        full[..., rows, cols] = selected
        return full

    def time_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂φ/∂t = 0 at points ``(..., n)``; returns ``(...)``."""
        return np.zeros(self._check(points, t).shape[:-1])

    def time_gradient(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂∇φ/∂t = 0 at points ``(..., n)``; returns ``(..., n)``."""
        return np.zeros(self._check(points, t).shape)

    def time_second_derivative(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∂²φ/∂t² = 0 at points ``(..., n)``; returns ``(...)``."""
        return np.zeros(self._check(points, t).shape[:-1])

    def kernel_part(self) -> KernelPart:
        """The compiled-kernel functions; numbers ``[N, ω₁..ω_N, centres (N·m, row-major)]``."""
        name, source = _kernel_source(self._kernel.f, self._dim, self._coordinates)
        params = np.concatenate([[float(len(self._weights))], self._weights, self._centres.ravel()])
        return KernelPart(name=name, source=source, params=params)

    # -- helpers -----------------------------------------------------------------------------
    def _check(self, points: Any, t: float) -> np.ndarray:
        validation.finite_float("t", t)
        return validation.points(points, self._dim)

    def _differences(self, points: Any, t: float) -> tuple[np.ndarray, np.ndarray]:
        """dₖ = q − q⁽ᵏ⁾ in the coordinates used, ``(..., N, m)``, and rₖ = ‖dₖ‖, ``(..., N)``."""
        q = self._check(points, t)[..., self._coordinates]
        d = q[..., None, :] - self._centres
        return d, np.sqrt(np.einsum("...j,...j->...", d, d))

    def _scatter(self, selected: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        full = np.zeros((*shape, self._dim))
        full[..., self._coordinates] = selected
        return full

    # -- value semantics ---------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RBFImplicit):
            return NotImplemented
        return (
            self._kernel.f == other._kernel.f
            and (self._dim, self._coordinates) == (other._dim, other._coordinates)
            and np.array_equal(self._centres, other._centres)
            and np.array_equal(self._weights, other._weights)
        )

    def __hash__(self) -> int:
        return self._hash

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("RBFImplicit is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("RBFImplicit is immutable")

    def __reduce__(self) -> tuple:
        # copy and pickle would otherwise restore the slots through the blocked __setattr__.
        args = (self._centres.tolist(), self._text, self._dim, self._coordinates, self._weights.tolist())
        return (_rebuild, args)

    def __repr__(self) -> str:
        return (
            f"RBFImplicit(N={len(self._weights)}, kernel={self._text!r}, dim={self._dim}, "
            f"coordinates={self._coordinates})"
        )


def _rebuild(
    centres: list, kernel: str, dim: int, coordinates: tuple[int, ...], weights: list
) -> RBFImplicit:
    return RBFImplicit(centres, kernel, dim=dim, coordinates=coordinates, weights=weights)


# -- the compiled-kernel source ------------------------------------------------------------------
def _kernel_lines(exprs: Sequence[sp.Expr], names: Sequence[str], indent: str) -> list[str]:
    """Assignments ``name = expr`` (in the local ``r``), with common subexpressions shared."""
    printer = KernelPrinter()
    r = sp.Symbol("r", real=True)
    renamed = [e.xreplace({_R: r}) for e in exprs]
    replacements, reduced = sp.cse(renamed, symbols=sp.numbered_symbols("z"), optimizations="basic")
    lines = [f"{indent}{printer.doprint(s)} = {printer.doprint(v)}" for s, v in replacements]
    lines += [f"{indent}{n} = float({printer.doprint(e)})" for n, e in zip(names, reduced, strict=True)]
    return lines


def _function(name: str, n: int, used: tuple[int, ...], kernel: _Kernel, order: int) -> str:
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
    lines.append("        if r == 0.0:")
    lines += [f"            {v} = {limit}" for v, limit in zip(names, limits, strict=True)]
    lines += ["        else:", *_kernel_lines(exprs, names, " " * 12)]
    lines.append("        s += w * fk")
    lines += [f"        g{i} += w * ak * d{i}" for i in range(m)] if order >= 1 else []
    if order == 2:
        lines += ["        sa += w * ak", "        wb = w * bk", "        inv = 1.0 / r if r != 0.0 else 0.0"]
        lines += [f"        h{i}_{j} += wb * (d{i} * inv) * (d{j} * inv)" for i, j in pairs]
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
def _kernel_source(f: sp.Expr, n: int, used: tuple[int, ...]) -> tuple[str, str]:
    """(name, source) of the five kernel functions: depends on f, n and the coordinates only."""
    kernel = _kernel(f, str(f))  # cached: checked when the object was built
    pieces = [_function(f"NAME{s}", n, used, kernel, order) for order, s in enumerate(("_v", "_g", "_h"))]
    template = "\n\n".join([*pieces, _static_functions("NAME", n)])
    name = "rbf_" + structure_hash(template)
    return name, template.replace("NAME", name)

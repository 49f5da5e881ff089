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

This module fits the interpolant (the sample points, the weights) and evaluates it; the kernel f(r) is
derived and checked in :mod:`gvfield.model.radial_kernels` and the compiled kernel's source is written by
:mod:`gvfield.model.rbf_source`.

>>> rbf = RBFImplicit([(1.5, 0), (1.5, 2.6), (-0.75, 1.3), (-3, 0), (-0.75, -1.3), (1.5, -2.6)])
>>> np.round(rbf.weights, 3)
array([-0.048,  0.035, -0.048,  0.035, -0.048,  0.035])
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from .. import validation
from ..errors import ParameterError
from ..kernels.parts import KernelPart
from .radial_kernels import RadialKernel, evaluate_kernel, parse_kernel, radial_kernel
from .rbf_source import rbf_kernel_source

__all__ = ["DEFAULT_KERNEL", "MAX_CONDITION", "MAX_UNROLLED", "RBFImplicit"]

#: The paper's kernel f(r) = r² ln(r + 1).
DEFAULT_KERNEL = "r**2*log(r+1)"
#: Largest condition number of the Gram matrix G accepted when the weights are solved for.
MAX_CONDITION = 1e12
#: Most centres for which the compiled kernel part is unrolled (:meth:`RBFImplicit.kernel_part`).
MAX_UNROLLED = 16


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


def _solve_weights(kernel: RadialKernel, distances: np.ndarray, text: str) -> np.ndarray:
    """ω = G⁻¹1 with G = [f(‖q⁽ⁱ⁾ − q⁽ʲ⁾‖)], or raise if G is not finite or ill-conditioned."""
    gram = evaluate_kernel(kernel, distances)[0]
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
    the kernel, n, the coordinates and (up to :data:`MAX_UNROLLED` centres, unrolled) N only; ω and the
    centres are parameters.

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
        text, expr = parse_kernel(kernel)
        derived = radial_kernel(expr, text)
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
        f = evaluate_kernel(self._kernel, r)[0]
        return np.asarray(-1.0 + f @ self._weights)

    def gradient(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇φ = Σₖ ωₖ a(rₖ) dₖ at points ``(..., n)``; returns ``(..., n)``."""
        d, r = self._differences(points, t)
        a = evaluate_kernel(self._kernel, r)[1]
        return self._scatter(np.einsum("...k,...kj->...j", a * self._weights, d), d.shape[:-2])

    def hessian(self, points: Any, t: float = 0.0) -> np.ndarray:
        """∇²φ = Σₖ ωₖ [a I_S + (f″ − a) uₖuₖᵀ] at points ``(..., n)``; returns ``(..., n, n)``."""
        d, r = self._differences(points, t)
        _, a, b = evaluate_kernel(self._kernel, r)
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
        """The compiled-kernel functions; numbers ``[N, ω₁..ω_N, centres (N·m, row-major)]``.

        Up to :data:`MAX_UNROLLED` centres φ, ∇φ and ∇²φ are unrolled over them (straight-line code, which
        the field's loop and, on the path, the Jacobian's point function inline: 1.3–1.6× the field's
        throughput and 1.4× the Jacobian's with Simulation IV's six centres), so N is part of the
        structure; above, they loop over the N read from the parameters (see
        :data:`~gvfield.model.rbf_source.UNROLLED_ORDERS`)."""
        count = len(self._weights) if len(self._weights) <= MAX_UNROLLED else None
        name, source = rbf_kernel_source(self._kernel.f, self._dim, self._coordinates, count)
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

"""Primitive implicit functions of the plane, with the paper's canonical forms.

:func:`line`, :func:`circle`, :func:`ellipse`, :func:`cassini`, :func:`superellipse`, :func:`sinusoid`,
and :func:`polynomial` (every coefficient a parameter: all polynomials of one degree share one structure;
:func:`polynomial_coefficients` expands any polynomial primitive). Every primitive is an
:class:`~gvfield.model.implicit.Implicit` in ``x, y`` whose numbers are parameters; φ < 0 inside closed
curves. :func:`checked_size` is the rule for radii and semi-axes, here and in ℝⁿ
(:mod:`gvfield.model.spatial_primitives`). All primitives are listed in :mod:`gvfield.model.primitives`.

>>> circle((0, 0), 2).value([2.0, 0.0])
array(0.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import sympy as sp

from .. import validation
from ..errors import ParameterError
from .expr import symbol
from .implicit import Implicit
from .templates import param_symbols

__all__ = [
    "SIZE_RANGE",
    "cassini",
    "checked_size",
    "circle",
    "ellipse",
    "line",
    "polynomial",
    "polynomial_coefficients",
    "sinusoid",
    "superellipse",
]

#: The sizes (radii, semi-axes) whose squares, fourth powers and inverses stay finite and non-zero.
SIZE_RANGE = (1e-75, 1e75)

_X, _Y = symbol("x"), symbol("y")


def _make(template: sp.Expr, params: Sequence[float]) -> Implicit:
    return Implicit.from_template(template, params, (_X, _Y))


def checked_size(name: str, value: Any) -> float:
    """``value`` as a positive radius or semi-axis within :data:`SIZE_RANGE` (so that 1/a², a⁴ … are
    usable), or raise :class:`~gvfield.errors.ParameterError` naming ``name``."""
    size = validation.positive_float(name, value)
    low, high = SIZE_RANGE
    if not low <= size <= high:
        raise ParameterError(
            name, f"between {low:g} and {high:g} (its powers and inverse must be finite)", value
        )
    return size


def line(point: Sequence[float], direction: Sequence[float]) -> Implicit:
    """The straight line through ``point`` along ``direction``.

    φ(x, y) = d_y (x − p_x) − d_x (y − p_y) with d the unit direction, so that the path-following
    field with direction +1 travels along +d (E∇φ = d).
    """
    px, py = validation.vector("point", point, 2)
    dx, dy = validation.vector("direction", direction, 2)
    norm = math.hypot(dx, dy)
    if norm == 0.0:
        raise ParameterError("direction", "a non-zero vector", direction)
    a, b, c, d = param_symbols(4)
    return _make(b * (_X - c) - a * (_Y - d), (dx / norm, dy / norm, px, py))


def circle(center: Sequence[float], radius: float) -> Implicit:
    """The circle φ = (x − o_x)² + (y − o_y)² − R² (canonical function of Simulation I)."""
    ox, oy = validation.vector("center", center, 2)
    r = checked_size("radius", radius)
    a, b, c = param_symbols(3)
    return _make((_X - a) ** 2 + (_Y - b) ** 2 - c**2, (ox, oy, r))


def ellipse(center: Sequence[float], axes: Sequence[float], angle: float = 0.0) -> Implicit:
    """The rotated ellipse of the paper's Simulation I.

    φ = ((x − o_x) cos β + (y − o_y) sin β)² / a² + ((x − o_x) sin β − (y − o_y) cos β)² / b² − 1,
    with semi-axes ``axes = (a, b)`` and rotation angle β about the centre (cos β, sin β, 1/a², 1/b²
    are the parameters).
    """
    ox, oy = validation.vector("center", center, 2)
    a_axis, b_axis = validation.vector("axes", axes, 2)
    checked_size("axes[0]", a_axis)
    checked_size("axes[1]", b_axis)
    beta = validation.finite_float("angle", angle)
    o1, o2, cb, sb, ia, ib = param_symbols(6)
    u, v = _X - o1, _Y - o2
    template = (u * cb + v * sb) ** 2 * ia + (u * sb - v * cb) ** 2 * ib - 1
    values = (ox, oy, math.cos(beta), math.sin(beta), 1 / a_axis**2, 1 / b_axis**2)
    return _make(template, values)


def cassini(focus1: Sequence[float], focus2: Sequence[float], constant: float) -> Implicit:
    """The Cassini oval φ = ((x − a₁)² + (y − a₂)²)((x − b₁)² + (y − b₂)²) − C (Simulation I).

    The oval is one closed curve around both foci when C > (|a − b|/2)⁴ and two curves otherwise.
    """
    a1, a2 = validation.vector("focus1", focus1, 2)
    b1, b2 = validation.vector("focus2", focus2, 2)
    const = validation.positive_float("constant", constant)
    p = param_symbols(5)
    template = ((_X - p[0]) ** 2 + (_Y - p[1]) ** 2) * ((_X - p[2]) ** 2 + (_Y - p[3]) ** 2) - p[4]
    return _make(template, (a1, a2, b1, b2, const))


def superellipse(
    center: Sequence[float], axes: Sequence[float], exponent: float = 4.0, angle: float = 0.0
) -> Implicit:
    """The superellipse φ = |u/a|^p + |v/b|^p − 1 in coordinates (u, v) rotated by β about the centre.

    ``exponent`` p ≥ 2 keeps φ twice differentiable; an even integer p gives a polynomial (no
    absolute values). The exponent is part of the structure, the other numbers are parameters.
    """
    ox, oy = validation.vector("center", center, 2)
    a_axis, b_axis = validation.vector("axes", axes, 2)
    checked_size("axes[0]", a_axis)
    checked_size("axes[1]", b_axis)
    power = validation.finite_float("exponent", exponent)
    if power < 2:
        raise ParameterError("exponent", ">= 2 (so that φ is twice differentiable)", exponent)
    beta = validation.finite_float("angle", angle)
    o1, o2, cb, sb, ia, ib = param_symbols(6)
    u = ((_X - o1) * cb + (_Y - o2) * sb) * ia
    v = (-(_X - o1) * sb + (_Y - o2) * cb) * ib
    even = power.is_integer() and int(power) % 2 == 0
    p = sp.Integer(int(power)) if power.is_integer() else sp.Float(power)
    template = (u**p + v**p if even else sp.Abs(u) ** p + sp.Abs(v) ** p) - 1
    values = (ox, oy, math.cos(beta), math.sin(beta), 1 / a_axis, 1 / b_axis)
    return _make(template, values)


def sinusoid(
    amplitude: float = 1.0, frequency: float = 1.0, phase: float = 0.0, offset: float = 0.0
) -> Implicit:
    """The sinusoid φ = y − A sin(ωx + p) + offset (the path of Simulation III is the default).

    Its zero set is the curve y = A sin(ωx + p) − offset; the path-following field with direction
    +1 travels along −x for this φ (E∇φ = (−1, −Aω cos(ωx + p))).
    """
    amp = validation.finite_float("amplitude", amplitude)
    omega = validation.finite_float("frequency", frequency)
    ph = validation.finite_float("phase", phase)
    off = validation.finite_float("offset", offset)
    a, w, p, o = param_symbols(4)
    return _make(_Y - a * sp.sin(w * _X + p) + o, (amp, omega, ph, off))


def polynomial(coefficients: Any, center: Sequence[float] = (0.0, 0.0)) -> Implicit:
    """The bivariate polynomial φ = Σᵢ₊ⱼ≤d aᵢⱼ (x − o_x)ⁱ (y − o_y)ʲ, every coefficient a parameter.

    ``coefficients`` is a ``(d + 1, d + 1)`` array with ``a[i, j]`` the coefficient of uⁱvʲ, u = x − o_x,
    v = y − o_y (entries with i + j > d must be zero); d ≥ 1 is its size minus one. All polynomials of
    one degree share one structure, hence one compiled kernel, whatever their coefficients and centre.
    Expanding about a point near the curve keeps the coefficients small: far from the origin, powers of
    x alone would cancel to round-off.
    """
    try:
        a = np.array(coefficients, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("coefficients", "a square array of real numbers", coefficients) from None
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] < 2:
        raise ParameterError("coefficients", "a square (d + 1, d + 1) array with d ≥ 1", a.shape)
    if not np.all(np.isfinite(a)):
        raise ParameterError("coefficients", "finite", coefficients)
    ox, oy = validation.vector("center", center, 2)
    d = a.shape[0] - 1
    i, j = np.indices(a.shape)
    if np.any(a[i + j > d] != 0.0):
        raise ParameterError(
            "coefficients", f"zero where i + j > {d} (a polynomial of degree {d})", a.tolist()
        )
    terms = [(int(p), int(q)) for p, q in zip(i.ravel(), j.ravel(), strict=True) if p + q <= d]
    o1, o2, *symbols = param_symbols(len(terms) + 2)
    u, v = _X - o1, _Y - o2
    template = sp.Add(*(c * u**p * v**q for c, (p, q) in zip(symbols, terms, strict=True)))
    return _make(template, [ox, oy, *(a[p, q] for p, q in terms)])


def polynomial_coefficients(
    phi: Implicit, degree: int | None = None, center: Sequence[float] = (0.0, 0.0)
) -> np.ndarray:
    """The ``(d + 1, d + 1)`` coefficients of a planar static polynomial φ about ``center`` (for
    :func:`polynomial`): a[i, j] multiplies (x − o_x)ⁱ (y − o_y)ʲ.

    ``degree`` pads to a larger d (default: φ's total degree). Raises for a function that is not a
    polynomial in x, y.
    """
    if not isinstance(phi, Implicit) or phi.dim != 2 or phi.time_varying:
        raise ParameterError("phi", "a planar static Implicit", phi)
    ox, oy = validation.vector("center", center, 2)
    u, v = sp.Symbol("_u", real=True), sp.Symbol("_v", real=True)
    shifted = phi.expr.subs({_X: u + sp.Float(ox), _Y: v + sp.Float(oy)}, simultaneous=True)
    try:
        poly = sp.Poly(shifted, u, v)  # expands in its own representation: faster than sp.expand
    except sp.PolynomialError:
        raise ParameterError("phi", "a polynomial in x and y", str(phi.expr)) from None
    d = poly.total_degree() if degree is None else int(degree)
    if d < max(1, poly.total_degree()):
        raise ParameterError("degree", f"at least the total degree {poly.total_degree()} (and ≥ 1)", degree)
    a = np.zeros((d + 1, d + 1))
    for (p, q), c in poly.as_dict().items():
        a[p, q] = float(c)
    return a

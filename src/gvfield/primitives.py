"""Primitive implicit functions with the paper's canonical forms.

Every primitive is an :class:`~gvfield.implicit.Implicit` whose numbers (centre, axes, angle, ...) are
parameters, so primitives of one kind share one compiled kernel. Sign convention: φ < 0 inside closed
curves, so a primitive can be a reactive boundary directly.

>>> circle((0, 0), 2).value([2.0, 0.0])
array(0.)
>>> float(ellipse((2, 0), (1, 0.5), angle=0.7853981634).value([2.0, 0.0]))
-1.0
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import sympy as sp

from . import _validate
from .errors import ParameterError
from .expr import symbol
from .implicit import Implicit, param_symbols

__all__ = ["cassini", "circle", "ellipse", "line", "sinusoid", "superellipse"]

_X, _Y = symbol("x"), symbol("y")


def _make(template: sp.Expr, params: Sequence[float]) -> Implicit:
    return Implicit.from_template(template, params, (_X, _Y))


def line(point: Sequence[float], direction: Sequence[float]) -> Implicit:
    """The straight line through ``point`` along ``direction``.

    φ(x, y) = d_y (x − p_x) − d_x (y − p_y) with d the unit direction, so that the path-following
    field with direction +1 travels along +d (E∇φ = d).
    """
    px, py = _validate.vector("point", point, 2)
    dx, dy = _validate.vector("direction", direction, 2)
    norm = math.hypot(dx, dy)
    if norm == 0.0:
        raise ParameterError("direction", "a non-zero vector", direction)
    a, b, c, d = param_symbols(4)
    return _make(b * (_X - c) - a * (_Y - d), (dx / norm, dy / norm, px, py))


def circle(center: Sequence[float], radius: float) -> Implicit:
    """The circle φ = (x − o_x)² + (y − o_y)² − R² (canonical function of Simulation I)."""
    ox, oy = _validate.vector("center", center, 2)
    r = _validate.positive_float("radius", radius)
    a, b, c = param_symbols(3)
    return _make((_X - a) ** 2 + (_Y - b) ** 2 - c**2, (ox, oy, r))


def ellipse(center: Sequence[float], axes: Sequence[float], angle: float = 0.0) -> Implicit:
    """The rotated ellipse of the paper's Simulation I.

    φ = ((x − o_x) cos β + (y − o_y) sin β)² / a² + ((x − o_x) sin β − (y − o_y) cos β)² / b² − 1,
    with semi-axes ``axes = (a, b)`` and rotation angle β about the centre (cos β, sin β, 1/a², 1/b²
    are the parameters).
    """
    ox, oy = _validate.vector("center", center, 2)
    a_axis, b_axis = _validate.vector("axes", axes, 2)
    _validate.positive_float("axes[0]", a_axis)
    _validate.positive_float("axes[1]", b_axis)
    beta = _validate.finite_float("angle", angle)
    o1, o2, cb, sb, ia, ib = param_symbols(6)
    u, v = _X - o1, _Y - o2
    template = (u * cb + v * sb) ** 2 * ia + (u * sb - v * cb) ** 2 * ib - 1
    values = (ox, oy, math.cos(beta), math.sin(beta), 1 / a_axis**2, 1 / b_axis**2)
    return _make(template, values)


def cassini(focus1: Sequence[float], focus2: Sequence[float], constant: float) -> Implicit:
    """The Cassini oval φ = ((x − a₁)² + (y − a₂)²)((x − b₁)² + (y − b₂)²) − C (Simulation I).

    The oval is one closed curve around both foci when C > (|a − b|/2)⁴ and two curves otherwise.
    """
    a1, a2 = _validate.vector("focus1", focus1, 2)
    b1, b2 = _validate.vector("focus2", focus2, 2)
    const = _validate.positive_float("constant", constant)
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
    ox, oy = _validate.vector("center", center, 2)
    a_axis, b_axis = _validate.vector("axes", axes, 2)
    _validate.positive_float("axes[0]", a_axis)
    _validate.positive_float("axes[1]", b_axis)
    power = _validate.finite_float("exponent", exponent)
    if power < 2:
        raise ParameterError("exponent", ">= 2 (so that φ is twice differentiable)", exponent)
    beta = _validate.finite_float("angle", angle)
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
    amp = _validate.finite_float("amplitude", amplitude)
    omega = _validate.finite_float("frequency", frequency)
    ph = _validate.finite_float("phase", phase)
    off = _validate.finite_float("offset", offset)
    a, w, p, o = param_symbols(4)
    return _make(_Y - a * sp.sin(w * _X + p) + o, (amp, omega, ph, off))

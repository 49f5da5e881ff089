"""Primitive implicit functions with the paper's canonical forms, in the plane, in ℝ³ and in ℝⁿ.

Every primitive is an :class:`~gvfield.model.implicit.Implicit` whose numbers (centre, axes, angle, ...) are
parameters, so primitives of one kind (and dimension) share one structure and one compiled kernel. Sign
convention: φ < 0 inside closed curves and surfaces, φ = 0 on them, so a primitive can be a reactive
boundary directly.

In the plane: :func:`line`, :func:`circle`, :func:`ellipse`, :func:`cassini`, :func:`superellipse`,
:func:`sinusoid`, and :func:`polynomial` (every coefficient a parameter: all polynomials of one degree
share one structure — a circle, a rotated ellipse, a Cassini oval and a quartic superellipse as quartics
compile once; :func:`polynomial_coefficients` expands any polynomial primitive). In ℝⁿ (n = the length
of the centre or point): :func:`sphere`, :func:`ellipsoid`, :func:`plane`; in ℝ³: :func:`cylinder` (and
:func:`rotation_matrix` for ellipsoid axes). :func:`lift` extends a function of the first k coordinates
to ℝⁿ (a 2D curve becomes a vertical cylinder in ℝ³).

>>> circle((0, 0), 2).value([2.0, 0.0])
array(0.)
>>> float(ellipse((2, 0), (1, 0.5), angle=0.7853981634).value([2.0, 0.0]))
-1.0
>>> sphere((-2.8, 0, 0), 1.0).expr  # the ball of the paper's Simulation IV
y**2 + z**2 + (x + 2.8)**2 - 1.0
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
from .implicit import Implicit, default_coordinates, param_symbols

__all__ = [
    "cassini",
    "circle",
    "cylinder",
    "ellipse",
    "ellipsoid",
    "lift",
    "line",
    "plane",
    "polynomial",
    "polynomial_coefficients",
    "rotation_matrix",
    "sinusoid",
    "sphere",
    "superellipse",
]

#: Tolerance of the orthonormality check of a rotation matrix (max |RᵀR − I|).
ROTATION_TOLERANCE = 1e-9
#: The sizes (radii, semi-axes) whose squares, fourth powers and inverses stay finite and non-zero.
SIZE_RANGE = (1e-75, 1e75)

_X, _Y = symbol("x"), symbol("y")


def _make(template: sp.Expr, params: Sequence[float]) -> Implicit:
    return Implicit.from_template(template, params, (_X, _Y))


def _size(name: str, value: Any) -> float:
    """A positive radius or semi-axis within :data:`SIZE_RANGE` (so that 1/a², a⁴ … are usable)."""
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
    r = _size("radius", radius)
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
    _size("axes[0]", a_axis)
    _size("axes[1]", b_axis)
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
    _size("axes[0]", a_axis)
    _size("axes[1]", b_axis)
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
        poly = sp.Poly(sp.expand(shifted), u, v)
    except sp.PolynomialError:
        raise ParameterError("phi", "a polynomial in x and y", str(phi.expr)) from None
    d = poly.total_degree() if degree is None else int(degree)
    if d < max(1, poly.total_degree()):
        raise ParameterError("degree", f"at least the total degree {poly.total_degree()} (and ≥ 1)", degree)
    a = np.zeros((d + 1, d + 1))
    for (p, q), c in poly.as_dict().items():
        a[p, q] = float(c)
    return a


# -- ℝ³ and ℝⁿ -----------------------------------------------------------------------------------------


def _coords(dim: int) -> tuple[sp.Symbol, ...]:
    """The default coordinate symbols of ℝ^dim (x, y[, z], or x1, ..., xn for n ≥ 4)."""
    return tuple(symbol(name) for name in default_coordinates(dim))


def _point_vector(name: str, value: Any) -> tuple[float, ...]:
    """A finite vector of length n ≥ 2: the point that fixes the dimension of a primitive."""
    vector = validation.vector(name, value)
    if len(vector) < 2:
        raise ParameterError(name, "a sequence of at least 2 numbers (one per coordinate)", value)
    return vector


def _unit(name: str, value: Any, dim: int) -> tuple[float, ...]:
    """``value`` (a finite vector of length ``dim``) divided by its norm; a zero vector is an error."""
    vector = validation.vector(name, value, dim)
    norm = math.hypot(*vector)
    if norm == 0.0:
        raise ParameterError(name, "a non-zero vector", value)
    return tuple(v / norm for v in vector)


def _axes(axes: Any, dim: int) -> tuple[float, ...]:
    values = validation.vector("axes", axes, dim)
    for j, a in enumerate(values):
        _size(f"axes[{j}]", a)
    return values


def sphere(center: Sequence[float], radius: float) -> Implicit:
    """The sphere of centre o and radius R in ℝⁿ, n = ``len(center)`` ≥ 2.

    φ(ξ) = ‖ξ − o‖² − R² = Σⱼ (ξⱼ − oⱼ)² − R²,

    negative inside the ball. The parameters are o and R; in 2D the result equals
    :func:`circle` (same structure and numbers).

    Parameters
    ----------
    center
        The centre o (its length is the dimension n ≥ 2).
    radius
        The radius R > 0.

    Returns
    -------
    Implicit
        φ in the default coordinates of ℝⁿ (``x, y, z`` in 3D, ``x1, ..., xn`` for n ≥ 4).

    Examples
    --------
    The ball of the paper's Simulation IV, (x + 2.8)² + y² + z² − 1:

    >>> ball = sphere((-2.8, 0, 0), 1.0)
    >>> ball.dim, float(ball.value([-2.8, 0.0, 0.0])), float(ball.value([-2.8, 0.0, 1.0]))
    (3, -1.0, 0.0)
    >>> sphere((0, 0, 0, 0), 2.0).coordinates
    (x1, x2, x3, x4)
    """
    o = _point_vector("center", center)
    r = _size("radius", radius)
    coords = _coords(len(o))
    p = param_symbols(len(o) + 1)
    template = sum(((c - q) ** 2 for c, q in zip(coords, p[:-1], strict=True)), sp.Integer(0)) - p[-1] ** 2
    return Implicit.from_template(template, (*o, r), coords)


def rotation_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """The 3×3 matrix of the rotation by ``angle`` about ``axis`` (right-hand rule), by Rodrigues' formula.

    R = I + sin θ K + (1 − cos θ) K²,  K = [â]×,

    with â the unit axis and [â]× its cross-product matrix ([â]× v = â × v). Euler angles in any
    convention are products of such matrices, e.g. ``rotation_matrix(z, α) @ rotation_matrix(y, β) @
    rotation_matrix(x, γ)`` for the intrinsic z-y'-x'' (yaw, pitch, roll) angles.

    Parameters
    ----------
    axis
        The axis, a non-zero 3-vector (normalized here).
    angle
        The angle θ in radians.

    Returns
    -------
    numpy.ndarray
        The rotation matrix, shape (3, 3), orthonormal with determinant +1.

    Examples
    --------
    >>> np.round(rotation_matrix((0, 0, 1), np.pi / 2) @ [1.0, 0.0, 0.0], 12) + 0.0
    array([0., 1., 0.])
    """
    a = _unit("axis", axis, 3)
    theta = validation.finite_float("angle", angle)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(theta) * k + (1.0 - math.cos(theta)) * (k @ k)


def _rotation(value: Any, dim: int) -> np.ndarray:
    """``value`` as a dim×dim rotation matrix (orthonormal to ROTATION_TOLERANCE, det +1), or raise."""
    if value is None:
        return np.eye(dim)
    try:
        matrix = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("rotation", f"a {dim}×{dim} array of real numbers", value) from None
    if matrix.shape != (dim, dim):
        raise ParameterError("rotation", f"a {dim}×{dim} matrix (n = len(center))", f"shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ParameterError("rotation", "finite", matrix.tolist())
    error = float(np.max(np.abs(matrix.T @ matrix - np.eye(dim))))
    if error > ROTATION_TOLERANCE:
        rule = f"orthonormal (a rotation matrix: max |RᵀR − I| ≤ {ROTATION_TOLERANCE:g})"
        raise ParameterError("rotation", rule, f"max |RᵀR − I| = {error:.3g}")
    det = float(np.linalg.det(matrix))
    if det < 0.0:
        raise ParameterError("rotation", "a rotation (det +1), not a reflection (det −1)", f"det = {det:.3g}")
    return matrix


def ellipsoid(
    center: Sequence[float], axes: Sequence[float], rotation: Sequence[Sequence[float]] | None = None
) -> Implicit:
    """The ellipsoid of centre o, semi-axes a and orientation R in ℝⁿ, n = ``len(center)`` ≥ 2.

    φ(ξ) = Σⱼ ((Rᵀ(ξ − o))ⱼ / aⱼ)² − 1,

    negative inside. The columns of R are the directions of the semi-axes: the surface is
    {o + R diag(a) u : ‖u‖ = 1}, and φ(o) = −1. The parameters are o, 1/aⱼ² and the entries of R (so a
    rotated and an axis-aligned ellipsoid share one structure).

    Parameters
    ----------
    center
        The centre o (its length is the dimension n ≥ 2).
    axes
        The n semi-axes aⱼ > 0.
    rotation
        An n×n rotation matrix R (orthonormal to within 1e-9, determinant +1); default the identity.
        Only a matrix is accepted — Euler angles come in many conventions; in 3D build R from
        :func:`rotation_matrix` (a product of such matrices for Euler angles).

    Returns
    -------
    Implicit
        φ in the default coordinates of ℝⁿ.

    Examples
    --------
    >>> phi = ellipsoid((0, 0, 1), (2, 1, 0.5), rotation_matrix((0, 0, 1), np.pi / 2))
    >>> float(phi.value([0.0, 0.0, 1.0])), round(float(phi.value([0.0, 2.0, 1.0])), 12) + 0.0
    (-1.0, 0.0)
    """
    o = _point_vector("center", center)
    n = len(o)
    a = _axes(axes, n)
    matrix = _rotation(rotation, n)
    coords = _coords(n)
    p = param_symbols(2 * n + n * n)
    offsets, inverse_squares, entries = p[:n], p[n : 2 * n], p[2 * n :]
    u = [c - q for c, q in zip(coords, offsets, strict=True)]
    w = [sum((entries[i * n + j] * u[i] for i in range(n)), sp.Integer(0)) for j in range(n)]
    template = sum((w[j] ** 2 * inverse_squares[j] for j in range(n)), sp.Integer(0)) - 1
    values = (*o, *(1.0 / aj**2 for aj in a), *matrix.ravel().tolist())
    return Implicit.from_template(template, values, coords)


def plane(point: Sequence[float], normal: Sequence[float]) -> Implicit:
    """The hyperplane through ``point`` with normal ``normal`` in ℝⁿ, n = ``len(point)`` ≥ 2.

    φ(ξ) = n̂ · (ξ − p),  n̂ = normal / ‖normal‖,

    the signed distance to the plane: negative on the side opposite to the normal, ∇φ = n̂. (Its
    zero set is not closed, so it is no obstacle on its own.)

    Parameters
    ----------
    point
        A point p of the plane (its length is the dimension n ≥ 2).
    normal
        A non-zero normal vector of length n (normalized here).

    Examples
    --------
    >>> phi = plane((0, 0, 1), (0, 0, 2))
    >>> float(phi.value([5.0, -3.0, 4.0])), phi.gradient([0.0, 0.0, 0.0])
    (3.0, array([0., 0., 1.]))
    """
    q = _point_vector("point", point)
    unit = _unit("normal", normal, len(q))
    coords = _coords(len(q))
    p = param_symbols(2 * len(q))
    offsets, normals = p[: len(q)], p[len(q) :]
    template = sum((m * (c - o) for c, o, m in zip(coords, offsets, normals, strict=True)), sp.Integer(0))
    return Implicit.from_template(template, (*q, *unit), coords)


def cylinder(point: Sequence[float], axis: Sequence[float], radius: float) -> Implicit:
    """The circular cylinder of radius R around the line through ``point`` along ``axis``, in ℝ³.

    φ(ξ) = ‖(ξ − p) − ((ξ − p)·â) â‖² − R²,  â = axis / ‖axis‖,

    the squared distance to the axis minus R²: negative inside. (The cylinder is unbounded along its
    axis, so it is no obstacle on its own; for a vertical cylinder over any 2D curve see :func:`lift`.)

    Parameters
    ----------
    point
        A point p of the axis (3 numbers).
    axis
        The direction of the axis, a non-zero 3-vector (normalized here).
    radius
        The radius R > 0.

    Examples
    --------
    >>> phi = cylinder((1, 0, 0), (0, 0, 3), 0.5)
    >>> float(phi.value([1.5, 0.0, 7.0])), float(phi.value([1.0, 0.0, -2.0]))
    (0.0, -0.25)
    """
    q = validation.vector("point", point, 3)
    unit = _unit("axis", axis, 3)
    r = _size("radius", radius)
    coords = _coords(3)
    p = param_symbols(7)
    u = [c - o for c, o in zip(coords, p[:3], strict=True)]
    along = sum((ui * ai for ui, ai in zip(u, p[3:6], strict=True)), sp.Integer(0))
    perpendicular = [ui - along * ai for ui, ai in zip(u, p[3:6], strict=True)]
    template = sum((w**2 for w in perpendicular), sp.Integer(0)) - p[6] ** 2
    return Implicit.from_template(template, (*q, *unit, r), coords)


def lift(phi: Implicit, dim: int = 3) -> Implicit:
    """φ(ξ₁, ..., ξ_k) as a function on ℝ^dim, independent of the coordinates ξ_{k+1}, ..., ξ_dim.

    φ̃(ξ₁, ..., ξ_dim, t) = φ(ξ₁, ..., ξ_k, t).

    A 2D curve φ(x, y) = 0 becomes the vertical cylinder over it in ℝ³ (a 2D obstacle becomes an
    infinitely tall prism; a time-varying φ stays time-varying). The template and the numbers are
    kept; the coordinates become those of ℝ^dim (:func:`~gvfield.model.implicit.default_coordinates`),
    matched by position: ``x, y, z`` for dim = 3, and ``x1, ..., xn`` for dim ≥ 4 (so x → x1, y → x2,
    z → x3). Custom coordinate names of φ are replaced by position in the same way. (The lifted zero
    set is unbounded: :class:`~gvfield.model.obstacle.Obstacle`, which checks for a bounded reactive area,
    refuses it.)

    Parameters
    ----------
    phi
        An :class:`~gvfield.model.implicit.Implicit` of dimension k.
    dim
        The dimension of the result, an integer ≥ k (default 3).

    Examples
    --------
    >>> tall = lift(circle((0, 0), 1.0))
    >>> tall.coordinates, float(tall.value([1.0, 0.0, 42.0]))
    ((x, y, z), 0.0)
    >>> lift(circle((0, 0), 1.0), dim=4).expr
    x1**2 + x2**2 - 1.0
    """
    if not isinstance(phi, Implicit):
        raise ParameterError("phi", "an Implicit (lift substitutes its coordinate symbols)", phi)
    if isinstance(dim, bool) or not isinstance(dim, int | np.integer) or dim < max(2, phi.dim):
        raise ParameterError("dim", f"an integer ≥ phi.dim = {phi.dim}", dim)
    coords = _coords(dim)
    mapping = dict(zip(phi.coordinates, coords, strict=False))
    return Implicit.from_template(phi.template.xreplace(mapping), phi.params, coords)

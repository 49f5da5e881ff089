"""Primitive implicit functions of ℝ³ and ℝⁿ, and the lift of a function to more coordinates.

In ℝⁿ (n = the length of the centre or point): :func:`sphere`, :func:`ellipsoid`, :func:`plane`; in ℝ³:
:func:`cylinder` (and :func:`rotation_matrix` for ellipsoid axes). :func:`lift` extends a function of the
first k coordinates to ℝⁿ (a 2D curve becomes a vertical cylinder in ℝ³). Every primitive is an
:class:`~gvfield.model.implicit.Implicit` whose numbers are parameters (primitives of one kind and
dimension share one structure); φ < 0 inside closed surfaces. All primitives are listed in
:mod:`gvfield.model.primitives`.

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
from .implicit import Implicit, default_coordinates
from .planar_primitives import checked_size
from .templates import param_symbols

__all__ = ["ROTATION_TOLERANCE", "cylinder", "ellipsoid", "lift", "plane", "rotation_matrix", "sphere"]

#: Tolerance of the orthonormality check of a rotation matrix (max |RᵀR − I|).
ROTATION_TOLERANCE = 1e-9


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
        checked_size(f"axes[{j}]", a)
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
    r = checked_size("radius", radius)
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
    r = checked_size("radius", radius)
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
    >>> from gvfield.model.planar_primitives import circle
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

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

This module is the catalogue (``gvfield.primitives``): the planar primitives are defined in
:mod:`gvfield.model.planar_primitives`, those of ℝ³ and ℝⁿ in :mod:`gvfield.model.spatial_primitives`.

>>> circle((0, 0), 2).value([2.0, 0.0])
array(0.)
>>> float(ellipse((2, 0), (1, 0.5), angle=0.7853981634).value([2.0, 0.0]))
-1.0
>>> sphere((-2.8, 0, 0), 1.0).expr  # the ball of the paper's Simulation IV
y**2 + z**2 + (x + 2.8)**2 - 1.0
"""

from __future__ import annotations

from .planar_primitives import (
    cassini,
    circle,
    ellipse,
    line,
    polynomial,
    polynomial_coefficients,
    sinusoid,
    superellipse,
)
from .spatial_primitives import cylinder, ellipsoid, lift, plane, rotation_matrix, sphere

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

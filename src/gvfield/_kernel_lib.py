"""Scalar numba building blocks of the compiled kernels (internal).

The source below the marker line is copied verbatim into every generated kernel module (so a kernel
file is self-contained and its hash covers this code); the module itself is importable so that these
functions can be tested against the NumPy reference directly. Formulas: see :mod:`gvfield.blending`.
The dimension-specific functions (guiding fields, normalization, ϖ) are generated per dimension by
:mod:`gvfield._kernel_gen`.
"""

# --- kernel library ---
import math

import numba

_jit = numba.njit(cache=True, error_model="numpy", nogil=True)


@_jit
def _sign(x):
    return 0.0 if x == 0.0 else math.copysign(1.0, x)


@_jit
def bump(f, c, l1, l2):
    """(S, Z, dS/dφ) of the zero-in/zero-out functions, as logistics of l1/(c-φ) - l2/φ."""
    if f <= c:
        return 0.0, 1.0, 0.0
    if f >= 0.0:
        return 1.0, 0.0, 0.0
    if f != f:
        return f, f, f
    level = l2 * c / (l1 + l2)
    if f == level:
        u = 0.0
    else:
        u = l1 / (c - f) - l2 / f
        if u != u:
            u = math.inf if f > level else -math.inf
    e = math.exp(-abs(u))
    small = e / (1.0 + e)
    big = 1.0 - small
    if u >= 0.0:
        s, z = big, small
    else:
        s, z = small, big
    w = s * z
    if w == 0.0:
        return s, z, 0.0
    return s, z, w * (l1 / ((c - f) * (c - f)) + l2 / (f * f))

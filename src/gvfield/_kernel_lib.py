"""Scalar numba building blocks of the compiled kernels (internal).

The source below the marker line is copied verbatim into every generated kernel module (so a kernel
file is self-contained and its hash covers this code); the module itself is importable so that these
functions can be tested against the NumPy reference directly. Formulas: see :mod:`gvfield.blending`
and :mod:`gvfield.fields`.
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


@_jit
def guiding2(f, g0, g1, k, gam):
    """χ = γ E∇φ − k φ ∇φ in 2D."""
    return -gam * g1 - k * f * g0, gam * g0 - k * f * g1


@_jit
def guiding_jac2(f, g0, g1, h00, h01, h11, k, gam):
    """(χ, ∂χ/∂ξ) with ∂χ/∂ξ = γ E H − k (∇φ∇φᵀ + φ H), row-major."""
    v0, v1 = -gam * g1 - k * f * g0, gam * g0 - k * f * g1
    j00 = -gam * h01 - k * (g0 * g0 + f * h00)
    j01 = -gam * h11 - k * (g0 * g1 + f * h01)
    j10 = gam * h00 - k * (g1 * g0 + f * h01)
    j11 = gam * h01 - k * (g1 * g1 + f * h11)
    return v0, v1, j00, j01, j10, j11


@_jit
def normalize2(v0, v1):
    """(χ̂, ‖χ‖); χ̂ = 0 where ‖χ‖ = 0 (NaN where χ is not finite). Straight-line, to be inlined.

    ‖χ‖ is sqrt(v0² + v1²) where the squares neither underflow nor overflow, else hypot(v0, v1).
    """
    s = v0 * v0 + v1 * v1
    n = math.sqrt(s) if 1e-290 < s < 1e290 else math.hypot(v0, v1)
    u0 = v0 / n if n != 0.0 else 0.0
    u1 = v1 / n if n != 0.0 else 0.0
    return u0, u1, n


@_jit
def normalize_jac2(v0, v1, j00, j01, j10, j11):
    """(χ̂, (I − χ̂χ̂ᵀ) J/‖χ‖, ‖χ‖); zeros where ‖χ‖ = 0 (NaN where χ is not finite). Straight-line."""
    s = v0 * v0 + v1 * v1
    n = math.sqrt(s) if 1e-290 < s < 1e290 else math.hypot(v0, v1)
    inv = 1.0 / n if n != 0.0 else 0.0
    u0 = v0 / n if n != 0.0 else 0.0
    u1 = v1 / n if n != 0.0 else 0.0
    m00 = (1.0 - u0 * u0) * inv
    m01 = -u0 * u1 * inv
    m11 = (1.0 - u1 * u1) * inv
    a00 = m00 * j00 + m01 * j10
    a01 = m00 * j01 + m01 * j11
    a10 = m01 * j00 + m11 * j10
    a11 = m01 * j01 + m11 * j11
    return u0, u1, a00, a01, a10, a11, n


@_jit
def normalize_dt2(u0, u1, n, d0, d1):
    """∂χ̂/∂t = (I − χ̂χ̂ᵀ) (∂χ/∂t)/‖χ‖ from χ̂, ‖χ‖ and ∂χ/∂t; zeros where ‖χ‖ = 0. Straight-line."""
    inv = 1.0 / n if n != 0.0 else 0.0
    dot = u0 * d0 + u1 * d1
    return (d0 - u0 * dot) * inv, (d1 - u1 * dot) * inv


@_jit
def guiding_dt2(f, g0, g1, a, b0, b1, k, gam):
    """∂χ/∂t = γ E ∂∇φ/∂t − k (∂φ/∂t ∇φ + φ ∂∇φ/∂t), with a = ∂φ/∂t and b = ∂∇φ/∂t."""
    return -gam * b1 - k * (a * g0 + f * b0), gam * b0 - k * (a * g1 + f * b1)


@_jit
def varpi2(g0, g1, w):
    """(ϖ, ‖∇φ‖²) with ϖ = w ∇φ/‖∇φ‖² (eq. eq14, w = −∂φ/∂t + ρ − lφ); ϖ = 0 where ∇φ = 0 (singular)."""
    q = g0 * g0 + g1 * g1
    inv = 1.0 / q if q != 0.0 else 0.0
    return w * inv * g0, w * inv * g1, q


@_jit
def varpi_jac2(g0, g1, h00, h01, h11, w, wg0, wg1):
    """(ϖ, ∂ϖ/∂ξ row-major, ‖∇φ‖²): ∂ϖ/∂ξ = (∇φ ∇wᵀ + w H − (2w/‖∇φ‖²) ∇φ (H∇φ)ᵀ)/‖∇φ‖².

    ``wg0, wg1`` is ∇w = −∂∇φ/∂t + ∇ρ − l∇φ. Zeros where ∇φ = 0.
    """
    q = g0 * g0 + g1 * g1
    inv = 1.0 / q if q != 0.0 else 0.0
    m0 = h00 * g0 + h01 * g1
    m1 = h01 * g0 + h11 * g1
    c = 2.0 * w * inv
    j00 = inv * (g0 * wg0 + w * h00 - c * g0 * m0)
    j01 = inv * (g0 * wg1 + w * h01 - c * g0 * m1)
    j10 = inv * (g1 * wg0 + w * h01 - c * g1 * m0)
    j11 = inv * (g1 * wg1 + w * h11 - c * g1 * m1)
    return w * inv * g0, w * inv * g1, j00, j01, j10, j11, q


@_jit
def varpi_dt2(g0, g1, w, wt, b0, b1):
    """∂ϖ/∂t = (∇φ ∂w/∂t + w b − (2w/‖∇φ‖²)(∇φᵀb) ∇φ)/‖∇φ‖², b = ∂∇φ/∂t; zeros where ∇φ = 0."""
    q = g0 * g0 + g1 * g1
    inv = 1.0 / q if q != 0.0 else 0.0
    c = 2.0 * w * inv * (g0 * b0 + g1 * b1)
    return inv * (g0 * wt + w * b0 - c * g0), inv * (g1 * wt + w * b1 - c * g1)

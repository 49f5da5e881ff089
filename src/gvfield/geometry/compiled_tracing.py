"""Compiled predictor–corrector continuation of a planar level curve {φ = L}: the algorithm of
:func:`gvfield.geometry.continuation.march` in numba, on the compiled (φ, ∇φ) of the function.

The Python :func:`~gvfield.geometry.continuation.march` (the reference) calls φ and ∇φ point by point
through NumPy, ~0.5 ms a step. Here the whole component — the march along +τ and, for an open curve, along
−τ from the seed — is one call of compiled code, with the same algorithm step for step: the predictor
x + hτ (τ = E∇φ/‖∇φ‖ times the sign), Newton's corrector ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖² (at most
:data:`~gvfield.geometry.continuation.NEWTON_STEPS` steps, until |φ − L| ≤ tol), a step refused when the
corrector fails, lands farther than 0.3h from the prediction or τ turns by more than the angle (cos τ·τ′ <
``cos_angle``), h halved on a refusal and grown by 1.5 (up to ``max_step``) on an acceptance from
``max_step``/4, the same closing tests (back within a step of the seed heading towards it, or a segment
passing over it), a curve open at its first vertex outside the box, and "critical" where h falls below
10⁻⁹ ``max_step`` or τ is undefined at the seed. The vertices agree with the Python path's to round-off
(φ and ∇φ come from the kernel's generated code instead of the lambdified NumPy functions: the same
formulas, evaluated in another order).

(φ, ∇φ) is the function's kernel part's ``<name>_g(x0, x1, t, p, o)`` (:mod:`gvfield.kernels.parts`), from
its shared, disk-cached module (:func:`gvfield.kernels.shared.part_module`, the one the field kernels
import). Design — the tracer is compiled **once** (and cached on disk, in the kernel cache, as a generated
module of :mod:`gvfield.kernels.shared`) for a numba *first-class function* argument of the type of every
planar ``_g``, ``(float64, float64, float64, float64[::1], int64) -> UniTuple(float64, 3)``, and takes the
part's function at run time. Measured on this machine (2 cores, under load), cold kernel cache: the tracer
compiles in ~1 s once per cache, then a never-seen structure costs ~0.01 s beyond its own ``_g`` (which its
field kernel compiles anyway). The alternative, a generated tracer module per part that imports its ``_g``
(inlined by LLVM), compiled in ~1.2 s for *every* new structure, to save the indirect calls: a march of
~300 vertices takes ~0.07 ms here against ~0.03 ms inlined, while a whole
:func:`~gvfield.geometry.level_curves.trace_level` takes ~2–6 ms (its seeds) either way. The vertices are
written to a buffer the caller allocates with room for the longest curve (untouched pages cost nothing):
growing an array inside the compiled loop made it compile 7× slower.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import types

from ..kernels import shared
from .continuation import MAX_POINTS, NEWTON_STEPS

__all__ = ["CRITICAL", "OK", "TOO_LONG", "CompiledLevel", "compiled_level", "trace_component"]

#: Status of a traced component: done; ∇φ vanishes (or the curve turns too fast) at ``where``; more than
#: :data:`~gvfield.geometry.continuation.MAX_POINTS` vertices.
OK, CRITICAL, TOO_LONG = 0, 1, 2

_SOURCE = """
@_jit
def _tangent(gx, gy, sign):
    # E∇φ/‖∇φ‖ times the sign; ok False where ∇φ vanishes or is not finite
    norm = math.sqrt(gy * gy + gx * gx)
    if not norm > 0.0 or not math.isfinite(norm):
        return False, 0.0, 0.0
    return True, sign * (-gy / norm), sign * (gx / norm)


@_jit
def _project(g, p, o, t, level, tol, x0, x1):
    # Newton's method onto φ = L; returns (ok, y0, y1, ∂φ/∂x0, ∂φ/∂x1 at y)
    y0, y1 = x0, x1
    for _ in range(NEWTON):
        f, gx, gy = g(y0, y1, t, p, o)
        r = f - level
        if abs(r) <= tol:
            return True, y0, y1, gx, gy
        s = r / (gx * gx + gy * gy)
        s0, s1 = gx * s, gy * s
        if not (math.isfinite(s0) and math.isfinite(s1)):
            return False, y0, y1, gx, gy
        y0, y1 = y0 - s0, y1 - s1
    f, gx, gy = g(y0, y1, t, p, o)
    return abs(f - level) <= tol, y0, y1, gx, gy


@_jit
def _step(g, p, o, t, level, tol, cos_angle, x0, x1, tau0, tau1, h, sign):
    # predictor x + hτ, corrector; ok False if it fails, lands far away or turns too much
    q0, q1 = x0 + h * tau0, x1 + h * tau1
    ok, y0, y1, gx, gy = _project(g, p, o, t, level, tol, q0, q1)
    if not ok:
        return False, y0, y1, tau0, tau1
    ok, n0, n1 = _tangent(gx, gy, sign)
    if not ok or math.sqrt((y0 - q0) * (y0 - q0) + (y1 - q1) * (y1 - q1)) > 0.3 * h:
        return False, y0, y1, tau0, tau1
    return n0 * tau0 + n1 * tau1 >= cos_angle, y0, y1, n0, n1


@_jit
def _passes(s0, s1, x0, x1, y0, y1):
    # whether the segment x -> y passes (within a tenth of its length) over the start s
    d0, d1 = y0 - x0, y1 - x1
    dd = d0 * d0 + d1 * d1
    a0, a1 = s0 - x0, s1 - x1
    s = (a0 * d0 + a1 * d1) / dd
    e0, e1 = a0 - s * d0, a1 - s * d1
    return 0.0 <= s <= 1.0 and math.sqrt(e0 * e0 + e1 * e1) <= 0.1 * math.sqrt(dd)


@_jit
def march(g, p, o, t, level, s0, s1, sign, max_step, cos_angle, tol, box, points):
    # continuation.march compiled: the vertices go to points (its length is the most allowed); returns
    # (their count, closed, status, x0, x1 where critical)
    max_points = points.shape[0]
    points[0, 0] = s0
    points[0, 1] = s1
    count = 1
    f, gx, gy = g(s0, s1, t, p, o)
    ok, t00, t01 = _tangent(gx, gy, sign)
    if not ok:
        return count, False, 1, s0, s1
    x0, x1, tau0, tau1, h, walked = s0, s1, t00, t01, max_step / 4, 0.0
    while count < max_points:
        a0, a1 = s0 - x0, s1 - x1
        gap = math.sqrt(a0 * a0 + a1 * a1)
        heading = a0 * tau0 + a1 * tau1 >= 0.8 * gap and tau0 * t00 + tau1 * t01 > 0.5
        if walked > 2 * gap and gap <= h and heading:
            return count, True, 0, x0, x1
        ok, y0, y1, n0, n1 = _step(g, p, o, t, level, tol, cos_angle, x0, x1, tau0, tau1, h, sign)
        if not ok:
            h /= 2
            if h < 1e-9 * max_step:
                return count, False, 1, x0, x1
            continue
        tau0, tau1 = n0, n1
        if not (box[0] <= y0 <= box[1] and box[2] <= y1 <= box[3]):
            points[count, 0] = y0
            points[count, 1] = y1
            return count + 1, False, 0, x0, x1
        if walked > 2 * h and _passes(s0, s1, x0, x1, y0, y1):
            return count, True, 0, x0, x1
        walked += math.sqrt((y0 - x0) * (y0 - x0) + (y1 - x1) * (y1 - x1))
        points[count, 0] = y0
        points[count, 1] = y1
        count += 1
        x0, x1, h = y0, y1, min(1.5 * h, max_step)
    return count, False, 2, x0, x1
""".replace("NEWTON", str(NEWTON_STEPS))

_ARRAY = types.Array(types.float64, 1, "C")
#: The type of every planar kernel part's ``<name>_g(x0, x1, t, p, o) -> (φ, ∂φ/∂x0, ∂φ/∂x1)``.
GRADIENT_2D = types.FunctionType(
    types.UniTuple(types.float64, 3)(types.float64, types.float64, types.float64, _ARRAY, types.int64)
)
_F = types.float64
_SIGNATURE = (
    GRADIENT_2D,
    _ARRAY,
    types.int64,
    _F,
    _F,
    _F,
    _F,
    _F,
    _F,
    _F,
    _F,
    _ARRAY,
    types.Array(_F, 2, "C"),
)


@functools.cache
def _march() -> Any:
    """The compiled march (loaded from the kernel cache, compiled there the first time), for the
    first-class function type of the planar ``_g`` only."""
    dispatcher = shared.linked_module(_SOURCE).march
    dispatcher.compile(_SIGNATURE)
    dispatcher.disable_compile()  # a dispatcher argument converts to GRADIENT_2D: no specialization per part
    return dispatcher


@dataclass(frozen=True)
class CompiledLevel:
    """The compiled (φ, ∇φ) of a planar implicit function: its kernel part's ``<name>_g`` and numbers.

    Attributes
    ----------
    gradient
        The numba dispatcher ``<name>_g(x0, x1, t, p, o) -> (φ, ∂φ/∂x0, ∂φ/∂x1)``.
    params
        Its numbers ``p`` ``(m,)`` (read from offset ``o`` = 0).
    """

    gradient: Any
    params: np.ndarray


def compiled_level(phi: Any) -> CompiledLevel | None:
    """The compiled (φ, ∇φ) of a planar implicit function, or None if it has no kernel part (a class that
    implements the protocol without compiled code raises NotImplementedError there)."""
    try:
        part = phi.kernel_part()
    except NotImplementedError:
        return None
    module = shared.part_module(part)
    params = np.ascontiguousarray(part.params, dtype=float).copy()  # writable: the type is a mutable array
    return CompiledLevel(getattr(module, f"{part.name}_g"), params)


def trace_component(
    level_function: CompiledLevel,
    level: float,
    t: float,
    seed: np.ndarray,
    bounds: np.ndarray,
    options: tuple[float, float, float],
) -> tuple[np.ndarray, bool, int, np.ndarray]:
    """The component of {φ = level} through the point ``seed`` ``(2,)`` (on the level) in the box
    ``bounds`` ``(2, 2)``, traced as :func:`gvfield.geometry.level_curves.trace_level` does.

    ``options`` is ``(max_step, cos_angle, tol)``. Returns ``(points (k, 2), closed, status, where)``:
    the vertices counter-clockwise around {φ < level} (an open curve from its first vertex outside the box
    to its last), whether it closed, :data:`OK`, :data:`CRITICAL` or :data:`TOO_LONG`, and the point
    ``(2,)`` where it could not be followed.
    """
    march = _march()
    max_step, cos_angle, tol = (float(v) for v in options)
    box = np.ascontiguousarray(bounds, dtype=float).ravel()
    g, p = level_function.gradient, level_function.params
    common = (float(level), float(seed[0]), float(seed[1]))
    forward = np.empty((MAX_POINTS, 2))  # untouched pages cost nothing: room for the longest curve
    count, closed, status, w0, w1 = march(
        g, p, 0, float(t), *common, 1.0, max_step, cos_angle, tol, box, forward
    )
    if status != OK or closed:
        return forward[:count].copy(), closed, status, np.array([w0, w1])
    backward = np.empty((MAX_POINTS, 2))
    back, _, status, w0, w1 = march(g, p, 0, float(t), *common, -1.0, max_step, cos_angle, tol, box, backward)
    points = np.concatenate([backward[back - 1 : 0 : -1], forward[:count]])
    return points, False, status, np.array([w0, w1])

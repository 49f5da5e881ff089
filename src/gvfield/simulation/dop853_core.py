"""The compiled DOP853 integrator: scipy's algorithm in numba, with dense output and located events.

Long: one integrator, its step-size control, its dense output, its event location (Brent) and its growable
storage belong together: each piece is short, but they share the work arrays and the status codes.

What it reproduces (scipy 1.17, ``scipy/integrate/_ivp/rk.py`` and ``common.py``), operation by operation,
so that it takes the same accepted steps as scipy's ``DOP853`` to rounding (the only differences are the
order of the sums that numpy hands to BLAS):

- the stages ``K_s = f(t + C_s h, y + h Σ_{j<s} A_sj K_j)`` (s = 1 … 11, K_0 = f(t, y) reused from the
  previous step), ``y_new = y + h Σ B_s K_s`` and ``K_12 = f(t + h, y_new)``;
- the error norm of the 5th- and 3rd-order estimates combined as in scipy,
  ``‖e‖ = |h| ‖e₅‖² / √((‖e₅‖² + 0.01 ‖e₃‖²) n)``, with ``e_k = Σ E_k,s K_s / scale`` and
  ``scale = atol + max(|y|, |y_new|) rtol``;
- the step-size control: accept when ‖e‖ < 1 and multiply h by ``min(10, 0.9 ‖e‖^(-1/8))`` (at most 1 after
  a rejection of this step), else multiply it by ``max(0.2, 0.9 ‖e‖^(-1/8))``; h is clipped to
  ``max_step`` and to the end time, and a step below ``10 · spacing(t)`` fails;
- the initial step of ``select_initial_step`` (Hairer, Nørsett & Wanner, Sec. II.4);
- the dense output of ``Dop853DenseOutput``: three more stages (13 – 15) and the seven coefficients
  ``F`` of the order-7 interpolant, evaluated by scipy's nested product in x = (t − t_old)/h.

What it adds: a stage that is not finite (or a non-finite error norm, or a non-finite dense-output stage)
rejects the trial step with the factor 0.2, as a NaN error norm does in scipy; when the step then falls
below the smallest step the integration ends with :data:`NONFINITE` and the steps accepted so far. (scipy
accepts a step whose last stage f(t + h, y_new) alone is not finite, since that stage has no weight in the
error estimate, and fails on the next one; here that step is rejected, so the trajectory ends closer to
where the right-hand side stops being finite.) A callback that returns a nonzero code ends the integration
with :data:`STOPPED`, that code, and the stage's (t, y) — at once, as an exception raised in scipy's
right-hand side would, but without losing the result.

Events, after every accepted step (as :mod:`gvfield.simulation.stepper`): all event functions are
evaluated at the step's end; event k crossed zero in its direction d_k (−1 down, +1 up, 0 both) if
``g_old < 0 ≤ g_new`` (up) or ``g_old > 0 ≥ g_new`` (down), looking also at ``samples[k]`` equally spaced
inner points of the step on the dense output (a pair of zeros inside a step); the crossing is located on
the dense output by Brent's method as scipy's ``brentq`` (xtol = 4ε max(1, |t_b|), rtol = 4ε, 100
iterations). The crossings of a step are taken in time order (ties by index); each is recorded, and the
first terminal one whose ``condition`` holds ends the integration at its zero. An event whose function is
within 1e-12 of zero at the start of a ``restart`` segment is armed only once it has left zero.
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
from numba import types
from numba.core.compiler_lock import global_compiler_lock

from ..kernels.cache import cache_dir
from ..kernels.locks import module_lock
from .dop853_tableau import E3, E5, INTERPOLATOR_POWER, N_STAGES, N_STAGES_EXTENDED, A, B, C, D

__all__ = [
    "COMPLETED",
    "CONDITION_TYPE",
    "EVENT",
    "FUNCTION_TYPE",
    "MAX_STEPS",
    "NONFINITE",
    "STEP_TOO_SMALL",
    "STOPPED",
    "always",
    "integrate_kernel",
    "interpolate",
    "no_events",
]

# How an integration ended (the wrapper's SegmentEnd has the same values).
COMPLETED = 0
EVENT = 1
MAX_STEPS = 2
STEP_TOO_SMALL = 3
NONFINITE = 4
STOPPED = 5
_ACCEPTED = -1

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
#: -1 / (error estimator order + 1): the estimator of DOP853 has order 7.
ERROR_EXPONENT = -1.0 / 8.0
#: |g| at or below this at the start of a restarted segment counts as "on the event".
AT_ZERO = 1e-12
EPS = np.finfo(np.float64).eps
BRENT_ITERATIONS = 100
_INITIAL_CAPACITY = 64


_FLOAT = types.float64
_VECTOR = types.Array(types.float64, 1, "C")
#: The type of ``rhs(t, y, p, out) -> code`` and ``events(t, y, q, out) -> code`` (first-class functions).
FUNCTION_TYPE = types.FunctionType(types.int64(_FLOAT, _VECTOR, _VECTOR, _VECTOR))
#: The type of ``condition(t, y, q, k) -> int``: nonzero where terminal event k may end the integration.
CONDITION_TYPE = types.FunctionType(types.int64(_FLOAT, _VECTOR, _VECTOR, types.int64))

_jit = numba.njit(cache=True, error_model="numpy", nogil=True)
#: Functions called from one place (or tiny) are inlined by numba into their caller: a separately compiled
#: function is optimized and turned into machine code again in every caller's module, which made the first
#: compilation 40 s; with these inlined it takes 13 – 16 s (once per machine: numba caches it).
_inline = numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")


@_jit
def no_events(t, y, q, out):
    """The event function of a segment without events (never called)."""
    return 0


@_jit
def always(t, y, q, k):
    """The condition of events that fire wherever they cross."""
    return 1


@_inline
def _copy(source, target):
    """``target[:] = source`` for vectors of one length (a loop: numba's slice assignment compiles shape
    checks with formatted messages, seconds of compile time)."""
    for i in range(source.shape[0]):
        target[i] = source[i]


@_inline
def _finite(v):
    """Whether every entry of the vector v is finite."""
    for x in v:  # noqa: SIM110 (a loop: numba compiles no generator expressions into all())
        if not math.isfinite(x):
            return False
    return True


@_inline
def _finite_rows(K, start, stop):
    """Whether the rows ``start:stop`` of K are finite."""
    for s in range(start, stop):
        for x in K[s]:
            if not math.isfinite(x):
                return False
    return True


@_inline
def _combine(K, s, row, h, y, out):
    """``out = y + (Σ_{j<s} row_j K_j) h`` (scipy: ``y + np.dot(K[:s].T, row[:s]) * h``)."""
    for i in range(y.shape[0]):
        acc = 0.0
        for j in range(s):
            acc += K[j, i] * row[j]
        out[i] = y[i] + acc * h


@_inline
def _call(function, p, t, y, out, stop, counts):
    """``function(t, y, p, out)``, counted in ``counts[0]``; a nonzero code goes to ``counts[3]`` and (t, y)
    to ``stop``."""
    counts[0] += 1
    code = function(t, y, p, out)
    if code != 0:
        stop[0] = t
        for i in range(y.shape[0]):
            stop[1 + i] = y[i]
        counts[3] = code
    return code


@_inline
def _stage(rhs, p, t, h, s, y, K, ys, stop, counts):
    """``K_s = f(t + C_s h, y + h Σ_{j<s} A_sj K_j)``; returns the right-hand side's code."""
    _combine(K, s, A[s], h, y, ys)
    return _call(rhs, p, t + C[s] * h, ys, K[s], stop, counts)


@_inline
def _trial(rhs, p, t, y, h, K, ys, y_new, stop, counts):
    """Stages 1 – 12 of a step of length h from (t, y), K_0 = f(t, y) given: ``(code, finite)``."""
    for s in range(1, N_STAGES):
        code = _stage(rhs, p, t, h, s, y, K, ys, stop, counts)
        if code != 0:
            return code, False
    _combine(K, N_STAGES, B, h, y, y_new)
    code = _call(rhs, p, t + h, y_new, K[N_STAGES], stop, counts)
    if code != 0:
        return code, False
    return 0, _finite_rows(K, 1, N_STAGES + 1) and _finite(y_new)


@_inline
def _error_norm(K, h, y, y_new, rtol, atol):
    """scipy's DOP853 ``_estimate_error_norm``: |h| ‖e₅‖² / √((‖e₅‖² + 0.01 ‖e₃‖²) n)."""
    n = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        scale = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(N_STAGES + 1):
            a5 += K[j, i] * E5[j]
            a3 += K[j, i] * E3[j]
        a5 = a5 / scale
        a3 = a3 / scale
        e5 += a5 * a5
        e3 += a3 * a3
    e5 = math.sqrt(e5) ** 2  # np.linalg.norm(...) ** 2, as scipy
    e3 = math.sqrt(e3) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@_inline
def _dense(rhs, p, t, y, y_new, h, K, ys, F, stop, counts):
    """Stages 13 – 15 and the coefficients F ``(7, n)`` of the interpolant of the step (t, y) → y_new:
    ``F₀ = Δy``, ``F₁ = h f_old − Δy``, ``F₂ = 2Δy − h (f_new + f_old)``, ``F₃…₆ = h D K``."""
    for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
        code = _stage(rhs, p, t, h, s, y, K, ys, stop, counts)
        if code != 0:
            return code, False
    for i in range(y.shape[0]):
        dy = y_new[i] - y[i]
        F[0, i] = dy
        F[1, i] = h * K[0, i] - dy
        F[2, i] = 2.0 * dy - h * (K[N_STAGES, i] + K[0, i])
        for r in range(INTERPOLATOR_POWER - 3):
            acc = 0.0
            for j in range(N_STAGES_EXTENDED):
                acc += D[r, j] * K[j, i]
            F[3 + r, i] = h * acc
    return 0, _finite_rows(K, N_STAGES + 1, N_STAGES_EXTENDED)


@_jit
def interpolate(F, y_old, t_old, h, t, out):
    """The dense output of a step at t into ``out`` (scipy's ``Dop853DenseOutput``): with
    x = (t − t_old)/h, y = y_old + (((F₆ x + F₅)(1 − x) + F₄) x + …)(1 − x) + F₀) x."""
    x = (t - t_old) / h
    for i in range(out.shape[0]):
        v = 0.0
        for r in range(INTERPOLATOR_POWER):
            v += F[INTERPOLATOR_POWER - 1 - r, i]
            if r % 2 == 0:
                v *= x
            else:
                v *= 1.0 - x
        out[i] = v + y_old[i]


@_inline
def _step_factor(error, rejected):
    """The factor of h after an accepted step of error norm ``error`` (at most 1 after a rejection)."""
    factor = MAX_FACTOR if error == 0.0 else min(MAX_FACTOR, SAFETY * error**ERROR_EXPONENT)
    return min(1.0, factor) if rejected else factor


@_jit
def _advance(rhs, p, t, y, h_abs, t_end, max_step, rtol, atol, K, ys, y_new, F, stop, counts):
    """One accepted step from (t, y) with its dense output (scipy's ``RungeKutta._step_impl``):
    returns ``(outcome, t_new, h, next |h|)``, the outcome ``_ACCEPTED`` or how the integration ends."""
    min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
    if h_abs > max_step:
        h_abs = max_step
    elif h_abs < min_step:
        h_abs = min_step
    rejected = False
    nonfinite = False
    while True:
        if h_abs < min_step:
            return (NONFINITE if nonfinite else STEP_TOO_SMALL), t, 0.0, h_abs
        t_new = t + h_abs
        if t_new - t_end > 0:
            t_new = t_end
        h = t_new - t
        h_abs = abs(h)
        code, finite = _trial(rhs, p, t, y, h, K, ys, y_new, stop, counts)
        if code != 0:
            return STOPPED, t, h, h_abs
        error = _error_norm(K, h, y, y_new, rtol, atol) if finite else np.nan
        if error < 1.0:
            code, finite = _dense(rhs, p, t, y, y_new, h, K, ys, F, stop, counts)
            if code != 0:
                return STOPPED, t, h, h_abs
            if finite:
                return _ACCEPTED, t_new, h, h_abs * _step_factor(error, rejected)
            error = np.nan
        nonfinite = error != error
        h_abs *= MIN_FACTOR if nonfinite else max(MIN_FACTOR, SAFETY * error**ERROR_EXPONENT)
        rejected = True
        counts[2] += 1


@_inline
def _rms(v, scale):
    """scipy's ``norm(v / scale)``: ‖v / scale‖₂ / √n."""
    acc = 0.0
    for i in range(v.shape[0]):
        x = v[i] / scale[i]
        acc += x * x
    return math.sqrt(acc) / v.shape[0] ** 0.5


@_inline
def _initial_step(rhs, p, t0, y0, f0, t_end, max_step, rtol, atol, ys, f1, stop, counts):
    """scipy's ``select_initial_step`` for an error estimator of order 7: ``(code, |h|)``."""
    interval = abs(t_end - t0)
    if interval == 0.0:
        return 0, 0.0
    n = y0.shape[0]
    scale, change = np.empty(n), np.empty(n)
    for i in range(n):
        scale[i] = atol[i] + abs(y0[i]) * rtol
    d0, d1 = _rms(y0, scale), _rms(f0, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        ys[i] = y0[i] + h0 * f0[i]
    code = _call(rhs, p, t0 + h0, ys, f1, stop, counts)
    if code != 0:
        return code, 0.0
    for i in range(n):
        change[i] = f1[i] - f0[i]
    d2 = _rms(change, scale) / h0
    small = d1 <= 1e-15 and d2 <= 1e-15
    h1 = max(1e-6, h0 * 1e-3) if small else (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return 0, min(100 * h0, h1, interval, max_step)


# --- events ---


@_inline
def _crossed(g_old, g_new, direction):
    """Whether g went from g_old to g_new through zero in the direction (−1 down, +1 up, 0 both)."""
    up = g_old < 0.0 <= g_new
    down = g_old > 0.0 >= g_new
    return (up and direction >= 0) or (down and direction <= 0)


@_inline
def _g(events, q, F, y_old, t_old, h, t, k, yb, gb):
    """g_k at time t on the step's dense output (all the event functions are evaluated into ``gb``)."""
    interpolate(F, y_old, t_old, h, t, yb)
    events(t, yb, q, gb)
    return gb[k]


@_jit
def _brent(events, q, F, y_old, t_old, h, k, a, b, fa, fb, yb, gb):
    """The zero of g_k in [a, b], where g_k(a) = fa and g_k(b) = fb are nonzero and of opposite signs:
    Brent's method step for step as scipy's ``brentq`` (Brent 1973, Ch. 4; scipy's C version by Charles
    Harris), xtol = 4ε max(1, |b|), rtol = 4ε, at most 100 iterations (then the last estimate)."""
    xtol = 4.0 * EPS * max(1.0, abs(b))
    rtol = 4.0 * EPS
    xpre, xcur, fpre, fcur = a, b, fa, fb
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    for _ in range(BRENT_ITERATIONS):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):  # xcur: the best estimate
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = _g(events, q, F, y_old, t_old, h, xcur, k, yb, gb)
    return xcur


@_inline
def _locate(events, q, F, y_old, t_old, h, k, a, b, yb, gb):
    """The crossing of g_k in [a, b] on the dense output (the stepper's ``_locate``): a where g_k(a) = 0,
    b where g_k(b) = 0 or where the interpolant's ends have one sign, else Brent's zero."""
    fa = _g(events, q, F, y_old, t_old, h, a, k, yb, gb)
    fb = _g(events, q, F, y_old, t_old, h, b, k, yb, gb)
    if fa == 0.0:
        return a
    if fb == 0.0 or fa * fb > 0.0:
        return b
    return _brent(events, q, F, y_old, t_old, h, k, a, b, fa, fb, yb, gb)


@_inline
def _inner_values(events, q, F, y_old, t_old, t_new, h, count, inner, yb):
    """The event functions at the ``count`` inner points of ``np.linspace(t_old, t_new, count + 2)``
    into the rows of ``inner``."""
    step = (t_new - t_old) / (count + 1)
    for i in range(count):
        t = (i + 1) * step + t_old
        interpolate(F, y_old, t_old, h, t, yb)
        events(t, yb, q, inner[i])


@_inline
def _first_crossing(events, q, F, y_old, t_old, t_new, h, k, direction, g_old, g_new, count, inner, yb, gb):
    """The first zero of g_k in the step in its direction, NaN if none; ``count`` inner points, where
    g_k is ``inner[:count, k]``, split the step (the stepper's ``_first_crossing``)."""
    step = (t_new - t_old) / (count + 1)
    left_t, left_g = t_old, g_old
    for i in range(count + 1):
        if i < count:
            right_t, right_g = (i + 1) * step + t_old, inner[i, k]
        else:
            right_t, right_g = t_new, g_new
        if _crossed(left_g, right_g, direction):
            return _locate(events, q, F, y_old, t_old, h, k, left_t, right_t, yb, gb)
        left_t, left_g = right_t, right_g
    return np.nan


@_jit
def _step_crossings(events, q, F, y_old, t_old, t_new, h, directions, samples, armed, g_old, g_new, work):
    """This step's crossings, sorted by time then index, into ``work.found_t``/``found_k``: how many.

    An event not armed is armed when its value at the step's end has left zero (and not looked at in
    this step)."""
    inner, found_t, found_k, yb, gb = work
    cached, found = 0, 0
    for k in range(directions.shape[0]):
        if not armed[k]:
            armed[k] = abs(g_new[k]) > AT_ZERO
            continue
        count = samples[k]
        if count > 0 and count != cached:
            _inner_values(events, q, F, y_old, t_old, t_new, h, count, inner, yb)
            cached = count
        t = _first_crossing(
            events, q, F, y_old, t_old, t_new, h, k, directions[k], g_old[k], g_new[k], count, inner, yb, gb
        )
        if t == t:
            at = found
            while at > 0 and found_t[at - 1] > t:  # stable: equal times keep the index order
                found_t[at], found_k[at] = found_t[at - 1], found_k[at - 1]
                at -= 1
            found_t[at], found_k[at] = t, k
            found += 1
    return found


@_inline
def _record(condition, q, F, y_old, t_old, h, terminal, found, work, log, logged):
    """Log the step's ``found`` crossings in time order up to the first that fires (terminal, and its
    condition holds there): ``(entries logged, whether one fired)``."""
    found_t, found_k, yb = work[1], work[2], work[3]
    log_t, log_y, log_k, log_fired = log
    for j in range(found):
        t, k = found_t[j], found_k[j]
        interpolate(F, y_old, t_old, h, t, yb)
        fired = terminal[k] and condition(t, yb, q, k) != 0
        log_t[logged], log_k[logged], log_fired[logged] = t, k, fired
        _copy(yb, log_y[logged])
        logged += 1
        if fired:
            return logged, True
    return logged, False


# --- storage ---


@_inline
def _grow_steps(times, states, dense):
    """The step arrays with twice the room, their entries kept."""
    room, n = 2 * dense.shape[0], states.shape[1]
    new_times, new_states = np.empty(room + 1), np.empty((room + 1, n))
    new_dense = np.empty((room, INTERPOLATOR_POWER, n))
    _copy(times, new_times)
    for j in range(states.shape[0]):
        _copy(states[j], new_states[j])
    for j in range(dense.shape[0]):
        for r in range(INTERPOLATOR_POWER):
            _copy(dense[j, r], new_dense[j, r])
    return new_times, new_states, new_dense


@_inline
def _grow_log(log, need):
    """The event log with room for at least ``need`` entries (twice as much), its entries kept."""
    log_t, log_y, log_k, log_fired = log
    room = max(need, 2 * log_t.shape[0])
    new = (
        np.empty(room),
        np.empty((room, log_y.shape[1])),
        np.empty(room, np.int64),
        np.empty(room, np.bool_),
    )
    for j in range(log_t.shape[0]):
        new[0][j], new[2][j], new[3][j] = log_t[j], log_k[j], log_fired[j]
        _copy(log_y[j], new[1][j])
    return new


@_inline
def _start(
    rhs, events, p, q, t0, y, t_end, rtol, atol, max_step, first_step, restart, K, ys, g, armed, stop, counts
):
    """f(t0, y0) into K_0, the first |h| (given, or scipy's choice), the events at the start and which are
    armed: ``(status, |h|)``, the status COMPLETED when the integration can go on."""
    if _call(rhs, p, t0, y, K[0], stop, counts) != 0:
        return STOPPED, 0.0
    if not _finite_rows(K, 0, 1):
        return NONFINITE, 0.0
    h_abs = first_step
    if h_abs <= 0.0:
        code, h_abs = _initial_step(rhs, p, t0, y, K[0], t_end, max_step, rtol, atol, ys, K[1], stop, counts)
        if code != 0:
            return STOPPED, 0.0
    if g.shape[0] > 0:
        events(t0, y, q, g)
        for k in range(g.shape[0]):
            armed[k] = abs(g[k]) > AT_ZERO or not restart
    return COMPLETED, h_abs


def _integrate(
    rhs, events, condition, t0, y0, t_end, p, q, rtol, atol, max_step, first_step, max_steps,
    directions, terminal, samples, restart,
):  # fmt: skip
    """The compiled entry (see :func:`integrate_kernel`)."""
    n, m = y0.shape[0], directions.shape[0]
    K, y, y_new, ys = np.empty((N_STAGES_EXTENDED, n)), y0.copy(), np.empty(n), np.empty(n)
    stop, counts = np.full(n + 1, np.nan), np.zeros(4, np.int64)
    room = _INITIAL_CAPACITY
    times, states, dense = (
        np.empty(room + 1),
        np.empty((room + 1, n)),
        np.empty((room, INTERPOLATOR_POWER, n)),
    )
    log = (np.empty(room), np.empty((room, n)), np.empty(room, np.int64), np.empty(room, np.bool_))
    most = 1
    for k in range(m):
        most = max(most, samples[k])
    work = (np.empty((most, m)), np.empty(m), np.empty(m, np.int64), np.empty(n), np.empty(m))
    g_old, g_new, armed = np.empty(m), np.empty(m), np.ones(m, np.bool_)
    times[0] = t0
    _copy(y0, states[0])
    status, h_abs = _start(
        rhs, events, p, q, t0, y, t_end, rtol, atol, max_step, first_step, restart, K, ys, g_old, armed, stop,
        counts,
    )  # fmt: skip
    t, steps, logged = t0, 0, 0
    while status == COMPLETED and t < t_end:
        if steps >= max_steps:
            status = MAX_STEPS
            break
        if steps == dense.shape[0]:
            times, states, dense = _grow_steps(times, states, dense)
        F = dense[steps]
        outcome, t_new, h, h_abs = _advance(
            rhs, p, t, y, h_abs, t_end, max_step, rtol, atol, K, ys, y_new, F, stop, counts
        )
        if outcome != _ACCEPTED:
            status = outcome
            break
        steps += 1
        counts[1] += 1
        times[steps] = t_new
        _copy(y_new, states[steps])
        if m > 0:
            events(t_new, y_new, q, g_new)
            if logged + m > log[0].shape[0]:
                log = _grow_log(log, logged + m)
            found = _step_crossings(
                events, q, F, y, t, t_new, h, directions, samples, armed, g_old, g_new, work
            )
            logged, fired = _record(condition, q, F, y, t, h, terminal, found, work, log, logged)
            if fired:
                status = EVENT
                break
            g_old, g_new = g_new, g_old
        _copy(K[N_STAGES], K[0])
        _copy(y_new, y)
        t = t_new
    end_t, end_y = (log[0][logged - 1], log[1][logged - 1].copy()) if status == EVENT else (t, y.copy())
    return (
        status, steps, times[: steps + 1], states[: steps + 1], dense[:steps], log[0][:logged],
        log[1][:logged], log[2][:logged], log[3][:logged], end_t, end_y, stop, counts, h_abs,
    )  # fmt: skip


_INT_VECTOR = types.Array(types.int64, 1, "C")
_SIGNATURE = (
    FUNCTION_TYPE, FUNCTION_TYPE, CONDITION_TYPE, _FLOAT, _VECTOR, _FLOAT, _VECTOR, _VECTOR, _FLOAT,
    _VECTOR, _FLOAT, _FLOAT, types.int64, _INT_VECTOR, types.Array(types.boolean, 1, "C"), _INT_VECTOR,
    types.boolean,
)  # fmt: skip


@functools.cache
def integrate_kernel():
    """The compiled integrator (compiled, or loaded from numba's cache, on the first call):

    ``kernel(rhs, events, condition, t0, y0, t_end, p, q, rtol, atol, max_step, first_step, max_steps,
    directions, terminal, samples, restart)`` → ``(status, steps, t (steps + 1,), y (steps + 1, n),
    dense (steps, 7, n), event_t (e,), event_y (e, n), event_index (e,), event_fired (e,), end_t,
    end_y (n,), stop (1 + n,), counts (4,), next |h|)``.

    ``first_step ≤ 0`` lets it choose; ``counts`` holds the right-hand side's evaluations, the accepted and
    the rejected steps and the stopping code, ``stop`` the (t, y) at which a callback stopped it, ``next |h|``
    the step size the control proposes after the last step. The functions are first-class
    (:data:`FUNCTION_TYPE`, :data:`CONDITION_TYPE`), so this one machine code serves every right-hand side.
    """
    directory = cache_dir()
    directory.mkdir(parents=True, exist_ok=True)
    # as the generated kernels (gvfield.kernels.locks): processes that need it at once compile it once, the
    # others wait and load numba's cache (numba's lock first, then the file's, the order used everywhere)
    with global_compiler_lock, module_lock(directory / "dop853.lock"):
        return numba.njit(_SIGNATURE, cache=True, error_model="numpy", nogil=True)(_integrate)

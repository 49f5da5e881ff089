"""The batch loop of the single integrator in ℝⁿ, compiled once for every structure, and the template
machinery the car and switching loops (:mod:`gvfield.batch.cars`, :mod:`gvfield.batch.switching`) share.

The loop module of dimension n (:func:`loop_module_source`) is generated for n and the scheme only: the loop
over the initial conditions, each integrated with the classical 4th-order Runge–Kutta method at a fixed step
(:func:`rk4_stages`, :func:`rk4_combine`) or with the adaptive DOP853 of :mod:`gvfield.batch.dop853`
(``method="dop853"``: a loop over accepted steps), written for the scalars x0, …, x{n-1} (as the kernels of
:mod:`gvfield.kernels.compiler`). It takes the structure's functions as first-class function arguments
(:mod:`gvfield.batch.functions`): the field's ``point_field`` and the structure module's ``obstacle_values``,
``path_residual`` and ``path_tangent`` (:mod:`gvfield.batch.values`), so it is compiled once per installation
(:func:`batch_loop`, an explicit signature, cached on disk) and a new structure compiles only its small
structure module. The number of obstacles is the length of ``c``. After every step the obstacles' functions
are evaluated; a step over which φᵢ − cᵢ changes sign downward entered the closed repulsive area of obstacle
i, and the entry time is located by bisection inside the step (re-integrating the partial step with the same
scheme). Per trajectory the loop keeps the figures of :class:`~gvfield.simulation.metrics.Metrics` that do not
need the whole path, and the progress and rejoin figures of :data:`~gvfield.batch.result.TRACK_FIGURES`. The
loops run serially over a chunk of the starts (``nogil``), chunks on threads (:mod:`gvfield.batch.rows`).

The templates are rendered by :func:`loop_module_source` (without compiling anything; tests lint the
rendered text) and the structure's kernels bound by :func:`batch_module`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from ..kernels.cache import load_module
from ..kernels.shared import module_source
from ..kernels.source import joined, numbered
from ..model.composite import CompositeField
from .dop853 import (
    adaptive_head,
    advance_source,
    counts_type,
    first_step_source,
    partial_source,
    scheme_pieces,
    scheme_types,
    trial_source,
)
from .functions import (
    FLOAT,
    INT,
    INT_VECTOR,
    MASK,
    MATRIX,
    VECTOR,
    compiled_loop,
    first_class,
    function_types,
)
from .rows import run_rows
from .values import norm_source, values_module

__all__ = [
    "BATCH_FUNCTIONS",
    "INLINE_JIT",
    "OUTPUT_TYPES",
    "BatchKernels",
    "batch_loop",
    "batch_module",
    "bind",
    "loop_module",
    "loop_module_source",
    "loop_source",
    "rk4_combine",
    "rk4_stages",
    "row_load",
    "row_store",
    "structure_functions",
]

#: The decorator of the generated straight-line functions numba inlines into their callers.
INLINE_JIT = '@numba.njit(inline="always", cache=True, error_model="numpy")'
_STAGES = (
    ("a", "", "t"),
    ("b", "0.5 * h * ", "t + 0.5 * h"),
    ("c", "0.5 * h * ", "t + 0.5 * h"),
    ("d", "h * ", "t + h"),
)

_ENTRY = '''
@numba.njit(cache=True, error_model="numpy")
def _entry(field, obstacles, {x}, t, h, p, q, j, c):
    """Bisection on τ in (0, h] for φ_j({scheme} step of length τ) = c_j: the entry time and state."""
    values = np.empty(c.shape[0])
    low, high = 0.0, h
    {y} = {x}
    for _ in range(60):
        mid = 0.5 * (low + high)
        {z}, _fl, _sp = {step}(field, {x}, t, mid, p)
        obstacles({z}, t + mid, q, values)
        if values[j] <= c[j]:
            high, {y} = mid, {z}
        else:
            low = mid
    return t + high, {y}


@numba.njit(cache=True, error_model="numpy")
def _begin_figures(c, clearance, reactive, i, previous):
    """The row i of the figures initialized from φᵢ at the start (``previous``)."""
    for j in range(c.shape[0]):
        clearance[i, j] = previous[j] - c[j]
        reactive[i, j] = 0.0
    return 0


@numba.njit(cache=True, error_model="numpy")
def _bookkeep(previous, current, c, clearance, reactive, i, dt):
    """Update the figures over a step; (outside every closed reactive area, the obstacle entered or -1)."""
    outside, entered = True, -1
    for j in range(c.shape[0]):
        clearance[i, j] = min(clearance[i, j], current[j] - c[j])
        reactive[i, j] += 0.5 * dt * ((previous[j] < 0.0) + (current[j] < 0.0))
        outside = outside and previous[j] > 0.0 and current[j] > 0.0
        if entered < 0 and previous[j] > c[j] and current[j] <= c[j]:
            entered = j
    return outside, entered


@numba.njit(cache=True, error_model="numpy")
def _inside(values):
    """Whether the point lies in an open reactive area (some φⱼ < 0)."""
    for j in range(values.shape[0]):
        if values[j] < 0.0:
            return True
    return False
'''

_TRACK = '''
@numba.njit(cache=True, error_model="numpy")
def _track_start(dist, {u}, t, tp, inside, s):
    """Start the progress and rejoin figures of a trajectory in ``s`` (tp = [tolerance, step, γ]), given
    the first-order distance to the path and τ̂ at the start (unused inside an obstacle)."""
    on = (not inside) and dist <= tp[0]
    s[0], s[1], s[2], s[3] = 0.0, 0.0, t, 0.0  # progress, its anchor, the anchor's time, the longest idle
    s[4] = 1.0 if inside else 0.0  # passing an obstacle
    s[5] = np.nan if inside else t  # the last exit from the obstacles (the start when outside)
    s[6] = 1.0 if on else 0.0  # on the path since the last exit
    s[7] = 0.0 if on else np.nan  # how long the last exit took to rejoin the path
    s[8] = 0.0  # passes: entries into the obstacles
    s[9] = t if on else np.nan  # the last time on the path
    {store}


@numba.njit(cache=True, error_model="numpy")
def _track_step(tangent, {x}, {y}, t, q, tp, inside, s):
    """Update ``s`` over a step from x to y ending at t (``inside``: y passes an obstacle). The path's
    tangent is evaluated only outside the obstacles, where progress and the rejoin are counted."""
    if inside:
        dist, {u} = np.inf, {zeros}
    else:
        dist, {u} = tangent({y}, t, q, tp[2])
    _track_seen({x}, {y}, dist, {u}, t, tp, inside, s)


@numba.njit(cache=True, error_model="numpy")
def _track_seen({x}, {y}, dist, {u}, t, tp, inside, s):
    """:func:`_track_step` given the first-order distance to the path and τ̂ at y (unused if ``inside``)."""
    was_outside = s[4] == 0.0
    if inside and was_outside:
        s[8] += 1.0
    elif not inside and not was_outside:
        s[5], s[6], s[7] = t, 0.0, np.nan
    s[4] = 1.0 if inside else 0.0
    if not inside:
        if was_outside:  # a step outside the obstacles (around one, τ̂'s curl would make up progress)
            s[0] += 0.5 * ({progress})
        if dist <= tp[0]:
            if s[6] == 0.0:
                s[6], s[7] = 1.0, t - s[5]
            s[9] = t
        {store}
    if s[0] - s[1] >= tp[1]:
        s[1], s[2] = s[0], t
    s[3] = max(s[3], t - s[2])


@numba.njit(cache=True, error_model="numpy")
def _track_end(t, s, track, i):
    """Row i of ``track``: the figures of TRACK_FIGURES."""
    s[3] = max(s[3], t - s[2])
    track[i, 0], track[i, 1], track[i, 2], track[i, 3] = s[0], s[3], s[8], s[4]
    track[i, 4], track[i, 5], track[i, 6], track[i, 7] = s[5], s[6], s[7], s[9]
    return 0
'''

_BATCH = """

def _batch_loop(
    field, obstacles, after, X0, {scheme_args}, p, q, c, stall_speed, {stall}, tp,
    final, stop, status, clearance, reactive, path_error, decreasing, track,
{counts}):
    m = c.shape[0]
    for i in range(X0.shape[0]):
        {x}, t = {load}, t0
        previous = np.empty(m)
        current = np.empty(m)
        tr = np.empty(TRACKED)
        error, dist, {u} = after({x}, t, q, tp[2], previous)
        _begin_figures(c, clearance, reactive, i, previous)
        _track_start(dist, {u}, t, tp, _inside(previous), tr)
{head}
            if fl != 0:
                code = 1 if fl & 1 else 4  # singular point, or a non-finite state: diverged
                break
            new_error, dist, {u} = after({y}, t + h, q, tp[2], current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, {x} = _entry(field, obstacles, {x}, t, h, p, q, entered, c)
                break
            {still}
            _track_seen({x}, {y}, dist, {u}, t + h, tp, _inside(current), tr)
            {x}, t, error = {y}, t + h, new_error
            previous[:] = current
            if {stalled}:
                code = 3
                break
        {store}
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        _track_end(t, tr, track, i){finish}
"""


def rk4_stages(state: list[str], call: str, outputs: str = "") -> list[str]:
    """Lines of the four RK4 stages ``a0, …, <outputs> = call`` (then b, c, d) at the state's shifts.

    ``call`` is a format string of ``{state}`` (the stage's arguments) and ``{t}``; the stage values are
    named ``a0…``, ``b0…``, ``c0…``, ``d0…`` (one per entry of ``state``), followed by ``outputs`` (a
    format string of the stage number ``{k}`` = 1…4, e.g. ``"f{k}"``; empty: none).
    """
    lines, previous = [], ""
    for k, (name, scale, at) in enumerate(_STAGES, start=1):
        args = [f"{s} + {scale}{previous}{i}" if previous else s for i, s in enumerate(state)]
        lhs = joined([*numbered(name, len(state)), *([outputs.format(k=k)] if outputs else [])])
        lines.append(f"    {lhs} = {call.format(state=joined(args), t=at)}")
        previous = name
    return lines


def rk4_combine(state: list[str]) -> list[str]:
    """Lines ``y_i = state_i + h / 6 (a_i + 2 b_i + 2 c_i + d_i)`` of the RK4 step."""
    return [
        f"    y{i} = {s} + h / 6.0 * (a{i} + 2.0 * b{i} + 2.0 * c{i} + d{i})" for i, s in enumerate(state)
    ]


def row_store(array: str, names: list[str]) -> str:
    """``array[i, 0], array[i, 1], … = names``: a row written from scalars."""
    return f"{joined([f'{array}[i, {a}]' for a in range(len(names))])} = {joined(names)}"


def row_load(array: str, n: int) -> str:
    """``array[i, 0], array[i, 1], …``: a row read into scalars."""
    return joined([f"{array}[i, {a}]" for a in range(n)])


def _rk4_source(n: int) -> str:
    """``_rk4(x0, …, x{n-1}, t, h, p) -> (y0, …, flags, |χ(x)|)``: one RK4 step of the single integrator."""
    x = numbered("x", n)
    lines = [INLINE_JIT, f"def _rk4(field, {joined(x)}, t, h, p):"]
    lines += rk4_stages(x, "field({state}, {t}, p)", "f{k}")
    lines += rk4_combine(x)
    lines.append(f"    return {joined(numbered('y', n))}, f1 | f2 | f3 | f4, {norm_source(numbered('a', n))}")
    return "\n".join(lines) + "\n"


def _dop853_source(n: int) -> str:
    """The single integrator's DOP853 functions (:mod:`gvfield.batch.dop853`): ``_dop_trial``, ``_dop``
    (the bisection's partial step), ``_dop_first`` and ``_dop_advance``."""
    x, call = numbered("x", n), "field({state}, {t}, p)"
    speed = norm_source(numbered("k0_", n))
    return "\n\n".join([
        trial_source("_dop_trial", "field", x, "p", call, "f{k}", speed),
        partial_source("_dop", "_dop_trial", "field", x, "p", 1),
        first_step_source("_dop_first", "field", x, "p", call, "_f{k}"),
        advance_source("_dop_advance", "_dop_trial", "field", x, "p", ["speed"]),
    ])  # fmt: skip


def _single_head(method: str) -> str:
    """The head of ``_batch_loop``: the counters, the loop over the steps and the step."""
    start = "        code, still, monotone = 0, {zero}, True\n"
    if method == "rk4":
        return start.format(zero="0") + (
            "        for _ in range(steps):\n            {y}, fl, speed = _rk4(field, {x}, t, h, p)"
        )
    first, advance = (
        "_dop_first(field, {x}, t, t_end, p, tol)",
        "_dop_advance(field, {x}, t, h_abs, t_end, p, tol)",
    )
    return start.format(zero="0.0") + adaptive_head(first, advance, "{y}, fl, speed", "h")


def loop_source(n: int, method: str = "rk4") -> str:
    """The single integrator's batch loop in ℝⁿ: the scheme's step (``_rk4``, or the DOP853 functions of
    :func:`_dop853_source`), ``_entry``, ``_begin_figures``, ``_bookkeep``, ``_inside``, the tracking
    (:func:`_track_source`) and ``_batch_loop`` (the car and switching loop modules carry all but the
    last)."""
    x = numbered("x", n)
    names = {
        "x": joined(x), "y": joined(numbered("y", n)), "z": joined(numbered("z", n)),
        "load": row_load("X0", n), "store": row_store("final", x), "u": joined(numbered("u", n)),
    }  # fmt: skip
    pieces = scheme_pieces(method) | {"step": "_rk4" if method == "rk4" else "_dop"}
    pieces["head"] = _single_head(method).format(**names)
    entry = _ENTRY.format(**names, **pieces) + _track_source(n)
    scheme = _rk4_source(n) if method == "rk4" else _dop853_source(n)
    return "\n\n" + scheme + "\n" + entry + _BATCH.format(**names, **pieces)


def _track_source(n: int) -> str:
    """``_track_start``, ``_track_step`` (``_track_seen``) and ``_track_end`` in ℝⁿ: the progress ∫τ̂·ẋ dt
    outside the obstacles (trapezoidal over each step, τ̂ from ``path_tangent``), the longest time it did
    not grow by ``tp[1]``, and when the trajectory was on the path (first-order distance ≤ ``tp[0]``,
    outside every obstacle)."""
    x, y, u = numbered("x", n), numbered("y", n), numbered("u", n)
    progress = " + ".join(f"(u{a} + s[{10 + a}]) * (y{a} - x{a})" for a in range(n))
    names = {
        "x": joined(x), "y": joined(y), "u": joined(u), "progress": progress, "zeros": joined(["0.0"] * n),
        "store": f"{joined([f's[{10 + a}]' for a in range(n)])} = {joined(u)}",
    }  # fmt: skip
    return f"\nTRACKED = {10 + n}\n" + _TRACK.format(**names)


def loop_module_source(n: int, method: str = "rk4") -> str:
    """The source of the single integrator's loop module in ℝⁿ: :func:`loop_source` (``_batch_loop`` plain,
    compiled by :func:`batch_loop` with its explicit signature). It depends on n and the method only."""
    what = "" if method == "rk4" else f" ({method})"
    header = f"# Generated by gvfield.batch.loops{what}: the loops of every structure in R^{n}; do not edit."
    return module_source([loop_source(n, method)], (), header)


@functools.cache
def loop_module(n: int, method: str = "rk4") -> ModuleType:
    """The module of :func:`loop_module_source` (imported; nothing compiled)."""
    return load_module(loop_module_source(n, method))


def structure_functions(n: int, names: tuple[str, ...]) -> tuple:
    """The types of the structure's functions ``names`` (:func:`~gvfield.batch.functions.function_types`)."""
    kinds = function_types(n)
    return tuple(kinds[name] for name in names)


#: The structure's functions the single integrator's loop takes, in order.
BATCH_FUNCTIONS = ("point_field", "obstacle_values", "step_values")
#: The types of the arguments after the starts: t0, h, steps, p, q, c, stall_speed, stall_steps, tp.
_BATCH_ARGS = (FLOAT, FLOAT, INT, VECTOR, VECTOR, VECTOR, FLOAT, INT, VECTOR)
#: The same with DOP853: t0, t_end, tol = [rtol, atol, max_step], p, q, c, stall_speed, stall_time, tp.
_ADAPTIVE_ARGS = (FLOAT, FLOAT, VECTOR, VECTOR, VECTOR, VECTOR, FLOAT, FLOAT, VECTOR)
#: The types of the outputs: final, stop, status, clearance, reactive, path_error, decreasing, track.
OUTPUT_TYPES = (MATRIX, VECTOR, INT_VECTOR, MATRIX, MATRIX, VECTOR, MASK, MATRIX)


@functools.cache
def batch_loop(n: int, method: str = "rk4") -> Any:
    """``_batch_loop(field, obstacles, after, X0, t0, h, steps, p, q, c, stall_speed,
    stall_steps, tp, final, stop, status, clearance, reactive, path_error, decreasing, track)`` in ℝⁿ,
    compiled once (cached on disk) for every structure; with ``method="dop853"`` the arguments ``t0,
    t_end, tol, p, q, c, stall_speed, stall_time, tp`` after the starts and the output ``counts`` last."""
    args = scheme_types(method, _BATCH_ARGS, _ADAPTIVE_ARGS)
    signature = (*structure_functions(n, BATCH_FUNCTIONS), MATRIX, *args, *OUTPUT_TYPES, *counts_type(method))
    return compiled_loop(loop_module(n, method), "_batch_loop", signature)


@dataclass(frozen=True)
class BatchKernels:
    """A structure's batch kernels: its module of scalar functions, the loop module of its dimension, the
    compiled loop and the structure's functions it takes (first-class).

    Attributes
    ----------
    values
        The structure module (:mod:`gvfield.batch.values`; a switching field's adds ``perturbed``,
        ``perturbed_derivatives``).
    loops
        The generated loop module of the dimension (and kind of loop).
    loop
        The compiled loop (explicit signature: one machine code for every structure).
    functions
        Its leading arguments, the structure's first-class functions.
    """

    values: ModuleType
    loops: ModuleType
    loop: Any
    functions: tuple

    def run(self, starts: np.ndarray, args: tuple, outputs: tuple) -> None:
        """``loop(*functions, starts, *args, *outputs)`` on threads by chunks of the starts."""
        run_rows(self.loop, self.functions, starts, args, outputs)


def bind(n: int, owners: dict[str, Any], names: tuple[str, ...]) -> tuple:
    """The first-class functions ``names`` (taken from ``owners[name]``, a dispatcher) in ℝⁿ."""
    return tuple(first_class(owners[name], name, n) for name in names)


def batch_module(
    field: CompositeField, compiled: Any = None, method: str = "rk4"
) -> tuple[BatchKernels, np.ndarray]:
    """The single integrator's :class:`BatchKernels` of a velocity field on ``field`` — the composite
    itself, or the kernels ``compiled`` of a baseline wrapping it (their ``point_field``) — and its ``q``.

    The loop takes ``(X0, t0, h, steps, p, q, c, stall_speed, stall_steps, tp, final, stop, status,
    clearance, reactive, path_error, decreasing, track)`` after the functions (DOP853: :func:`batch_loop`)."""
    compiled = field.compiled if compiled is None else compiled
    values, q = values_module(field)
    owners = {"point_field": compiled.point_field, **vars(values)}
    functions = bind(field.dim, owners, BATCH_FUNCTIONS)
    loops, loop = loop_module(field.dim, method), batch_loop(field.dim, method)
    return BatchKernels(values, loops, loop, functions), q

"""The generated batch loops of a composite field in ℝⁿ, and the template machinery the car and switching
loops (:mod:`gvfield.batch.cars`, :mod:`gvfield.batch.switching`) share.

For a composite field in ℝⁿ, a second generated module sits beside the field's kernel module: it
imports the field's ``point_field(x0, …, x{n-1}, t, p)``, adds the scalar functions of the path error
‖(φ₁, …, φₙ₋₁)‖ and of every φᵢ (:func:`value_functions`), and runs one ``prange`` loop over the initial
conditions, each integrated with the classical 4th-order Runge–Kutta method at a fixed step
(:func:`rk4_stages`, :func:`rk4_combine`). The loop is written for the dimension (functions of the scalars
x0, …, x{n-1}, as the kernels of :mod:`gvfield.kernels.compiler`). After every step the obstacles'
functions are evaluated; a step over which φᵢ − cᵢ changes sign downward entered the closed repulsive area
of obstacle i, and the entry time is located by bisection inside the step (re-integrating the partial
step). Per trajectory the loop keeps the figures of :class:`~gvfield.simulation.metrics.Metrics` that do
not need the whole path, and the progress and rejoin figures of
:data:`~gvfield.batch.result.TRACK_FIGURES`.

The templates are rendered by :func:`batch_module_source` (without compiling anything; tests lint the
rendered text) and compiled by :func:`batch_module`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..kernels.cache import load_module
from ..kernels.compiler import shared_modules
from ..kernels.layout import obstacle_slots
from ..kernels.shared import module_source
from ..kernels.source import joined, numbered
from ..model.composite import CompositeField

__all__ = [
    "INLINE_JIT",
    "batch_module",
    "batch_module_source",
    "imported_modules",
    "loop_source",
    "norm_source",
    "rk4_combine",
    "rk4_stages",
    "row_load",
    "row_store",
    "value_functions",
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
def _entry({x}, t, h, p, q, j, c):
    """Bisection on τ in (0, h] for φ_j(RK4 step of length τ) = c_j: the entry time and state."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    {y} = {x}
    for _ in range(60):
        mid = 0.5 * (low + high)
        {z}, _fl, _sp = _rk4({x}, t, mid, p)
        obstacle_values({z}, t + mid, q, values)
        if values[j] <= c[j]:
            high, {y} = mid, {z}
        else:
            low = mid
    return t + high, {y}


@numba.njit(cache=True, error_model="numpy")
def _begin({x}, t, q, c, clearance, reactive, i, previous):
    """φᵢ at the start into ``previous``, the row i of the figures initialized; returns the path error."""
    obstacle_values({x}, t, q, previous)
    for j in range(c.shape[0]):
        clearance[i, j] = previous[j] - c[j]
        reactive[i, j] = 0.0
    return path_residual({x}, t, q)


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
def _track_begin({x}, t, q, tp, inside, s):
    """Start the progress and rejoin figures of a trajectory in ``s`` (tp = [tolerance, step, γ])."""
    dist, {u} = path_tangent({x}, t, q, tp[2])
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
def _track_step({x}, {y}, t, q, tp, inside, s):
    """Update ``s`` over a step from x to y ending at t (``inside``: y passes an obstacle). The path's
    tangent is evaluated only outside the obstacles, where progress and the rejoin are counted."""
    was_outside = s[4] == 0.0
    if inside and was_outside:
        s[8] += 1.0
    elif not inside and not was_outside:
        s[5], s[6], s[7] = t, 0.0, np.nan
    s[4] = 1.0 if inside else 0.0
    if not inside:
        dist, {u} = path_tangent({y}, t, q, tp[2])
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
    X0, t0, h, steps, p, q, c, stall_speed, stall_steps, tp,
    final, stop, status, clearance, reactive, path_error, decreasing, track,
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        {x}, t = {load}, t0
        previous = np.empty(m)
        current = np.empty(m)
        tr = np.empty(TRACKED)
        error = _begin({x}, t, q, c, clearance, reactive, i, previous)
        _track_begin({x}, t, q, tp, _inside(previous), tr)
        code, still, monotone = 0, 0, True
        for _ in range(steps):
            {y}, fl, speed = _rk4({x}, t, h, p)
            if fl != 0:
                code = 1 if fl & 1 else 4  # singular point, or a non-finite state: diverged
                break
            obstacle_values({y}, t + h, q, current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            new_error = path_residual({y}, t + h, q)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, {x} = _entry({x}, t, h, p, q, entered, c)
                break
            still = still + 1 if speed < stall_speed else 0
            _track_step({x}, {y}, t + h, q, tp, _inside(current), tr)
            {x}, t, error = {y}, t + h, new_error
            previous[:] = current
            if still >= stall_steps:
                code = 3
                break
        {store}
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        _track_end(t, tr, track, i)


batch_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_batch_loop)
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


def norm_source(names: list[str]) -> str:
    """``math.sqrt(a * a + b * b + …)``."""
    return "math.sqrt(" + " + ".join(f"{v} * {v}" for v in names) + ")"


def row_store(array: str, names: list[str]) -> str:
    """``array[i, 0], array[i, 1], … = names``: a row written from scalars."""
    return f"{joined([f'{array}[i, {a}]' for a in range(len(names))])} = {joined(names)}"


def row_load(array: str, n: int) -> str:
    """``array[i, 0], array[i, 1], …``: a row read into scalars."""
    return joined([f"{array}[i, {a}]" for a in range(n)])


def _rk4_source(n: int) -> str:
    """``_rk4(x0, …, x{n-1}, t, h, p) -> (y0, …, flags, |χ(x)|)``: one RK4 step of the single integrator."""
    x = numbered("x", n)
    lines = [INLINE_JIT, f"def _rk4({joined(x)}, t, h, p):"]
    lines += rk4_stages(x, "point_field({state}, {t}, p)", "f{k}")
    lines += rk4_combine(x)
    lines.append(f"    return {joined(numbered('y', n))}, f1 | f2 | f3 | f4, {norm_source(numbered('a', n))}")
    return "\n".join(lines) + "\n"


def loop_source(n: int) -> str:
    """The single integrator's batch loop in ℝⁿ: ``_rk4``, ``_entry``, ``_begin``, ``_bookkeep``,
    ``_inside``, the tracking (:func:`_track_source`) and ``batch_parallel`` (the car and switching loops
    reuse all but the last)."""
    x = numbered("x", n)
    names = {
        "x": joined(x), "y": joined(numbered("y", n)), "z": joined(numbered("z", n)),
        "load": row_load("X0", n), "store": row_store("final", x),
    }  # fmt: skip
    entry = _ENTRY.format(**names) + _track_source(n)
    return "\n\n" + _rk4_source(n) + "\n" + entry + _BATCH.format(**names)


def _track_source(n: int) -> str:
    """``_track_begin``, ``_track_step`` and ``_track_end`` in ℝⁿ: the progress ∫τ̂·ẋ dt outside the
    obstacles (trapezoidal over each step, τ̂ from ``path_tangent``), the longest time it did not grow by
    ``tp[1]``, and when the trajectory was on the path (first-order distance ≤ ``tp[0]``, outside every
    obstacle)."""
    x, y, u = numbered("x", n), numbered("y", n), numbered("u", n)
    progress = " + ".join(f"(u{a} + s[{10 + a}]) * (y{a} - x{a})" for a in range(n))
    names = {
        "x": joined(x), "y": joined(y), "u": joined(u), "progress": progress,
        "store": f"{joined([f's[{10 + a}]' for a in range(n)])} = {joined(u)}",
    }  # fmt: skip
    return f"\nTRACKED = {10 + n}\n" + _TRACK.format(**names)


def value_functions(field: CompositeField) -> tuple[str, np.ndarray]:
    """Generated ``path_residual(x0, …, t, q)`` → ‖(φ₁, …, φₙ₋₁)‖ (|φ| in ℝ²) and
    ``obstacle_values(x0, …, t, q, out)`` → φᵢ, and their parameter vector q."""
    surfaces = [s.kernel_part() for s in field.path_field.surfaces]
    parts = surfaces + [o.reactive.kernel_part() for o in field.obstacles]
    offsets = np.cumsum([0] + [len(part.params) for part in parts])
    x, m = joined(numbered("x", field.dim)), len(surfaces)
    calls = [f"{part.name}_v({x}, t, q, {offsets[k]})" for k, part in enumerate(parts)]
    lines = ["@_jit", f"def path_residual({x}, t, q):"]
    if m == 1:
        lines.append(f"    return abs({calls[0]})")
    else:
        lines += [f"    e{k} = {call}" for k, call in enumerate(calls[:m])]
        lines.append(f"    return {norm_source(numbered('e', m))}")
    lines += ["", "", "@_jit", f"def obstacle_values({x}, t, q, out):"]
    lines += [f"    out[{j}] = {call}" for j, call in enumerate(calls[m:])]
    lines += ["    return 0", "", "", *_tangent_lines(field, surfaces, offsets)]
    q = np.concatenate([part.params for part in parts]) if parts else np.zeros(0)
    return "\n".join(lines) + "\n", q.astype(float)


def _tangent_lines(field: CompositeField, surfaces: list, offsets: np.ndarray) -> list[str]:
    """``path_tangent(x0, …, t, q, gam)`` → (the first-order distance to the path, τ̂): τ = γ⊗(∇φ₁, …)
    through the kernel module's ``gvf_{n}_{m}`` with zero gains; the distance |φ|/‖∇φ‖ for one surface,
    ‖(φᵢ/‖∇φᵢ‖)ᵢ‖ for several (exact where the gradients are orthogonal), ∞ where a gradient vanishes."""
    n, m = field.dim, len(surfaces)
    x, u = joined(numbered("x", n)), numbered("u", n)
    lines = ["@_jit", f"def path_tangent({x}, t, q, gam):", "    far = 0.0"]
    for k, part in enumerate(surfaces):
        g = numbered(f"g{k}_", n)
        lines.append(f"    f{k}, {joined(g)} = {part.name}_g({x}, t, q, {offsets[k]})")
        lines.append(f"    n{k} = {norm_source(g)}")
        lines.append(f"    far += (f{k} / n{k}) ** 2 if n{k} > 0.0 else np.inf")
    values = [f"f{k}" for k in range(m)]
    grads = [v for k in range(m) for v in numbered(f"g{k}_", n)]
    zeros = ", ".join(["0.0"] * m)
    lines.append(f"    {joined(numbered('v', n))} = gvf_{n}_{m}({joined(values + grads)}, {zeros}, gam)")
    lines.append(f"    {joined(u)}, _nrm = normalize_{n}({joined(numbered('v', n))})")
    lines.append(f"    return math.sqrt(far), {joined(u)}")
    return lines


def batch_module_source(field: CompositeField, compiled: Any = None) -> tuple[str, np.ndarray]:
    """The source of the single integrator's batch module of a velocity field on ``field`` — the composite
    itself, or the kernels ``compiled`` of a baseline wrapping it (their ``point_field``) — and its ``q``.

    Renders the text only (the kernel modules it imports from are loaded, nothing is compiled); the module
    defines ``batch_parallel(X0, t0, h, steps, p, q, c, stall_speed, stall_steps, tp, final, stop, status,
    clearance, reactive, path_error, decreasing, track)``.
    """
    compiled = field.compiled if compiled is None else compiled
    values, q = value_functions(field)
    pieces = [f"NOBS = {len(field.obstacles)}", values, loop_source(field.dim)]
    header = "# Generated by gvfield.batch.loops: do not edit."
    return module_source(pieces, imported_modules(field, compiled), header), q


def imported_modules(field: CompositeField, compiled: Any = None) -> list[Any]:
    """The generated modules a batch module of ``field`` imports from: the field's kernels (``compiled``:
    a baseline's; default the composite's) and the shared modules of its structure."""
    compiled = field.compiled if compiled is None else compiled
    surfaces, slots, _ = obstacle_slots(field)
    return [compiled.module, *shared_modules(field.dim, surfaces, slots)]


def batch_module(field: CompositeField, compiled: Any = None) -> tuple[Any, np.ndarray]:
    """The compiled module of :func:`batch_module_source` (``batch_parallel``) and its ``q``."""
    source, q = batch_module_source(field, compiled)
    return load_module(source), q

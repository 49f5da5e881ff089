"""The batch kernels of the cars on a composite field: the unicycle (the paper's 2D Dubins car) and the 3D
Dubins car.

State (x, y, θ) of :class:`~gvfield.simulation.robots.Unicycle`: ẋ = s cos θ, ẏ = s sin θ, θ̇ = u_θ; state
(x, y, z, θ) of :class:`~gvfield.simulation.robots.Dubins3D`: the same and ż = u_z. The commands are the
compiled laws of :mod:`gvfield.simulation.laws` (``unicycle_turn_rate``, ``dubins3d_commands``, those of
:class:`~gvfield.control.controller.Controller`), from one compiled call giving χ_c, its exact Jacobian and
∂χ_c/∂t (``point_derivatives``, a first-class function argument); the loops are generated for the
dimension and compiled once for every structure, as the single integrator's (:mod:`gvfield.batch.loops`).
Classical RK4 at a fixed step, or DOP853 (:mod:`gvfield.batch.dop853`; a trial step over which the heading
turns by more than 0.5 rad is rejected); a step entering a closed repulsive area is located by bisection.
A constant-speed car cannot follow the field where its horizontal part (χ_x, χ_y) vanishes (its desired
heading is undefined there, and θ̇_d grows like 1/‖(χ_x, χ_y)‖): a trajectory where ‖(χ_x, χ_y)‖ falls to
1e-6, or whose turn rate exceeds 0.5 rad per step, ends with ``reached_singular_set``, as in
:func:`~gvfield.simulation.simulator.simulate`. Cars on a switching field (the unicycle in ℝ², the 3D car
in ℝ³; the automaton of :mod:`gvfield.batch.switching`, the laws on χ_Rδ in mode 2):
:func:`switching_car_module`.
"""

from __future__ import annotations

import functools
import inspect
from types import ModuleType
from typing import Any

import numpy as np

from ..kernels.cache import load_module
from ..kernels.parts import structure_hash
from ..kernels.shared import module_source
from ..kernels.source import joined, numbered, numbered_matrix
from ..simulation import laws
from ..simulation.dop853_tableau import N_STAGES
from . import dop853
from .functions import FLOAT, INT, MATRIX, VECTOR, compiled_loop
from .loops import (
    INLINE_JIT,
    OUTPUT_TYPES,
    BatchKernels,
    bind,
    loop_source,
    rk4_combine,
    rk4_stages,
    row_load,
    row_store,
    structure_functions,
)
from .switching import SWITCHING_OUTPUT_TYPES, switching_module_source, switching_source
from .values import values_module

__all__ = [
    "CAR_FUNCTIONS",
    "SWITCHING_CAR",
    "car_loop",
    "car_loop_module",
    "car_loop_source",
    "car_module",
    "switching_car_module",
]

_CAR_LOOP = '''

@numba.njit(cache=True, error_model="numpy")
def _car_entry(derivs, obstacles, {s}, t, h, p, robot, q, j, c):
    """Bisection on τ in (0, h] for φ_j({scheme} step of length τ) = c_j: the entry time and state."""
    values = np.empty(c.shape[0])
    low, high = 0.0, h
    {ys} = {s}
    for _ in range(60):
        mid = 0.5 * (low + high)
        {zs}, _fl, _nm, _turn = {car_step}(derivs, {s}, t, mid, p, robot)
        obstacles({zx}, t + mid, q, values)
        if values[j] <= c[j]:
            high, {ys} = mid, {zs}
        else:
            low = mid
    return t + high, {ys}


def _car_loop(
    derivs, obstacles, after, X0, {scheme_args}, p, q, c, robot, tp,
    final, stop, status, clearance, reactive, path_error, decreasing, track,
{counts}):
    m = c.shape[0]
    for i in range(X0.shape[0]):
        {s}, t = {load}, t0
        previous = np.empty(m)
        current = np.empty(m)
        tr = np.empty(TRACKED)
        error, dist, {u} = after({x}, t, q, tp[2], previous)
        _begin_figures(c, clearance, reactive, i, previous)
        _track_start(dist, {u}, t, tp, _inside(previous), tr)
{head}
            if fl != 0 or norm <= 1e-6 or turn * h > 0.5:
                # undefined, or a heading rate no step resolves (the field nearly vanishes), or diverged
                code = 4 if fl & 6 and not fl & 1 else 1
                break
            new_error, dist, {u} = after({yx}, t + h, q, tp[2], current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, {s} = _car_entry(derivs, obstacles, {s}, t, h, p, robot, q, entered, c)
                break
            _track_seen({x}, {yx}, dist, {u}, t + h, tp, _inside(current), tr)
            {s}, t, error = {ys}, t + h, new_error
            previous[:] = current
        {store}
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        _track_end(t, tr, track, i){finish}
'''

#: Per dimension: the compiled law of :mod:`gvfield.simulation.laws`, what it returns, the rates it gives
#: after the horizontal velocity (the state is (x0, …, x{n-1}, θ)), and the entries of ``robot`` it reads.
_LAWS = {2: ("unicycle_turn_rate", "u", "u", 3), 3: ("dubins3d_commands", "u, w", "w, u", 4)}


def _rate_source(n: int) -> str:
    """``_rate(x0, …, x{n-1}, th, t, p, robot) -> (ẋ0, …, θ̇, flags, ‖(χ_x, χ_y)‖)``: the car's derivative."""
    law, commands, rates, count = _LAWS[n]
    x = joined(numbered("x", n))
    outputs = joined(numbered("r", n) + numbered_matrix("a", n) + numbered("d", n))
    robot = joined([f"robot[{k}]" for k in range(count)])
    velocity = "robot[0] * math.cos(th), robot[0] * math.sin(th)"  # s(cos θ, sin θ)
    return (
        f"\n\n{INLINE_JIT}\ndef _rate(derivs, {x}, th, t, p, robot):\n"
        f"    {outputs}, fl = derivs({x}, t, p)\n"
        f"    {commands} = {law}({outputs}, th, {robot})\n"
        f"    return {velocity}, {rates}, fl, math.sqrt(r0 * r0 + r1 * r1)\n"
    )


def _rk4_car_source(
    n: int,
    name: str = "_rk4_car",
    call: str = "_rate(derivs, {state}, {t}, p, robot)",
    functions: str = "derivs",
    args: str = ", robot",
) -> str:
    """``_rk4_car(x0, …, th, t, h, p, robot) -> (y…, flags, min ‖(χ_x, χ_y)‖, max |θ̇|)``: one RK4 step
    (``name``, the stage ``call`` and the arguments after ``p``: the same step of another rate function)."""
    state = [*numbered("x", n), "th"]
    lines = [
        "",
        "",
        '@numba.njit(cache=True, error_model="numpy")',
        f"def {name}({functions}, {joined(state)}, t, h, p{args}):",
    ]
    lines += rk4_stages(state, call, "f{k}, n{k}")
    lines += rk4_combine(state)
    lines.append(f"    turn = max(abs(a{n}), abs(b{n}), abs(c{n}), abs(d{n}))")
    lines.append(f"    return {joined(numbered('y', n + 1))}, f1 | f2 | f3 | f4, min(n1, n2, n3, n4), turn")
    return "\n".join(lines) + "\n"


def _car_names(n: int) -> dict[str, str]:
    """The names the car loops are formatted with: the state (x0, …, x{n-1}, th) ``s``, its position ``x``,
    the step's ``ys``/``yx`` and the bisection's ``zs``/``zx``, the row load and store, τ̂ ``u``."""
    state = [*numbered("x", n), "th"]
    return {
        "s": joined(state), "x": joined(state[:n]), "ys": joined(numbered("y", n + 1)),
        "yx": joined(numbered("y", n)), "zs": joined(numbered("z", n + 1)), "zx": joined(numbered("z", n)),
        "load": row_load("X0", n + 1), "store": row_store("final", state), "u": joined(numbered("u", n)),
    }  # fmt: skip


_RK4_HEADS = (
    "        code, monotone = 0, True\n        for _ in range(steps):\n"
    "            {ys}, fl, norm, turn = _rk4_car(derivs, {s}, t, h, p, robot)",
    "        code, monotone = 0, True\n        count, last, shortest, two = 0, -1.0, np.inf, 0.0\n"
    "        t_end = t0 + steps * h\n        while t < t_end - 1e-12 * max(1.0, t_end):\n"
    "            step = min(h, t_end - t)\n"
    "            {ys}, fl, norm, turn = _rk4_car_mode("
    "derivs, mode_derivs, {s}, t, step, p, q, sw, robot, mode)",
)
#: The car's DOP853 functions of the composite field and of the switching modes: (prefix, functions,
#: the arguments after the step, the stage's call).
_DOP853_KINDS = (
    ("_dop_car", "derivs", "p, robot", "_rate(derivs, {state}, {t}, p, robot)"),
    ("_dop_car_mode", "derivs, mode_derivs", "p, q, sw, robot, mode",
     "_rate_mode(derivs, mode_derivs, {state}, {t}, p, q, sw, robot, mode)"),
)  # fmt: skip


def _dop853_car_source(n: int, switching: bool) -> str:
    """The car's DOP853 functions (:mod:`gvfield.batch.dop853`): ``{prefix}_trial``, the bisection's
    ``{prefix}``, ``{prefix}_first`` and ``{prefix}_advance``, on the field (``_dop_car``) or in a mode
    (``_dop_car_mode``). A stage where ‖(χ_x, χ_y)‖ ≤ 1e-6 is singular; a trial step over which the heading
    turns by more than 0.5 rad at some stage is rejected (the step shrinks until it resolves the turn)."""
    prefix, functions, args, call = _DOP853_KINDS[switching]
    state = [*numbered("x", n), "th"]
    norms = f"min({joined([f'n{k}' for k in range(N_STAGES)])})"
    turns = f"max({joined([f'abs(k{k}_{n})' for k in range(N_STAGES)])})"
    checks = (f"nrm, turn = {norms}, {turns}", "if nrm <= 1e-6:", "    fl = fl | 1", "if turn * h > 0.5:")
    checks += ("    err = np.inf",)
    trial = f"{prefix}_trial"
    return "\n\n".join([
        dop853.trial_source(trial, functions, state, args, call, "f{k}, n{k}", "nrm, turn", checks),
        dop853.partial_source(prefix, trial, functions, state, args, 2),
        dop853.first_step_source(f"{prefix}_first", functions, state, args, call, "_f{k}, _n{k}"),
        dop853.advance_source(f"{prefix}_advance", trial, functions, state, args, ["norm", "turn"]),
    ])  # fmt: skip


def _car_pieces(n: int, method: str, switching: bool) -> dict[str, str]:
    """The scheme's pieces of a car loop template (:func:`~gvfield.batch.loops.scheme_pieces`), its head
    and the names of its partial steps."""
    names = _car_names(n)
    pieces = dop853.scheme_pieces(method, "step" if switching else "h")
    if method == "rk4":
        pieces |= {"car_step": "_rk4_car", "car_mode_step": "_rk4_car_mode"}
        pieces["head"] = _RK4_HEADS[switching].format(**names)
        return pieces
    prefix, functions, args, _call = _DOP853_KINDS[switching]
    first = f"{prefix}_first({functions}, {names['s']}, t, t_end, {args}, tol)"
    advance = f"{prefix}_advance({functions}, {names['s']}, t, h_abs, t_end, {args}, tol)"
    head = "        code, monotone = 0, True\n"
    if switching:
        head += "        count, last, shortest, two = 0, -1.0, np.inf, 0.0\n"
    head += dop853.adaptive_head(
        first, advance, f"{names['ys']}, fl, norm, turn", "step" if switching else "h"
    )
    return pieces | {"car_step": "_dop_car", "car_mode_step": "_dop_car_mode", "head": head}


def _car_source(n: int, method: str = "rk4") -> str:
    """The batch loop of the car on a field in ℝⁿ (state (x0, …, x{n-1}, θ)): ``_car_loop``."""
    step = _rk4_car_source(n) if method == "rk4" else "\n\n" + _dop853_car_source(n, False)
    return _rate_source(n) + step + _CAR_LOOP.format(**_car_names(n), **_car_pieces(n, method, False))


_SWITCHING_CAR_LOOP = '''
@numba.njit(cache=True, error_model="numpy")
def _car_event(
    derivs, obstacles, mode_derivs, {s}, t, h, p, q, sw, robot, mode, band, exits, start, kind, j, c
):
    """Bisection for the first τ in (0, h]: kind 0 the mode's guard holds, kind 1 φ_j ≤ c_j."""
    values = np.empty(c.shape[0])
    low, high = 0.0, h
    {ys} = {s}
    for _ in range(60):
        mid = 0.5 * (low + high)
        {zs}, _fl, _nm, _turn = {car_mode_step}(derivs, mode_derivs, {s}, t, mid, p, q, sw, robot, mode)
        obstacles({zx}, t + mid, q, values)
        if kind == 1:
            hit = values[j] <= c[j]
        elif mode < 0:
            hit = band_entered(start, values, band) >= 0
        else:
            hit = in_exit({zx}, values[mode], mode, exits)
        if hit:
            high, {ys} = mid, {zs}
        else:
            low = mid
    return t + high, {ys}


def _car_switching_loop(
    derivs, obstacles, residual, tangent, after, mode_derivs,
    X0, {scheme_args}, p, q, sw, band, exits, c, robot, tp,
    final, stop, status, clearance, reactive, path_error, decreasing, switches, dwell, in_mode2, track,
{counts}):
    m = c.shape[0]
    for i in range(X0.shape[0]):
        {s}, t = {load}, t0
        previous = np.empty(m)
        current = np.empty(m)
        tr = np.empty(TRACKED)
        error, dist, {u} = after({x}, t, q, tp[2], previous)
        _begin_figures(c, clearance, reactive, i, previous)
        mode = in_band(previous, band)
        _track_start(dist, {u}, t, tp, mode >= 0 or _inside(previous), tr)
{head}
            if fl != 0 or norm <= 1e-6 or turn * step > 0.5:
                code = 4 if fl & 6 and not fl & 1 else 1
                break
            new_error, dist, {u} = after({yx}, t + step, q, tp[2], current)
            if mode < 0:
                target = band_entered(previous, current, band)
                target = target if target >= 0 else -2
            else:
                target = -1 if in_exit({yx}, current[mode], mode, exits) else -2
                frac = _exit_on_chord({x}, {yx}, mode, exits) if target == -2 else -1.0
                if frac > 0.0:  # through a ball within the step: its end in the ball, if it is
                    {zs}, bad, _nz, _tz = {car_mode_step}(
                        derivs, mode_derivs, {s}, t, frac * step, p, q, sw, robot, mode
                    )
                    obstacles({zx}, t + frac * step, q, current)
                    if bad == 0 and in_exit({zx}, current[mode], mode, exits):
                        target, step, {ys} = -1, frac * step, {zs}
                    else:
                        obstacles({yx}, t + step, q, current)
            t_next = t + step
            if target != -2:
                t_next, {ys} = _car_event(
                    derivs, obstacles, mode_derivs, {s}, t, step, p, q, sw, robot, mode, band, exits,
                    previous, 0, 0, c,
                )
                obstacles({yx}, t_next, q, current)
            if mode >= 0:
                two += t_next - t
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, t_next - t)
            if entered >= 0:
                code = 2
                t_next, {ys} = _car_event(
                    derivs, obstacles, mode_derivs, {s}, t, t_next - t, p, q, sw, robot, mode, band,
                    exits, previous, 1, entered, c,
                )
            moved = target != -2 or entered >= 0  # the step ends at an event, not where ``after`` looked
            if moved:
                new_error = residual({yx}, t_next, q)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            passing = (mode >= 0 and target != -1) or target >= 0 or _inside(current)
            if moved:
                _track_step(tangent, {x}, {yx}, t_next, q, tp, passing, tr)
            else:
                _track_seen({x}, {yx}, dist, {u}, t_next, tp, passing, tr)
            {s}, t, error = {ys}, t_next, new_error
            previous[:] = current
            if code == 2:
                break
            if target != -2:
                if last >= 0.0:
                    shortest = min(shortest, t - last)
                count, last, mode = count + 1, t, target
        {store}
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        switches[i], dwell[i], in_mode2[i] = count, shortest, two
        _track_end(t, tr, track, i){finish}
'''


def _rate_mode_source(n: int) -> str:
    """``_rate_mode(x0, …, th, t, p, q, sw, robot, mode)``: the car's derivative in ``mode`` (−1: ``_rate``
    on χ_c; j ≥ 0: the law on χ_Rδ of obstacle j and its Jacobian, ∂χ_Rδ/∂t = 0)."""
    law, commands, rates, count = _LAWS[n]
    state, x = joined([*numbered("x", n), "th"]), joined(numbered("x", n))
    outputs = joined(numbered("r", n) + numbered_matrix("a", n))
    robot = joined([f"robot[{k}]" for k in range(count)])
    zeros = joined(["0.0"] * n)
    velocity = "robot[0] * math.cos(th), robot[0] * math.sin(th)"
    return (
        f"\n\n{INLINE_JIT}\ndef _rate_mode(derivs, mode_derivs, {state}, t, p, q, sw, robot, mode):\n"
        "    if mode < 0:\n"
        f"        return _rate(derivs, {state}, t, p, robot)\n"
        f"    {outputs} = mode_derivs(mode, {x}, t, q, sw)\n"
        f"    {commands} = {law}({outputs}, {zeros}, th, {robot})\n"
        f"    return {velocity}, {rates}, 0, math.sqrt(r0 * r0 + r1 * r1)\n"
    )


def _switching_car_source(n: int, method: str = "rk4") -> str:
    """The batch loop of the car on a switching field in ℝⁿ: ``_car_switching_loop``."""
    if method == "rk4":
        call = "_rate_mode(derivs, mode_derivs, {state}, {t}, p, q, sw, robot, mode)"
        functions = "derivs, mode_derivs"
        step = _rk4_car_source(n, "_rk4_car_mode", call, functions, ", q, sw, robot, mode")
    else:
        step = "\n\n" + _dop853_car_source(n, True)
    loop = _SWITCHING_CAR_LOOP.format(**_car_names(n), **_car_pieces(n, method, True))
    return _rate_mode_source(n) + step + "\n" + loop


def _laws_hash() -> str:
    """A hash of the source of :mod:`gvfield.simulation.laws`, written into the generated modules' text:
    numba's cache does not track imports, so a module that imports a law must change when the laws do."""
    return structure_hash(inspect.getsource(laws))


def car_loop_source(n: int, switching: bool = False, method: str = "rk4") -> str:
    """The source of the car loop module in ℝⁿ (every structure's; the unicycle in ℝ², the 3D Dubins car in
    ℝ³): :func:`~gvfield.batch.loops.loop_source` and the car's loop ``_car_loop``, or with ``switching``
    the automaton (:func:`~gvfield.batch.switching.switching_source`) and ``_car_switching_loop``, after
    the imports of the car's law (:mod:`gvfield.simulation.laws`, whose hash the header carries), for the
    scheme ``method``."""
    what = " (switching)" if switching else ""
    what += "" if method == "rk4" else f" ({method})"
    header = (
        f"# Generated by gvfield.batch.cars{what}: the car loops in R^{n}; do not edit. Laws {_laws_hash()}."
    )
    pieces = [loop_source(n, method)]
    if switching:
        pieces += [switching_source(n, method), _switching_car_source(n, method)]
    return module_source([*pieces, _car_source(n, method)], [laws], header)


@functools.cache
def car_loop_module(n: int, switching: bool = False, method: str = "rk4") -> ModuleType:
    """The module of :func:`car_loop_source` (imported; nothing compiled)."""
    return load_module(car_loop_source(n, switching, method))


#: The structure's functions the car loops take, in order (``_car_switching_loop``: :data:`SWITCHING_CAR`).
CAR_FUNCTIONS = ("point_derivatives", "obstacle_values", "step_values")
SWITCHING_CAR = (
    "point_derivatives", "obstacle_values", "path_residual", "path_tangent", "step_values",
    "perturbed_derivatives",
)  # fmt: skip
#: The types of the arguments after the starts: t0, h, steps, p, q, c, robot, tp (the switching loop:
#: t0, h, steps, p, q, sw, band, exits, c, robot, tp); with DOP853 t0, t_end, tol for t0, h, steps.
_CAR_ARGS = (FLOAT, FLOAT, INT, VECTOR, VECTOR, VECTOR, VECTOR, VECTOR)
_SWITCHING_ARGS = (FLOAT, FLOAT, INT, VECTOR, VECTOR, MATRIX, MATRIX, MATRIX, VECTOR, VECTOR, VECTOR)
_ADAPTIVE = (FLOAT, FLOAT, VECTOR)


@functools.cache
def car_loop(n: int, switching: bool = False, method: str = "rk4") -> Any:
    """``_car_loop(derivs, obstacles, after, X0, t0, h, steps, p, q, c, robot, tp, final,
    stop, status, clearance, reactive, path_error, decreasing, track)`` in ℝⁿ, or with ``switching``
    ``_car_switching_loop(derivs, obstacles, residual, tangent, after, mode_derivs, X0, t0, h, steps, p,
    q, sw, band, exits, c, robot, tp, <the outputs of the switching loop>)``: compiled once (cached); with
    ``method="dop853"`` ``t0, t_end, tol`` for ``t0, h, steps`` and the output ``counts`` last."""
    module, counts = car_loop_module(n, switching, method), dop853.counts_type(method)
    if switching:
        args = dop853.scheme_types(method, _SWITCHING_ARGS, (*_ADAPTIVE, *_SWITCHING_ARGS[3:]))
        functions = structure_functions(n, SWITCHING_CAR)
        signature = (*functions, MATRIX, *args, *SWITCHING_OUTPUT_TYPES, *counts)
        return compiled_loop(module, "_car_switching_loop", signature)
    args = dop853.scheme_types(method, _CAR_ARGS, (*_ADAPTIVE, *_CAR_ARGS[3:]))
    signature = (*structure_functions(n, CAR_FUNCTIONS), MATRIX, *args, *OUTPUT_TYPES, *counts)
    return compiled_loop(module, "_car_loop", signature)


def switching_car_module(system: Any, method: str = "rk4") -> tuple[BatchKernels, np.ndarray, np.ndarray]:
    """The :class:`~gvfield.batch.loops.BatchKernels` of cars on a switching field (the loop
    ``_car_switching_loop``: the unicycle in ℝ², the 3D Dubins car in ℝ³), its ``q`` and ``sw``."""
    source, q, sw = switching_module_source(system)
    values, n = load_module(source), system.dim
    owners = {"point_derivatives": system.composite.compiled.point_derivatives, **vars(values)}
    functions = bind(n, owners, SWITCHING_CAR)
    loops, loop = car_loop_module(n, True, method), car_loop(n, True, method)
    return BatchKernels(values, loops, loop, functions), q, sw


def car_module(field: Any, compiled: Any = None, method: str = "rk4") -> tuple[BatchKernels, np.ndarray]:
    """The :class:`~gvfield.batch.loops.BatchKernels` of the car on a composite field — or on the kernels
    ``compiled`` of a baseline wrapping it (their ``point_derivatives``) — and its ``q``: the unicycle on a
    planar field, the 3D Dubins car in ℝ³ (the loop ``_car_loop``)."""
    compiled = field.compiled if compiled is None else compiled
    values, q = values_module(field)
    owners = {"point_derivatives": compiled.point_derivatives, **vars(values)}
    functions = bind(field.dim, owners, CAR_FUNCTIONS)
    loops, loop = car_loop_module(field.dim, False, method), car_loop(field.dim, False, method)
    return BatchKernels(values, loops, loop, functions), q

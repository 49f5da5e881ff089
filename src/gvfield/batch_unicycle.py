"""The batch kernels of the cars on a composite field: the unicycle (the paper's 2D Dubins car) and the 3D
Dubins car.

State (x, y, θ) of :class:`~gvfield.robots.Unicycle`: ẋ = s cos θ, ẏ = s sin θ, θ̇ = u_θ; state
(x, y, z, θ) of :class:`~gvfield.robots.Dubins3D`: the same and ż = u_z. The commands are the compiled
laws of :class:`~gvfield.controller.Controller` (``_turn_rate``, ``_dubins3d_commands``), from one
compiled call giving χ_c, its exact Jacobian and ∂χ_c/∂t; the loop is generated for the dimension, as
the single integrator's (:mod:`gvfield.batch`). Classical RK4 at a fixed step; a step entering a closed
repulsive area is located by bisection inside it. A constant-speed car cannot follow the field where
its horizontal part (χ_x, χ_y) vanishes (its desired heading is undefined there, and θ̇_d grows like
1/‖(χ_x, χ_y)‖): a trajectory where ‖(χ_x, χ_y)‖ falls to 1e-6, or whose turn rate exceeds 0.5 rad per
step, ends with ``reached_singular_set``, as in :func:`~gvfield.simulate.simulate`. Unicycles on a
(planar) switching field: ``switching_unicycle_module``.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from .batch import _INLINE, _loop_source, _rk4_combine, _rk4_stages, _row_load, _row_store, _value_functions
from .codegen import structure_hash
from .compile import _library_source, _load, _matrix, _names, _tuple

__all__ = ["car_module", "switching_unicycle_module"]

_CAR_LOOP = '''

@numba.njit(cache=True, error_model="numpy")
def _car_entry({s}, t, h, p, robot, q, j, c):
    """Bisection on τ in (0, h] for φ_j(RK4 step of length τ) = c_j: the entry time and state."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    {ys} = {s}
    for _ in range(60):
        mid = 0.5 * (low + high)
        {zs}, fl, nm, turn = _rk4_car({s}, t, mid, p, robot)
        obstacle_values({zx}, t + mid, q, values)
        if values[j] <= c[j]:
            high, {ys} = mid, {zs}
        else:
            low = mid
    return t + high, {ys}


def _car_loop(
    X0, t0, h, steps, p, q, c, robot, final, stop, status, clearance, reactive, path_error, decreasing
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        {s}, t = {load}, t0
        previous = np.empty(m)
        current = np.empty(m)
        error = _begin({x}, t, q, c, clearance, reactive, i, previous)
        code, monotone = 0, True
        for _ in range(steps):
            {ys}, fl, norm, turn = _rk4_car({s}, t, h, p, robot)
            if fl != 0 or norm <= 1e-6 or turn * h > 0.5:
                # undefined, or a heading rate no step resolves (the field nearly vanishes), or diverged
                code = 4 if fl & 6 and not fl & 1 else 1
                break
            obstacle_values({yx}, t + h, q, current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            new_error = path_residual({yx}, t + h, q)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, {s} = _car_entry({s}, t, h, p, robot, q, entered, c)
                break
            {s}, t, error = {ys}, t + h, new_error
            previous[:] = current
        {store}
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone


car_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_car_loop)
'''

#: Per dimension: the compiled law of :mod:`gvfield.controller`, what it returns, the rates it gives
#: after the horizontal velocity (the state is (x0, …, x{n-1}, θ)), and the entries of ``robot`` it reads.
_LAWS = {2: ("_turn_rate", "u", "u", 3), 3: ("_dubins3d_commands", "u, w", "w, u", 4)}


def _rate_source(n: int) -> str:
    """``_rate(x0, …, x{n-1}, th, t, p, robot) -> (ẋ0, …, θ̇, flags, ‖(χ_x, χ_y)‖)``: the car's derivative."""
    law, commands, rates, count = _LAWS[n]
    x = _tuple(_names("x", n))
    outputs = _tuple(_names("r", n) + _matrix("a", n) + _names("d", n))
    robot = _tuple([f"robot[{k}]" for k in range(count)])
    velocity = "robot[0] * math.cos(th), robot[0] * math.sin(th)"  # s(cos θ, sin θ)
    return (
        f"\n\n{_INLINE}\ndef _rate({x}, th, t, p, robot):\n"
        f"    {outputs}, fl = point_derivatives({x}, t, p)\n"
        f"    {commands} = {law}({outputs}, th, {robot})\n"
        f"    return {velocity}, {rates}, fl, math.sqrt(r0 * r0 + r1 * r1)\n"
    )


def _rk4_car_source(n: int) -> str:
    """``_rk4_car(x0, …, th, t, h, p, robot) -> (y…, flags, min ‖(χ_x, χ_y)‖, max |θ̇|)``: one RK4 step."""
    state = [*_names("x", n), "th"]
    lines = [
        "",
        "",
        '@numba.njit(cache=True, error_model="numpy")',
        f"def _rk4_car({_tuple(state)}, t, h, p, robot):",
    ]
    lines += _rk4_stages(state, "_rate({state}, {t}, p, robot)", "f{k}, n{k}")
    lines += _rk4_combine(state)
    lines.append(f"    turn = max(abs(a{n}), abs(b{n}), abs(c{n}), abs(d{n}))")
    lines.append(f"    return {_tuple(_names('y', n + 1))}, f1 | f2 | f3 | f4, min(n1, n2, n3, n4), turn")
    return "\n".join(lines) + "\n"


def _car_source(n: int) -> str:
    """The batch loop of the car on a field in ℝⁿ (state (x0, …, x{n-1}, θ)): ``car_parallel``."""
    state = [*_names("x", n), "th"]
    names = {
        "s": _tuple(state), "x": _tuple(state[:n]), "ys": _tuple(_names("y", n + 1)),
        "yx": _tuple(_names("y", n)), "zs": _tuple(_names("z", n + 1)), "zx": _tuple(_names("z", n)),
        "load": _row_load("X0", n + 1), "store": _row_store("final", state),
    }  # fmt: skip
    return _rate_source(n) + _rk4_car_source(n) + _CAR_LOOP.format(**names)


_SWITCHING_CAR_LOOP = '''
@numba.njit(inline="always", cache=True, error_model="numpy")
def _rate_mode(x0, x1, th, t, p, q, sw, robot, mode):
    if mode < 0:
        return _rate(x0, x1, th, t, p, robot)
    r0, r1, a00, a01, a10, a11 = perturbed_derivatives(mode, x0, x1, t, q, sw)
    u = _turn_rate(r0, r1, a00, a01, a10, a11, 0.0, 0.0, th, robot[0], robot[1], robot[2])
    return robot[0] * math.cos(th), robot[0] * math.sin(th), u, 0, math.sqrt(r0 * r0 + r1 * r1)


@numba.njit(cache=True, error_model="numpy")
def _rk4_car_mode(x0, x1, th, t, h, p, q, sw, robot, mode):
    a0, a1, a2, f1, n1 = _rate_mode(x0, x1, th, t, p, q, sw, robot, mode)
    b0, b1, b2, f2, n2 = _rate_mode(
        x0 + 0.5 * h * a0, x1 + 0.5 * h * a1, th + 0.5 * h * a2, t + 0.5 * h, p, q, sw, robot, mode
    )
    c0, c1, c2, f3, n3 = _rate_mode(
        x0 + 0.5 * h * b0, x1 + 0.5 * h * b1, th + 0.5 * h * b2, t + 0.5 * h, p, q, sw, robot, mode
    )
    d0, d1, d2, f4, n4 = _rate_mode(x0 + h * c0, x1 + h * c1, th + h * c2, t + h, p, q, sw, robot, mode)
    y0 = x0 + h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
    y1 = x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
    y2 = th + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    turn = max(abs(a2), abs(b2), abs(c2), abs(d2))
    return y0, y1, y2, f1 | f2 | f3 | f4, min(n1, n2, n3, n4), turn


@numba.njit(cache=True, error_model="numpy")
def _car_event(x0, x1, th, t, h, p, q, sw, robot, mode, band, exits, start, kind, j, c):
    """Bisection for the first τ in (0, h]: kind 0 the mode's guard holds, kind 1 φ_j ≤ c_j."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    y0, y1, y2 = x0, x1, th
    for _ in range(60):
        mid = 0.5 * (low + high)
        z0, z1, z2, fl, nm, turn = _rk4_car_mode(x0, x1, th, t, mid, p, q, sw, robot, mode)
        obstacle_values(z0, z1, t + mid, q, values)
        if kind == 1:
            hit = values[j] <= c[j]
        elif mode < 0:
            hit = _entered(start, values, band) >= 0
        else:
            hit = _in_exit(z0, z1, values[mode], mode, exits)
        if hit:
            high, y0, y1, y2 = mid, z0, z1, z2
        else:
            low = mid
    return t + high, y0, y1, y2


def _car_switching_loop(
    X0, t0, h, steps, p, q, sw, band, exits, c, robot,
    final, stop, status, clearance, reactive, path_error, decreasing, switches, dwell, in_mode2,
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        x0, x1, th, t = X0[i, 0], X0[i, 1], X0[i, 2], t0
        previous = np.empty(m)
        current = np.empty(m)
        error = _begin(x0, x1, t, q, c, clearance, reactive, i, previous)
        mode = _in_band(previous, band)
        code, monotone = 0, True
        count, last, shortest, two = 0, -1.0, np.inf, 0.0
        t_end = t0 + steps * h
        while t < t_end - 1e-12 * max(1.0, t_end):
            step = min(h, t_end - t)
            y0, y1, y2, fl, norm, turn = _rk4_car_mode(x0, x1, th, t, step, p, q, sw, robot, mode)
            if fl != 0 or norm <= 1e-6 or turn * step > 0.5:
                code = 4 if fl & 6 and not fl & 1 else 1
                break
            obstacle_values(y0, y1, t + step, q, current)
            if mode < 0:
                target = _entered(previous, current, band)
                target = target if target >= 0 else -2
            else:
                target = -1 if _in_exit(y0, y1, current[mode], mode, exits) else -2
            t_next = t + step
            if target != -2:
                t_next, y0, y1, y2 = _car_event(
                    x0, x1, th, t, step, p, q, sw, robot, mode, band, exits, previous, 0, 0, c
                )
                obstacle_values(y0, y1, t_next, q, current)
            if mode >= 0:
                two += t_next - t
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, t_next - t)
            if entered >= 0:
                code = 2
                t_next, y0, y1, y2 = _car_event(
                    x0, x1, th, t, t_next - t, p, q, sw, robot, mode, band, exits, previous, 1, entered, c
                )
            new_error = path_residual(y0, y1, t_next, q)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            x0, x1, th, t, error = y0, y1, y2, t_next, new_error
            previous[:] = current
            if code == 2:
                break
            if target != -2:
                if last >= 0.0:
                    shortest = min(shortest, t - last)
                count, last, mode = count + 1, t, target
        final[i, 0], final[i, 1], final[i, 2] = x0, x1, th
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        switches[i], dwell[i], in_mode2[i] = count, shortest, two


car_switching_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_car_switching_loop)
'''


def _laws_hash() -> str:
    """A hash of the compiled laws of :mod:`gvfield.controller` (numba's cache does not track imports)."""
    from . import controller

    laws = [value.py_func for value in vars(controller).values() if hasattr(value, "py_func")]
    return structure_hash("".join(inspect.getsource(law) for law in laws))


def _car_header(composite: Any, imports: str = "") -> str:
    """The generated module's imports: the field's point functions (and ``imports``) and the car's law."""
    kernels = composite.compiled.module.__name__
    return (
        f"# Generated by gvfield.batch_unicycle: do not edit. Laws {_laws_hash()}.\nimport numpy as np\n"
        f"from {kernels} import point_field, point_derivatives{imports}\n"
        f"from gvfield.controller import {_LAWS[composite.dim][0]}\n"
        f"NOBS = {len(composite.obstacles)}\n"
    )


def switching_unicycle_module(system: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The compiled batch module of unicycles on a switching field, its ``q`` and ``sw`` parameters."""
    from .batch_switching import _SWITCHING_LOOP, _perturbed_function, check_planar

    check_planar(system)
    composite = system.composite
    values, q = _value_functions(composite)
    perturbed, sw = _perturbed_function(system)
    body = (
        values + "\n" + perturbed + _loop_source(2) + _SWITCHING_LOOP + _car_source(2) + _SWITCHING_CAR_LOOP
    )
    header = _car_header(composite, ", gvf_jac_2_1, normalize_jac_2")
    return _load(header + _library_source() + "\n\n" + body), q, sw


def car_module(field: Any) -> tuple[Any, np.ndarray]:
    """The compiled module of the car batch kernel (``car_parallel``) of a composite field, and its ``q``:
    the unicycle on a planar field, the 3D Dubins car on a field in ℝ³."""
    values, q = _value_functions(field)
    body = values + _loop_source(field.dim) + _car_source(field.dim)
    return _load(_car_header(field) + _library_source() + "\n\n" + body), q

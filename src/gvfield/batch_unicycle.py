"""The batch kernel of unicycles (the paper's 2D Dubins car) on a composite field.

State (x, y, θ), ẋ = s cos θ, ẏ = s sin θ, θ̇ = u_θ with the heading law of
:class:`~gvfield.robots.Unicycle` (the same compiled function as :class:`~gvfield.controller.Controller`),
from one compiled call giving χ_c, its exact Jacobian and ∂χ_c/∂t. Classical RK4 at a fixed step; a step
entering a closed repulsive area is located by bisection inside it. A constant-speed robot cannot follow
the field through a zero of it (its desired heading is undefined there, and θ̇_d grows like 1/|χ_c|): a
trajectory where |χ_c| falls to 1e-6, or whose turn rate exceeds 0.5 rad per step, ends with
``reached_singular_set``, as in :func:`~gvfield.simulate.simulate`.
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np

from .batch import _LOOP, _value_functions
from .codegen import structure_hash
from .compile import _library_source, _load
from .controller import _turn_rate

__all__ = ["switching_unicycle_module", "unicycle_module"]

_UNICYCLE_LOOP = '''
@numba.njit(inline="always", cache=True, error_model="numpy")
def _rate(x0, x1, th, t, p, robot):
    r0, r1, a00, a01, a10, a11, d0, d1, fl = point_derivatives(x0, x1, t, p)
    u = _turn_rate(r0, r1, a00, a01, a10, a11, d0, d1, th, robot[0], robot[1], robot[2])
    return robot[0] * math.cos(th), robot[0] * math.sin(th), u, fl, math.sqrt(r0 * r0 + r1 * r1)


@numba.njit(cache=True, error_model="numpy")
def _rk4_car(x0, x1, th, t, h, p, robot):
    a0, a1, a2, f1, n1 = _rate(x0, x1, th, t, p, robot)
    b0, b1, b2, f2, n2 = _rate(x0 + 0.5 * h * a0, x1 + 0.5 * h * a1, th + 0.5 * h * a2, t + 0.5 * h, p, robot)
    c0, c1, c2, f3, n3 = _rate(x0 + 0.5 * h * b0, x1 + 0.5 * h * b1, th + 0.5 * h * b2, t + 0.5 * h, p, robot)
    d0, d1, d2, f4, n4 = _rate(x0 + h * c0, x1 + h * c1, th + h * c2, t + h, p, robot)
    y0 = x0 + h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
    y1 = x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
    y2 = th + h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    turn = max(abs(a2), abs(b2), abs(c2), abs(d2))
    return y0, y1, y2, f1 | f2 | f3 | f4, min(n1, n2, n3, n4), turn


@numba.njit(cache=True, error_model="numpy")
def _car_entry(x0, x1, th, t, h, p, robot, q, j, c):
    """Bisection on τ in (0, h] for φ_j(RK4 step of length τ) = c_j: the entry time and state."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    y0, y1, y2 = x0, x1, th
    for _ in range(60):
        mid = 0.5 * (low + high)
        z0, z1, z2, fl, nm, turn = _rk4_car(x0, x1, th, t, mid, p, robot)
        obstacle_values(z0, z1, t + mid, q, values)
        if values[j] <= c[j]:
            high, y0, y1, y2 = mid, z0, z1, z2
        else:
            low = mid
    return t + high, y0, y1, y2


def _car_loop(
    X0, t0, h, steps, p, q, c, robot, final, stop, status, clearance, reactive, path_error, decreasing
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        x0, x1, th, t = X0[i, 0], X0[i, 1], X0[i, 2], t0
        previous = np.empty(m)
        current = np.empty(m)
        error = _begin(x0, x1, t, q, c, clearance, reactive, i, previous)
        code, monotone = 0, True
        for _ in range(steps):
            y0, y1, y2, fl, norm, turn = _rk4_car(x0, x1, th, t, h, p, robot)
            if fl != 0 or norm <= 1e-6 or turn * h > 0.5:
                # undefined, or a heading rate no step resolves (the field nearly vanishes), or diverged
                code = 4 if fl & 6 and not fl & 1 else 1
                break
            obstacle_values(y0, y1, t + h, q, current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            new_error = abs(path_value(y0, y1, t + h, q))
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, x0, x1, th = _car_entry(x0, x1, th, t, h, p, robot, q, entered, c)
                break
            x0, x1, th, t, error = y0, y1, y2, t + h, new_error
            previous[:] = current
        final[i, 0], final[i, 1], final[i, 2] = x0, x1, th
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone


car_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_car_loop)
'''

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
            new_error = abs(path_value(y0, y1, t_next, q))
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


def switching_unicycle_module(system: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The compiled batch module of unicycles on a switching field, its ``q`` and ``sw`` parameters."""
    from .batch_switching import _SWITCHING_LOOP, _perturbed_function

    composite = system.composite
    values, q = _value_functions(composite)
    perturbed, sw = _perturbed_function(system)
    law = structure_hash(inspect.getsource(_turn_rate.py_func))
    header = (
        f"# Generated by gvfield.batch_unicycle: do not edit. Heading law {law}.\nimport numpy as np\n"
        f"from {composite.compiled.module.__name__} import point_field, point_derivatives\n"
        f"from {composite.compiled.module.__name__} import gvf_jac_2_1, normalize_jac_2\n"
        "from gvfield.controller import _turn_rate\n"
        f"NOBS = {len(composite.obstacles)}\n"
    )
    body = values + "\n" + perturbed + _LOOP + _SWITCHING_LOOP + _UNICYCLE_LOOP + _SWITCHING_CAR_LOOP
    return _load(header + _library_source() + "\n\n" + body), q, sw


def unicycle_module(field: Any) -> tuple[Any, np.ndarray]:
    """The compiled module of the unicycle batch kernel of a composite field, and its ``q``."""
    values, q = _value_functions(field)
    law = structure_hash(inspect.getsource(_turn_rate.py_func))  # numba's cache does not track imports
    header = (
        f"# Generated by gvfield.batch_unicycle: do not edit. Heading law {law}.\nimport numpy as np\n"
        f"from {field.compiled.module.__name__} import point_field, point_derivatives\n"
        "from gvfield.controller import _turn_rate\n"
        f"NOBS = {len(field.obstacles)}\n"
    )
    return _load(header + _library_source() + "\n\n" + values + _LOOP + _UNICYCLE_LOOP), q

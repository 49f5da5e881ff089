"""The batch kernel of a switching field (eq. ``eqswitch``): RK4 per start, switches located in the step.

Same scheme as :mod:`gvfield.batch`, with the automaton of :class:`~gvfield.switching.SwitchingField`:

- σ = 1 → 2 (obstacle i) when the state enters the band E^ε_i = {|φᵢ − l₂cᵢ/(l₁+l₂)| ≤ εᵢ}; a step over
  which φᵢ − l₂cᵢ/(l₁+l₂) changes sign jumped over the band and counts as entering it;
- σ = 2 → 1 when φᵢ ≥ 0 and the state lies in one of the ε_o balls of J_int^o of obstacle i.

The time of a switch is located by bisection inside the step (re-integrating the partial step), and
the integration goes on from the located state in the new mode. In mode 2 the field is the perturbed
reactive field χ_Rδ = γᵢE∇φᵢ − k_δ(φᵢ − δᵢ)∇φᵢ of the active obstacle (normalized if the switching
field is).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .batch import _loop_source, _value_functions
from .compile import _library_source, _load
from .errors import ParameterError

__all__ = ["check_planar", "switching_module"]

_SWITCHING_LOOP = '''
@numba.njit(inline="always", cache=True, error_model="numpy")
def _rk4_mode(x0, x1, t, h, p, q, sw, mode):
    if mode < 0:
        return _rk4(x0, x1, t, h, p)
    a0, a1 = perturbed(mode, x0, x1, t, q, sw)
    b0, b1 = perturbed(mode, x0 + 0.5 * h * a0, x1 + 0.5 * h * a1, t + 0.5 * h, q, sw)
    c0, c1 = perturbed(mode, x0 + 0.5 * h * b0, x1 + 0.5 * h * b1, t + 0.5 * h, q, sw)
    d0, d1 = perturbed(mode, x0 + h * c0, x1 + h * c1, t + h, q, sw)
    y0 = x0 + h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
    y1 = x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
    bad = 0 if (y0 - y0) + (y1 - y1) == 0.0 else 2  # FLAG_NONFINITE
    return y0, y1, bad, math.sqrt(a0 * a0 + a1 * a1)


@numba.njit(cache=True, error_model="numpy")
def _in_band(values, band):
    """The first enabled obstacle whose band holds the point, or -1."""
    for j in range(band.shape[0]):
        if band[j, 2] > 0.0 and abs(values[j] - band[j, 0]) <= band[j, 1]:
            return j
    return -1


@numba.njit(cache=True, error_model="numpy")
def _entered(previous, current, band):
    """Obstacle whose band the step entered (or jumped over), or -1."""
    for j in range(band.shape[0]):
        if band[j, 2] > 0.0:
            a, b = previous[j] - band[j, 0], current[j] - band[j, 0]
            if abs(b) <= band[j, 1] or a * b < 0.0:
                return j
    return -1


@numba.njit(cache=True, error_model="numpy")
def _in_exit(x0, x1, value, j, exits):
    """φ_j ≥ 0 and the point lies in one of obstacle j's ε_o balls."""
    if value < 0.0:
        return False
    for k in range(exits.shape[0]):
        if exits[k, 0] == j and (x0 - exits[k, 1]) ** 2 + (x1 - exits[k, 2]) ** 2 <= exits[k, 3] ** 2:
            return True
    return False


@numba.njit(cache=True, error_model="numpy")
def _event_point(x0, x1, t, h, p, q, sw, mode, band, exits, start_values, kind, j, c):
    """Bisection for the first τ in (0, h]: kind 0 the guard of ``mode`` holds, kind 1 φ_j ≤ c_j."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    y0, y1 = x0, x1
    for _ in range(60):
        mid = 0.5 * (low + high)
        z0, z1, bad, speed = _rk4_mode(x0, x1, t, mid, p, q, sw, mode)
        obstacle_values(z0, z1, t + mid, q, values)
        if kind == 1:
            hit = values[j] <= c[j]
        elif mode < 0:
            hit = _entered(start_values, values, band) >= 0
        else:
            hit = _in_exit(z0, z1, values[mode], mode, exits)
        if hit:
            high, y0, y1 = mid, z0, z1
        else:
            low = mid
    return t + high, y0, y1


def _switching_loop(
    X0, t0, h, steps, p, q, sw, band, exits, c, stall_speed, stall_steps,
    final, stop, status, clearance, reactive, path_error, decreasing, switches, dwell, in_mode2,
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        x0, x1, t = X0[i, 0], X0[i, 1], t0
        previous = np.empty(m)
        current = np.empty(m)
        error = _begin(x0, x1, t, q, c, clearance, reactive, i, previous)
        mode = _in_band(previous, band)
        code, still, monotone = 0, 0, True
        count, last, shortest, two = 0, -1.0, np.inf, 0.0
        t_end = t0 + steps * h
        while t < t_end - 1e-12 * max(1.0, t_end):
            step = min(h, t_end - t)  # the last step ends at t_end (a switch shortens its step)
            y0, y1, fl, speed = _rk4_mode(x0, x1, t, step, p, q, sw, mode)
            if fl != 0:
                code = 1 if fl & 1 else 4  # singular point, or a non-finite state: diverged
                break
            obstacle_values(y0, y1, t + step, q, current)
            if mode < 0:
                target = _entered(previous, current, band)
                target = target if target >= 0 else -2
            else:
                target = -1 if _in_exit(y0, y1, current[mode], mode, exits) else -2
            t_next = t + step
            if target != -2:
                t_next, y0, y1 = _event_point(x0, x1, t, step, p, q, sw, mode, band, exits, previous, 0, 0, c)
                obstacle_values(y0, y1, t_next, q, current)
            if mode >= 0:
                two += t_next - t
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, t_next - t)
            if entered >= 0:
                code = 2
                t_next, y0, y1 = _event_point(
                    x0, x1, t, t_next - t, p, q, sw, mode, band, exits, previous, 1, entered, c
                )
            new_error = path_residual(y0, y1, t_next, q)
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            x0, x1, t, error = y0, y1, t_next, new_error
            previous[:] = current
            if code == 2:
                break
            if target != -2:
                if last >= 0.0:
                    shortest = min(shortest, t - last)
                count, last, mode = count + 1, t, target
            still = still + 1 if speed < stall_speed else 0
            if still >= stall_steps:
                code = 3
                break
        final[i, 0], final[i, 1] = x0, x1
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone
        switches[i], dwell[i], in_mode2[i] = count, shortest, two


switching_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_switching_loop)
'''


def _perturbed_function(system: Any) -> tuple[str, np.ndarray]:
    """Generated ``perturbed(j, x0, x1, t, q, sw)`` → χ_Rδ of obstacle j, and ``sw`` = [γ, k_δ, δ] rows."""
    composite = system.composite
    parts = [surface.kernel_part() for surface in composite.path_field.surfaces]
    parts += [o.reactive.kernel_part() for o in composite.obstacles]
    offsets = np.cumsum([0] + [len(part.params) for part in parts])
    lines = ["@_jit", "def perturbed(j, x0, x1, t, q, sw):"]
    for j, part in enumerate(parts[1:]):
        lines.append(f"    {'if' if j == 0 else 'elif'} j == {j}:")
        lines.append(f"        f, g0, g1 = {part.name}_g(x0, x1, t, q, {offsets[j + 1]})")
    lines += ["    else:", "        f, g0, g1 = 0.0, 0.0, 0.0"]
    lines += [
        "    u = sw[j, 1] * (f - sw[j, 2])",
        "    v0, v1 = -sw[j, 0] * g1 - u * g0, sw[j, 0] * g0 - u * g1",
    ]
    if system.normalized:
        lines += ["    n = math.sqrt(v0 * v0 + v1 * v1)", "    return v0 / n, v1 / n"]
    else:
        lines.append("    return v0, v1")
    lines += ["", *_perturbed_derivatives(parts, offsets, system.normalized)]
    rows = [
        (o.direction, s.k_delta, s.delta) for o, s in zip(composite.obstacles, system.switching, strict=True)
    ]
    return "\n".join(lines) + "\n", np.array(rows, dtype=float).reshape(-1, 3)


def _perturbed_derivatives(parts: list, offsets: np.ndarray, normalized: bool) -> list[str]:
    """``perturbed_derivatives(j, x0, x1, t, q, sw)`` → (χ_Rδ, ∂χ_Rδ/∂ξ row-major) of obstacle j.

    ∂χ_Rδ/∂ξ = γ E H − k_δ (∇φ∇φᵀ + (φ − δ) H), through the kernel module's ``gvf_jac_2_1`` (and
    ``normalize_jac_2`` for a normalized field): the obstacles are static, so ∂χ_Rδ/∂t = 0.
    """
    lines = ["@_jit", "def perturbed_derivatives(j, x0, x1, t, q, sw):"]
    for j, part in enumerate(parts[1:]):
        lines.append(f"    {'if' if j == 0 else 'elif'} j == {j}:")
        lines.append(f"        f, g0, g1, h00, h01, h11 = {part.name}_h(x0, x1, t, q, {offsets[j + 1]})")
    lines += ["    else:", "        f, g0, g1, h00, h01, h11 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0"]
    lines.append("    k, gam = sw[j, 1], sw[j, 0]")
    lines.append("    v0, v1, j00, j01, j10, j11 = gvf_jac_2_1(f - sw[j, 2], g0, g1, h00, h01, h11, k, gam)")
    if normalized:
        lines.append("    v0, v1, j00, j01, j10, j11, n = normalize_jac_2(v0, v1, j00, j01, j10, j11)")
    lines.append("    return v0, v1, j00, j01, j10, j11")
    return lines


def switching_arrays(system: Any) -> tuple[np.ndarray, np.ndarray]:
    """``band`` rows [level, ε, enabled] per obstacle and ``exits`` rows [obstacle, qx, qy, ε_o]."""
    band = np.array([(s.level, s.epsilon, float(s.enabled)) for s in system.switching], dtype=float)
    exits = [(s.index, *q, s.eps_o) for s in system.switching if s.enabled for q in s.exits]
    return band.reshape(-1, 3), np.array(exits, dtype=float).reshape(-1, 4)


def check_planar(system: Any) -> None:
    """Raise unless the switching field is planar: these kernels are written for ℝ²."""
    if system.dim != 2:
        rule = "a planar SwitchingField (the compiled switching kernels are 2D; simulate() runs it in ℝⁿ)"
        raise ParameterError("system", rule, f"a switching field in dimension {system.dim}")


def switching_module(system: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The compiled module of a switching field's batch kernel, its ``q`` and ``sw`` parameters."""
    check_planar(system)
    composite = system.composite
    values, q = _value_functions(composite)
    perturbed, sw = _perturbed_function(system)
    header = (
        "# Generated by gvfield.batch_switching: do not edit.\nimport numpy as np\n"
        f"from {composite.compiled.module.__name__} import point_field, gvf_jac_2_1, normalize_jac_2\n"
        f"NOBS = {len(composite.obstacles)}\n"
    )
    source = (
        header + _library_source() + "\n\n" + values + "\n" + perturbed + _loop_source(2) + _SWITCHING_LOOP
    )
    return _load(source), q, sw

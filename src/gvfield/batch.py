"""Many trajectories at once: a compiled, parallel fixed-step RK4 kernel (``simulate_batch``).

For a composite field, a second generated module sits beside the field's kernel module: it imports the
field's ``point_field``, adds the scalar functions of φ and of every φᵢ, and runs one ``prange`` loop
over the initial conditions, each integrated with the classical 4th-order Runge–Kutta method at a fixed
step. After every step the obstacles' functions are evaluated; a step over which φᵢ − cᵢ changes sign
downward entered the closed repulsive area of obstacle i, and the entry time is located by bisection
inside the step (re-integrating the partial step). Per trajectory the kernel keeps the figures of
:class:`~gvfield.metrics.Metrics` that do not need the whole path.

Statuses are those of :func:`~gvfield.simulate.simulate` — ``completed``, ``reached_singular_set``,
``entered_repulsive_area``, ``stalled`` — and ``diverged``: the fixed-step integration produced a
non-finite state (the step ``dt`` is too long for the field; reduce it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from . import _validate
from .compile import _library_source, _load
from .composite import CompositeField
from .errors import ParameterError
from .robots import SingleIntegrator, Unicycle

__all__ = ["BATCH_STATUSES", "BatchResult", "simulate_batch"]

BATCH_STATUSES = ("completed", "reached_singular_set", "entered_repulsive_area", "stalled", "diverged")

_LOOP = '''
@numba.njit(inline="always", cache=True, error_model="numpy")
def _rk4(x0, x1, t, h, p):
    a0, a1, f1 = point_field(x0, x1, t, p)
    b0, b1, f2 = point_field(x0 + 0.5 * h * a0, x1 + 0.5 * h * a1, t + 0.5 * h, p)
    c0, c1, f3 = point_field(x0 + 0.5 * h * b0, x1 + 0.5 * h * b1, t + 0.5 * h, p)
    d0, d1, f4 = point_field(x0 + h * c0, x1 + h * c1, t + h, p)
    y0 = x0 + h / 6.0 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
    y1 = x1 + h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
    return y0, y1, f1 | f2 | f3 | f4, math.sqrt(a0 * a0 + a1 * a1)


@numba.njit(cache=True, error_model="numpy")
def _entry(x0, x1, t, h, p, q, j, c):
    """Bisection on τ in (0, h] for φ_j(RK4 step of length τ) = c_j: the entry time and state."""
    values = np.empty(NOBS)
    low, high = 0.0, h
    y0, y1 = x0, x1
    for _ in range(60):
        mid = 0.5 * (low + high)
        z0, z1, fl, sp = _rk4(x0, x1, t, mid, p)
        obstacle_values(z0, z1, t + mid, q, values)
        if values[j] <= c[j]:
            high, y0, y1 = mid, z0, z1
        else:
            low = mid
    return t + high, y0, y1


@numba.njit(cache=True, error_model="numpy")
def _begin(x0, x1, t, q, c, clearance, reactive, i, previous):
    """φᵢ at the start into ``previous``, the row i of the figures initialized; returns |φ|."""
    obstacle_values(x0, x1, t, q, previous)
    for j in range(c.shape[0]):
        clearance[i, j] = previous[j] - c[j]
        reactive[i, j] = 0.0
    return abs(path_value(x0, x1, t, q))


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


def _batch_loop(
    X0, t0, h, steps, p, q, c, stall_speed, stall_steps,
    final, stop, status, clearance, reactive, path_error, decreasing,
):
    m = c.shape[0]
    for i in numba.prange(X0.shape[0]):
        x0, x1, t = X0[i, 0], X0[i, 1], t0
        previous = np.empty(m)
        current = np.empty(m)
        error = _begin(x0, x1, t, q, c, clearance, reactive, i, previous)
        code, still, monotone = 0, 0, True
        for _ in range(steps):
            y0, y1, fl, speed = _rk4(x0, x1, t, h, p)
            if fl != 0:
                code = 1 if fl & 1 else 4  # singular point, or a non-finite state: diverged
                break
            obstacle_values(y0, y1, t + h, q, current)
            outside, entered = _bookkeep(previous, current, c, clearance, reactive, i, h)
            new_error = abs(path_value(y0, y1, t + h, q))
            if outside and not (new_error < error or new_error <= 1e-9):
                monotone = False
            if entered >= 0:
                code = 2
                t, x0, x1 = _entry(x0, x1, t, h, p, q, entered, c)
                break
            still = still + 1 if speed < stall_speed else 0
            x0, x1, t, error = y0, y1, t + h, new_error
            previous[:] = current
            if still >= stall_steps:
                code = 3
                break
        final[i, 0], final[i, 1] = x0, x1
        stop[i], status[i], path_error[i], decreasing[i] = t, code, error, monotone


batch_parallel = numba.njit(parallel=True, cache=True, error_model="numpy")(_batch_loop)
'''


def _value_functions(field: CompositeField) -> tuple[str, np.ndarray]:
    """Generated ``path_value(x0, x1, t, q)`` and ``obstacle_values(x0, x1, t, q, out)``, and q."""
    parts = [field.path.kernel_part()] + [o.reactive.kernel_part() for o in field.obstacles]
    offsets = np.cumsum([0] + [len(part.params) for part in parts])
    sources = {part.name: part.source for part in parts}
    lines = ["@_jit", "def path_value(x0, x1, t, q):", f"    return {parts[0].name}_v(x0, x1, t, q, 0)", ""]
    lines += ["@_jit", "def obstacle_values(x0, x1, t, q, out):"]
    lines += [
        f"    out[{j}] = {part.name}_v(x0, x1, t, q, {offsets[j + 1]})" for j, part in enumerate(parts[1:])
    ]
    lines += ["    return 0"]
    q = np.concatenate([part.params for part in parts]) if parts else np.zeros(0)
    return "\n\n".join(sources.values()) + "\n\n" + "\n".join(lines) + "\n", q.astype(float)


def _batch_module(field: CompositeField) -> tuple[Any, np.ndarray]:
    compiled = field.compiled
    values, q = _value_functions(field)
    header = (
        "# Generated by gvfield.batch: do not edit.\nimport numpy as np\n"
        f"from {compiled.module.__name__} import point_field\n"
        f"NOBS = {len(field.obstacles)}\n"
    )
    return _load(header + _library_source() + "\n\n" + values + _LOOP), q


@dataclass(frozen=True)
class BatchResult:
    """Per-trajectory outcomes of :func:`simulate_batch` (arrays over the N initial conditions).

    Attributes
    ----------
    initial, final_states
        ``(N, 2)``, or ``(N, 3)`` for unicycles.
    t_stop
        When each trajectory ended (t_final unless it stopped), ``(N,)``.
    status
        ``(N,)`` strings from :data:`BATCH_STATUSES`.
    min_clearance, time_in_reactive
        ``(N, m)``: min over time of φᵢ − cᵢ (at the steps), time with φᵢ < 0.
    entered_repulsive
        ``(N,)``: the trajectory crossed into a closed repulsive area from outside it.
    final_path_error, path_error_decreasing, stalled
        ``(N,)``.
    switches, min_dwell_time, time_in_mode2
        ``(N,)``: mode switches of a switching field, the shortest time between two (∞ with fewer than
        two), and the time with σ = 2 (0, ∞, 0 for a composite field).
    """

    initial: np.ndarray
    final_states: np.ndarray
    t_stop: np.ndarray
    status: np.ndarray
    min_clearance: np.ndarray
    time_in_reactive: np.ndarray
    entered_repulsive: np.ndarray
    final_path_error: np.ndarray
    path_error_decreasing: np.ndarray
    stalled: np.ndarray
    switches: np.ndarray
    min_dwell_time: np.ndarray
    time_in_mode2: np.ndarray

    def counts(self) -> dict[str, int]:
        """How many trajectories ended with each status."""
        return {name: int(np.sum(self.status == name)) for name in BATCH_STATUSES}


def _check(field: Any, X0: Any, t_final: Any, dt: Any, robot: Any) -> tuple[np.ndarray, int, float]:
    """Validated starts, the number of steps and the step that divides t_final."""
    from .switching import SwitchingField

    if not isinstance(field, CompositeField | SwitchingField):
        raise ParameterError("system", "a CompositeField or a SwitchingField", type(field).__name__)
    if not isinstance(robot, SingleIntegrator | Unicycle):
        raise ParameterError("robot", "a SingleIntegrator or a Unicycle", type(robot).__name__)
    starts = _validate.points(X0, robot.state_dim(field.dim), name="X0")
    if starts.ndim != 2:
        raise ParameterError("X0", "an array of shape (N, 2)", f"shape {starts.shape}")
    horizon = _validate.positive_float("t_final", t_final)
    steps = max(1, math.ceil(horizon / _validate.positive_float("dt", dt) - 1e-9))
    return np.ascontiguousarray(starts), steps, horizon / steps


def simulate_batch(
    system: Any,
    X0: Any,
    t_final: float,
    dt: float = 1e-3,
    *,
    stall_speed: float = 1e-6,
    stall_time: float = 5.0,
    robot: Any = None,
    chunk: int = 4096,
    progress: bool | None = None,
) -> BatchResult:
    """Integrate many single-integrator trajectories at once (compiled, parallel).

    Parameters
    ----------
    system
        A composite field, or a switching field (:mod:`gvfield.batch_switching`: the same automaton as
        :func:`~gvfield.simulate.simulate`, switches located by bisection inside the step).
    X0
        Initial states, ``(N, 2)`` positions (single integrator) or ``(N, 3)`` poses (x, y, θ) (unicycle).
    t_final, dt
        The horizon and the fixed RK4 step (``dt`` is shrunk so that it divides ``t_final``).
    stall_speed, stall_time
        A trajectory whose speed stays below ``stall_speed`` for ``stall_time`` has stalled (and stops).
    robot
        :class:`~gvfield.robots.SingleIntegrator` (default) or :class:`~gvfield.robots.Unicycle`
        (:mod:`gvfield.batch_unicycle`; composite fields).
    chunk, progress
        Trajectories per kernel call, and whether to show a progress bar (default: for > 4 chunks).
    """
    robot = SingleIntegrator() if robot is None else robot
    starts, steps, h = _check(system, X0, t_final, dt, robot)
    composite = getattr(system, "composite", system)
    n, m = len(starts), len(composite.obstacles)
    c = np.array([o.c for o in composite.obstacles], dtype=float)
    out = {
        "final": np.empty(starts.shape), "stop": np.empty(n), "status": np.empty(n, dtype=np.int64),
        "clearance": np.empty((n, m)), "reactive": np.empty((n, m)), "path_error": np.empty(n),
        "decreasing": np.empty(n, dtype=np.bool_),
    }  # fmt: skip
    out |= {"switches": np.zeros(n, dtype=np.int64), "dwell": np.full(n, np.inf), "mode2": np.zeros(n)}
    stall_steps = max(1, math.ceil(stall_time / h))
    kernel = _kernel(system, robot, h, steps, c, stall_speed, stall_steps)
    bounds = range(0, n, chunk)
    show = len(bounds) > 4 if progress is None else progress
    for start in tqdm(bounds, disable=not show, desc="simulate_batch", unit="chunk"):
        s = slice(start, min(start + chunk, n))
        kernel(starts[s], [array[s] for array in out.values()])
    return _result(starts, out)


def _kernel(
    system: Any, robot: Any, h: float, steps: int, c: np.ndarray, stall_speed: float, stall_steps: int
) -> Any:
    """``run(starts, outputs)`` for a composite or a switching field, and the robot."""
    if isinstance(robot, Unicycle) and not isinstance(system, CompositeField):
        return _switching_car_kernel(system, robot, h, steps, c)
    if isinstance(robot, Unicycle):
        from .batch_unicycle import unicycle_module

        module, q = unicycle_module(system)
        params, law = system.compiled.params, _turn_law(robot)

        def run_car(starts: np.ndarray, outputs: list) -> None:
            module.car_parallel(starts, 0.0, h, steps, params, q, c, law, *outputs[:7])

        return run_car
    if isinstance(system, CompositeField):
        module, q = _batch_module(system)
        params = system.compiled.params

        def run(starts: np.ndarray, outputs: list) -> None:
            module.batch_parallel(starts, 0.0, h, steps, params, q, c, stall_speed, stall_steps, *outputs[:7])

        return run
    from .batch_switching import switching_arrays, switching_module

    module, q, sw = switching_module(system)
    band, exits = switching_arrays(system)
    params = system.composite.compiled.params

    def run_switching(starts: np.ndarray, outputs: list) -> None:
        module.switching_parallel(
            starts, 0.0, h, steps, params, q, sw, band, exits, c, stall_speed, stall_steps, *outputs
        )

    return run_switching


def _turn_law(robot: Unicycle) -> np.ndarray:
    """[s, k_θ, ω_max] for the compiled heading law."""
    limit = math.inf if robot.max_turn_rate is None else robot.max_turn_rate
    return np.array([robot.speed, robot.k_theta, limit])


def _switching_car_kernel(system: Any, robot: Unicycle, h: float, steps: int, c: np.ndarray) -> Any:
    from .batch_switching import switching_arrays
    from .batch_unicycle import switching_unicycle_module

    module, q, sw = switching_unicycle_module(system)
    band, exits = switching_arrays(system)
    params, law = system.composite.compiled.params, _turn_law(robot)

    def run(starts: np.ndarray, outputs: list) -> None:
        module.car_switching_parallel(starts, 0.0, h, steps, params, q, sw, band, exits, c, law, *outputs)

    return run


def _result(starts: np.ndarray, out: dict) -> BatchResult:
    status = np.array(BATCH_STATUSES)[out["status"]]
    return BatchResult(
        initial=starts, final_states=out["final"], t_stop=out["stop"], status=status,
        min_clearance=out["clearance"], time_in_reactive=out["reactive"],
        entered_repulsive=status == "entered_repulsive_area", final_path_error=out["path_error"],
        path_error_decreasing=out["decreasing"], stalled=status == "stalled",
        switches=out["switches"], min_dwell_time=out["dwell"], time_in_mode2=out["mode2"],
    )  # fmt: skip

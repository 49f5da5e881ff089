"""Many trajectories at once: a compiled, parallel fixed-step RK4 kernel (``simulate_batch``).

For a composite field in ℝⁿ, a second generated module sits beside the field's kernel module: it
imports the field's ``point_field(x0, …, x{n-1}, t, p)``, adds the scalar functions of the path error
‖(φ₁, …, φₙ₋₁)‖ and of every φᵢ, and runs one ``prange`` loop over the initial conditions, each
integrated with the classical 4th-order Runge–Kutta method at a fixed step. The loop is written for the
dimension (functions of the scalars x0, …, x{n-1}, as the kernels of :mod:`gvfield.kernels.compiler`). After
every step the obstacles' functions are evaluated; a step over which φᵢ − cᵢ changes sign downward
entered the closed repulsive area of obstacle i, and the entry time is located by bisection inside the
step (re-integrating the partial step). Per trajectory the kernel keeps the figures of
:class:`~gvfield.simulation.metrics.Metrics` that do not need the whole path.

Statuses are those of :func:`~gvfield.simulation.simulator.simulate` — ``completed``,
``reached_singular_set``, ``entered_repulsive_area``, ``stalled`` — and ``diverged``: the fixed-step
integration produced a non-finite state (the step ``dt`` is too long for the field; reduce it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .. import validation
from ..errors import ParameterError
from ..kernels.compiler import joined, library_source, load_module, numbered
from ..model.composite import CompositeField
from ..simulation.robots import Dubins3D, SingleIntegrator, Unicycle

__all__ = ["BATCH_STATUSES", "TRACK_FIGURES", "BatchResult", "simulate_batch"]

BATCH_STATUSES = ("completed", "reached_singular_set", "entered_repulsive_area", "stalled", "diverged")
#: The progress and rejoin figures the loops write per trajectory, in the order of their ``track`` rows.
TRACK_FIGURES = (
    "progress", "max_idle", "passes", "passing", "last_exit", "rejoined", "rejoin_time", "last_on_path",
)  # fmt: skip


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
        {z}, fl, sp = _rk4({x}, t, mid, p)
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
    sources = {part.name: part.source for part in parts}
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
    return "\n\n".join(sources.values()) + "\n\n" + "\n".join(lines) + "\n", q.astype(float)


def _tangent_lines(field: CompositeField, surfaces: list, offsets: np.ndarray) -> list[str]:
    """``path_tangent(x0, …, t, q, gam)`` → (the first-order distance to the path, τ̂): τ = γ⊗(∇φ₁, …)
    through the kernel module's ``gvf_{n}_{m}`` with zero gains; the distance |φ|/‖∇φ‖ for one surface,
    ‖(φᵢ/‖∇φᵢ‖)ᵢ‖ for several (exact where the gradients are orthogonal), ∞ where a gradient vanishes."""
    n, m = field.dim, len(surfaces)
    x, u = joined(numbered("x", n)), numbered("u", n)
    lines = [
        f"from {field.compiled.module.__name__} import gvf_{n}_{m}, normalize_{n}",
        "",
        "",
        "@_jit",
        f"def path_tangent({x}, t, q, gam):",
        "    far = 0.0",
    ]
    for k, part in enumerate(surfaces):
        g = numbered(f"g{k}_", n)
        lines.append(f"    f{k}, {joined(g)} = {part.name}_g({x}, t, q, {offsets[k]})")
        lines.append(f"    n{k} = {norm_source(g)}")
        lines.append(f"    far += (f{k} / n{k}) ** 2 if n{k} > 0.0 else np.inf")
    values = [f"f{k}" for k in range(m)]
    grads = [v for k in range(m) for v in numbered(f"g{k}_", n)]
    zeros = ", ".join(["0.0"] * m)
    lines.append(f"    {joined(numbered('v', n))} = gvf_{n}_{m}({joined(values + grads)}, {zeros}, gam)")
    lines.append(f"    {joined(u)}, nrm = normalize_{n}({joined(numbered('v', n))})")
    lines.append(f"    return math.sqrt(far), {joined(u)}")
    return lines


def _batch_module(field: CompositeField, compiled: Any = None) -> tuple[Any, np.ndarray]:
    """The single integrator's batch module of a velocity field on ``field`` — the composite itself, or the
    kernels ``compiled`` of a baseline wrapping it (their ``point_field``) — and its ``q``."""
    compiled = field.compiled if compiled is None else compiled
    values, q = value_functions(field)
    header = (
        "# Generated by gvfield.batch.simulator: do not edit.\nimport numpy as np\n"
        f"from {compiled.module.__name__} import point_field\n"
        f"NOBS = {len(field.obstacles)}\n"
    )
    return load_module(header + library_source() + "\n\n" + values + loop_source(field.dim)), q


@dataclass(frozen=True)
class BatchResult:
    """Per-trajectory outcomes of :func:`simulate_batch` (arrays over the N initial conditions).

    Attributes
    ----------
    initial, final_states
        ``(N, n)`` positions for a field in ℝⁿ (single integrator), ``(N, n + 1)`` for cars: (x, y, θ)
        for a unicycle (n = 2), (x, y, z, θ) for a 3D Dubins car (n = 3).
    t_stop
        When each trajectory ended (t_final unless it stopped), ``(N,)``.
    status
        ``(N,)`` strings from :data:`BATCH_STATUSES`.
    min_clearance, time_in_reactive
        ``(N, m)``: min over time of φᵢ − cᵢ (at the steps), time with φᵢ < 0.
    entered_repulsive
        ``(N,)``: the trajectory crossed into a closed repulsive area from outside it.
    final_path_error, path_error_decreasing, stalled
        ``(N,)``: the path error ‖(φ₁, …, φₙ₋₁)‖ at the end (|φ| in ℝ², as
        :meth:`~gvfield.model.composite.CompositeField.path_error`), whether it strictly decreased on every
        step outside all closed reactive areas (up to 1e-9), and the status ``stalled``.
    switches, min_dwell_time, time_in_mode2
        ``(N,)``: mode switches of a switching field, the shortest time between two (∞ with fewer than
        two), and the time with σ = 2 (0, ∞, 0 for a composite field).
    progress, max_idle
        ``(N,)``: the progress along the path ∫τ̂·ẋ dt outside the obstacles (τ̂ = γ⊗(∇φ₁, …)/‖·‖, the
        unit tangent of the path's level sets in the direction of travel; trapezoidal over each step that
        starts and ends outside them: around an obstacle the curl of τ̂ would make up progress for a
        robot going round it) and the longest time over which it did not grow by ``progress_step`` (a
        robot that stalls, circles an obstacle or goes backwards is idle; so is one on a long pass).
    passes, passing, last_exit
        ``(N,)``: how often the trajectory entered an obstacle (an open reactive area φᵢ < 0; for a
        switching field also σ = 2), whether it ends passing one, and when it last left them (the start
        time for a start outside them; NaN if it never left).
    rejoined, rejoin_time, last_on_path
        ``(N,)``: whether it was on the path (first-order distance ≤ ``path_tolerance``, outside the
        obstacles) after its last exit from them; how long that exit took to reach the path (NaN if it
        did not; 0 for a start on the path, the time to converge for one outside the obstacles); the last
        time it was on the path (NaN: never).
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
    progress: np.ndarray
    max_idle: np.ndarray
    passes: np.ndarray
    passing: np.ndarray
    last_exit: np.ndarray
    rejoined: np.ndarray
    rejoin_time: np.ndarray
    last_on_path: np.ndarray

    def counts(self) -> dict[str, int]:
        """How many trajectories ended with each status."""
        return {name: int(np.sum(self.status == name)) for name in BATCH_STATUSES}


def _velocity_field(system: Any) -> tuple[CompositeField, Any] | None:
    """(the composite field, the compiled kernels whose ``point_field`` and ``point_derivatives`` the loops
    call) of a system with one velocity field — a composite field or a baseline of
    :mod:`gvfield.baselines` — or None (a switching field)."""
    from ..baselines import Baseline

    if isinstance(system, CompositeField):
        return system, system.compiled
    if isinstance(system, Baseline):
        return system.composite, system.compiled
    return None


def _check(field: Any, X0: Any, t_final: Any, dt: Any, robot: Any) -> tuple[np.ndarray, int, float]:
    """Validated starts, the number of steps and the step that divides t_final."""
    from ..baselines import Baseline
    from ..switching.field import SwitchingField

    if not isinstance(field, CompositeField | SwitchingField | Baseline):
        rule = "a CompositeField or a SwitchingField (or a baseline of gvfield.baselines)"
        raise ParameterError("system", rule, type(field).__name__)
    _check_robot(robot)
    dim = robot.state_dim(field.dim)
    starts = validation.points(X0, dim, name="X0")
    if starts.ndim != 2:
        raise ParameterError("X0", f"an array of shape (N, {dim})", f"shape {starts.shape}")
    horizon = validation.positive_float("t_final", t_final)
    steps = max(1, math.ceil(horizon / validation.positive_float("dt", dt) - 1e-9))
    return np.ascontiguousarray(starts), steps, horizon / steps


def _check_robot(robot: Any) -> None:
    """Raise unless the batch kernels know the robot."""
    if not isinstance(robot, SingleIntegrator | Unicycle | Dubins3D):
        rule = "a SingleIntegrator or a Unicycle (2D) or a Dubins3D (3D)"
        raise ParameterError("robot", rule, type(robot).__name__)


def simulate_batch(
    system: Any,
    X0: Any,
    t_final: float,
    dt: float = 1e-3,
    *,
    stall_speed: float = 1e-6,
    stall_time: float = 5.0,
    path_tolerance: float = 1e-2,
    progress_step: float = 0.5,
    robot: Any = None,
    chunk: int = 4096,
    progress: bool | None = None,
) -> BatchResult:
    """Integrate many trajectories at once (compiled, parallel fixed-step RK4).

    Parameters
    ----------
    system
        A composite field in ℝⁿ (n ≥ 2), a switching field in ℝⁿ (:mod:`gvfield.batch.switching`: the
        same automaton as :func:`~gvfield.simulation.simulator.simulate`, switches located by bisection in the
        step), or a baseline of :mod:`gvfield.baselines` (its generated kernels,
        :mod:`gvfield.baselines.kernels`, in the composite's loops; statuses and figures from the
        composite it wraps).
    X0
        Initial states: ``(N, n)`` positions (single integrator), ``(N, 3)`` poses (x, y, θ) (unicycle,
        n = 2), ``(N, 4)`` states (x, y, z, θ) (3D Dubins car, n = 3).
    t_final, dt
        The horizon and the fixed RK4 step (``dt`` is shrunk so that it divides ``t_final``).
    stall_speed, stall_time
        A trajectory whose speed stays below ``stall_speed`` for ``stall_time`` has stalled (and stops).
    path_tolerance, progress_step
        The first-order distance to the path within which a trajectory is on it, and the gain in
        progress ∫τ̂·ẋ dt that ends an idle time (``rejoined``, ``rejoin_time``, ``max_idle``).
    robot
        :class:`~gvfield.simulation.robots.SingleIntegrator` (default),
        :class:`~gvfield.simulation.robots.Unicycle` (planar composite and switching fields) or
        :class:`~gvfield.simulation.robots.Dubins3D` (composite and switching fields in ℝ³); the cars:
    :mod:`gvfield.batch.cars`. chunk, progress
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
    out["track"] = np.empty((n, len(TRACK_FIGURES)))
    stall_steps = max(1, math.ceil(stall_time / h))
    tolerance = validation.positive_float("path_tolerance", path_tolerance)
    tp = np.array([tolerance, validation.positive_float("progress_step", progress_step), 0.0])
    tp[2] = float(composite.path_field.direction)
    kernel = _kernel(system, robot, h, steps, c, stall_speed, stall_steps, tp)
    bounds = range(0, n, chunk)
    show = len(bounds) > 4 if progress is None else progress
    for start in tqdm(bounds, disable=not show, desc="simulate_batch", unit="chunk"):
        s = slice(start, min(start + chunk, n))
        kernel(starts[s], {name: array[s] for name, array in out.items()})
    return _result(starts, out)


#: The outputs of the loops of a composite field or a baseline, in the order they take them; a switching
#: field's loops take :data:`_SWITCHING_OUTPUTS`.
_OUTPUTS = ("final", "stop", "status", "clearance", "reactive", "path_error", "decreasing", "track")
_SWITCHING_OUTPUTS = (*_OUTPUTS[:-1], "switches", "dwell", "mode2", "track")


def _kernel(
    system: Any,
    robot: Any,
    h: float,
    steps: int,
    c: np.ndarray,
    stall_speed: float,
    stall_steps: int,
    tp: np.ndarray,
) -> Any:
    """``run(starts, outputs)`` for a composite field, a baseline or a switching field, and the robot
    (``outputs``: the arrays by name)."""
    single = _velocity_field(system)
    if isinstance(robot, Unicycle | Dubins3D) and single is None:
        return _switching_car_kernel(system, robot, h, steps, c, tp)
    if isinstance(robot, Unicycle | Dubins3D):
        from .cars import car_module

        module, q = car_module(*single)
        params, law = single[1].params, _turn_law(robot)

        def run_car(starts: np.ndarray, outputs: dict) -> None:
            module.car_parallel(starts, 0.0, h, steps, params, q, c, law, tp, *(outputs[k] for k in _OUTPUTS))

        return run_car
    if single is not None:
        module, q = _batch_module(*single)
        params = single[1].params

        def run(starts: np.ndarray, outputs: dict) -> None:
            arrays = [outputs[k] for k in _OUTPUTS]
            module.batch_parallel(starts, 0.0, h, steps, params, q, c, stall_speed, stall_steps, tp, *arrays)

        return run
    from .switching import switching_arrays, switching_module

    module, q, sw = switching_module(system)
    band, exits = switching_arrays(system)
    params = system.composite.compiled.params

    def run_switching(starts: np.ndarray, outputs: dict) -> None:
        arrays = [outputs[k] for k in _SWITCHING_OUTPUTS]
        module.switching_parallel(
            starts, 0.0, h, steps, params, q, sw, band, exits, c, stall_speed, stall_steps, tp, *arrays
        )

    return run_switching


def _turn_law(robot: Unicycle | Dubins3D) -> np.ndarray:
    """[s, k_θ, ω_max] for the compiled heading law (and u_max for the 3D car's climb law); ∞: no limit."""
    limits = [robot.max_turn_rate] + ([robot.max_climb_rate] if isinstance(robot, Dubins3D) else [])
    return np.array([robot.speed, robot.k_theta, *(math.inf if u is None else u for u in limits)])


def _switching_car_kernel(
    system: Any, robot: Unicycle | Dubins3D, h: float, steps: int, c: np.ndarray, tp: np.ndarray
) -> Any:
    """``run(starts, outputs)`` for cars on a switching field (the unicycle in ℝ², the 3D car in ℝ³)."""
    from .cars import switching_car_module
    from .switching import switching_arrays

    module, q, sw = switching_car_module(system)
    band, exits = switching_arrays(system)
    params, law = system.composite.compiled.params, _turn_law(robot)

    def run(starts: np.ndarray, outputs: dict) -> None:
        arrays = [outputs[k] for k in _SWITCHING_OUTPUTS]
        module.car_switching_parallel(starts, 0.0, h, steps, params, q, sw, band, exits, c, law, tp, *arrays)

    return run


def _result(starts: np.ndarray, out: dict) -> BatchResult:
    track = out["track"]
    status = np.array(BATCH_STATUSES)[out["status"]]
    return BatchResult(
        initial=starts, final_states=out["final"], t_stop=out["stop"], status=status,
        min_clearance=out["clearance"], time_in_reactive=out["reactive"],
        entered_repulsive=status == "entered_repulsive_area", final_path_error=out["path_error"],
        path_error_decreasing=out["decreasing"], stalled=status == "stalled",
        switches=out["switches"], min_dwell_time=out["dwell"], time_in_mode2=out["mode2"],
        progress=track[:, 0], max_idle=track[:, 1], passes=track[:, 2].astype(np.int64),
        passing=track[:, 3] > 0.0, last_exit=track[:, 4], rejoined=track[:, 5] > 0.0,
        rejoin_time=track[:, 6], last_on_path=track[:, 7],
    )  # fmt: skip

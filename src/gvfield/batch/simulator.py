"""Many trajectories at once: :func:`simulate_batch`, compiled loops (fixed-step RK4 or adaptive DOP853) run
on threads.

The loops are generated for the field's dimension and the kind of loop only, and compiled once per
installation: the single integrator's on a composite field or a baseline (:mod:`gvfield.batch.loops`), on a
switching field (:mod:`gvfield.batch.switching`), and the cars' (:mod:`gvfield.batch.cars`). They take the
structure's functions as first-class functions (:mod:`gvfield.batch.functions`; the structure's small
module: :mod:`gvfield.batch.values`). This module validates the arguments, picks the loop and runs it over
chunks of the starts (:mod:`gvfield.batch.rows`). What it returns: :mod:`gvfield.batch.result`.

Statuses are those of :func:`~gvfield.simulation.simulator.simulate` — ``completed``,
``reached_singular_set``, ``entered_repulsive_area``, ``stalled`` — and ``diverged``: the fixed-step
integration produced a non-finite state (the step ``dt`` is too long for the field; reduce it), or the
adaptive step fell below 10 · spacing(t) (the field is not finite, or too steep, there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .. import validation
from ..baselines import Baseline
from ..errors import ParameterError
from ..model.composite import CompositeField
from ..model.implicit import nonfinite_allowed
from ..simulation.robots import Dubins3D, SingleIntegrator, Unicycle
from ..switching.field import SwitchingField
from .cars import car_module, switching_car_module
from .dop853 import METHODS
from .functions import writable
from .loops import batch_module
from .result import BATCH_STATUSES, TRACK_FIGURES, BatchResult, batch_result
from .switching import switching_arrays, switching_module

__all__ = ["BATCH_STATUSES", "MAX_HORIZON", "MAX_STEPS", "TRACK_FIGURES", "BatchResult", "simulate_batch"]

#: The work of a batch is bounded up front: at most MAX_STEPS RK4 steps a trajectory (t_final / dt), and
#: with DOP853 (whose steps adapt) a horizon of at most MAX_HORIZON seconds.
MAX_STEPS, MAX_HORIZON = 100_000_000, 1e6


def _velocity_field(system: Any) -> tuple[CompositeField, Any] | None:
    """(the composite field, the compiled kernels whose ``point_field`` and ``point_derivatives`` the loops
    call) of a system with one velocity field — a composite field or a baseline of
    :mod:`gvfield.baselines` — or None (a switching field)."""
    if isinstance(system, CompositeField):
        return system, system.compiled
    if isinstance(system, Baseline):
        return system.composite, system.compiled
    return None


def _check(
    field: Any, x0: Any, t_final: Any, dt: Any, robot: Any, method: str
) -> tuple[np.ndarray, int, float]:
    """Validated starts, the number of RK4 steps and the step that divides t_final (for RK4 at most
    :data:`MAX_STEPS`; DOP853 does not use them)."""
    if not isinstance(field, CompositeField | SwitchingField | Baseline):
        rule = "a CompositeField or a SwitchingField (or a baseline of gvfield.baselines)"
        raise ParameterError("system", rule, type(field).__name__)
    _check_robot(robot)
    dim = robot.state_dim(field.dim)
    starts = validation.points(x0, dim, name="x0")
    if starts.ndim != 2:
        raise ParameterError("x0", f"an array of shape (N, {dim})", f"shape {starts.shape}")
    horizon = validation.positive_float("t_final", t_final)
    ratio = horizon / validation.positive_float("dt", dt)
    if ratio > MAX_STEPS and method == "rk4":
        rule = f"at most {MAX_STEPS:.0e} RK4 steps a trajectory: t_final / dt ≤ {MAX_STEPS:.0e}"
        raise ParameterError("t_final", f"{rule} (here {ratio:.3g})", t_final)
    steps = max(1, math.ceil(min(ratio, MAX_STEPS) - 1e-9))
    return np.ascontiguousarray(starts), steps, horizon / steps


def _check_robot(robot: Any) -> None:
    """Raise unless the batch kernels know the robot."""
    if not isinstance(robot, SingleIntegrator | Unicycle | Dubins3D):
        rule = "a SingleIntegrator or a Unicycle (2D) or a Dubins3D (3D)"
        raise ParameterError("robot", rule, type(robot).__name__)


def _check_method(method: Any, rtol: Any, atol: Any, max_step: Any, t_final: float) -> np.ndarray:
    """The ``tol`` = [rtol, atol, max_step] of a validated ``method`` (for RK4 unused); DOP853's horizon at
    most :data:`MAX_HORIZON`."""
    if method == "dop853" and t_final > MAX_HORIZON:
        rule = f"at most {MAX_HORIZON:.0e} s with method='dop853' (each trajectory's steps are unbounded)"
        raise ParameterError("t_final", rule, t_final)
    tol = [validation.positive_float(name, value) for name, value in (("rtol", rtol), ("atol", atol))]
    if not (isinstance(max_step, int | float) and not isinstance(max_step, bool) and max_step > 0):
        raise ParameterError("max_step", "a positive number (math.inf: unbounded)", max_step)
    return np.array([*tol, float(max_step)])


@nonfinite_allowed()
def simulate_batch(
    system: Any,
    x0: Any,
    t_final: float,
    *,
    robot: Any = None,
    method: str = "rk4",
    dt: float = 1e-3,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    max_step: float = 0.1,
    stall_speed: float = 1e-6,
    stall_time: float = 5.0,
    path_tolerance: float = 1e-2,
    progress_step: float = 0.5,
    chunk: int = 4096,
    progress: bool | None = None,
) -> BatchResult:
    """Integrate many trajectories at once (compiled, parallel; fixed-step RK4 or adaptive DOP853).

    Parameters
    ----------
    system
        A composite field in ℝⁿ (n ≥ 2), a switching field in ℝⁿ (:mod:`gvfield.batch.switching`: the
        same automaton as :func:`~gvfield.simulation.simulator.simulate`, switches located by bisection in the
        step), or a baseline of :mod:`gvfield.baselines` (its generated kernels,
        :mod:`gvfield.baselines.kernels`, in the composite's loops; statuses and figures from the
        composite it wraps).
    x0
        Initial states: ``(N, n)`` positions (single integrator), ``(N, 3)`` poses (x, y, θ) (unicycle,
        n = 2), ``(N, 4)`` states (x, y, z, θ) (3D Dubins car, n = 3).
    t_final
        The horizon.
    method
        ``"rk4"`` (default): the classical Runge–Kutta method at the fixed step ``dt`` (shrunk so that it
        divides ``t_final``). ``"dop853"``: each trajectory with the adaptive Dormand–Prince 8(5,3) method
        and scipy's step-size control (:mod:`gvfield.batch.dop853`; the error norm, step factor and
        initial step of ``solve_ivp(method="DOP853", rtol=rtol, atol=atol, max_step=max_step)``), the
        accepted and rejected steps counted in ``steps_accepted``, ``steps_rejected``.
    dt
        RK4's step (unused by DOP853).
    rtol, atol, max_step
        DOP853's tolerances and its longest step (unused by RK4). The loops look at the state only at the
        end of each accepted step: ``max_step`` is also the longest interval at which the figures (the
        clearance, the path error's monotonicity, the progress, the rejoin) are sampled and at which an
        entry into a closed repulsive area or a switching guard is detected (a step that enters and
        leaves within itself is not seen) — as ``dt`` is RK4's.
    stall_speed, stall_time
        A trajectory whose speed stays below ``stall_speed`` for ``stall_time`` has stalled (and stops):
        RK4 counts the steps (``ceil(stall_time / dt)``), DOP853 adds up the accepted steps' lengths.
    path_tolerance, progress_step
        The first-order distance to the path within which a trajectory is on it, and the gain in
        progress ∫τ̂·ẋ dt that ends an idle time (``rejoined``, ``rejoin_time``, ``max_idle``).
    robot
        :class:`~gvfield.simulation.robots.SingleIntegrator` (default),
        :class:`~gvfield.simulation.robots.Unicycle` (planar composite and switching fields) or
        :class:`~gvfield.simulation.robots.Dubins3D` (composite and switching fields in ℝ³); the cars:
        :mod:`gvfield.batch.cars`.
    chunk, progress
        Trajectories per kernel call, and whether to show a progress bar (default: for > 4 chunks).
    """
    robot = SingleIntegrator() if robot is None else robot
    validation.choice("method", method, METHODS)
    starts, steps, h = _check(system, x0, t_final, dt, robot, method)
    tol = _check_method(method, rtol, atol, max_step, float(t_final))
    chunk = validation.count("chunk", chunk)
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
    out["started"] = _started_in(composite, starts[:, : composite.dim], c)
    tolerance = validation.positive_float("path_tolerance", path_tolerance)
    tp = np.array([tolerance, validation.positive_float("progress_step", progress_step), 0.0])
    tp[2] = float(composite.path_field.direction)
    scheme = _scheme(method, (h, steps), float(t_final), tol, stall_time)
    if method != "rk4":
        out["counts"] = np.zeros((n, 2), dtype=np.int64)
    kernel = _kernel(system, robot, scheme, c, stall_speed, tp)
    bounds = range(0, n, chunk)
    show = len(bounds) > 4 if progress is None else progress
    for start in tqdm(bounds, disable=not show, desc="simulate_batch", unit="chunk"):
        s = slice(start, min(start + chunk, n))
        kernel(starts[s], {name: array[s] for name, array in out.items()})
    return batch_result(starts, out)


def _scheme(
    method: str, fixed: tuple[float, int], t_final: float, tol: np.ndarray, stall_time: Any
) -> Scheme:
    """The :class:`Scheme` of ``method``: RK4 with its step and number of steps ``fixed``, DOP853 to
    ``t_final`` with ``tol``; the stall limit in steps (RK4) or seconds."""
    stall = validation.positive_float("stall_time", stall_time)
    if method == "rk4":
        h, steps = fixed
        count = steps + 1 if stall / h > steps else max(1, math.ceil(stall / h))  # more can never stall
        return Scheme(method, (0.0, h, steps), count)
    return Scheme(method, (0.0, t_final, tol), stall)


@dataclass(frozen=True)
class Scheme:
    """What the loops of a method take: ``method``, the arguments after the starts (RK4: t0, h, steps;
    DOP853: t0, t_end, tol = [rtol, atol, max_step]) and the stall limit (RK4: steps; DOP853: seconds)."""

    method: str
    timing: tuple
    stall: int | float

    def outputs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        """The loop's outputs: ``names``, then ``counts`` with DOP853."""
        return names if self.method == "rk4" else (*names, "counts")


#: The outputs of the loops of a composite field or a baseline, in the order they take them; a switching
#: field's loops take :data:`_SWITCHING_OUTPUTS`.
_OUTPUTS = ("final", "stop", "status", "clearance", "reactive", "path_error", "decreasing", "track")
_SWITCHING_OUTPUTS = (*_OUTPUTS[:-1], "switches", "dwell", "mode2", "track")


def _kernel(
    system: Any, robot: Any, scheme: Scheme, c: np.ndarray, stall_speed: float, tp: np.ndarray
) -> Any:
    """``run(starts, outputs)`` for a composite field, a baseline or a switching field, and the robot
    (``outputs``: the arrays by name)."""
    single = _velocity_field(system)
    cars = isinstance(robot, Unicycle | Dubins3D)
    if cars and single is None:
        return _switching_car_kernel(system, robot, scheme, c, tp)
    if cars:
        kernels, q = car_module(*single, method=scheme.method)
        args = (*scheme.timing, writable(single[1].params), writable(q), writable(c), _turn_law(robot), tp)
        return _runner(kernels, args, scheme.outputs(_OUTPUTS))
    if single is not None:
        kernels, q = batch_module(*single, method=scheme.method)
        args = (*scheme.timing, writable(single[1].params), writable(q), writable(c), float(stall_speed))
        args += (scheme.stall, tp)
        return _runner(kernels, args, scheme.outputs(_OUTPUTS))
    kernels, q, sw = switching_module(system, scheme.method)
    numbers = _switching_numbers(system, q, sw)
    args = (*scheme.timing, *numbers, writable(c), float(stall_speed), scheme.stall, tp)
    return _runner(kernels, args, scheme.outputs(_SWITCHING_OUTPUTS))


def _started_in(composite: CompositeField, positions: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(N,)``: whether each start lies in a closed repulsive area (φᵢ(ξ, 0) ≤ cᵢ for some i)."""
    inside = np.zeros(len(positions), dtype=bool)
    for obstacle, level in zip(composite.obstacles, c, strict=True):
        inside |= np.asarray(obstacle.reactive.value(positions, 0.0)) <= level
    return inside


def _runner(kernels: Any, args: tuple, names: tuple[str, ...]) -> Any:
    """``run(starts, outputs)``: the kernels' loop on the starts with ``args``, writing ``outputs[names]``."""

    def run(starts: np.ndarray, outputs: dict) -> None:
        kernels.run(writable(starts), args, tuple(outputs[k] for k in names))

    return run


def _switching_numbers(system: Any, q: np.ndarray, sw: np.ndarray) -> tuple[np.ndarray, ...]:
    """``p, q, sw, band, exits`` of a switching field's loops (C-contiguous, writable)."""
    band, exits = switching_arrays(system)
    arrays = (system.composite.compiled.params, q, sw, band, exits)
    return tuple(writable(a) for a in arrays)


def _turn_law(robot: Unicycle | Dubins3D) -> np.ndarray:
    """[s, k_θ, ω_max] for the compiled heading law (and u_max for the 3D car's climb law) of
    :mod:`gvfield.simulation.laws`, the loops' ``robot`` array; ∞: no limit."""
    limits = [robot.max_turn_rate] + ([robot.max_climb_rate] if isinstance(robot, Dubins3D) else [])
    return np.array([robot.speed, robot.k_theta, *(math.inf if u is None else u for u in limits)])


def _switching_car_kernel(
    system: Any, robot: Unicycle | Dubins3D, scheme: Scheme, c: np.ndarray, tp: np.ndarray
) -> Any:
    """``run(starts, outputs)`` for cars on a switching field (the unicycle in ℝ², the 3D car in ℝ³)."""
    kernels, q, sw = switching_car_module(system, scheme.method)
    args = (*scheme.timing, *_switching_numbers(system, q, sw), writable(c), _turn_law(robot), tp)
    return _runner(kernels, args, scheme.outputs(_SWITCHING_OUTPUTS))

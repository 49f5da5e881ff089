"""Many trajectories at once: :func:`simulate_batch`, compiled fixed-step RK4 loops run on threads.

The loops are generated for the field's dimension and the kind of loop only, and compiled once per
installation: the single integrator's on a composite field or a baseline (:mod:`gvfield.batch.loops`), on a
switching field (:mod:`gvfield.batch.switching`), and the cars' (:mod:`gvfield.batch.cars`). They take the
structure's functions as first-class functions (:mod:`gvfield.batch.functions`; the structure's small
module: :mod:`gvfield.batch.values`). This module validates the arguments, picks the loop and runs it over
chunks of the starts (:mod:`gvfield.batch.rows`). What it returns: :mod:`gvfield.batch.result`.

Statuses are those of :func:`~gvfield.simulation.simulator.simulate` — ``completed``,
``reached_singular_set``, ``entered_repulsive_area``, ``stalled`` — and ``diverged``: the fixed-step
integration produced a non-finite state (the step ``dt`` is too long for the field; reduce it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .. import validation
from ..baselines import Baseline
from ..errors import ParameterError
from ..model.composite import CompositeField
from ..simulation.robots import Dubins3D, SingleIntegrator, Unicycle
from ..switching.field import SwitchingField
from .cars import car_module, switching_car_module
from .functions import writable
from .loops import batch_module
from .result import BATCH_STATUSES, TRACK_FIGURES, BatchResult, batch_result
from .switching import switching_arrays, switching_module

__all__ = ["BATCH_STATUSES", "TRACK_FIGURES", "BatchResult", "simulate_batch"]


def _velocity_field(system: Any) -> tuple[CompositeField, Any] | None:
    """(the composite field, the compiled kernels whose ``point_field`` and ``point_derivatives`` the loops
    call) of a system with one velocity field — a composite field or a baseline of
    :mod:`gvfield.baselines` — or None (a switching field)."""
    if isinstance(system, CompositeField):
        return system, system.compiled
    if isinstance(system, Baseline):
        return system.composite, system.compiled
    return None


def _check(field: Any, x0: Any, t_final: Any, dt: Any, robot: Any) -> tuple[np.ndarray, int, float]:
    """Validated starts, the number of steps and the step that divides t_final."""
    if not isinstance(field, CompositeField | SwitchingField | Baseline):
        rule = "a CompositeField or a SwitchingField (or a baseline of gvfield.baselines)"
        raise ParameterError("system", rule, type(field).__name__)
    _check_robot(robot)
    dim = robot.state_dim(field.dim)
    starts = validation.points(x0, dim, name="x0")
    if starts.ndim != 2:
        raise ParameterError("x0", f"an array of shape (N, {dim})", f"shape {starts.shape}")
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
    x0: Any,
    t_final: float,
    *,
    robot: Any = None,
    dt: float = 1e-3,
    stall_speed: float = 1e-6,
    stall_time: float = 5.0,
    path_tolerance: float = 1e-2,
    progress_step: float = 0.5,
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
    x0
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
    starts, steps, h = _check(system, x0, t_final, dt, robot)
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
    return batch_result(starts, out)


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
        kernels, q = car_module(*single)
        args = (0.0, h, steps, writable(single[1].params), writable(q), writable(c), _turn_law(robot), tp)
        return _runner(kernels, args, _OUTPUTS)
    if single is not None:
        kernels, q = batch_module(*single)
        args = (0.0, h, steps, writable(single[1].params), writable(q), writable(c), float(stall_speed))
        args += (stall_steps, tp)

        return _runner(kernels, args, _OUTPUTS)
    kernels, q, sw = switching_module(system)
    args = (
        0.0,
        h,
        steps,
        *_switching_numbers(system, q, sw),
        writable(c),
        float(stall_speed),
        stall_steps,
        tp,
    )
    return _runner(kernels, args, _SWITCHING_OUTPUTS)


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
    system: Any, robot: Unicycle | Dubins3D, h: float, steps: int, c: np.ndarray, tp: np.ndarray
) -> Any:
    """``run(starts, outputs)`` for cars on a switching field (the unicycle in ℝ², the 3D car in ℝ³)."""
    kernels, q, sw = switching_car_module(system)
    args = (0.0, h, steps, *_switching_numbers(system, q, sw), writable(c), _turn_law(robot), tp)
    return _runner(kernels, args, _SWITCHING_OUTPUTS)

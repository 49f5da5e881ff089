"""Accurate simulation of one trajectory, with exact event handling.

``simulate(system, x0, t_final, robot=SingleIntegrator())`` integrates with DOP853 (an 8th-order adaptive
Runge–Kutta method with dense output): scipy's, stepped by :mod:`gvfield.simulation.stepper` (the Python
reference, ``engine="python"``), or the same algorithm compiled (:mod:`gvfield.simulation.dop853`, the
default ``engine="compiled"``) wherever it applies — a single integrator on a composite or switching
field, or a car on either, or a baseline — with the same steps to rounding and the same events
(:mod:`gvfield.simulation.compiled_segment`). Every mode switch of a hybrid field and every crossing of
a reactive or repulsive boundary is an event function whose zero is located on the accepted step's dense
output — never decided inside the right-hand side, never at rejected trial stages. At a switch the
integration restarts from the located state in the new mode.

Outcomes are a status with a message, not exceptions: ``completed``, ``reached_singular_set``,
``entered_repulsive_area``, ``stalled``, ``max_steps``. Bad arguments are exceptions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError, SingularPointError
from ..model.composite import CompositeField
from ..model.hybrid import Guard, HybridField, Mode, SingleMode
from ..model.implicit import nonfinite_allowed
from .arguments import MAX_SAMPLES, solver_options, stall_arguments, validated_start
from .car_callbacks import ZERO_FIELD
from .compiled_segment import compiled_reason, integrate_compiled
from .metrics import Metrics, compute_metrics
from .robots import Robot, SingleIntegrator
from .status import STATUSES, Status
from .stepper import Crossing, EventFunction, Segment, integrate_segment
from .switching_callbacks import GUARD_SAMPLES

__all__ = ["ENGINES", "MAX_SAMPLES", "STATUSES", "Event", "Trajectory", "simulate"]

#: The integrators of :func:`simulate`: the compiled DOP853 core and scipy's, stepped from Python.
ENGINES = ("compiled", "python")

_MAX_SEGMENTS = 100_000


@dataclass(frozen=True)
class Event:
    """One located event: its time, the state there, its kind, and the obstacle it concerns."""

    t: float
    state: np.ndarray = field(repr=False)
    kind: str
    obstacle: int | None


@dataclass(frozen=True)
class Trajectory:
    """The result of :func:`simulate`.

    Attributes
    ----------
    t
        Sample times ``(N,)``: the solver's steps, a uniform grid and the events.
    states
        The states at those times, ``(N, n_state)``.
    sigma
        The mode σ at those times, ``(N,)`` (1: composite field, 2: perturbed reactive field).
    events
        Every located event in time order (boundary crossings, switches, the stop).
    status, message
        The outcome, a :class:`~gvfield.simulation.status.Status` of :data:`STATUSES`, and what happened
        and what to try.
    metrics
        The trajectory's figures (:class:`~gvfield.simulation.metrics.Metrics`).
    engine
        The integrator that ran it, one of :data:`ENGINES` (``"python"`` where the compiled one was asked
        for but does not apply).
    """

    t: np.ndarray
    states: np.ndarray
    sigma: np.ndarray
    events: tuple[Event, ...]
    status: Status
    message: str
    metrics: Metrics
    engine: str = "python"

    @property
    def final_state(self) -> np.ndarray:
        """The state at the last time."""
        return self.states[-1]


class _Stop(Exception):
    """Raised inside the right-hand side to end the integration with a status."""

    def __init__(self, status: Status, t: float, state: np.ndarray, detail: str = "") -> None:
        super().__init__(status)
        self.status, self.t, self.state, self.detail = status, t, state, detail


@dataclass
class _Run:
    """Mutable bookkeeping of one simulation (internal)."""

    system: HybridField
    composite: CompositeField
    robot: Robot
    options: dict
    engine: str = "python"
    pieces: list = field(default_factory=list)  # (times, states, mode) per integration segment
    events: list = field(default_factory=list)
    switch_times: list = field(default_factory=list)
    steps: int = 0

    def rhs(self, mode: Mode) -> Callable:
        def derivative(t: float, y: np.ndarray) -> np.ndarray:
            try:
                return self.robot.derivative(self.system, y, t, mode)
            except SingularPointError as error:
                raise _Stop(Status.REACHED_SINGULAR_SET, t, y, str(error)) from None

        return derivative


def _as_hybrid(system: Any) -> tuple[HybridField, CompositeField]:
    if isinstance(system, CompositeField):
        return SingleMode(system), system
    if isinstance(system, HybridField) and isinstance(getattr(system, "composite", None), CompositeField):
        return system, system.composite
    raise ParameterError(
        "system", "a CompositeField or a switching field built on one", type(system).__name__
    )


def _boundary_events(run: _Run) -> list[EventFunction]:
    """Events of the reactive (φᵢ = 0) and repulsive (φᵢ = cᵢ) boundaries, one per direction.

    Entering a closed repulsive area is terminal (a safety violation); the others are only logged.
    """
    found = []
    for i, obstacle in enumerate(run.composite.obstacles):
        for level, name in ((0.0, "reactive"), (obstacle.c, "repulsive")):

            def g(t: float, y: np.ndarray, phi=obstacle.reactive, level=level) -> float:
                return float(phi.value(run.robot.position(y), t)) - level

            for direction, verb in ((-1, "enter"), (1, "leave")):
                terminal = (name, verb) == ("repulsive", "enter")
                found.append(EventFunction(g, direction, terminal, (f"{verb}_{name}", i)))
    return found


def _guard_events(run: _Run, guards: tuple[Guard, ...]) -> list[EventFunction]:
    """Terminal events of a mode's guards; a crossing where the guard's condition fails is only logged."""

    def on_position(function: Callable) -> Callable:
        return lambda t, y: function(run.robot.position(y), t)

    return [
        EventFunction(on_position(g.function), g.direction, True, g, on_position(g.condition), GUARD_SAMPLES)
        for g in guards
    ]


@nonfinite_allowed()
def simulate(
    system: Any,
    x0: Any,
    t_final: float,
    *,
    robot: Robot | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    max_step: float = math.inf,
    max_steps: int = 1_000_000,
    stall_speed: float = 1e-6,
    stall_time: float = 5.0,
    output_dt: float = 0.01,
    engine: str = "compiled",
) -> Trajectory:
    """Integrate one trajectory of a composite or switching field.

    Parameters
    ----------
    system
        A :class:`~gvfield.model.composite.CompositeField` or a switching field (a
        :class:`~gvfield.model.hybrid.HybridField` with a ``composite`` attribute).
    x0
        The initial state: the position ``(n,)`` for a single integrator, ``(x, y, θ)`` for a unicycle,
        ``(x, y, z, θ)`` for a :class:`~gvfield.simulation.robots.Dubins3D`.
    t_final
        The horizon, > 0; the run's output grid t_final / ``output_dt`` may hold at most
        :data:`MAX_SAMPLES` (10⁷) samples, a longer one is refused up front (its work is bounded: the
        solver's steps by ``max_steps``).
    robot
        The robot model (default :class:`~gvfield.simulation.robots.SingleIntegrator`).
    rtol, atol, max_step
        DOP853 tolerances and largest step.
    max_steps
        Accepted solver steps allowed before the status ``max_steps`` (an integer in [1, 10¹⁵]).
    stall_speed, stall_time
        A trajectory whose speed stays below ``stall_speed`` (≥ 0) over the last ``stall_time`` (> 0) has
        stalled.
    output_dt
        Spacing of the uniform output grid (added to the solver's steps and the events).
    engine
        ``"compiled"`` (default): the compiled DOP853 core (:mod:`gvfield.simulation.dop853`) for a
        :class:`~gvfield.simulation.robots.SingleIntegrator` on a
        :class:`~gvfield.model.composite.CompositeField` (static or moving obstacles, any dimension) or a
        :class:`~gvfield.switching.field.SwitchingField` (both modes and their guards), for a car on
        either, and for a baseline with compiled kernels (any of the three robots) — other robot classes
        and baselines without kernels go through the Python stepper automatically
        (``Trajectory.engine`` says which).
        ``"python"``: scipy's DOP853 stepped from Python (:mod:`gvfield.simulation.stepper`), the reference.
        Both take the same steps to rounding (scipy sums the stages with BLAS, so long runs drift apart
        within the tolerances) and locate the same events. Neither raises where the field is not finite
        (outside its domain, or a stage that overflows): the trial step is rejected and retried shorter,
        and where it cannot be shortened further the run ends ``diverged``, with the trajectory so far.

    Returns
    -------
    Trajectory
    """
    robot = SingleIntegrator() if robot is None else robot
    validation.choice("engine", engine, ENGINES)
    hybrid, composite = _as_hybrid(system)
    state, t_end = validated_start(hybrid, x0, t_final, robot)
    numbers = {"rtol": rtol, "atol": atol, "max_step": max_step, "output_dt": output_dt}
    options = solver_options(t_end, numbers, max_steps)
    stall_speed, stall_time = stall_arguments(stall_speed, stall_time)
    compiled = engine == "compiled" and compiled_reason(system, robot) is None
    run = _Run(hybrid, composite, robot, options, "compiled" if compiled else "python")
    mode = hybrid.initial_mode(robot.position(state), 0.0)
    status, message = _integrate(run, state, t_end, mode)
    return _finish(run, status, message, t_end, stall_speed, stall_time)


def _integrate(run: _Run, state: np.ndarray, t_end: float, mode: Mode) -> tuple[Status, str]:
    t, boundary = 0.0, _boundary_events(run)
    for _ in range(_MAX_SEGMENTS):
        segment = Segment()
        events = boundary + _guard_events(run, run.system.guards(mode)) + _heading_events(run, mode)
        options = {**run.options, "max_steps": run.options["max_steps"] - run.steps}
        try:
            _segment(run, mode, t, state, t_end, events, options, segment)
        except _Stop as stop:
            _record(run, segment, mode)
            return _stopped(run, stop)
        _record(run, segment, mode)
        if segment.end == "t_end":
            return Status.COMPLETED, f"integrated to t = {t_end:g}"
        if segment.end == "max_steps":
            return (
                Status.MAX_STEPS,
                f"stopped after {run.options['max_steps']} steps at t = {segment.times[-1]:.6g}; "
                "raise max_steps, or loosen rtol",
            )
        if segment.end == "failed":
            return _failed(run, segment, mode)
        if segment.end == "nonfinite":
            return _diverged(run, segment)
        crossing = segment.crossings[-1]
        t, state = crossing.t, crossing.y
        if isinstance(crossing.event.label, Guard):
            mode = _switch(run, crossing)
            continue
        kind, i = crossing.event.label
        if kind == "field_vanishes":
            return _vanished(run, t, run.robot.position(state), ZERO_FIELD)
        return Status.ENTERED_REPULSIVE_AREA, (
            f"at t = {t:.6g} the trajectory entered the closed repulsive area of obstacle {i} at "
            f"{validation.rounded(run.robot.position(state))}; check the paper's conditions for this "
            "scenario (Theorem 1), or use a switching field"
        )
    return Status.MAX_STEPS, f"more than {_MAX_SEGMENTS} integration segments: the switching does not settle"


def _segment(run: _Run, mode: Mode, t: float, state: np.ndarray, t_end: float, *rest: Any) -> None:
    """One segment by the run's engine (``rest``: events, options, segment); the compiled core's stop at a
    singular point is raised as the stepper's."""
    events, options, segment = rest
    if run.engine == "python":
        integrate_segment(run.rhs(mode), t, state, t_end, events, options, segment, restart=t > 0.0)
        return
    field = run.composite if isinstance(run.system, SingleMode) else run.system
    integrate_compiled(field, mode, t, state, t_end, options, segment, restart=t > 0.0, robot=run.robot)
    if segment.end == "stopped":
        t_stop, y_stop = segment.stop
        try:
            run.robot.derivative(run.system, y_stop, t_stop, mode)
            detail = "the compiled field flagged a singular point"
        except SingularPointError as error:
            detail = str(error)
        raise _Stop(Status.REACHED_SINGULAR_SET, t_stop, y_stop, detail)


def _heading_events(run: _Run, mode: Mode) -> list[EventFunction]:
    """For a constant-speed robot (a :class:`~gvfield.simulation.robots.Car`): the norm ‖(χ_x, χ_y)‖ of the
    part of the field that sets its heading falling to ~0, where the desired heading is undefined (a zero of χ
    for the 2D car, a vertical or zero χ for the 3D car)."""
    if not getattr(run.robot, "constant_speed", False):
        return []

    def g(t: float, y: np.ndarray) -> float:
        return _heading_norm(run, mode, t, run.robot.position(y)) - ZERO_FIELD

    return [EventFunction(g, -1, True, ("field_vanishes", None))]


def _heading_norm(run: _Run, mode: Mode, t: float, position: np.ndarray) -> float:
    """‖(χ_x, χ_y)‖ for a car (the robot's ``heading_norm``), ‖χ‖ for a single integrator."""
    chi = run.system.vector(position, t, mode)
    if getattr(run.robot, "constant_speed", False):
        return run.robot.heading_norm(chi)
    return float(np.linalg.norm(chi))


def _failed(run: _Run, segment: Segment, mode: Mode) -> tuple[Status, str]:
    """The solver could not go on: at a zero of the field (a heading that is undefined) or otherwise."""
    t, state = segment.times[-1], segment.states[-1]
    position = run.robot.position(state)
    speed = _heading_norm(run, mode, t, position)
    if speed <= ZERO_FIELD:
        return _vanished(run, t, position, speed)
    where = validation.rounded(position)
    message = f"the solver failed at t = {t:.6g} at {where}: {segment.message}; try a larger rtol"
    return Status.MAX_STEPS, message


def _diverged(run: _Run, segment: Segment) -> tuple[Status, str]:
    """The field stopped being finite ahead of the last accepted state (the trial steps were rejected
    until the step underflowed): a field outside its domain, or so steep that every step overflows."""
    t, where = segment.times[-1], validation.rounded(run.robot.position(segment.states[-1]))
    return Status.DIVERGED, f"the field stopped being finite after t = {t:.6g} at {where}: {segment.message}"


def _vanished(run: _Run, t: float, position: np.ndarray, speed: float) -> tuple[Status, str]:
    where = validation.rounded(position)
    if getattr(run.robot, "constant_speed", False) and len(position) > 2:  # the 3D car: (χ_x, χ_y) vanishes
        return Status.REACHED_SINGULAR_SET, (
            f"at t = {t:.6g} the horizontal part of the field vanishes at {where} (‖(χ_x, χ_y)‖ = "
            f"{speed:.1e}: the field is vertical or zero), where a constant-speed car's desired heading "
            "atan2(χ_y, χ_x) is undefined; a single integrator can follow a vertical field"
        )
    return Status.REACHED_SINGULAR_SET, (
        f"at t = {t:.6g} the field vanishes at {where} (|χ| = {speed:.1e}), "
        "where a constant-speed robot's desired heading is undefined; the unnormalized composite field "
        "has zeros in mixed areas — try normalized=True (as the paper's published runs), or a single "
        "integrator"
    )


def _switch(run: _Run, crossing: Crossing) -> Mode:
    guard = crossing.event.label
    run.switch_times.append(crossing.t)
    run.events.append(Event(crossing.t, crossing.y, f"switch:{guard.kind}", guard.obstacle))
    return guard.target


def _stopped(run: _Run, stop: _Stop) -> tuple[Status, str]:
    """Log the stop (the samples end at the last accepted step before it)."""
    run.events.append(Event(stop.t, np.array(stop.state), stop.status, None))
    position = validation.rounded(run.robot.position(np.asarray(stop.state)))
    return stop.status, (
        f"at t = {stop.t:.6g} the trajectory reached {position}, where the normalized field is undefined "
        f"({stop.detail}); start elsewhere or use normalized=False"
    )


def _record(run: _Run, segment: Segment, mode: Mode) -> None:
    """Keep a segment's samples and its logged boundary crossings."""
    run.steps += segment.steps
    if len(segment.times):
        run.pieces.append((np.array(segment.times), np.array(segment.states), mode))
    for crossing in segment.crossings:
        label = crossing.event.label
        if isinstance(label, Guard):
            continue
        kind, obstacle = label
        if not _duplicate(run.events, crossing.t, kind, obstacle):
            run.events.append(Event(crossing.t, crossing.y, kind, obstacle))


def _duplicate(events: list, t: float, kind: str, obstacle: int | None) -> bool:
    return any(abs(e.t - t) < 1e-9 and e.kind == kind and e.obstacle == obstacle for e in events[-8:])


def _finish(
    run: _Run, status: Status, message: str, t_end: float, stall_speed: float, stall_time: float
) -> Trajectory:
    times = np.concatenate([p[0] for p in run.pieces])
    states = np.concatenate([p[1] for p in run.pieces])
    sigma = np.concatenate([np.full(len(p[0]), p[2].sigma) for p in run.pieces])
    if isinstance(run.robot, SingleIntegrator):
        positions = states
    else:
        positions = np.array([run.robot.position(s) for s in states])
    stalled = status == Status.COMPLETED and _stalled(run, stall_speed, stall_time)
    if stalled:
        status = Status.STALLED
        message = (
            f"the speed stayed below {stall_speed:g} from t = {t_end - stall_time:g} on, near "
            f"{validation.rounded(positions[-1])}: the trajectory is stuck at an equilibrium; a switching "
            "field escapes it (SwitchingField)"
        )
    metrics = _metrics(run, times, positions, sigma, stalled)
    if metrics.started_in_repulsive:
        message += "; it started in a closed repulsive area (outside the safety guarantee: ξ(0) outside)"
    events = tuple(sorted(run.events, key=lambda e: e.t))
    return Trajectory(times, states, sigma, events, status, message, metrics, run.engine)


def _stalled(run: _Run, speed: float, window: float) -> bool:
    """Whether the speed stayed below ``speed`` on every sample of the last ``window`` of time."""
    t_last = run.pieces[-1][0][-1]
    if t_last - run.pieces[0][0][0] < window:
        return False
    for times, states, mode in run.pieces:
        for t, state in zip(times, states, strict=True):
            if t < t_last - window:
                continue
            velocity = run.robot.derivative(run.system, state, float(t), mode)
            if np.linalg.norm(velocity[: run.system.dim]) >= speed:
                return False
    return True


def _metrics(
    run: _Run, times: np.ndarray, positions: np.ndarray, sigma: np.ndarray, stalled: bool
) -> Metrics:
    composite = run.composite
    with np.errstate(over="ignore", invalid="ignore"):  # far away |φ| may overflow to ∞: reported as such
        path = composite.path_error(positions)  # |φ| in ℝ², ‖(φ₁, …, φₙ₋₁)‖ in ℝⁿ
        columns = [_values_over_time(o.reactive, positions, times) for o in composite.obstacles]
        obstacle_values = np.stack(columns, axis=1) if columns else np.zeros((len(times), 0))
        levels = [o.c for o in composite.obstacles]
        return compute_metrics(times, path, obstacle_values, levels, sigma, run.switch_times, stalled)


def _values_over_time(phi: Any, positions: np.ndarray, times: np.ndarray) -> np.ndarray:
    if not phi.time_varying:
        return phi.value(positions)
    return np.array([float(phi.value(p, t)) for p, t in zip(positions, times, strict=True)])

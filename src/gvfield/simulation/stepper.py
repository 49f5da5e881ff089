"""Adaptive integration with located events: DOP853 stepped by hand (internal to the simulator).

scipy's DOP853 takes the steps (8th order, error-controlled); after every *accepted* step each event
function is compared at the step's two ends and, where it changed sign in its direction, its zero is
located on the step's dense output by Brent's method to ~machine precision in t. The right-hand side
never decides anything: rejected trial stages cannot trigger an event. A terminal event whose
condition holds ends the segment at its zero; one whose condition fails is only recorded.

An event whose function is (within 1e-12 of) zero at the segment's start — the segment restarts at a
located event — is armed only once its function has left zero, so it is not found again there.

Nothing is lost to an exception from the field: a trial stage at a non-finite state, or where the
right-hand side is not finite or raises :class:`~gvfield.errors.EvaluationError` (outside the field's
domain), gets a NaN derivative, which makes scipy reject the trial step and retry it shorter (the factor
0.2 of a NaN error estimate), as the compiled core does. When the step then falls below the spacing of t
the segment ends ``"nonfinite"``, with the steps accepted so far. (scipy accepts a step whose last stage
f(t + h, y_new) alone is not finite, since that stage has no weight in the error estimate; the next step
then fails, so the segment ends at y_new.) An event function that raises ``EvaluationError`` at an
accepted step ends the segment ``"nonfinite"`` too.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validation
from ..errors import EvaluationError

__all__ = ["Crossing", "EventFunction", "Segment", "integrate_segment"]


#: scipy's message when the step falls below its smallest.
_TOO_SMALL_STEP = "Required step size is less than spacing between numbers."
#: |g| at or below this at a segment's start counts as "on the event" (a restart at a located zero).
_AT_ZERO = 1e-12


def _always(t: float, y: np.ndarray) -> bool:
    return True


@dataclass(frozen=True)
class EventFunction:
    """g(t, y) with a crossing ``direction`` (−1 down, +1 up, 0 both), terminal or not, and a label."""

    function: Callable[[float, np.ndarray], float]
    direction: int
    terminal: bool
    label: Any
    condition: Callable[[float, np.ndarray], bool] = _always
    samples: int = 0  # interior points of each step where g is also looked at (a zero pair inside a step)


@dataclass(frozen=True)
class Crossing:
    """A located zero of an event function; ``fired`` says whether it was terminal and its condition held."""

    t: float
    y: np.ndarray
    event: EventFunction
    fired: bool


@dataclass
class Segment:
    """The samples of one integration segment and how it ended."""

    times: list = field(default_factory=list)
    states: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    end: str = "running"  # "t_end", "event", "max_steps", "failed", "nonfinite", "stopped"
    message: str = ""
    steps: int = 0
    stop: tuple | None = None  # "stopped" by the compiled core: (t, y) where the right-hand side stopped


def _crossed(g_old: float, g_new: float, direction: int) -> bool:
    up = g_old < 0.0 <= g_new
    down = g_old > 0.0 >= g_new
    return (up and direction >= 0) or (down and direction <= 0)


def _locate(event: EventFunction, interpolant: Callable, t_old: float, t_new: float) -> float:
    def g(t: float) -> float:
        return event.function(t, interpolant(t))

    g_old, g_new = g(t_old), g(t_new)
    if g_old == 0.0:
        return t_old
    if g_new == 0.0 or g_old * g_new > 0.0:
        return t_new
    from scipy.optimize import brentq

    tolerance = 4 * np.finfo(float).eps * max(1.0, abs(t_new))
    return float(brentq(g, t_old, t_new, xtol=tolerance, rtol=4 * np.finfo(float).eps))


def _first_crossing(
    event: EventFunction, interpolant: Callable, t_old: float, t_new: float, g_old: float, g_new: float
) -> float | None:
    """The first zero of g in the step in the event's direction, looking at ``event.samples`` inner points.

    The inner points catch a pair of zeros between the step's ends (a step passing through a small ball).
    """
    times = np.linspace(t_old, t_new, event.samples + 2)
    values = [g_old, *(event.function(t, interpolant(t)) for t in times[1:-1]), g_new]
    for k in range(len(times) - 1):
        if _crossed(values[k], values[k + 1], event.direction):
            return _locate(event, interpolant, float(times[k]), float(times[k + 1]))
    return None


def _samples(t_old: float, t_new: float, dt: float) -> np.ndarray:
    start = math.floor(t_old / dt) + 1
    grid = np.arange(start, math.ceil(t_new / dt)) * dt
    return grid[(grid > t_old) & (grid < t_new)]


def integrate_segment(
    fun: Callable[[float, np.ndarray], np.ndarray],
    t0: float,
    y0: np.ndarray,
    t_end: float,
    events: list[EventFunction],
    options: dict,
    segment: Segment,
    restart: bool = False,
) -> Segment:
    """Integrate from ``(t0, y0)`` until ``t_end``, a firing terminal event, or ``options['max_steps']``.

    ``options``: ``rtol``, ``atol``, ``max_step``, ``max_steps``, ``output_dt``. Samples and crossings
    are appended to ``segment`` as they are accepted (an exception other than the field's
    ``EvaluationError``, such as the simulator's stop at a singular point, leaves the samples so far in
    it). ``restart``: the segment starts at a located event, so events at zero there
    are not armed yet (at the first segment every event is armed).
    """
    from scipy.integrate import DOP853

    segment.times.append(t0)
    segment.states.append(np.array(y0, dtype=float))
    guarded = _Guarded(fun)
    if not np.all(np.isfinite(guarded(t0, np.asarray(y0, dtype=float)))):
        segment.end, segment.message = "nonfinite", f"not finite at the start: {guarded.why}"
        return segment
    solver = DOP853(
        guarded, t0, y0, t_end, rtol=options["rtol"], atol=options["atol"], max_step=options["max_step"]
    )
    previous = _event_values(events, t0, y0, segment)
    if previous is None:
        return segment
    armed = [abs(value) > _AT_ZERO or not restart for value in previous]
    while solver.status == "running":
        if segment.steps >= options["max_steps"]:
            segment.end, segment.message = "max_steps", f"{segment.steps} steps"
            return segment
        guarded.why = ""
        message = _step(solver)
        segment.steps += 1
        if solver.status == "failed":
            segment.end = "nonfinite" if guarded.why else "failed"
            segment.message = f"{message} ({guarded.why})" if guarded.why else str(message)
            return segment
        interpolant = solver.dense_output()
        current = _event_values(events, solver.t, solver.y, segment)
        if current is None:
            return segment
        stop = _step_events(segment, events, previous, current, armed, interpolant, solver.t_old, solver.t)
        end_time = stop.t if stop is not None else solver.t
        for t in _samples(solver.t_old, end_time, options["output_dt"]):
            segment.times.append(float(t))
            segment.states.append(interpolant(t))
        if stop is not None:
            segment.times.append(stop.t)
            segment.states.append(stop.y)
            segment.end = "event"
            return segment
        segment.times.append(float(solver.t))
        segment.states.append(np.array(solver.y))
        previous = current
    segment.end = "t_end"
    return segment


def _step(solver: Any) -> str | None:
    """``solver.step()``, with a step whose last stage f(t + h, y_new) is not finite rejected: the solver is
    put back at the step's start (its ``t``, ``y``, ``f``) with the step shortened by the factor 0.2 of a
    rejection, and stepped again — so that, as in the compiled core, no accepted step ends where the
    field is not finite (its dense output would not be either). Relies on the fields ``t``, ``y``, ``f``
    and ``h_abs`` of scipy's ``RungeKutta`` solvers (scipy 1.17)."""
    while True:
        t, y, f = solver.t, solver.y, solver.f
        message = solver.step()
        if solver.status == "failed" or np.all(np.isfinite(solver.f)):
            return message
        step = abs(solver.t - t)
        solver.t, solver.y, solver.f, solver.status = t, y, f, "running"
        if step <= 20.0 * abs(np.spacing(t)):  # scipy's smallest step is 10 spacings: no shorter one to try
            solver.status = "failed"
            return _TOO_SMALL_STEP
        solver.h_abs = 0.2 * step


class _Guarded:
    """The right-hand side ``fun(t, y)``, with NaN where it cannot be evaluated: at a non-finite y, where it
    raises :class:`~gvfield.errors.EvaluationError`, or where its value is not finite (``why``: the last
    such case since it was cleared)."""

    def __init__(self, fun: Callable[[float, np.ndarray], np.ndarray]) -> None:
        self.fun, self.why = fun, ""

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(y)):
            self.why = f"a trial stage left the finite numbers at t = {t:.6g}"
            return np.full(np.shape(y), np.nan)
        try:
            with np.errstate(all="ignore"):
                value = np.asarray(self.fun(t, y), dtype=float)
        except EvaluationError as error:
            self.why = str(error)
            return np.full(np.shape(y), np.nan)
        if not np.all(np.isfinite(value)):
            self.why = f"the field is not finite at t = {t:.6g}, ξ = {validation.rounded(y)}"
            return np.full(np.shape(y), np.nan)
        return value


def _event_values(events: list[EventFunction], t: float, y: np.ndarray, segment: Segment) -> list | None:
    """g_k(t, y) of every event at an accepted state; None (the segment ended ``"nonfinite"``) where one
    cannot be evaluated."""
    try:
        with np.errstate(all="ignore"):
            values = [float(e.function(t, y)) for e in events]
    except EvaluationError as error:
        segment.end, segment.message = "nonfinite", f"an event function failed at t = {t:.6g}: {error}"
        return None
    if not all(math.isfinite(v) for v in values):
        where = validation.rounded(np.asarray(y, dtype=float))
        segment.end, segment.message = "nonfinite", f"an event function is not finite at t = {t:.6g}, {where}"
        return None
    return values


def _step_events(
    segment: Segment,
    events: list[EventFunction],
    previous: list,
    current: list,
    armed: list,
    interpolant: Callable,
    t_old: float,
    t_new: float,
) -> Crossing | None:
    """Locate this step's crossings in time order; return the first firing terminal one, if any."""
    found = []
    for k, event in enumerate(events):
        if not armed[k]:
            armed[k] = abs(current[k]) > _AT_ZERO
            continue
        crossing = _first_crossing(event, interpolant, t_old, t_new, previous[k], current[k])
        if crossing is not None:
            found.append((crossing, k))
    for t, k in sorted(found):
        event, y = events[k], interpolant(t)
        fired = event.terminal and bool(event.condition(t, y))
        segment.crossings.append(Crossing(t, y, event, fired))
        if fired:
            return segment.crossings[-1]
    return None

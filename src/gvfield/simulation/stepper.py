"""Adaptive integration with located events: DOP853 stepped by hand (internal to the simulator).

scipy's DOP853 takes the steps (8th order, error-controlled); after every *accepted* step each event
function is compared at the step's two ends and, where it changed sign in its direction, its zero is
located on the step's dense output by Brent's method to ~machine precision in t. The right-hand side
never decides anything: rejected trial stages cannot trigger an event. A terminal event whose
condition holds ends the segment at its zero; one whose condition fails is only recorded.

An event whose function is (within 1e-12 of) zero at the segment's start — the segment restarts at a
located event — is armed only once its function has left zero, so it is not found again there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Crossing", "EventFunction", "Segment", "integrate_segment"]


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
    end: str = "running"  # "t_end", "event", "max_steps", "failed", "stopped"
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
    are appended to ``segment`` as they are accepted, so an exception raised by ``fun`` leaves the
    samples so far in it. ``restart``: the segment starts at a located event, so events at zero there
    are not armed yet (at the first segment every event is armed).
    """
    from scipy.integrate import DOP853

    segment.times.append(t0)
    segment.states.append(np.array(y0, dtype=float))
    solver = DOP853(
        fun, t0, y0, t_end, rtol=options["rtol"], atol=options["atol"], max_step=options["max_step"]
    )
    previous = [e.function(t0, y0) for e in events]
    armed = [abs(value) > _AT_ZERO or not restart for value in previous]
    while solver.status == "running":
        if segment.steps >= options["max_steps"]:
            segment.end, segment.message = "max_steps", f"{segment.steps} steps"
            return segment
        message = solver.step()
        segment.steps += 1
        if solver.status == "failed":
            segment.end, segment.message = "failed", str(message)
            return segment
        interpolant = solver.dense_output()
        current = [e.function(solver.t, solver.y) for e in events]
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

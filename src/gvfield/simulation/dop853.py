"""One integration segment by the compiled DOP853 (:mod:`gvfield.simulation.dop853_core`), from Python.

:func:`integrate` runs scipy's DOP853 algorithm — same tableau, error estimate, step-size control, initial
step and dense output, so the same accepted steps to rounding — from ``(t0, y0)`` to ``t_end``, the first
terminal event whose condition holds, or ``max_steps``, entirely in compiled code, and returns a frozen
:class:`Dop853Result`: the accepted steps, the coefficients of each step's dense output
(:meth:`Dop853Result.sample` evaluates them anywhere in the segment), the located events and how the
segment ended (:class:`SegmentEnd`). Nothing is lost to an exception: a right-hand side that stops
(a nonzero code) or stops being finite ends the segment with a status and everything accepted so far.

The right-hand side and the events are numba-compiled functions passed as *first-class functions*::

    rhs(t, y, p, out) -> int          # out[:] = f(t, y); 0, or a code that stops the integration
    events(t, y, q, out) -> int       # out[k] = g_k(t, y) for every event k (the code is ignored)
    condition(t, y, q, k) -> int      # nonzero: terminal event k may end the segment at (t, y)

with ``t`` a float and ``y``, ``p``, ``q``, ``out`` contiguous float64 vectors (``p`` and ``q`` hold the
numbers of a structure's generated functions). :mod:`gvfield.simulation.dop853_callbacks` writes them for a
composite field from its generated kernels.

Why first-class functions — measured on Simulation I from (2, 2) over 100 s at rtol 1e-9, atol 1e-12, with
its 20 boundary events, on this project's 2-core machine (shared, so medians), numba 0.68.1:

- first-class (this module): the integrator compiles once per machine (14 – 16 s), then loads from numba's
  cache in 0.04 s; a new structure compiles only its two callbacks (0.8 s); the run takes 9.6 ms;
- a source template per structure (the field inlined): 22.5 s of compilation for each structure; 8.5 ms.

The integrator takes the callbacks as arguments of a numba ``FunctionType`` (passed as their addresses, a
``WrapperAddressProtocol`` looked up once per function), so its one machine code serves every structure and
is cached on disk (``cache=True``); a template would pay the integrator's compilation for each structure.
The price is an indirect call that LLVM cannot inline, ~30 ns for each of the ~33 000 right-hand side
evaluations (~12 % of the run). The same trajectory through ``solve_ivp(method="DOP853")`` with the compiled
``field.at`` takes 370 – 430 ms (30 – 40× longer), the stepper of :mod:`gvfield.simulation.stepper` ~3 s.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import IntEnum, unique
from typing import Any

import numpy as np
from numba.core.ccallback import CFunc
from numba.core.dispatcher import Dispatcher
from numba.core.errors import NumbaError

from ..errors import ParameterError
from ..kernels.first_class import FirstClass
from . import dop853_core as core

__all__ = ["Dop853Result", "EventSet", "SegmentEnd", "integrate"]

_EPS = float(np.finfo(float).eps)


@unique
class SegmentEnd(IntEnum):
    """How a segment ended.

    Members
    -------
    COMPLETED
        Integrated to ``t_end``.
    EVENT
        A terminal event whose condition holds was crossed: the segment ends at its zero.
    MAX_STEPS
        ``max_steps`` steps were accepted before ``t_end``.
    STEP_TOO_SMALL
        The step size fell below 10 spacings of t (scipy's "Required step size is less than spacing
        between numbers").
    NONFINITE
        The right-hand side stopped being finite: the trial steps were rejected until the step was too
        small (or f(t0, y0) was not finite).
    STOPPED
        A callback returned a nonzero code (``stop_code``, at ``stop_t``, ``stop_y``).
    """

    COMPLETED = core.COMPLETED
    EVENT = core.EVENT
    MAX_STEPS = core.MAX_STEPS
    STEP_TOO_SMALL = core.STEP_TOO_SMALL
    NONFINITE = core.NONFINITE
    STOPPED = core.STOPPED


@dataclass(frozen=True)
class EventSet:
    """m event functions g_k(t, y), compiled together, and how each is treated.

    Attributes
    ----------
    function
        ``events(t, y, q, out) -> int``: writes g_k(t, y) into ``out[k]`` (``out`` has m entries).
    directions
        ``(m,)``: −1 counts only downward crossings (g from > 0 to ≤ 0), +1 only upward, 0 both.
    terminal
        ``(m,)``: whether a crossing of event k ends the segment (if its condition holds there).
    params
        ``q``, the numbers ``function`` and ``condition`` read.
    samples
        ``(m,)``: inner points of each step where g_k is also looked at, on the dense output (a pair of
        zeros inside one step); default none.
    condition
        ``condition(t, y, q, k) -> int``: nonzero where terminal event k fires; default always.
    """

    function: Any
    directions: Any
    terminal: Any
    params: Any = ()
    samples: Any = None
    condition: Any = core.always

    def __post_init__(self) -> None:
        directions = _integers("events.directions", self.directions)
        m = len(directions)
        if not np.all(np.isin(directions, (-1, 0, 1))):
            raise ParameterError("events.directions", "−1, 0 or +1 for each event", self.directions)
        terminal = np.asarray(self.terminal)
        if terminal.shape != (m,) or terminal.dtype.kind not in "bi" or not np.all(np.isin(terminal, (0, 1))):
            raise ParameterError("events.terminal", f"{m} booleans, one for each direction", self.terminal)
        samples = (
            np.zeros(m, dtype=np.int64) if self.samples is None else _integers("events.samples", self.samples)
        )
        if samples.shape != (m,) or np.any(samples < 0):
            raise ParameterError("events.samples", f"{m} counts ≥ 0, one for each direction", self.samples)
        object.__setattr__(self, "directions", directions)
        object.__setattr__(self, "terminal", np.array(terminal, dtype=np.bool_, order="C"))
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "params", _vector("events.params", self.params))
        _compiled("events.function", self.function)  # compiles it, or says why it cannot be compiled
        _compiled("events.condition", self.condition, "condition")

    @property
    def count(self) -> int:
        """m, the number of event functions."""
        return len(self.directions)


@dataclass(frozen=True)
class Dop853Result:
    """A segment integrated by :func:`integrate`.

    Attributes
    ----------
    status
        How it ended (:class:`SegmentEnd`).
    t, y
        The accepted steps' ends ``(s + 1,)`` and states ``(s + 1, n)``, from ``(t0, y0)``.
    dense
        ``(s, 7, n)``: the coefficients F of each step's interpolant, y(t) = y_i + (((F₆ x + F₅)(1 − x)
        + F₄) x + … + F₀) x with x = (t − t_i)/(t_{i+1} − t_i) (scipy's ``Dop853DenseOutput``).
    event_t, event_y, event_index, event_fired
        The located crossings in time order ``(e,)``, ``(e, n)``, ``(e,)``, ``(e,)``: time, state on the
        dense output, which event function, and whether it ended the segment (the last one, if any).
    end_t, end_y
        Where the segment ends: the last step's end, or the firing event's zero.
    stop_code, stop_t, stop_y
        For :attr:`SegmentEnd.STOPPED`: the callback's code and the (t, y) it was called with (0 and NaN
        otherwise).
    nfev, rejected
        Right-hand side evaluations (as scipy's ``nfev`` with a dense output at every step) and rejected
        trial steps.
    next_step
        The step size the control proposes after the last step (scipy's ``h_abs``).
    """

    status: SegmentEnd
    t: np.ndarray
    y: np.ndarray
    dense: np.ndarray
    event_t: np.ndarray
    event_y: np.ndarray
    event_index: np.ndarray
    event_fired: np.ndarray
    end_t: float
    end_y: np.ndarray
    stop_code: int
    stop_t: float
    stop_y: np.ndarray
    nfev: int
    rejected: int
    next_step: float

    @property
    def steps(self) -> int:
        """The number of accepted steps."""
        return len(self.dense)

    def sample(self, times: Any) -> np.ndarray:
        """The dense output at ``times`` (any shape, within ``[t[0], end_t]``): states ``(*shape, n)``.

        A time on a step boundary is taken on the earlier step (scipy's ``OdeSolution``); each value is
        computed as scipy's ``Dop853DenseOutput`` computes it, so they agree to the last bit.
        """
        times = np.asarray(times, dtype=float)
        if times.size and not (np.all(times >= self.t[0]) and np.all(times <= self.end_t)):
            raise ParameterError("times", f"within the segment [{self.t[0]}, {self.end_t}]", times)
        flat = times.reshape(-1)
        if self.steps == 0:
            return np.broadcast_to(self.y[0], (*times.shape, self.y.shape[1])).copy()
        i = np.clip(np.searchsorted(self.t, flat, side="left") - 1, 0, self.steps - 1)
        x = ((flat - self.t[i]) / (self.t[i + 1] - self.t[i]))[:, None]
        coefficients = self.dense[i]
        values = np.zeros((len(flat), self.y.shape[1]))
        for r in range(coefficients.shape[1]):
            values += coefficients[:, -1 - r]
            values *= x if r % 2 == 0 else 1 - x
        values += self.y[i]
        return values.reshape(*times.shape, self.y.shape[1])

    def samples(self, output_dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The segment's samples as :func:`gvfield.simulation.stepper.integrate_segment` keeps them: the
        start, every step's end, and the grid k·``output_dt`` strictly inside the steps, on the dense output,
        up to where the segment ends (a firing event's zero ends them, the rest of its step is left out).

        Returns ``(times (N,), states (N, n))``, the times increasing.
        """
        dt = _number("output_dt", output_dt, 0.0)
        fired = self.status == SegmentEnd.EVENT
        ends, states = (self.t[:-1], self.y[:-1]) if fired else (self.t, self.y)
        k = np.arange(math.floor(self.t[0] / dt) + 1, math.ceil(self.end_t / dt))
        grid = k * dt
        grid = grid[(grid > self.t[0]) & (grid < self.end_t) & ~np.isin(grid, self.t)]
        times = np.concatenate([ends, grid, [self.end_t] if fired else []])
        values = np.concatenate(
            [states, self.sample(grid), [self.end_y] if fired else np.zeros((0, len(self.end_y)))]
        )
        order = np.argsort(times, kind="stable")
        return times[order], values[order]


@functools.cache
def _no_events() -> EventSet:
    return EventSet(core.no_events, np.zeros(0, np.int64), np.zeros(0, np.bool_))


def _integers(name: str, value: Any) -> np.ndarray:
    array = np.asarray(value)
    if array.ndim != 1 or (array.size and array.dtype.kind not in "iub"):
        raise ParameterError(name, "a sequence of integers", value)
    return np.array(array, dtype=np.int64, order="C")  # a writable copy: the kernel takes no read-only array


def _vector(name: str, value: Any) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, "a vector of numbers", value) from None
    if array.ndim != 1:
        raise ParameterError(name, "a vector of numbers", value)
    return np.array(array, order="C")  # a writable copy (a read-only array has another numba type)


_ADDRESSES: dict[tuple[Dispatcher, str], FirstClass] = {}
_KINDS = {"function": core.FUNCTION_TYPE, "condition": core.CONDITION_TYPE}


def _compiled(name: str, function: Any, kind: str = "function") -> Any:
    """``function`` (a numba-compiled function) as a first-class function of the type ``_KINDS[kind]``."""
    if isinstance(function, FirstClass | CFunc):
        return function
    if not isinstance(function, Dispatcher):
        raise ParameterError(name, "a numba-compiled function (numba.njit)", function)
    address = _ADDRESSES.get((function, kind))
    if address is None:
        try:
            address = _ADDRESSES[function, kind] = FirstClass(function, _KINDS[kind])
        except (NumbaError, TypeError) as error:  # a type error, or a signature of another arity
            message = str(error).strip().splitlines()[0]
            raise ParameterError(
                name, f"compilable as {_KINDS[kind].signature} ({message})", function
            ) from None
    return address


def _number(name: str, value: Any, low: float, high: float = math.inf, closed: bool = False) -> float:
    """A float in (low, high] (``closed``: [low, high])."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ParameterError(name, "a number", value)
    number = float(value)
    if not (low <= number if closed else low < number) or not number <= high or math.isnan(number):
        bracket = "[" if closed else "("
        raise ParameterError(name, f"a number in {bracket}{low:g}, {high:g}]", value)
    return number


def _options(y0: np.ndarray, t0: float, t_end: float, options: dict) -> tuple:
    """rtol (raised to 100ε as scipy does), atol ``(n,)``, max_step, first_step (0: choose), max_steps."""
    rtol = max(_number("rtol", options["rtol"], 0.0, math.inf), 100 * _EPS)
    atol = np.asarray(options["atol"], dtype=float) if not isinstance(options["atol"], bool) else None
    if atol is None or atol.ndim > 1 or atol.size not in (1, len(y0)) or not np.all(np.isfinite(atol)):
        raise ParameterError("atol", f"a number ≥ 0 or {len(y0)} of them", options["atol"])
    if np.any(atol < 0):
        raise ParameterError("atol", "≥ 0", options["atol"])
    atol = np.array(np.broadcast_to(atol, y0.shape), dtype=float, order="C")
    max_step = _number("max_step", options["max_step"], 0.0)
    first = options["first_step"]
    first_step = 0.0 if first is None else _number("first_step", first, 0.0, t_end - t0)
    max_steps = options["max_steps"]
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer) or max_steps < 0:
        raise ParameterError("max_steps", "an integer ≥ 0", max_steps)
    return rtol, atol, max_step, first_step, int(max_steps)


def _start(y0: Any, t0: Any, t_end: Any) -> tuple[np.ndarray, float, float]:
    state = _vector("y0", y0)
    if state.size == 0 or not np.all(np.isfinite(state)):
        raise ParameterError("y0", "a non-empty vector of finite numbers", y0)
    start = _number("t0", t0, -math.inf, math.inf, closed=True)
    if not math.isfinite(start):
        raise ParameterError("t0", "finite", t0)
    end = _number("t_end", t_end, start, math.inf, closed=True)
    if not math.isfinite(end):
        raise ParameterError("t_end", f"finite and ≥ t0 = {start:g}", t_end)
    return state, start, end


def integrate(
    rhs: Any,
    t0: float,
    y0: Any,
    t_end: float,
    *,
    params: Any = (),
    events: EventSet | None = None,
    restart: bool = False,
    rtol: float = 1e-3,
    atol: Any = 1e-6,
    max_step: float = math.inf,
    first_step: float | None = None,
    max_steps: int = 1_000_000,
) -> Dop853Result:
    """Integrate y' = f(t, y) from ``(t0, y0)`` to ``t_end`` with DOP853 and located events, compiled.

    Parameters
    ----------
    rhs
        ``rhs(t, y, p, out) -> int``, numba-compiled: f(t, y) into ``out``; a nonzero return ends the
        segment (:attr:`SegmentEnd.STOPPED`). A non-finite f rejects the trial step (smaller steps).
    t0, y0, t_end
        The start (y0 of shape ``(n,)``, finite) and the end time, ``t_end ≥ t0``.
    params
        ``p``, the numbers ``rhs`` reads.
    events
        The event functions (:class:`EventSet`); none by default.
    restart
        The segment restarts at a located event: an event within 1e-12 of zero at ``(t0, y0)`` is armed
        only once it has left zero.
    rtol, atol, max_step, first_step
        As scipy's ``DOP853``: tolerances (``atol`` a number or ``(n,)``; rtol below 100ε is raised to
        100ε), the largest step, the first step (None: scipy's choice, ``select_initial_step``).
    max_steps
        Accepted steps allowed before :attr:`SegmentEnd.MAX_STEPS`.

    Returns
    -------
    Dop853Result
    """
    state, start, end = _start(y0, t0, t_end)
    rtol, atol, max_step, first, max_steps = _options(
        state, start, end,
        {"rtol": rtol, "atol": atol, "max_step": max_step, "first_step": first_step, "max_steps": max_steps},
    )  # fmt: skip
    rhs = _compiled("rhs", rhs)
    if events is not None and not isinstance(events, EventSet):
        raise ParameterError("events", "an EventSet or None", events)
    events = events or _no_events()
    function = _compiled("events.function", events.function)
    condition = _compiled("events.condition", events.condition, "condition")
    out = core.integrate_kernel()(
        rhs, function, condition, start, state, end, _vector("params", params), events.params,
        rtol, atol, max_step, first, max_steps, events.directions, events.terminal, events.samples,
        bool(restart),
    )  # fmt: skip
    status, _, t, y, dense, event_t, event_y, event_index, event_fired, end_t, end_y, stop, counts, h = out
    return Dop853Result(
        SegmentEnd(status), t, y, dense, event_t, event_y, event_index, event_fired, float(end_t), end_y,
        int(counts[3]), float(stop[0]), stop[1:], int(counts[0]), int(counts[2]), float(h),
    )  # fmt: skip

"""One integration segment of :func:`~gvfield.simulate` on the compiled DOP853 (internal to the simulator).

:func:`integrate_compiled` is :func:`gvfield.simulation.stepper.integrate_segment` for a single integrator
on a :class:`~gvfield.model.composite.CompositeField` (static or moving obstacles, ℝⁿ), in one mode of a
:class:`~gvfield.switching.field.SwitchingField` or on a baseline (:mod:`gvfield.baselines`), and for a car
on a composite field, in one mode of a switching field or on a baseline: the same algorithm (scipy's DOP853,
events located by Brent's method on the dense output of accepted steps) run by
:func:`gvfield.simulation.dop853.integrate` on the field's compiled callbacks
(:func:`gvfield.simulation.dop853_callbacks.composite_callbacks`: ξ̇ = χ_c(ξ, t) and the four boundary events
of each obstacle, in the simulator's order; :func:`~gvfield.simulation.dop853_callbacks.baseline_callbacks`:
ξ̇ = the baseline's command and the events of the composite it wraps, the obstacles the simulator watches;
:func:`gvfield.simulation.switching_callbacks.mode_callbacks`: the mode's field, χ_c or χ_Rδ, and those events
followed by the mode's guards, with their conditions and inner samples;
:func:`gvfield.simulation.car_callbacks.car_callbacks` for the cars on a composite field or a baseline, and
:func:`gvfield.simulation.car_switching_callbacks.car_switching_callbacks` in each mode of a switching field:
the car's laws on χ_c or χ_Rδ and its exact Jacobian, the mode's events, then the heading's). It fills the
same :class:`~gvfield.simulation.stepper.Segment` — samples (start, step ends, the output grid inside the
steps, the event), crossings labelled ``(kind, obstacle)`` or by their
:class:`~gvfield.model.hybrid.Guard`, steps, how it ended — so the simulator treats both alike.

How the compiled statuses map to the stepper's ends:

- ``COMPLETED`` → ``"t_end"``, ``EVENT`` (entering a closed repulsive area) → ``"event"``,
  ``MAX_STEPS`` → ``"max_steps"``;
- ``STOPPED`` (the right-hand side met a singular point of the field) → ``"stopped"``, with the (t, y) of
  that evaluation in ``Segment.stop`` (the stepper raises from the right-hand side there);
- ``STEP_TOO_SMALL`` → ``"failed"`` with scipy's message, ``NONFINITE`` → ``"nonfinite"``: where the field
  is not finite both paths reject the trial step (scipy's rule for a NaN error estimate) and end
  ``"nonfinite"`` once the step underflows.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np

from ..baselines import Baseline
from ..model.composite import CompositeField
from ..model.hybrid import COMPOSITE, Mode
from ..switching.field import SwitchingField
from .car_callbacks import car_callbacks
from .car_switching_callbacks import car_switching_callbacks
from .dop853 import SegmentEnd, integrate
from .dop853_callbacks import baseline_callbacks, composite_callbacks
from .robots import Dubins3D, SingleIntegrator, Unicycle
from .stepper import Crossing, EventFunction, Segment
from .switching_callbacks import GUARD_KINDS, ModeCallbacks, mode_callbacks, switching_module

__all__ = ["compiled_reason", "integrate_compiled"]

#: scipy's DOP853 message when the step falls below the spacing of t (also where the field is not finite).
TOO_SMALL_STEP = "Required step size is less than spacing between numbers."

_ENDS = {
    SegmentEnd.COMPLETED: "t_end",
    SegmentEnd.EVENT: "event",
    SegmentEnd.MAX_STEPS: "max_steps",
    SegmentEnd.STEP_TOO_SMALL: "failed",
    SegmentEnd.NONFINITE: "nonfinite",
    SegmentEnd.STOPPED: "stopped",
}


def compiled_reason(system: Any, robot: Any) -> str | None:
    """Why ``simulate(system, …, robot=robot)`` cannot run on the compiled core (None: it can).

    The compiled core runs a :class:`~gvfield.simulation.robots.SingleIntegrator` on a
    :class:`~gvfield.model.composite.CompositeField` or a :class:`~gvfield.switching.field.SwitchingField`
    (whose guards are those of :mod:`gvfield.switching.guards`), and a
    :class:`~gvfield.simulation.robots.Unicycle` or :class:`~gvfield.simulation.robots.Dubins3D` on either
    (in both modes of the automaton); a baseline (:class:`~gvfield.baselines.base.Baseline` with compiled
    kernels) drives any of the three robots on its compiled command with its composite's boundary events.
    """
    if isinstance(system, Baseline):
        if not callable(getattr(system, "kernel_lines", None)):
            return f"the baseline {type(system).__name__} (no compiled kernels)"
        if type(robot) not in (SingleIntegrator, Unicycle, Dubins3D):
            return f"the robot {type(robot).__name__} (not compiled)"
        return None
    if type(robot) not in (SingleIntegrator, Unicycle, Dubins3D):
        return f"the robot {type(robot).__name__} (not compiled)"
    if type(system) is SwitchingField:
        modes = [COMPOSITE, *(Mode(2, s.index) for s in system.switching if s.enabled)]
        unknown = {g.kind for mode in modes for g in system.guards(mode)} - set(GUARD_KINDS)
        return f"the guards {sorted(unknown)} (not compiled)" if unknown else None
    if type(system) is not CompositeField:
        return f"the system {type(system).__name__} (only a CompositeField or a SwitchingField is compiled)"
    return None


def _not_evaluated(t: float, y: np.ndarray) -> float:
    raise AssertionError("a compiled event's label is not evaluated in Python")


#: id(field) → {mode: its callbacks and labelled events}, dropped when the field is collected (a field need
#: not be hashable).
_CALLBACKS: dict[int, dict[tuple, tuple[ModeCallbacks, tuple[EventFunction, ...]]]] = {}


def _mode_callbacks(field: Any, mode: Mode, robot: Any) -> ModeCallbacks:
    if type(robot) is not SingleIntegrator:
        if type(field) is SwitchingField:
            return car_switching_callbacks(field, mode, robot)
        return car_callbacks(field, robot)
    if type(field) is CompositeField or isinstance(field, Baseline):
        c = composite_callbacks(field) if type(field) is CompositeField else baseline_callbacks(field)
        return ModeCallbacks(c.rhs, c.params, c.events, c.labels)
    return mode_callbacks(field, switching_module(field), mode)


def _callbacks(field: Any, mode: Mode, robot: Any) -> tuple[ModeCallbacks, tuple[EventFunction, ...]]:
    """The compiled callbacks of ``robot`` in ``mode`` and one labelled :class:`EventFunction` per event
    (memoized)."""
    modes = _CALLBACKS.get(id(field))
    if modes is None:
        modes = _CALLBACKS[id(field)] = {}
        weakref.finalize(field, _CALLBACKS.pop, id(field), None)
    found = modes.get((mode, robot))
    if found is None:
        callbacks = _mode_callbacks(field, mode, robot)
        events = callbacks.events
        labels = tuple(
            EventFunction(_not_evaluated, int(d), bool(terminal), label, samples=int(k))
            for d, terminal, label, k in zip(
                events.directions, events.terminal, callbacks.labels, events.samples, strict=True
            )
        )
        found = modes[mode, robot] = (callbacks, labels)
    return found


def integrate_compiled(
    field: CompositeField | SwitchingField | Baseline,
    mode: Mode,
    t0: float,
    y0: np.ndarray,
    t_end: float,
    options: dict,
    segment: Segment,
    restart: bool = False,
    robot: Any = None,
) -> Segment:
    """Integrate ``robot`` (a single integrator: ξ̇ = χ_σ(ξ, t), χ_c for a composite field; or a car) in
    ``mode`` from ``(t0, y0)`` as :func:`~gvfield.simulation.stepper.integrate_segment`.

    ``options``: ``rtol``, ``atol``, ``max_step``, ``max_steps``, ``output_dt``. Fills ``segment``: samples
    ``times`` ``(N,)`` and ``states`` ``(N, n)`` (arrays), ``crossings``, ``steps``, ``end`` and ``message``;
    for ``end == "stopped"``, ``stop`` = (t, y) where the field is singular.
    """
    robot = SingleIntegrator() if robot is None else robot
    callbacks, labels = _callbacks(field, mode, robot)
    result = integrate(
        callbacks.rhs, t0, y0, t_end,
        params=callbacks.params, events=callbacks.events, restart=restart, rtol=options["rtol"],
        atol=options["atol"], max_step=options["max_step"], max_steps=max(int(options["max_steps"]), 0),
    )  # fmt: skip
    segment.times, segment.states = result.samples(options["output_dt"])
    segment.steps = result.steps
    segment.crossings.extend(
        Crossing(float(t), np.array(y), labels[k], bool(fired))
        for t, y, k, fired in zip(
            result.event_t, result.event_y, result.event_index, result.event_fired, strict=True
        )
    )
    segment.end = _ENDS[result.status]
    if result.status == SegmentEnd.MAX_STEPS:
        segment.message = f"{result.steps} steps"
    elif segment.end == "failed":
        segment.message = TOO_SMALL_STEP
    elif segment.end == "nonfinite":
        segment.message = f"{TOO_SMALL_STEP} (the field is not finite there)"
    elif result.status == SegmentEnd.STOPPED:
        segment.stop = (result.stop_t, np.array(result.stop_y))
    return segment

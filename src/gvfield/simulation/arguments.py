"""The arguments of :func:`~gvfield.simulation.simulator.simulate`, validated: the robot and its start,
the horizon (bounded up front), the solver's options and the stall test."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.hybrid import HybridField
from .robots import Robot

__all__ = ["MAX_SAMPLES", "solver_options", "stall_arguments", "validated_start"]


#: The most output samples (t_final / output_dt) one call may produce: the work and memory of a run are
#: bounded up front (max_steps bounds the solver's steps).
MAX_SAMPLES = 10_000_000


def validated_start(system: HybridField, x0: Any, t_final: Any, robot: Robot) -> tuple[np.ndarray, float]:
    """(the start ``(n_state,)``, the horizon): a robot model, a finite state of its size, t_final > 0."""
    if not all(callable(getattr(robot, name, None)) for name in ("state_dim", "position", "derivative")):
        rule = "a robot model (SingleIntegrator, Unicycle or Dubins3D of gvfield.simulation.robots)"
        raise ParameterError("robot", rule, robot)
    n_state = robot.state_dim(system.dim)
    rule = f"a state of {n_state} real numbers for {type(robot).__name__}"
    state = validation.real_array(x0, "x0", rule)
    if state.shape != (n_state,):
        raise ParameterError("x0", rule, x0)
    if not np.all(np.isfinite(state)):
        raise ParameterError("x0", "finite", x0)
    return state, validation.positive_float("t_final", t_final)


def solver_options(t_end: float, numbers: dict[str, Any], max_steps: Any) -> dict[str, Any]:
    """The solver's options, validated: positive tolerances and steps, an integer max_steps ≥ 1 and at
    most :data:`MAX_SAMPLES` output samples."""
    options = {}
    for name, value in numbers.items():
        number = validation.real_float(name, value)
        if not number > 0.0 or (name != "max_step" and not math.isfinite(number)):
            raise ParameterError(name, "a positive number", value)
        options[name] = number
    samples = t_end / options["output_dt"]
    if samples > MAX_SAMPLES:
        raise ParameterError(
            "t_final",
            f"at most {MAX_SAMPLES:.0e} output samples: t_final / output_dt ≤ {MAX_SAMPLES:.0e} (here "
            f"{samples:.3g}); shorten the horizon or raise output_dt",
            t_end,
        )
    return {**options, "max_steps": validation.count("max_steps", max_steps)}


def stall_arguments(stall_speed: Any, stall_time: Any) -> tuple[float, float]:
    """(stall_speed ≥ 0, stall_time > 0), both finite, or :class:`ParameterError`."""
    speed = validation.finite_float("stall_speed", stall_speed)
    if speed < 0.0:
        raise ParameterError("stall_speed", "a finite number ≥ 0", stall_speed)
    return speed, validation.positive_float("stall_time", stall_time)

"""Deployment: one state in, one command out, per control tick.

``Controller(field, robot)(state, t)`` (the state first, as every field is called with ``(points, t)``)
returns

- for a :class:`~gvfield.simulation.robots.SingleIntegrator`: the velocity command χ_c(t, ξ), shape ``(n,)``,
  in any dimension n;
- for a :class:`~gvfield.simulation.robots.Unicycle`: the turn rate u_θ = θ̇_d + k_θ sin(θ_d − θ) (a float),
  from one compiled call that gives χ_c, its exact Jacobian and ∂χ_c/∂t, and a compiled heading law;
- for a :class:`~gvfield.simulation.robots.Dubins3D` (3D field): the commands ``(u_θ, u_z)`` (a tuple of
  floats), u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±u_max) first, then u_θ with χ̇ = J (s cos θ, s sin θ, u_z) + ∂χ/∂t
  (the compiled laws of :mod:`gvfield.simulation.laws`, which the batch loops of cars run too);
- for a switching field (in any dimension n, as the batch kernels of :mod:`gvfield.batch.switching`): the
  same commands for χ_σ, with the mode kept between ticks (in mode 2 the laws take χ_Rδ, its Jacobian
  and ∂χ_Rδ/∂t = 0);
- for a baseline of :mod:`gvfield.baselines`: the same commands for its field, from its generated kernels
  (:mod:`gvfield.baselines.kernels`, the point functions' signatures are the composite's).

The compiled point functions of an n-dimensional field are ``point_field(x0, …, x{n−1}, t, p) -> (r0, …,
r{n−1}, flag)`` and ``point_derivatives(x0, …, x{n−1}, t, p) -> (r0, …, r{n−1}, J00, J01, …, J{n−1}{n−1}
(row-major), d0, …, d{n−1} (∂χ/∂t), flag)``; the compiled laws take their outputs as they come.

Each tick takes a few microseconds (``benchmarks/bench_simulate.py`` reports the medians); the kernels
are compiled (or loaded from the cache) when the controller is built, not at the first tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import validation
from ..baselines import Baseline
from ..batch.switching import switching_arrays, switching_module
from ..errors import ParameterError, SingularPointError
from ..model.composite import CompositeField
from ..simulation.laws import dubins3d_commands, unicycle_turn_rate
from ..simulation.robots import Dubins3D, Robot, SingleIntegrator, Unicycle
from ..switching.field import SwitchingField

__all__ = ["Controller"]


def _limit(value: float | None) -> float:
    """A robot's limit for the compiled laws: ∞ for None (no limit)."""
    return math.inf if value is None else value


class Controller:
    """The guiding-vector-field control law of a robot, evaluated one tick at a time.

    Parameters
    ----------
    field
        A composite field (2D for a unicycle, 3D for a Dubins3D), a baseline of :mod:`gvfield.baselines` (its
        generated kernels; ``field`` is then the composite it wraps), or a switching field (in ℝⁿ): the
        controller then keeps the mode σ between ticks, switching when the state entered a band E^ε_i
        since the last tick (or jumped over it) and back when φᵢ ≥ 0 inside an ε_o ball — the automaton
        of eq. eqswitch, decided at the ticks. ``mode`` is −1 for σ = 1, else the active obstacle.
    robot
        :class:`~gvfield.simulation.robots.SingleIntegrator` (default),
        :class:`~gvfield.simulation.robots.Unicycle` or :class:`~gvfield.simulation.robots.Dubins3D`.

    Examples
    --------
    >>> from gvfield import Unicycle, circle, CompositeField
    >>> control = Controller(CompositeField(circle((0, 0), 2)), Unicycle(speed=1.0, k_theta=3.0))
    >>> round(control((2.0, 0.0, math.pi / 2), 0.0), 6)  # on the path, heading along it
    0.5
    """

    def __init__(self, field: Any, robot: Robot | None = None) -> None:
        self.switching = field if isinstance(field, SwitchingField) else None
        self.baseline = field if isinstance(field, Baseline) else None
        wrapped = self.switching is not None or self.baseline is not None
        composite = field.composite if wrapped else field
        if not isinstance(composite, CompositeField):
            rule = "a CompositeField or a SwitchingField (or a baseline of gvfield.baselines)"
            raise ParameterError("field", rule, type(field).__name__)
        self.field = composite
        self.robot = SingleIntegrator() if robot is None else robot
        self._command = self._law(self.robot)
        self._dim, self._n = self.robot.state_dim(composite.dim), composite.dim
        compiled = composite.compiled if self.baseline is None else self.baseline.compiled
        self._params = compiled.params
        self._point_field = compiled.point_field
        self._point_derivatives = compiled.point_derivatives
        origin = (1.0,) * self._n
        self._point_field(*origin, 0.0, self._params)  # compile now, not at the first tick
        self._point_derivatives(*origin, 0.0, self._params)
        if self.switching is not None:
            self._init_switching()

    def _law(self, robot: Robot) -> Callable:
        """The command of ``robot`` (a bound method); its compiled law is compiled (or loaded) now."""
        if isinstance(robot, SingleIntegrator):
            return self._velocity
        if not isinstance(robot, Unicycle | Dubins3D):
            raise ParameterError(
                "robot", "a SingleIntegrator, a Unicycle or a Dubins3D", type(robot).__name__
            )
        self._heading = robot.heading_index
        self._law_args = (robot.speed, robot.k_theta, _limit(robot.max_turn_rate))
        if isinstance(robot, Unicycle):
            unicycle_turn_rate(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, *self._law_args)
            return self._turn
        self._law_args = (*self._law_args, _limit(robot.max_climb_rate))
        dubins3d_commands(1.0, 0.0, 0.0, *(0.0,) * 12, 0.0, *self._law_args)
        return self._turn_and_climb

    def _init_switching(self) -> None:
        """The switching field's compiled module and arrays, the automaton reset (compiled or loaded now)."""
        self._module, self._q, self._sw = switching_module(self.switching)
        self._band, self._exits = switching_arrays(self.switching)
        self._values = np.empty(len(self.field.obstacles))
        self._previous = np.empty(len(self.field.obstacles))
        self._zeros = (0.0,) * self._n  # ∂χ_Rδ/∂t: the obstacles are static
        self.reset()
        origin = (1.0,) * self._n
        self._module.obstacle_values(*origin, 0.0, self._q, self._values)  # compile now
        self._module.band_entered(self._values, self._values, self._band)
        self._module.in_exit(*origin, 0.0, 0, self._exits)
        if len(self._values):
            self._module.perturbed(0, *origin, 0.0, self._q, self._sw)
            self._module.perturbed_derivatives(0, *origin, 0.0, self._q, self._sw)

    def reset(self) -> None:
        """Forget the mode: the next tick starts the automaton afresh (σ = 1 unless inside a band)."""
        self.mode, self._started = -1, False

    def __call__(self, state: Any, t: float = 0.0) -> Any:
        """The command for ``state`` at time ``t``: velocity ``(n,)``, turn rate, or ``(u_θ, u_z)``."""
        *numbers, t = validation.point_scalars(state, t, self._dim, name="state")
        state, point = numbers, tuple(numbers[: self._n])
        if self.switching is not None:
            self._update_mode(point, t)
            if self.mode >= 0:
                return self._perturbed_command(point, t, state)
        return self._command(point, t, state)

    def _velocity(self, point: tuple[float, ...], t: float, state: Any) -> np.ndarray:
        """The single integrator's command χ_c(t, ξ), shape ``(n,)``."""
        *values, flag = self._point_field(*point, t, self._params)
        if flag:
            self._raise(t, state)
        return np.array(values)

    def _turn(self, point: tuple[float, ...], t: float, state: Any) -> float:
        """The 2D car's turn rate u_θ."""
        *out, flag = self._point_derivatives(*point, t, self._params)
        if flag:
            self._raise(t, state)
        return self._turn_law(out, point, t, state)

    def _turn_law(self, out: list, point: tuple[float, ...], t: float, state: Any) -> float:
        """u_θ from (χ, J row-major, ∂χ/∂t) ``out``, ``(n + n² + n,)``."""
        return unicycle_turn_rate(*out, float(state[self._heading]), *self._law_args)

    def _turn_and_climb(self, point: tuple[float, ...], t: float, state: Any) -> tuple[float, float]:
        """The 3D car's commands (u_θ, u_z)."""
        *out, flag = self._point_derivatives(*point, t, self._params)
        if flag:
            self._raise(t, state)
        return self._climb_law(out, point, t, state)

    def _climb_law(self, out: list, point: tuple[float, ...], t: float, state: Any) -> tuple[float, float]:
        """(u_θ, u_z) from (χ, J row-major, ∂χ/∂t) ``out``, ``(n + n² + n,)``; raises where χ is vertical."""
        u_theta, u_z = dubins3d_commands(*out, float(state[self._heading]), *self._law_args)
        if not math.isfinite(u_z):
            raise SingularPointError(
                f"the field is vertical at {list(point)} (t = {t}): the 3D Dubins car's heading is undefined "
                "and its climb rate s χ_z/‖(χ_x, χ_y)‖ unbounded; set max_climb_rate"
            )
        return u_theta, u_z

    def _perturbed_command(self, point: tuple[float, ...], t: float, state: Any) -> Any:
        """The command in mode 2: χ_Rδ of the active obstacle ``(n,)``, or a car's law along it."""
        if isinstance(self.robot, SingleIntegrator):
            return np.array(self._module.perturbed(self.mode, *point, t, self._q, self._sw))
        out = self._module.perturbed_derivatives(self.mode, *point, t, self._q, self._sw)
        law = self._turn_law if isinstance(self.robot, Unicycle) else self._climb_law
        return law((*out, *self._zeros), point, t, state)

    def _update_mode(self, point: tuple[float, ...], t: float) -> None:
        """The automaton, decided between the last tick and this one."""
        module, values = self._module, self._values
        module.obstacle_values(*point, t, self._q, values)
        if not self._started:
            self.mode = int(module.in_band(values, self._band))
            self._started = True
        elif self.mode < 0:
            self.mode = int(module.band_entered(self._previous, values, self._band))
        elif module.in_exit(*point, values[self.mode], self.mode, self._exits):
            self.mode = -1
        self._previous[:] = values

    def _raise(self, t: float, state: Any) -> None:
        """Raise the field's own error for this point (singular, not finite, or a bad state)."""
        point = np.asarray(state, dtype=float)[: self.field.dim]
        if self.baseline is not None:
            self.baseline.value_and_jacobian(point, t)
        else:
            self.field.derivatives_at(point, t)
        raise SingularPointError(f"the field is undefined at {point.tolist()} (t = {t})")

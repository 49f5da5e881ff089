"""Deployment: one state in, one command out, per control tick.

``Controller(field, robot)(t, state)`` returns

- for a :class:`~gvfield.robots.SingleIntegrator`: the velocity command χ_c(t, ξ), shape ``(n,)``;
- for a :class:`~gvfield.robots.Unicycle`: the turn rate u_θ = θ̇_d + k_θ sin(θ_d − θ) (a float), from one
  compiled call that gives χ_c, its exact Jacobian and ∂χ_c/∂t, and a compiled heading law;
- for a switching field: the same commands for χ_σ, with the mode kept between ticks.

Each tick takes a few microseconds (``benchmarks/bench_simulate.py`` reports the medians); the kernels
are compiled (or loaded from the cache) when the controller is built, not at the first tick.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from .composite import CompositeField
from .errors import ParameterError, SingularPointError
from .robots import Robot, SingleIntegrator, Unicycle

__all__ = ["Controller"]


@numba.njit(cache=True, error_model="numpy")
def _turn_rate(r0, r1, a00, a01, a10, a11, d0, d1, theta, speed, k_theta, limit):  # pragma: no cover
    """u_θ = θ̇_d + k_θ sin(θ_d − θ) with θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/‖χ‖², χ̇ = J s(cos θ, sin θ) + ∂χ/∂t."""
    v0, v1 = speed * math.cos(theta), speed * math.sin(theta)
    c0 = a00 * v0 + a01 * v1 + d0
    c1 = a10 * v0 + a11 * v1 + d1
    norm2 = r0 * r0 + r1 * r1
    rate = (r0 * c1 - r1 * c0) / norm2 if norm2 > 0.0 else 0.0
    u = rate + k_theta * math.sin(math.atan2(r1, r0) - theta)
    return min(max(u, -limit), limit)


class Controller:
    """The guiding-vector-field control law of a robot, evaluated one tick at a time.

    Parameters
    ----------
    field
        A composite field (2D for a unicycle), or a switching field: the controller then keeps the mode σ
        between ticks, switching when the state entered a band E^ε_i since the
        last tick (or jumped over it) and back when φᵢ ≥ 0 inside an ε_o ball — the automaton of
        eq. eqswitch, decided at the ticks. ``mode`` is −1 for σ = 1, else the active obstacle.
    robot
        :class:`~gvfield.robots.SingleIntegrator` (default) or :class:`~gvfield.robots.Unicycle`.

    Examples
    --------
    >>> from gvfield import Unicycle, circle, CompositeField
    >>> control = Controller(CompositeField(circle((0, 0), 2)), Unicycle(speed=1.0, k_theta=3.0))
    >>> round(control(0.0, (2.0, 0.0, math.pi / 2)), 6)  # on the path, heading along it
    0.5
    """

    def __init__(self, field: Any, robot: Robot | None = None) -> None:
        from .switching import SwitchingField

        self.switching = field if isinstance(field, SwitchingField) else None
        composite = field.composite if self.switching is not None else field
        if not isinstance(composite, CompositeField):
            raise ParameterError("field", "a CompositeField or a SwitchingField", type(field).__name__)
        self.field = composite
        self.robot = SingleIntegrator() if robot is None else robot
        if not isinstance(self.robot, SingleIntegrator | Unicycle):
            raise ParameterError("robot", "a SingleIntegrator or a Unicycle", type(self.robot).__name__)
        self._dim = self.robot.state_dim(composite.dim)
        compiled = composite.compiled
        self._params = compiled.params
        self._point_field = compiled.point_field
        self._point_derivatives = compiled.module.point_derivatives
        self._point_field(1.0, 1.0, 0.0, self._params)  # compile now, not at the first tick
        self._point_derivatives(1.0, 1.0, 0.0, self._params)
        _turn_rate(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, math.inf)
        if self.switching is not None:
            self._init_switching()

    def _init_switching(self) -> None:
        from .batch_switching import switching_arrays, switching_module

        self._module, self._q, self._sw = switching_module(self.switching)
        self._band, self._exits = switching_arrays(self.switching)
        self._values = np.empty(len(self.field.obstacles))
        self._previous = np.empty(len(self.field.obstacles))
        self.reset()
        self._module.obstacle_values(1.0, 1.0, 0.0, self._q, self._values)  # compile now
        self._module._entered(self._values, self._values, self._band)
        self._module._in_exit(1.0, 1.0, 0.0, 0, self._exits)
        if len(self._values):
            self._module.perturbed(0, 1.0, 1.0, 0.0, self._q, self._sw)
            self._module.perturbed_derivatives(0, 1.0, 1.0, 0.0, self._q, self._sw)

    def reset(self) -> None:
        """Forget the mode: the next tick starts the automaton afresh (σ = 1 unless inside a band)."""
        self.mode, self._started = -1, False

    def __call__(self, t: float, state: Any) -> Any:
        """The command for ``state`` at time ``t`` (velocity ``(n,)`` or turn rate)."""
        if len(state) != self._dim:
            raise ParameterError("state", f"a state of {self._dim} numbers", state)
        x, y, t = float(state[0]), float(state[1]), float(t)
        if self.switching is not None:
            self._update_mode(x, y, t)
            if self.mode >= 0:
                return self._perturbed_command(x, y, t, state)
        if isinstance(self.robot, SingleIntegrator):
            r0, r1, flag = self._point_field(x, y, t, self._params)
            if flag:
                self._raise(t, state)
            return np.array((r0, r1))
        *out, flag = self._point_derivatives(x, y, t, self._params)
        if flag:
            self._raise(t, state)
        robot = self.robot
        limit = math.inf if robot.max_turn_rate is None else robot.max_turn_rate
        return _turn_rate(*out, float(state[2]), robot.speed, robot.k_theta, limit)

    def _perturbed_command(self, x: float, y: float, t: float, state: Any) -> Any:
        """The command in mode 2: χ_Rδ of the active obstacle, or the unicycle's turn rate along it."""
        if isinstance(self.robot, SingleIntegrator):
            return np.array(self._module.perturbed(self.mode, x, y, t, self._q, self._sw))
        out = self._module.perturbed_derivatives(self.mode, x, y, t, self._q, self._sw)
        robot = self.robot
        limit = math.inf if robot.max_turn_rate is None else robot.max_turn_rate
        return _turn_rate(*out, 0.0, 0.0, float(state[2]), robot.speed, robot.k_theta, limit)

    def _update_mode(self, x: float, y: float, t: float) -> None:
        """The automaton, decided between the last tick and this one."""
        module, values = self._module, self._values
        module.obstacle_values(x, y, t, self._q, values)
        if not self._started:
            self.mode = int(module._in_band(values, self._band))
            self._started = True
        elif self.mode < 0:
            self.mode = int(module._entered(self._previous, values, self._band))
        elif module._in_exit(x, y, values[self.mode], self.mode, self._exits):
            self.mode = -1
        self._previous[:] = values

    def _raise(self, t: float, state: Any) -> None:
        """Raise the field's own error for this point (singular, not finite, or a bad state)."""
        point = np.asarray(state, dtype=float)[: self.field.dim]
        self.field.derivatives_at(point, t)
        raise SingularPointError(f"the field is undefined at {point.tolist()} (t = {t})")

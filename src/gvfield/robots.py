"""Robot models driven by a guiding vector field.

- :class:`SingleIntegrator`: ξ̇ = χ(t, ξ); the state is the position.
- :class:`Unicycle` (the paper's 2D Dubins car): ẋ = s cos θ, ẏ = s sin θ, θ̇ = u_θ with the
  guiding-vector-field heading controller u_θ = θ̇_d + k_θ sin(θ_d − θ), θ_d = atan2(χ_y, χ_x),
  θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²), χ̇ = J_χ ξ̇ + ∂χ/∂t, ξ̇ = s(cos θ, sin θ), using the exact
  Jacobian of the active field; optionally |u_θ| ≤ ω_max.

A robot maps (field, mode, t, state) to the state's derivative; ``position(state)`` gives the point ξ
the field is evaluated at.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from . import _validate
from .errors import ParameterError
from .hybrid import HybridField, Mode

__all__ = ["Robot", "SingleIntegrator", "Unicycle"]


class Robot(Protocol):
    """What the simulator needs of a robot model."""

    def state_dim(self, dim: int) -> int: ...

    def position(self, state: np.ndarray) -> np.ndarray: ...

    def derivative(self, field: HybridField, mode: Mode, t: float, state: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class SingleIntegrator:
    """ξ̇ = χ(t, ξ): the robot moves with the field's vector."""

    def state_dim(self, dim: int) -> int:
        return dim

    def position(self, state: np.ndarray) -> np.ndarray:
        return state

    def derivative(self, field: HybridField, mode: Mode, t: float, state: np.ndarray) -> np.ndarray:
        return field.vector(mode, t, state)


@dataclass(frozen=True)
class Unicycle:
    """The 2D Dubins car (x, y, θ) with constant speed s and the GVF heading controller.

    Parameters
    ----------
    speed
        s > 0.
    k_theta
        Heading gain k_θ > 0.
    max_turn_rate
        ω_max > 0, or None for no limit: u_θ is clipped to [−ω_max, ω_max].
    """

    speed: float = 1.0
    k_theta: float = 3.0
    max_turn_rate: float | None = None
    #: The robot cannot slow down: where χ vanishes its desired heading is undefined.
    constant_speed = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", _validate.positive_float("speed", self.speed))
        object.__setattr__(self, "k_theta", _validate.positive_float("k_theta", self.k_theta))
        if self.max_turn_rate is not None:
            rate = _validate.positive_float("max_turn_rate", self.max_turn_rate)
            object.__setattr__(self, "max_turn_rate", rate)

    def state_dim(self, dim: int) -> int:
        if dim != 2:
            raise ParameterError("robot", "a 2D model for a 2D field (Unicycle is planar)", f"dim {dim}")
        return 3

    def position(self, state: np.ndarray) -> np.ndarray:
        return state[:2]

    def turn_rate(self, field: HybridField, mode: Mode, t: float, state: np.ndarray) -> float:
        """u_θ = θ̇_d + k_θ sin(θ_d − θ) (clipped to ±ω_max)."""
        position, theta = state[:2], float(state[2])
        chi, jacobian, chi_t = _derivatives(field, mode, t, position)
        velocity = self.speed * np.array([math.cos(theta), math.sin(theta)])
        chi_dot = jacobian @ velocity + chi_t
        norm2 = float(chi @ chi)
        theta_d = math.atan2(chi[1], chi[0])
        theta_d_dot = (chi[0] * chi_dot[1] - chi[1] * chi_dot[0]) / norm2 if norm2 > 0.0 else 0.0
        u = theta_d_dot + self.k_theta * math.sin(theta_d - theta)
        if self.max_turn_rate is not None:
            u = min(max(u, -self.max_turn_rate), self.max_turn_rate)
        return u

    def derivative(self, field: HybridField, mode: Mode, t: float, state: np.ndarray) -> np.ndarray:
        theta = float(state[2])
        u = self.turn_rate(field, mode, t, state)
        return np.array([self.speed * math.cos(theta), self.speed * math.sin(theta), u])


def _derivatives(field: Any, mode: Mode, t: float, position: np.ndarray) -> tuple:
    """(χ, ∂χ/∂ξ, ∂χ/∂t) of the active field: in one call where the field offers it."""
    together = getattr(field, "derivatives", None)
    if together is not None:
        return together(mode, t, position)
    chi, jacobian = field.vector(mode, t, position), field.jacobian(mode, t, position)
    return chi, jacobian, field.time_derivative(mode, t, position)

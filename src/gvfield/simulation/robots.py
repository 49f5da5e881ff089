"""Robot models driven by a guiding vector field.

- :class:`SingleIntegrator`: ξ̇ = χ(t, ξ); the state is the position.
- :class:`Unicycle` (the paper's 2D Dubins car): ẋ = s cos θ, ẏ = s sin θ, θ̇ = u_θ with the
  guiding-vector-field heading controller u_θ = θ̇_d + k_θ sin(θ_d − θ), θ_d = atan2(χ_y, χ_x),
  θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²), χ̇ = J_χ ξ̇ + ∂χ/∂t, ξ̇ = s(cos θ, sin θ), using the exact
  Jacobian of the active field; optionally |u_θ| ≤ ω_max.
- :class:`Dubins3D` (the paper's 3D Dubins car, Simulation IV): ẋ = s cos θ, ẏ = s sin θ, ż = u_z,
  θ̇ = u_θ, state (x, y, z, θ). The same heading law, now with ξ̇ = (s cos θ, s sin θ, u_z), and the
  climb rate u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±u_max): once θ = θ_d the velocity is parallel to χ.

A robot maps (field, mode, t, state) to the state's derivative; ``position(state)`` gives the point ξ
the field is evaluated at. The cars (:class:`Car`) move at the constant horizontal speed s and are
steered by the horizontal part (χ_x, χ_y) of the field, so their heading is undefined where it
vanishes: :func:`~gvfield.simulation.simulator.simulate` then stops with ``reached_singular_set``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from .. import validation
from ..errors import ParameterError, SingularPointError
from ..model.hybrid import HybridField, Mode

__all__ = ["Car", "Dubins3D", "Robot", "SingleIntegrator", "Unicycle", "climb_rate", "heading_rate"]


class Robot(Protocol):
    """What the simulator needs of a robot model."""

    def state_dim(self, dim: int) -> int: ...

    def position(self, state: np.ndarray) -> np.ndarray: ...

    def derivative(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> np.ndarray: ...


class Car(Robot, Protocol):
    """A constant-speed robot steered towards θ_d = atan2(χ_y, χ_x) (what the simulator and the controller
    need besides :class:`Robot`).

    Attributes
    ----------
    constant_speed
        True: the robot cannot slow down, so where (χ_x, χ_y) vanishes its desired heading is undefined.
    heading_index
        The index of θ in the state (2 for ``(x, y, θ)``, 3 for ``(x, y, z, θ)``).
    """

    constant_speed: ClassVar[bool]
    heading_index: ClassVar[int]

    def heading_norm(self, chi: np.ndarray) -> float:
        """‖(χ_x, χ_y)‖, the norm of the part of χ that sets the heading θ_d."""
        ...


@dataclass(frozen=True)
class SingleIntegrator:
    """ξ̇ = χ(t, ξ): the robot moves with the field's vector."""

    def state_dim(self, dim: int) -> int:
        return dim

    def position(self, state: np.ndarray) -> np.ndarray:
        return state

    def derivative(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return field.vector(state, t, mode)


def heading_rate(
    chi: np.ndarray, chi_dot: np.ndarray, theta: float, k_theta: float, max_turn_rate: float | None
) -> float:
    """The heading law u_θ = θ̇_d + k_θ sin(θ_d − θ), clipped to ±ω_max (no clipping for None).

    θ_d = atan2(χ_y, χ_x) and θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²), with θ̇_d = 0 (and θ_d = 0) where
    χ_x = χ_y = 0. ``chi`` and ``chi_dot`` are χ and χ̇ = J_χ ξ̇ + ∂χ/∂t, shape ``(n,)`` (n = 2 or 3:
    only their first two entries are used).
    """
    norm2 = chi[0] * chi[0] + chi[1] * chi[1]
    theta_d = math.atan2(chi[1], chi[0])
    theta_d_dot = (chi[0] * chi_dot[1] - chi[1] * chi_dot[0]) / norm2 if norm2 > 0.0 else 0.0
    u = theta_d_dot + k_theta * math.sin(theta_d - theta)
    if max_turn_rate is not None:
        u = min(max(u, -max_turn_rate), max_turn_rate)
    return float(u)


def climb_rate(chi: np.ndarray, speed: float, max_climb_rate: float | None) -> float:
    """The climb law u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±u_max) of the 3D Dubins car (no clipping for None).

    With the heading converged the velocity (s cos θ_d, s sin θ_d, u_z) = s χ/‖(χ_x, χ_y)‖ is parallel
    to χ (``chi`` has shape ``(3,)``). Where the field is vertical (χ_x = χ_y = 0, χ_z ≠ 0) the law is
    extended by its limit, u_z = u_max sign χ_z; without a limit it is unbounded there and
    :class:`~gvfield.errors.SingularPointError` is raised. Where χ = 0, u_z = 0.
    """
    horizontal, chi_z = math.hypot(chi[0], chi[1]), float(chi[2])
    if horizontal == 0.0:
        return _vertical_climb(chi_z, max_climb_rate)
    u = speed * chi_z / horizontal
    return u if max_climb_rate is None else min(max(u, -max_climb_rate), max_climb_rate)


def _vertical_climb(chi_z: float, max_climb_rate: float | None) -> float:
    """u_z where χ_x = χ_y = 0: u_max sign χ_z (0 where χ = 0), undefined without a limit."""
    if chi_z == 0.0:
        return 0.0
    if max_climb_rate is None:
        raise SingularPointError(
            "the field is vertical (χ_x = χ_y = 0): the 3D Dubins car's heading is undefined and its "
            "climb rate s χ_z/‖(χ_x, χ_y)‖ unbounded; set max_climb_rate"
        )
    return math.copysign(max_climb_rate, chi_z)


@dataclass(frozen=True)
class _HeadingCar:
    """What the planar and the 3D Dubins cars share: the speed, the heading law and its validation."""

    speed: float = 1.0
    k_theta: float = 3.0
    max_turn_rate: float | None = None
    #: The robot cannot slow down: where (χ_x, χ_y) vanishes its desired heading is undefined.
    constant_speed: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "speed", validation.positive_float("speed", self.speed))
        object.__setattr__(self, "k_theta", validation.positive_float("k_theta", self.k_theta))
        object.__setattr__(self, "max_turn_rate", _optional_limit("max_turn_rate", self.max_turn_rate))

    def heading_norm(self, chi: np.ndarray) -> float:
        """‖(χ_x, χ_y)‖, the norm of the part of χ that sets the desired heading θ_d = atan2(χ_y, χ_x)."""
        return float(np.linalg.norm(chi[:2]))

    def _turn(self, theta: float, derivatives: tuple, velocity: np.ndarray) -> float:
        """u_θ at heading θ from (χ, ∂χ/∂ξ, ∂χ/∂t) of the active field and the velocity ξ̇."""
        chi, jacobian, chi_t = derivatives
        return heading_rate(chi, jacobian @ velocity + chi_t, theta, self.k_theta, self.max_turn_rate)

    def _horizontal(self, theta: float) -> tuple[float, float]:
        """The horizontal velocity s(cos θ, sin θ)."""
        return self.speed * math.cos(theta), self.speed * math.sin(theta)


@dataclass(frozen=True)
class Unicycle(_HeadingCar):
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

    heading_index: ClassVar[int] = 2

    def state_dim(self, dim: int) -> int:
        if dim != 2:
            raise ParameterError("robot", "a 2D model for a 2D field (Unicycle is planar)", f"dim {dim}")
        return 3

    def position(self, state: np.ndarray) -> np.ndarray:
        return state[:2]

    def turn_rate(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> float:
        """u_θ = θ̇_d + k_θ sin(θ_d − θ) (clipped to ±ω_max), χ̇ = J_χ s(cos θ, sin θ) + ∂χ/∂t."""
        theta = float(state[2])
        derivatives = _derivatives(field, state[:2], t, mode)
        return self._turn(theta, derivatives, np.array(self._horizontal(theta)))

    def derivative(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """(ẋ, ẏ, θ̇) = (s cos θ, s sin θ, u_θ), shape ``(3,)``."""
        u = self.turn_rate(field, state, t, mode)
        return np.array([*self._horizontal(float(state[2])), u])


@dataclass(frozen=True)
class Dubins3D(_HeadingCar):
    """The 3D Dubins car (x, y, z, θ) of Simulation IV: ẋ = s cos θ, ẏ = s sin θ, ż = u_z, θ̇ = u_θ.

    Commands (:meth:`commands`), with χ, J_χ = ∂χ/∂ξ and ∂χ/∂t of the active field at ξ = (x, y, z):

    - climb: u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±u_max) (:func:`climb_rate`; a continuous law), so that once
      θ = θ_d the velocity s(cos θ_d, sin θ_d, χ_z/‖(χ_x, χ_y)‖) is parallel to χ;
    - heading: u_θ = θ̇_d + k_θ sin(θ_d − θ), θ_d = atan2(χ_y, χ_x), θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²)
      with χ̇ = J_χ ξ̇ + ∂χ/∂t and ξ̇ = (s cos θ, s sin θ, u_z) (:func:`heading_rate`, as the Unicycle).

    Where the field is vertical (χ_x = χ_y = 0) the heading is undefined: θ̇_d = 0 (as for the Unicycle
    at χ = 0) and u_z = ±u_max with the sign of χ_z (the limit of the clipped law); without a climb
    limit the command is undefined there (:class:`~gvfield.errors.SingularPointError`).
    :func:`~gvfield.simulation.simulator.simulate` stops with ``reached_singular_set`` when ‖(χ_x, χ_y)‖ falls
    to ~0 along a trajectory, as for the 2D car at a zero of χ.

    Parameters
    ----------
    speed
        The constant horizontal speed s > 0.
    k_theta
        Heading gain k_θ > 0.
    max_turn_rate
        ω_max > 0, or None for no limit: u_θ is clipped to [−ω_max, ω_max].
    max_climb_rate
        u_max > 0, or None for no limit: u_z is clipped to [−u_max, u_max].
    """

    max_climb_rate: float | None = None
    heading_index: ClassVar[int] = 3

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "max_climb_rate", _optional_limit("max_climb_rate", self.max_climb_rate))

    def state_dim(self, dim: int) -> int:
        if dim != 3:
            raise ParameterError(
                "robot", "a 3D field for a Dubins3D (state (x, y, z, θ))", f"a field of dimension {dim}"
            )
        return 4

    def position(self, state: np.ndarray) -> np.ndarray:
        return state[:3]

    def commands(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> tuple[float, float]:
        """The commands (u_θ, u_z) at ``state`` = (x, y, z, θ) (u_z first: χ̇ depends on it)."""
        theta = float(state[3])
        derivatives = _derivatives(field, state[:3], t, mode)
        u_z = climb_rate(derivatives[0], self.speed, self.max_climb_rate)
        velocity = np.array([*self._horizontal(theta), u_z])
        return self._turn(theta, derivatives, velocity), u_z

    def derivative(self, field: HybridField, state: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """(ẋ, ẏ, ż, θ̇) = (s cos θ, s sin θ, u_z, u_θ), shape ``(4,)``."""
        u_theta, u_z = self.commands(field, state, t, mode)
        return np.array([*self._horizontal(float(state[3])), u_z, u_theta])


def _optional_limit(name: str, value: Any) -> float | None:
    """None, or ``value`` as a positive float."""
    return None if value is None else validation.positive_float(name, value)


def _derivatives(field: Any, position: np.ndarray, t: float, mode: Mode) -> tuple:
    """(χ, ∂χ/∂ξ, ∂χ/∂t) of the active field: in one call where the field offers it."""
    together = getattr(field, "derivatives", None)
    if together is not None:
        return together(position, t, mode)
    chi, jacobian = field.vector(position, t, mode), field.jacobian(position, t, mode)
    return chi, jacobian, field.time_derivative(position, t, mode)

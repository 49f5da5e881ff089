"""The cars' control laws, compiled: the commands of the unicycle and of the 3D Dubins car from the outputs
of a field's compiled point functions.

The laws take χ, its Jacobian J = ∂χ/∂ξ (row-major) and ∂χ/∂t as the compiled ``point_derivatives`` of a
field gives them (``r0, …, r{n−1}, a00, a01, …, a{n−1}{n−1}, d0, …, d{n−1}``), then the heading θ and the
robot's numbers:

- the heading law u_θ = θ̇_d + k_θ sin(θ_d − θ), θ_d = atan2(χ_y, χ_x), θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²)
  (:func:`heading_law`);
- the unicycle (x, y, θ): u_θ with χ̇ = J s(cos θ, sin θ) + ∂χ/∂t (:func:`unicycle_turn_rate`);
- the 3D Dubins car (x, y, z, θ): u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±u_max) (:func:`climb_law`), then u_θ with
  χ̇ = J (s cos θ, s sin θ, u_z) + ∂χ/∂t (:func:`dubins3d_commands`).

They are the laws of :class:`~gvfield.control.controller.Controller` and of the generated batch loops of
:mod:`gvfield.batch.cars` (which import them by name); the NumPy versions of the robot models are
:func:`~gvfield.simulation.robots.heading_rate` and :func:`~gvfield.simulation.robots.climb_rate`. A limit
of ``math.inf`` means no limit.
"""

from __future__ import annotations

import math

import numba

__all__ = ["climb_law", "dubins3d_commands", "heading_law", "unicycle_turn_rate"]


@numba.njit(cache=True, error_model="numpy")
def heading_law(r0, r1, c0, c1, theta, k_theta, limit):  # pragma: no cover
    """The heading law u_θ = θ̇_d + k_θ sin(θ_d − θ), clipped to ±limit.

    θ_d = atan2(χ_y, χ_x) and θ̇_d = (χ_x χ̇_y − χ_y χ̇_x)/(χ_x² + χ_y²) (0 where χ_x = χ_y = 0), with
    (r0, r1) = (χ_x, χ_y) and (c0, c1) = (χ̇_x, χ̇_y); all arguments are floats, and so is u_θ.
    """
    norm2 = r0 * r0 + r1 * r1
    rate = (r0 * c1 - r1 * c0) / norm2 if norm2 > 0.0 else 0.0
    u = rate + k_theta * math.sin(math.atan2(r1, r0) - theta)
    return min(max(u, -limit), limit)


@numba.njit(cache=True, error_model="numpy")
def unicycle_turn_rate(r0, r1, a00, a01, a10, a11, d0, d1, theta, speed, k_theta, limit):  # pragma: no cover
    """The unicycle's turn rate u_θ of :func:`heading_law` with χ̇ = J s(cos θ, sin θ) + ∂χ/∂t.

    (r0, r1) = χ, a00 … a11 = J row-major, (d0, d1) = ∂χ/∂t; s = ``speed``, k_θ = ``k_theta``, ω_max =
    ``limit``.
    """
    v0, v1 = speed * math.cos(theta), speed * math.sin(theta)
    c0 = a00 * v0 + a01 * v1 + d0
    c1 = a10 * v0 + a11 * v1 + d1
    return heading_law(r0, r1, c0, c1, theta, k_theta, limit)


@numba.njit(cache=True, error_model="numpy")
def climb_law(r0, r1, r2, speed, limit):  # pragma: no cover
    """The 3D Dubins car's climb rate u_z = clip(s χ_z/‖(χ_x, χ_y)‖, ±limit).

    Where χ_x = χ_y = 0: ±limit with the sign of χ_z (±∞ for no limit: undefined), 0 where χ = 0;
    (r0, r1, r2) = χ.
    """
    horizontal = math.hypot(r0, r1)
    if horizontal > 0.0:
        u = speed * r2 / horizontal
    elif r2 == 0.0:
        return 0.0
    else:
        u = math.copysign(math.inf, r2)
    return min(max(u, -limit), limit)


@numba.njit(cache=True, error_model="numpy")
def dubins3d_commands(  # pragma: no cover
    r0, r1, r2, a00, a01, a02, a10, a11, a12, a20, a21, a22, d0, d1, d2, theta, speed, k_theta, turn, climb
):
    """The 3D Dubins car's commands (u_θ, u_z): u_z of :func:`climb_law` first, then u_θ of
    :func:`heading_law` with χ̇ = J (s cos θ, s sin θ, u_z) + ∂χ/∂t (only its x and y rows are needed).

    (r0, r1, r2) = χ, a00 … a22 = J row-major, (d0, d1, d2) = ∂χ/∂t; ``turn`` = ω_max, ``climb`` = u_max.
    """
    u_z = climb_law(r0, r1, r2, speed, climb)
    v0, v1 = speed * math.cos(theta), speed * math.sin(theta)
    c0 = a00 * v0 + a01 * v1 + a02 * u_z + d0
    c1 = a10 * v0 + a11 * v1 + a12 * u_z + d1
    return heading_law(r0, r1, c0, c1, theta, k_theta, turn), u_z

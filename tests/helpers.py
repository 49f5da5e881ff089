"""Helpers shared by the tests (numerical differentiation, level-set points, cached scenarios)."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np

from gvfield import CompositeField, CurvePath, Implicit, Obstacle, SwitchingField
from gvfield.paper import simulation1, simulation4


@cache
def sim(normalized: bool = True) -> CompositeField:
    """Simulation I, built once per test session."""
    return simulation1(normalized=normalized)


def newton_to_level(phi: Implicit, starts: np.ndarray, target: float, iterations: int = 60) -> np.ndarray:
    """Move points along ∇φ until φ = target (Newton's method on the gradient line)."""
    x = np.array(starts, dtype=float)
    for _ in range(iterations):
        g = phi.gradient(x)
        x = x - ((phi.value(x) - target) / np.sum(g * g, axis=-1))[..., None] * g
    return x


def central_jacobian(function: Callable, points: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """(∂f/∂ξ) by central differences in ℝⁿ (n = points.shape[-1]), shape (..., m, n)."""
    n = np.shape(points)[-1]
    columns = []
    for j in range(n):
        step = np.zeros(n)
        step[j] = h
        columns.append((function(points + step) - function(points - step)) / (2 * h))
    return np.stack(columns, axis=-1)


@cache
def lifted_simulation2() -> CompositeField:
    """Simulation II lifted to ℝ³: the plane z = 0 is invariant and carries the planar field (∇z × ∇φ = E∇φ,
    and −∇φᵢ × e_z = E∇φᵢ on it), so the composite field deadlocks there as in the plane."""
    square = Obstacle(
        Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2 + z**2"), c=-1.5, k=0.4, v=(0, 0, 1), direction=-1
    )
    return CompositeField(CurvePath(["z", "x**2/9 + y**2 - 1"], k=1.0), [square], l1=0.1, l2=0.1)


@cache
def lifted_switching() -> SwitchingField:
    """The switching field of :func:`lifted_simulation2` (ε = 0.1, δ = 0.5, k_δ = 0.4, the published
    unnormalized χ_Rδ), built once."""
    return SwitchingField(lifted_simulation2(), epsilon=0.1, delta=0.5, k_delta=0.4, normalized=False)


@cache
def simulation4_switching() -> SwitchingField:
    """Simulation IV's switching field (the defaults, with the unnormalized χ_Rδ of the paper's
    switching), built once."""
    return SwitchingField(simulation4(), normalized=False)


class DelegatingImplicit:
    """An implicit function that answers with another's values and derivatives: subclass it and override
    ``kernel_part`` to test what the kernels do with an unusual part."""

    def __init__(self, phi) -> None:
        self.phi = phi
        self.dim, self.time_varying = phi.dim, phi.time_varying

    def value(self, points, t=0.0):
        return self.phi.value(points, t)

    def gradient(self, points, t=0.0):
        return self.phi.gradient(points, t)

    def hessian(self, points, t=0.0):
        return self.phi.hessian(points, t)

    def time_derivative(self, points, t=0.0):
        return self.phi.time_derivative(points, t)

    def time_gradient(self, points, t=0.0):
        return self.phi.time_gradient(points, t)

    def time_second_derivative(self, points, t=0.0):
        return self.phi.time_second_derivative(points, t)

    def kernel_part(self):
        return self.phi.kernel_part()


def car_on_switching_field_runs(**options: Any) -> tuple:
    """(batch, reference) of the unicycle on Simulation II's switching field from (2, 0, π/2) over 50 s:
    ``simulate_batch`` with ``options`` (its scheme) and the event-exact ``simulate`` at rtol 1e-11."""
    from gvfield import Unicycle, simulate, simulate_batch
    from gvfield.paper import simulation2_switching

    field, car = simulation2_switching(), Unicycle(speed=1.0, k_theta=3.0)
    start = (2.0, 0.0, np.pi / 2)
    batch = simulate_batch(field, [start], 50.0, robot=car, **options)
    return batch, simulate(field, start, 50.0, robot=car, rtol=1e-11, atol=1e-13)


def assert_car_batch_agrees(batch: Any, reference: Any) -> None:
    """The batch's one car run has the reference's status, switches, shortest dwell and final state."""
    assert batch.status[0] == reference.status == "completed"
    assert batch.switches[0] == reference.metrics.switches >= 2
    assert abs(batch.min_dwell_time[0] - reference.metrics.min_dwell_time) <= 1e-6
    np.testing.assert_allclose(batch.final_states[0], reference.final_state, atol=1e-5)
    assert not batch.entered_repulsive[0]

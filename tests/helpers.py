"""Helpers shared by the tests (numerical differentiation, level-set points, cached scenarios)."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

from gvfield import CompositeField, Implicit
from gvfield.paper import simulation1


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
    """(∂f/∂ξ) by central differences, shape (..., m, 2)."""
    columns = []
    for j in range(2):
        step = np.zeros(2)
        step[j] = h
        columns.append((function(points + step) - function(points - step)) / (2 * h))
    return np.stack(columns, axis=-1)

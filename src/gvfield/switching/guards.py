"""The guards of the switching automaton (Fig. ``sigma``): entering a band E^ε_i, leaving to the path.

σ = 1 → 2 (:func:`enter_guards`) when φᵢ crosses ℓᵢ + εᵢ downwards or ℓᵢ − εᵢ upwards (ξ enters the band);
σ = 2 → 1 (:func:`leave_guards`) when ξ is outside the reactive area (φᵢ ≥ 0) and inside one of the closed
ε_o balls around the points of J_int^o — located as φᵢ crossing 0 upwards inside a ball, or
‖ξ − q‖² − ε_o² crossing 0 downwards with φᵢ ≥ 0. The guard functions are callable objects rather than
closures, so that a :class:`~gvfield.switching.field.SwitchingField` pickles.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.composite import CompositeField
from ..model.hybrid import COMPOSITE, Guard, Mode
from .setup import ObstacleSwitching

__all__ = ["enter_guards", "leave_guards"]


@dataclass(frozen=True)
class _Level:
    """g(ξ, t) = φ(ξ) − level."""

    phi: Any
    level: float

    def __call__(self, x: np.ndarray, t: float) -> float:
        return float(self.phi.value(x, t)) - self.level


@dataclass(frozen=True, eq=False)
class _Ball:
    """g(ξ, t) = ‖ξ − q‖² − ε_o²."""

    centre: np.ndarray
    radius: float

    def __call__(self, x: np.ndarray, t: float) -> float:
        return float(np.sum((np.asarray(x) - self.centre) ** 2)) - self.radius**2


@dataclass(frozen=True, eq=False)
class _InBalls:
    """ξ lies in one of the closed balls of radius ε_o around the points of J_int^o."""

    centres: np.ndarray
    radius: float

    def __call__(self, x: np.ndarray, t: float) -> bool:
        return bool(np.min(np.sum((self.centres - np.asarray(x)) ** 2, axis=-1)) <= self.radius**2)


@dataclass(frozen=True)
class _Outside:
    """ξ lies outside the reactive area: φᵢ(ξ) ≥ 0."""

    phi: Any

    def __call__(self, x: np.ndarray, t: float) -> bool:
        return float(self.phi.value(x, t)) >= 0.0


def enter_guards(composite: CompositeField, s: ObstacleSwitching) -> tuple[Guard, Guard]:
    """φᵢ crossing ℓ + ε downwards or ℓ − ε upwards: ξ enters E^ε_i → Mode(2, i)."""
    phi, target = composite.obstacles[s.index].reactive, Mode(2, s.index)
    return (
        Guard("enter_band_outer", s.index, _Level(phi, s.level + s.epsilon), -1, target),
        Guard("enter_band_inner", s.index, _Level(phi, s.level - s.epsilon), 1, target),
    )


def leave_guards(composite: CompositeField, s: ObstacleSwitching) -> tuple[Guard, ...]:
    """φᵢ crossing 0 upwards inside a ball, or ‖ξ − q‖² − ε_o² crossing 0 downwards with φᵢ ≥ 0 → σ = 1."""
    phi, i = composite.obstacles[s.index].reactive, s.index
    boundary = Guard("leave_reactive_in_ball", i, _Level(phi, 0.0), 1, COMPOSITE, _InBalls(s.exits, s.eps_o))
    balls = (Guard("leave_into_ball", i, _Ball(q, s.eps_o), -1, COMPOSITE, _Outside(phi)) for q in s.exits)
    return (boundary, *balls)

"""Smooth zero-in and zero-out functions (paper eqs. ``eq_bump`` and ``eq_zeroinoutbump``).

With f₁ = exp(l₁/(c − φ)) for φ > c (else 0) and f₂ = exp(l₂/φ) for φ < 0 (else 0), the paper's
zero-in function is S = f₁/(f₁ + f₂) and the zero-out function Z = f₂/(f₁ + f₂). Both exponentials
underflow near the boundaries, so S and Z are evaluated as logistic functions of

    u = l₁/(c − φ) − l₂/φ,     S = σ(u) = 1/(1 + e^(−u)),     Z = σ(−u) = 1 − S,

which equals the paper's quotient exactly in the mixed area c < φ < 0 and never overflows, divides 0
by 0 or returns NaN for a finite φ (a NaN φ gives NaN). Outside the mixed area the values are set
exactly: S = 0, Z = 1 on the closed repulsive area φ ≤ c and S = 1, Z = 0 on the closed non-reactive
area φ ≥ 0. S + Z = 1 exactly (the larger is 1 minus the smaller), and S = Z = 1/2 exactly on the level
φ = l₂c/(l₁ + l₂) (the set 𝓔 of the paper), where u is set to 0.

>>> zero_in([-1.0, -0.5, -0.25, 0.0], c=-0.5, l1=0.1, l2=0.1)
array([0. , 0. , 0.5, 1. ])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import validation

__all__ = ["Blending", "equal_level", "zero_in", "zero_in_derivative", "zero_out"]


@dataclass(frozen=True)
class Blending:
    """The rates l₁, l₂ > 0 of the zero-in/zero-out functions (both 0.1 in the paper)."""

    l1: float = 0.1
    l2: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "l1", validation.positive_float("l1", self.l1))
        object.__setattr__(self, "l2", validation.positive_float("l2", self.l2))

    def equal_level(self, c: float) -> float:
        """The level l₂c/(l₁ + l₂) of φ on which S = Z."""
        return equal_level(c, self.l1, self.l2)


def equal_level(c: float, l1: float = 0.1, l2: float = 0.1) -> float:
    """The level l₂c/(l₁ + l₂) of φ on which S = Z (the set 𝓔 = φ⁻¹(l₂c/(l₁+l₂)))."""
    return l2 * c / (l1 + l2)


def _logistic_argument(phi: np.ndarray, c: float, l1: float, l2: float) -> tuple:
    """u = l₁/(c − φ) − l₂/φ on the mixed area, and the mask of that area.

    u is set to exactly 0 on the level φ = l₂c/(l₁ + l₂) (rounding would leave a few ulps there), and
    where both terms overflow (∞ − ∞: a tiny |c| or huge l₁, l₂) to ±∞ with the sign of φ − l₂c/(l₁ + l₂).
    """
    mixed = (phi > c) & (phi < 0.0)
    safe = np.where(mixed, phi, 0.5 * c)
    level = equal_level(c, l1, l2)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        u = l1 / (c - safe) - l2 / safe
    u = np.where(np.isnan(u), np.where(safe > level, np.inf, -np.inf), u)
    u = np.where(safe == level, 0.0, u)
    return np.where(mixed, u, 0.0), mixed, safe


def _weights(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(σ(u), σ(−u)) with σ(u) = 1/(1 + e^(−u)), without overflow and summing to 1 exactly.

    The smaller of the two is e/(1 + e) with e = e^(−|u|), the larger is 1 minus it.
    """
    with np.errstate(over="ignore"):
        e = np.exp(-np.abs(u))
    small = e / (1.0 + e)
    big = 1.0 - small
    positive = u >= 0.0
    return np.where(positive, big, small), np.where(positive, small, big)


def zero_in(phi: Any, c: float, l1: float = 0.1, l2: float = 0.1) -> np.ndarray:
    """The zero-in function S(φ): 0 for φ ≤ c, 1 for φ ≥ 0, f₁/(f₁ + f₂) between. Shape of ``phi``."""
    phi = np.asarray(phi, dtype=float)
    u, mixed, _ = _logistic_argument(phi, c, l1, l2)
    return np.where(mixed, _weights(u)[0], np.where(phi >= 0.0, 1.0, np.where(phi <= c, 0.0, np.nan)))


def zero_out(phi: Any, c: float, l1: float = 0.1, l2: float = 0.1) -> np.ndarray:
    """The zero-out function Z(φ): 1 for φ ≤ c, 0 for φ ≥ 0, f₂/(f₁ + f₂) between. Shape of ``phi``."""
    phi = np.asarray(phi, dtype=float)
    u, mixed, _ = _logistic_argument(phi, c, l1, l2)
    return np.where(mixed, _weights(u)[1], np.where(phi <= c, 1.0, np.where(phi >= 0.0, 0.0, np.nan)))


def zero_in_derivative(phi: Any, c: float, l1: float = 0.1, l2: float = 0.1) -> np.ndarray:
    """dS/dφ = S Z (l₁/(c − φ)² + l₂/φ²) in the mixed area, 0 elsewhere; dZ/dφ = −dS/dφ.

    Where S Z underflows to 0 the derivative is 0 (its exact limit), never 0·∞.
    """
    phi = np.asarray(phi, dtype=float)
    u, mixed, safe = _logistic_argument(phi, c, l1, l2)
    s, z = _weights(u)
    weight = s * z
    with np.errstate(over="ignore", divide="ignore"):
        rate = l1 / (c - safe) ** 2 + l2 / safe**2
    derivative = np.where(mixed & (weight > 0.0), weight * np.where(weight > 0.0, rate, 0.0), 0.0)
    return np.where(np.isnan(phi), np.nan, derivative)

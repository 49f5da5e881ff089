"""Modes and guarded transitions: the interface between hybrid fields and the simulator.

A hybrid field (the switching field of the paper's Section V, eq. ``eqswitch``) is a family of vector
fields indexed by a :class:`Mode`, with :class:`Guard` transitions between modes. The simulator
locates every guard crossing with event functions (to solver tolerance, on the accepted step's dense
output — never inside the right-hand side) and then switches mode. A plain composite field is a hybrid
field with one mode and no guards (:class:`SingleMode`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["COMPOSITE", "Guard", "HybridField", "Mode", "SingleMode"]

ScalarFunction = Callable[[np.ndarray, float], float]


@dataclass(frozen=True)
class Mode:
    """σ = 1: the composite field; σ = 2: the perturbed reactive field of obstacle ``obstacle``."""

    sigma: int = 1
    obstacle: int | None = None


#: The mode of the composite field.
COMPOSITE = Mode()


def _always(x: np.ndarray, t: float) -> bool:
    return True


@dataclass(frozen=True)
class Guard:
    """A transition that fires where ``function(x, t)`` crosses 0 in ``direction`` and ``condition`` holds.

    Attributes
    ----------
    kind
        A short name for the event log (e.g. ``"enter_band"``, ``"leave_to_path"``).
    obstacle
        The obstacle the guard belongs to.
    function
        g(x, t), scalar; continuous along trajectories (a point ``(n,)`` and the time, as every field).
    direction
        −1: g goes from positive to negative, +1: negative to positive, 0: either.
    target
        The mode after the transition.
    condition
        Must hold at the crossing for the transition to fire (e.g. "inside one of the ε_o balls").
    """

    kind: str
    obstacle: int
    function: ScalarFunction
    direction: int
    target: Mode
    condition: Callable[[np.ndarray, float], bool] = _always


@runtime_checkable
class HybridField(Protocol):
    """What the simulator needs of a (possibly switching) field, for one point ``x`` of shape ``(n,)``."""

    @property
    def dim(self) -> int: ...

    def initial_mode(self, x: np.ndarray, t: float) -> Mode: ...

    def vector(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray: ...

    def jacobian(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray: ...

    def time_derivative(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray: ...

    def guards(self, mode: Mode) -> tuple[Guard, ...]: ...


@dataclass(frozen=True)
class SingleMode:
    """A composite field seen as a hybrid field with the one mode :data:`COMPOSITE` and no guards."""

    field: Any

    @property
    def dim(self) -> int:
        return self.field.dim

    def initial_mode(self, x: np.ndarray, t: float) -> Mode:
        return COMPOSITE

    def vector(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.field.at(x, t)

    def jacobian(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        return self.field.jacobian(x, t)

    def time_derivative(self, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
        """∂χ/∂t (zero for a field without a ``time_derivative`` method: a static field)."""
        method = getattr(self.field, "time_derivative", None)
        return np.zeros(self.dim) if method is None else method(x, t)

    def derivatives(self, x: np.ndarray, t: float, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(χ, ∂χ/∂ξ, ∂χ/∂t) at one point in one compiled call (what a unicycle controller needs)."""
        return self.field.derivatives_at(x, t)

    def guards(self, mode: Mode) -> tuple[Guard, ...]:
        return ()

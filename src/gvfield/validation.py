"""Small validation helpers shared by the model objects (internal)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import ParameterError


def finite_float(name: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError`."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, "a real number", value) from None
    if isinstance(value, bool) or not math.isfinite(number):
        raise ParameterError(name, "a finite real number", value)
    return number


def positive_float(name: str, value: Any) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`ParameterError`."""
    number = finite_float(name, value)
    if number <= 0.0:
        raise ParameterError(name, "positive", value)
    return number


def direction(name: str, value: Any) -> int:
    """Return ``value`` as the direction ±1, or raise :class:`ParameterError`."""
    if isinstance(value, bool) or value not in (1, -1):
        raise ParameterError(name, "+1 or -1 (the direction of travel)", value)
    return int(value)


def vector(name: str, value: Any, length: int | None = None) -> tuple[float, ...]:
    """Return ``value`` as a tuple of finite floats (of the given length), or raise."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, "a sequence of real numbers", value) from None
    if array.ndim != 1 or (length is not None and array.shape[0] != length):
        rule = "a sequence of real numbers" if length is None else f"a sequence of {length} numbers"
        raise ParameterError(name, rule, value)
    if not np.all(np.isfinite(array)):
        raise ParameterError(name, "finite", value)
    return tuple(float(v) for v in array)


def points(value: Any, dim: int, name: str = "points", finite: bool = True) -> np.ndarray:
    """Return ``value`` as a float array of shape ``(..., dim)`` (with finite entries), or raise.

    ``finite=False`` skips the finiteness check, for callers whose kernels flag non-finite input.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, f"an array of shape (..., {dim})", value) from None
    if array.ndim == 0 or array.shape[-1] != dim:
        raise ParameterError(name, f"an array of shape (..., {dim})", f"shape {array.shape}")
    if finite and not np.all(np.isfinite(array)):
        raise_not_finite(array, ~np.all(np.isfinite(array), axis=-1), name)
    return array


def raise_not_finite(array: np.ndarray, bad: np.ndarray, name: str = "points") -> None:
    """Raise the error for the non-finite points ``array[bad]`` (``bad`` a mask of the leading axes)."""
    index = np.argwhere(bad)[0]
    raise ParameterError(name, "finite", f"a non-finite point at index {tuple(index.tolist())}")


def choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``options``, or raise naming the valid choices."""
    if value not in options:
        listed = ", ".join(repr(str(o)) if isinstance(o, str) else repr(o) for o in options)  # enums by value
        raise ParameterError(name, f"one of {listed}", value)
    return value

"""Small validation helpers shared by the model objects (internal)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import ParameterError


def real_float(name: str, value: Any) -> float:
    """Return ``value`` (a real number: not a bool, a string or a complex) as a float, possibly infinite
    or NaN; raise :class:`ParameterError` otherwise (an integer too large for a float is infinite)."""
    if isinstance(value, bool | str | bytes | complex | np.complexfloating):
        raise ParameterError(name, "a real number", value)
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf
    except (TypeError, ValueError):
        raise ParameterError(name, "a real number", value) from None


def finite_float(name: str, value: Any) -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError`."""
    number = real_float(name, value)
    if not math.isfinite(number):
        raise ParameterError(name, "a finite real number", value)
    return number


def count(name: str, value: Any, low: int = 1, high: int = 10**15) -> int:
    """Return ``value`` as an int in [``low``, ``high``] (an integer, or a float with an integral value;
    not a bool); the default ``high`` keeps it an int64 with room to spare."""
    rule = f"an integer in [{low}, {high if high < 10**6 else f'{high:.0e}'}]"
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ParameterError(name, rule, value)
    if isinstance(value, float | np.floating) and not (math.isfinite(value) and float(value).is_integer()):
        raise ParameterError(name, rule, value)
    if not low <= int(value) <= high:
        raise ParameterError(name, rule, value)
    return int(value)


def real_array(value: Any, name: str, rule: str) -> np.ndarray:
    """``value`` as a float array, or :class:`ParameterError` (``rule``: what it must be, which names
    real numbers) if it holds anything but real numbers (complex numbers, strings, booleans, objects that
    are not numbers, ragged lists)."""
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        raise ParameterError(name, rule, value) from None
    if array.dtype.kind not in "iuf" and not (array.dtype.kind == "O" and _numbers(array)):
        raise ParameterError(name, rule, value if array.size < 20 else f"an array of dtype {array.dtype}")
    try:
        return np.asarray(array, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, rule, value) from None


def _numbers(array: np.ndarray) -> bool:
    """Whether every entry of an object array is a real number (a Python int too large for int64, say)."""
    return all(
        isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool) for v in array.flat
    )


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
    array = real_array(value, name, "a sequence of real numbers")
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
    array = real_array(value, name, f"an array of shape (..., {dim}) of real numbers")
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
    """Return ``value`` if it is one of ``options`` (strings), or raise naming the valid choices."""
    if not isinstance(value, str) or value not in options:
        listed = ", ".join(repr(str(o)) if isinstance(o, str) else repr(o) for o in options)  # enums by value
        raise ParameterError(name, f"one of {listed}", value)
    return value


def point_scalars(point: Any, t: Any, dim: int, name: str = "point") -> tuple[float, ...]:
    """(ξ₀, …, ξ_{dim−1}, t) as floats for the one-point kernels, or :class:`ParameterError`: ``point``
    (the argument ``name``) must be ``dim`` finite real numbers and ``t`` a finite real number (about a
    microsecond: a float array of the right shape is read in one ``tolist``, other sequences number by
    number)."""
    try:
        if type(point) is np.ndarray and point.dtype.kind == "f" and point.shape == (dim,):
            numbers = tuple(point.tolist())
        elif isinstance(point, str | bytes | dict) or len(point) != dim:
            raise TypeError
        else:
            numbers = tuple(v if type(v) is float else _coordinate(v) for v in point)
    except (TypeError, ValueError, OverflowError):
        what = "coordinates" if name == "point" else "numbers"
        raise ParameterError(name, f"a {name} of {dim} real {what}", point) from None
    time = t if type(t) is float else real_float("t", t)
    if not all(map(math.isfinite, numbers)):
        raise ParameterError(name, "finite", point)
    if not math.isfinite(time):
        raise ParameterError("t", "a finite real number", t)
    return (*numbers, time)


def _coordinate(value: Any) -> float:
    """A coordinate of a point as a float; TypeError for a bool, a string or a complex number."""
    if isinstance(value, bool | str | bytes | complex | np.complexfloating):
        raise TypeError
    return float(value)


def rounded(values: Any, digits: int = 6) -> list[float]:
    """The numbers of ``values`` as a flat list rounded to ``digits`` decimals, for messages (Python's
    ``round``: unlike ``np.round`` it does not overflow on huge numbers)."""
    return [round(float(v), digits) for v in np.ravel(np.asarray(values, dtype=float))]

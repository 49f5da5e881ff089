"""Exceptions raised by gvfield.

Every error is a :class:`ValueError` subclass whose message names the offending parameter, the rule it
breaks and the value received, so that a caller can fix the input without reading the source.
"""

from __future__ import annotations

__all__ = [
    "EvaluationError",
    "ExpressionError",
    "GvfieldError",
    "ParameterError",
    "SingularPointError",
]


class GvfieldError(ValueError):
    """Base class of all gvfield errors."""


class ParameterError(GvfieldError):
    """A parameter breaks a rule: ``"<name>: must be <rule>; got <value>"``."""

    def __init__(self, name: str, rule: str, value: object) -> None:
        self.name = name
        self.rule = rule
        self.value = value
        super().__init__(f"{name}: must be {rule}; got {value!r}")


class ExpressionError(GvfieldError):
    """A formula string is not in the whitelist grammar (see :mod:`gvfield.expr`)."""

    def __init__(self, message: str, text: str, position: int | None) -> None:
        self.text = text
        self.position = position
        where = "" if position is None else f" at position {position}"
        super().__init__(f"{message}{where} in formula {text!r}")


class SingularPointError(GvfieldError):
    """A normalized field was asked for at a point where its raw field vanishes."""


class EvaluationError(GvfieldError):
    """An evaluation produced a non-finite number (a formula outside its domain, an overflow)."""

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
    "ScenarioError",
    "SingularPointError",
]


class GvfieldError(ValueError):
    """Base class of all gvfield errors."""


class ParameterError(GvfieldError):
    """A parameter breaks a rule: ``"<name>: must be <rule>; got <value>"``, on one line (the value's repr
    with its line breaks and runs of spaces folded, cut to :data:`SHOWN` characters)."""

    def __init__(self, name: str, rule: str, value: object) -> None:
        self.name = name
        self.rule = rule
        self.value = value
        super().__init__(f"{name}: must be {rule}; got {shown(value)}")


#: The most characters of a value that an error message shows.
SHOWN = 200


def shown(value: object) -> str:
    """``repr(value)`` on one line, at most :data:`SHOWN` characters (cut with "…")."""
    text = " ".join(repr(value).split())
    return text if len(text) <= SHOWN else text[: SHOWN - 1] + "…"


class ScenarioError(ParameterError):
    """A scenario (a file, YAML text or a mapping; :mod:`gvfield.scenario`) breaks a rule.

    The message is one line that starts with the key path, e.g. ``"obstacles[0].c: must be negative
    (the repulsive boundary lies inside the reactive one); got 0.5"``; ``path`` is that key path
    (``"line 3, column 7"`` for malformed YAML) and ``rule`` the rest of the line.
    """

    def __init__(self, path: str, message: str) -> None:
        self.name = self.path = path
        self.rule = message
        self.value = None
        GvfieldError.__init__(self, f"{path}: {message}")


class ExpressionError(GvfieldError):
    """A formula string is not in the whitelist grammar (see :mod:`gvfield.model.expr`)."""

    def __init__(self, message: str, text: str, position: int | None) -> None:
        self.text = text
        self.position = position
        where = "" if position is None else f" at position {position}"
        super().__init__(f"{message}{where} in formula {shown(text)}")


class SingularPointError(GvfieldError):
    """A normalized field was asked for at a point where its raw field vanishes."""


class EvaluationError(GvfieldError):
    """An evaluation produced a non-finite number (a formula outside its domain, an overflow)."""

"""Structural checks of a scenario mapping (internal): plain data, finite numbers, the JSON Schema.

Every problem becomes one :class:`Fail` (a key path and a one-line message), turned into a
:class:`~gvfield.errors.ScenarioError` by :mod:`gvfield.scenario`. The schema's messages are written
from the failing keyword and the schema's own words, two annotation keywords of
``scenario.schema.json`` that validators ignore: ``x-rule``, the rule of a value (e.g. "negative (the
repulsive boundary lies inside the reactive one)"), or a mapping from keywords to rules; and
``x-type``, what a value of the wrong type should have been.
"""

from __future__ import annotations

import difflib
import functools
import json
import math
import re
from collections.abc import Mapping
from importlib import resources
from typing import Any

import jsonschema
import numpy as np

from .yaml_lines import MAX_DEPTH

__all__ = ["Fail", "check_schema", "dotted", "kind", "plain", "schema", "show"]

#: The largest integer accepted (the largest finite float).
_LARGEST = int(np.finfo(float).max)
#: How many characters of a value an error message shows.
_SHOWN = 60
_TYPES = {
    "string": "a string",
    "object": "a mapping",
    "array": "a list",
    "number": "a number",
    "integer": "an integer",
    "boolean": "true or false",
    "null": "null",
}


class Fail(Exception):
    """A problem at a key path (a tuple of keys and list indices), reported as a ScenarioError."""

    def __init__(self, keys: tuple, message: str) -> None:
        super().__init__(f"{dotted(keys)}: {message}")
        self.keys, self.message = tuple(keys), message


def dotted(keys: tuple) -> str:
    """``("obstacles", 0, "c")`` → ``"obstacles[0].c"`` (the root is ``"scenario"``)."""
    text = ""
    for key in keys:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text or "scenario"


def show(value: Any) -> str:
    """A value as the user wrote it in YAML (``.nan``, ``true``, ``null``, ``'text'``), shortened."""
    text = _show(value)
    return text if len(text) <= _SHOWN else text[: _SHOWN - 1] + "…"


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        number = float(value)
        if math.isnan(number):
            return ".nan"
        return ("-.inf" if number < 0 else ".inf") if math.isinf(number) else repr(number)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple | np.ndarray):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return str(value)


def kind(value: Any) -> str:
    """What a value is, in the words of the format: "a string", "a list", "a mapping", "a date", …"""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int | float):
        return "a number"
    for python, name in ((str, "a string"), (list, "a list"), (Mapping, "a mapping")):
        if isinstance(value, python):
            return name
    return {"date": "a date", "datetime": "a date and time", "bytes": "binary data", "set": "a set"}.get(
        type(value).__name__, f"a {type(value).__name__}"
    )


def plain(value: Any, keys: tuple = (), inside: frozenset[int] = frozenset()) -> Any:
    """``value`` as plain data: mappings with string keys, lists (from tuples and arrays), finite numbers.

    NumPy scalars become Python numbers; anything else is kept for the schema to refuse by its type.
    Raises :class:`Fail` for nesting deeper than ``MAX_DEPTH`` (64, as in a file), for a key that is not a
    string, for NaN, an infinity (YAML ``.nan``, ``.inf``) or an integer beyond the range of a float, which
    no key of a scenario accepts, and for a value that contains itself (a recursive YAML alias);
    ``inside`` holds the containers being converted.
    """
    if isinstance(value, Mapping | list | tuple) and id(value) in inside:
        raise Fail(keys, "must not contain itself (a recursive YAML alias)")
    if isinstance(value, Mapping | list | tuple) and len(keys) >= MAX_DEPTH:
        raise Fail(
            keys[:4],
            f"nests lists and mappings more than {MAX_DEPTH} deep (a scenario needs at most 6), at "
            f"{dotted(keys)[:80]}…",
        )
    within = inside | {id(value)}
    if isinstance(value, Mapping):
        for key in value:
            if not isinstance(key, str):
                raise Fail(keys, f"keys must be strings; got the key {show(key)} ({kind(key)})")
        return {key: plain(item, (*keys, key), within) for key, item in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        if type(value) is list and all(map(_usable_number, value)):
            return list(value)  # a list of usable numbers (a start): nothing to convert
        return [plain(item, (*keys, i), within) for i, item in enumerate(value)]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        if abs(int(value)) > _LARGEST:
            raise Fail(keys, f"must be a finite number; got an integer of {len(str(abs(int(value))))} digits")
        return int(value)
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            raise Fail(keys, f"must be a finite number; got {show(value)}")
        return float(value)
    return value


def _usable_number(value: Any) -> bool:
    """A float that is finite or an int within the range of floats (not a bool, not a NumPy number)."""
    kind_ = type(value)
    return (kind_ is float and math.isfinite(value)) or (kind_ is int and -_LARGEST <= value <= _LARGEST)


@functools.cache
def schema() -> dict:
    """The shipped JSON Schema (``gvfield/scenario/scenario.schema.json``), read once."""
    return json.loads(resources.files("gvfield.scenario").joinpath("scenario.schema.json").read_text("utf-8"))


@functools.cache
def _validator() -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(schema())


def check_schema(data: Any) -> None:
    """Validate plain data against the schema; raise :class:`Fail` for the first problem in document order."""
    if _plain_starts(data):  # 100 000 starts: one stands for all (the schema checks each the same way)
        data = {**data, "initial": data["initial"][:1]}
    errors = list(_validator().iter_errors(data))
    if not errors:
        return
    order = _document_order(data)
    first = min(errors, key=lambda e: (order.get(tuple(e.absolute_path), len(order)), -len(e.absolute_path)))
    raise _translate(first)


def _plain_starts(data: Any) -> bool:
    """Whether ``data["initial"]`` is a long list of lists of usable numbers (valid for the schema)."""
    starts = data.get("initial") if isinstance(data, dict) else None
    return (
        type(starts) is list
        and len(starts) > 1
        and all(type(s) is list and all(map(_usable_number, s)) for s in starts)
    )


def _document_order(data: Any) -> dict[tuple, int]:
    """The position of every key path in a walk of the data in document order."""
    order: dict[tuple, int] = {}

    def visit(value: Any, keys: tuple) -> None:
        order[keys] = len(order)
        items = (
            value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
        )
        for key, item in items:
            visit(item, (*keys, key))

    visit(data, ())
    return order


def _translate(error: jsonschema.ValidationError) -> Fail:
    """One clear line for one schema error: the key path, the rule, the value."""
    keys, sub, value = tuple(error.absolute_path), error.schema, error.instance
    if error.validator == "required":
        missing = next(k for k in error.validator_value if k not in value)
        return Fail((*keys, missing), f"required key missing ({_summary(sub['properties'][missing])})")
    if error.validator == "additionalProperties":
        valid = list(sub.get("properties", {}))
        extra = next(k for k in value if k not in valid)
        close = difflib.get_close_matches(extra, valid, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return Fail((*keys, extra), f"unknown key (valid keys here: {', '.join(valid)}){hint}")
    if error.validator == "type":
        got = "null" if value is None else f"{show(value)} ({kind(value)})"
        return Fail(keys, f"must be {_expected_type(sub)}; got {got}")
    rule = sub.get("x-rule")
    if isinstance(rule, dict):  # one rule per keyword
        rule = rule.get(error.validator)
    return Fail(keys, f"must be {rule or _rule(error)}; got {show(value)}")


def _summary(sub: dict) -> str:
    """The first sentence of a key's description (following one ``$ref``)."""
    text = sub.get("description")
    if text is None and "$ref" in sub:
        text = schema()["$defs"][sub["$ref"].rsplit("/", 1)[-1]].get("description", "")
    first = re.split(r"\.\s+(?=[A-Z])", text or "")[0].rstrip(".")
    return first[0].lower() + first[1:] if re.match(r"[A-Z][a-z]+\b", first) else first


def _expected_type(sub: dict) -> str:
    if "x-type" in sub:
        return sub["x-type"]
    names = sub["type"] if isinstance(sub["type"], list) else [sub["type"]]
    return " or ".join(_TYPES[n] for n in names)


def _rule(error: jsonschema.ValidationError) -> str:
    """The rule of a failed keyword, when the schema gives no ``x-rule``."""
    bound = error.validator_value
    words = {
        "minimum": f"≥ {bound}",
        "maximum": f"≤ {bound}",
        "exclusiveMinimum": "positive" if bound == 0 else f"> {bound}",
        "exclusiveMaximum": "negative" if bound == 0 else f"< {bound}",
        "minItems": f"a list of at least {bound} item(s)",
        "maxItems": f"a list of at most {bound} item(s)",
        "minLength": "a non-empty string",
        "uniqueItems": "a list without repeated items",
        "pattern": f"a string matching {bound}",
    }
    if error.validator == "enum":
        return "one of " + ", ".join(show(v) for v in bound)
    return words.get(error.validator, error.message)

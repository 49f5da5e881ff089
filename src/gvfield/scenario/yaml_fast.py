"""The fast path of :mod:`gvfield.scenario.yaml_lines` (internal): plain data straight from parser events.

Composing PyYAML nodes and constructing Python objects from them costs about ten times what libyaml's
parser takes to produce the events; most scenario files use none of what nodes are for (anchors,
aliases, tags, merge keys). :func:`events_to_data` builds the data and the line of every key path in one
pass over the events, with an explicit stack (no recursion), and gives up (returns None) at the first
thing it does not handle the way the full loader does — an anchor, an alias, an explicit tag, a key
that is not a plain or quoted string, a duplicate key, a scalar that does not resolve to a string, a
number, a boolean or null, nesting deeper or lists longer than the limits, more than one document — so
that the full loader reads the document and reports what it finds. What it returns is what the full
loader returns for the same text (tested on every built-in scenario and edge cases).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import yaml

__all__ = ["TooLong", "events_to_data"]

_STR = "tag:yaml.org,2002:str"
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
#: How each resolved scalar tag becomes a value (the safe constructor's own functions).
_CONVERT: dict[str, Callable[[yaml.ScalarNode], Any]] = {
    "tag:yaml.org,2002:int": _CONSTRUCTOR.construct_yaml_int,
    "tag:yaml.org,2002:float": _CONSTRUCTOR.construct_yaml_float,
    "tag:yaml.org,2002:bool": _CONSTRUCTOR.construct_yaml_bool,
    "tag:yaml.org,2002:null": _CONSTRUCTOR.construct_yaml_null,
}
_NO_KEY = object()


class TooLong(Exception):
    """A list longer than the limit: its key path and the line where it starts."""

    def __init__(self, path: tuple, line: int) -> None:
        super().__init__(path, line)
        self.path, self.line = path, line


class _GiveUp(Exception):
    """The document needs the full loader."""


class _Frame:
    """An open list or mapping: the container, its key path and the key waiting for its value."""

    __slots__ = ("container", "key", "line", "path")

    def __init__(self, container: list | dict, path: tuple, line: int) -> None:
        self.container, self.path, self.line, self.key = container, path, line, _NO_KEY


def events_to_data(
    parser: Any, resolver: yaml.resolver.BaseResolver, limits: tuple[int, int, int]
) -> tuple[Any, dict[tuple, int]] | None:
    """(data, line of each key path) from a parser's events, or None to use the full loader.

    ``limits``: (the deepest nesting, the longest list, the most values) beyond which it gives up.
    Raises :class:`TooLong` for a list longer than the limit; errors of the parser
    (:class:`yaml.YAMLError`) propagate.
    """
    try:
        return _read(parser, resolver, limits)
    except _GiveUp:
        return None


def _read(parser: Any, resolver: Any, limits: tuple[int, int, int]) -> tuple[Any, dict[tuple, int]]:
    max_depth, max_items, max_values = limits
    get = parser.get_event
    get()  # the stream's start
    if isinstance(parser.peek_event(), yaml.StreamEndEvent):
        return None, {}
    get()  # the document's start
    lines: dict[tuple, int] = {}
    stack: list[_Frame] = []
    root: list = []
    count = 0
    while True:
        event = get()
        kind = type(event)
        if kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
            stack.pop()
            continue
        if kind is yaml.DocumentEndEvent:
            break
        if kind not in (yaml.ScalarEvent, yaml.SequenceStartEvent, yaml.MappingStartEvent):
            raise _GiveUp  # an alias
        if event.anchor is not None or (event.tag is not None and kind is yaml.ScalarEvent):
            raise _GiveUp
        count += 1
        if count > max_values:
            raise _GiveUp
        frame = stack[-1] if stack else None
        if frame is not None and isinstance(frame.container, dict) and frame.key is _NO_KEY:
            frame.key = _key(event, kind, resolver, frame.container)
            continue
        path = () if frame is None else (*frame.path, _slot(frame, max_items))
        lines.setdefault(path, event.start_mark.line + 1)
        if kind is yaml.ScalarEvent:
            value = _scalar(event, resolver)
        else:
            if event.tag not in (None, "!") or len(stack) >= max_depth:
                raise _GiveUp
            value = [] if kind is yaml.SequenceStartEvent else {}
        _place(frame, root, value)
        if kind is not yaml.ScalarEvent:
            stack.append(_Frame(value, path, event.start_mark.line + 1))
    if not isinstance(parser.peek_event(), yaml.StreamEndEvent):
        raise _GiveUp  # a second document: the full loader says so
    return root[0], lines


def _key(event: Any, kind: type, resolver: Any, mapping: dict) -> str:
    """A mapping's key: a scalar resolving to a string, not seen before in this mapping."""
    if kind is not yaml.ScalarEvent or resolver.resolve(yaml.ScalarNode, event.value, event.implicit) != _STR:
        raise _GiveUp
    if event.value in mapping:
        raise _GiveUp
    return event.value


def _slot(frame: _Frame, max_items: int) -> Any:
    """The key path part of the next value in ``frame``: its key, or its index in a list."""
    if isinstance(frame.container, dict):
        return frame.key
    if len(frame.container) >= max_items:
        raise TooLong(frame.path, frame.line)
    return len(frame.container)


def _scalar(event: Any, resolver: Any) -> Any:
    tag = resolver.resolve(yaml.ScalarNode, event.value, event.implicit)
    if tag == _STR:
        return event.value
    if tag not in _CONVERT:
        raise _GiveUp  # a date, a YAML 1.1 form, …
    return _CONVERT[tag](yaml.ScalarNode(tag, event.value))


def _place(frame: _Frame | None, root: list, value: Any) -> None:
    if frame is None:
        root.append(value)
    elif isinstance(frame.container, dict):
        frame.container[frame.key] = value
        frame.key = _NO_KEY
    else:
        frame.container.append(value)

"""YAML for scenario files (internal): a safe loader with line numbers, and the dumper that writes them back.

The loader is PyYAML's safe loader (no Python objects, only mappings, lists, strings, numbers,
booleans and null; libyaml's C parser when PyYAML has it, several times faster than the pure-Python
one, whose messages are used for malformed YAML) with these changes:

- plain scalars follow YAML 1.2 (and JSON): ``1e-3`` is a float, booleans are only ``true``/``false``;
  the YAML 1.1 forms that YAML 1.2 reads otherwise — ``yes``/``no``/``on``/``off``, ``010`` (octal),
  ``0b1``, ``1:30`` (sexagesimal, 90) — are refused at their key with a hint (quote them for text;
  :mod:`~gvfield.scenario.yaml_scalars`);
- a key must be a string: ``on:``, ``~:`` or ``1:`` is refused at its line (quote it);
- a key that appears twice in one mapping is an error (PyYAML keeps the last silently);
- lists and mappings may nest at most :data:`MAX_DEPTH` deep and a list may hold at most
  :data:`MAX_ITEMS` items: both are refused while composing, before any recursion goes deeper;
- a document whose aliases expand to more than :data:`MAX_VALUES` values, or nest deeper than
  :data:`MAX_DEPTH` through them, is refused (YAML "billion laughs").

Most documents (no anchors, aliases or tags) are read straight from libyaml's events to plain data
(:mod:`~gvfield.scenario.yaml_fast`); the others, and malformed text, by the full loader.

It returns the document and, for every key path (a tuple of keys and list indices), the line where its
value starts, so that later errors can say where they are. The dumper uses the same resolver (a string
that this loader would read as a number is quoted) and writes short lists and mappings of scalars in
flow style (``center: [0, -2]``).
"""

from __future__ import annotations

import json
from typing import Any

import yaml
import yaml.cyaml

from .yaml_fast import TooLong, events_to_data
from .yaml_scalars import YAML11, YAML11_HINTS, Resolver12, quoting, yaml11_problem

__all__ = ["MAX_DEPTH", "MAX_ITEMS", "MAX_VALUES", "YamlProblem", "dump", "load"]

#: The deepest nesting of lists and mappings a document may have (a scenario needs at most 6).
MAX_DEPTH = 64
#: The most items a list may hold (``initial``: 100 000 starts; a batch grid gives more).
MAX_ITEMS = 100_000

#: The largest number of values (scalars, lists and mappings, aliases expanded) a document may hold.
MAX_VALUES = 1_000_000
#: Mappings of scalars up to this width (as JSON) are written on one line.
_FLOW_WIDTH = 76

#: Characters YAML reads as line breaks (besides \n) or drops: written escaped.
_OTHER_BREAKS = "\r\x85\u2028\u2029\ufeff"


class YamlProblem(Exception):
    """A problem found while reading the YAML text: where (a key path or a line) and what."""

    def __init__(self, where: str, message: str) -> None:
        super().__init__(f"{where}: {message}")
        self.where, self.message = where, message


class _Composer(yaml.composer.Composer):
    """PyYAML's composer, refusing (before it recurses) nesting deeper than :data:`MAX_DEPTH` and lists
    longer than :data:`MAX_ITEMS`, at the key path where that happens."""

    def __init__(self) -> None:
        super().__init__()
        self._keys: list = []

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        if parent is None:
            return super().compose_node(parent, index)
        key = index if isinstance(index, int) else "<key>" if index is None else _key_text(index)
        if isinstance(index, int) and index >= MAX_ITEMS:
            raise _too_long(tuple(self._keys), _line(parent))
        self._keys.append(key)
        try:
            if len(self._keys) >= MAX_DEPTH and self.check_event(
                yaml.SequenceStartEvent, yaml.MappingStartEvent
            ):
                event = self.peek_event()
                raise YamlProblem(
                    _dotted(tuple(self._keys[:4])) + f"…({len(self._keys)} levels)",
                    f"nests lists and mappings more than {MAX_DEPTH} deep (a scenario needs at most 6), at "
                    f"line {event.start_mark.line + 1}, column {event.start_mark.column + 1}",
                )
            return super().compose_node(parent, index)
        finally:
            self._keys.pop()

    def compose_sequence_node(self, anchor: str | None) -> yaml.Node:
        """A list, its plain and quoted scalars composed here without recursing (a list of 100 000
        starts is most of a large file)."""
        start = self.get_event()
        tag = start.tag
        if tag is None or tag == "!":
            tag = self.resolve(yaml.SequenceNode, None, start.implicit)
        node = yaml.SequenceNode(tag, [], start.start_mark, None, flow_style=start.flow_style)
        if anchor is not None:
            self.anchors[anchor] = node
        items, resolve, scalar_event = node.value, self.resolve, yaml.ScalarEvent
        while not self.check_event(yaml.SequenceEndEvent):
            if len(items) >= MAX_ITEMS:
                self.compose_node(node, len(items))  # refused there, at its key path
            if self.check_event(scalar_event) and self.peek_event().anchor is None:
                event = self.get_event()
                tag = event.tag
                if tag is None or tag == "!":
                    tag = resolve(yaml.ScalarNode, event.value, event.implicit)
                items.append(
                    yaml.ScalarNode(tag, event.value, event.start_mark, event.end_mark, style=event.style)
                )
            else:
                items.append(self.compose_node(node, len(items)))
        node.end_mark = self.get_event().end_mark
        return node


def _too_long(path: tuple, line: int) -> YamlProblem:
    return YamlProblem(
        _dotted(path),
        f"must hold at most {MAX_ITEMS} items (a list of a scenario file; for more initial states, give a "
        f"batch grid, batch: {{grid: …}}); the list at line {line} holds more",
    )


class _PythonLoader(
    yaml.reader.Reader,
    yaml.scanner.Scanner,
    yaml.parser.Parser,
    _Composer,
    yaml.constructor.SafeConstructor,
    Resolver12,
):
    """The pure-Python reader (its error messages), with :class:`_Composer` and :class:`Resolver12`."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        _Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        Resolver12.__init__(self)


if getattr(yaml, "__with_libyaml__", False):

    class _FastLoader(_Composer, yaml.cyaml.CParser, yaml.constructor.SafeConstructor, Resolver12):  # type: ignore[misc]
        """libyaml's parser (C; events only) under :class:`_Composer`, the safe constructor and
        :class:`Resolver12`: the same documents as :class:`_PythonLoader`, several times faster."""

        def __init__(self, stream: str) -> None:
            yaml.cyaml.CParser.__init__(self, stream)
            _Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            Resolver12.__init__(self)

else:  # pragma: no cover - PyYAML built without libyaml
    _FastLoader = _PythonLoader


_RESOLVER = Resolver12()


@quoting
class _Dumper(yaml.SafeDumper):
    """SafeDumper quoting the strings the loader would not read as strings; lists indented under keys."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def _line(node: yaml.Node) -> int:
    return node.start_mark.line + 1


def _where(node: yaml.Node) -> str:
    return f"line {_line(node)}, column {node.start_mark.column + 1}"


def _key_text(node: yaml.Node) -> Any:
    return node.value if isinstance(node, yaml.ScalarNode) else f"<{node.tag.rsplit(':', 1)[-1]}>"


def _index_nodes(root: yaml.Node) -> dict[tuple, int]:
    """The line of every key path's value; :class:`YamlProblem` for a duplicate key or a huge document."""
    lines: dict[tuple, int] = {(): _line(root)}
    sizes: dict[int, int] = {}
    depths: dict[int, int] = {}  # of lists and mappings, aliases expanded (they can stack nesting)

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key not in sizes:
            sizes[key], depths[key] = 0, 0  # a recursive alias counts once
            children = node.value if isinstance(node, yaml.SequenceNode) else ()
            if isinstance(node, yaml.MappingNode):
                children = [n for pair in node.value for n in pair]
            sizes[key] = 1 + sum(size(child) for child in children)
            if not isinstance(node, yaml.ScalarNode):
                depths[key] = 1 + max((depths[id(child)] for child in children), default=0)
                if depths[key] > MAX_DEPTH:  # memoized in document order: the recursion stays shallow
                    raise YamlProblem(
                        f"line {_line(node)}",
                        f"nests lists and mappings more than {MAX_DEPTH} deep through YAML aliases (a "
                        "scenario needs at most 6), from the value at this line",
                    )
        return sizes[key]

    def visit(node: yaml.Node, path: tuple, seen: set[int]) -> None:
        if id(node) in seen:
            return
        if node.tag == YAML11:
            raise YamlProblem(_dotted(path), yaml11_problem(node.value, _where(node)))
        seen = seen | {id(node)}
        if isinstance(node, yaml.SequenceNode):
            for i, child in enumerate(node.value):
                lines.setdefault((*path, i), _line(child))
                visit(child, (*path, i), seen)
        elif isinstance(node, yaml.MappingNode):
            first: dict[Any, yaml.Node] = {}
            for key_node, value_node in node.value:
                key = _key_text(key_node)
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                _check_key(key_node, path)
                if key in first:
                    raise YamlProblem(
                        _dotted((*path, key)),
                        f"duplicate key {key!r} at {_where(key_node)} (first at line {_line(first[key])}); "
                        "a key may appear once in a mapping",
                    )
                first[key] = key_node
                lines.setdefault((*path, key), _line(value_node))
                visit(value_node, (*path, key), seen)

    if size(root) > MAX_VALUES:
        raise YamlProblem("scenario", f"must hold at most {MAX_VALUES} values (are YAML aliases expanding?)")
    visit(root, (), set())
    return lines


def _check_key(node: yaml.Node, path: tuple) -> None:
    """:class:`YamlProblem` for a key that is not a string (``on:``, ``~:``, ``1:``, ``[a]:``)."""
    if node.tag == "tag:yaml.org,2002:str":
        return
    if isinstance(node, yaml.ScalarNode):
        read = {
            "tag:yaml.org,2002:null": "null",
            "tag:yaml.org,2002:bool": "a boolean",
            "tag:yaml.org,2002:int": "a number",
            "tag:yaml.org,2002:float": "a number",
        }.get(node.tag, "a date" if node.tag.endswith("timestamp") else "")
        if node.tag == YAML11:
            read = (
                next(what for pattern, what, _ in YAML11_HINTS if pattern.match(node.value)) + " in YAML 1.1"
            )
        got = f"the key {node.value or '(empty)'}" + (f" ({read})" if read else "")
        hint = f"; quote it if you mean the text: '{node.value}':"
    else:
        got, hint = f"a {'list' if isinstance(node, yaml.SequenceNode) else 'mapping'} as a key", ""
    raise YamlProblem(_dotted(path), f"keys must be strings; got {got} at {_where(node)}{hint}")


def _dotted(path: tuple) -> str:
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text or "scenario"


def load(text: str) -> tuple[Any, dict[tuple, int]]:
    """Parse one YAML document: (the data, the line of each key path's value).

    Raises :class:`YamlProblem` for malformed YAML (with its line and column, in the pure-Python
    parser's words), more than one document, nesting deeper than :data:`MAX_DEPTH`, lists longer than
    :data:`MAX_ITEMS`, keys that are not strings, YAML 1.1 scalars, duplicate keys and oversized
    documents.
    """
    try:
        yaml.reader.Reader(text)  # the characters, checked as the pure-Python reader does (a regex)
    except yaml.reader.ReaderError as error:
        raise YamlProblem(
            _position(text, error.position), f"malformed YAML: {_reader_problem(error)}"
        ) from None
    fast = _events_only(text)
    if fast is not None:
        return fast
    try:
        return _load(text, _FastLoader)
    except _Malformed:
        if _FastLoader is _PythonLoader:
            raise
        return _load(text, _PythonLoader)  # its message for the same problem (libyaml words it otherwise)


def _events_only(text: str) -> tuple[Any, dict[tuple, int]] | None:
    """The data and lines straight from libyaml's events (:mod:`~gvfield.scenario.yaml_fast`), or None
    when the document needs the full loader (or PyYAML has no libyaml)."""
    if _FastLoader is _PythonLoader:  # pragma: no cover - PyYAML built without libyaml
        return None
    parser = yaml.cyaml.CParser(text)
    try:
        return events_to_data(parser, _RESOLVER, (MAX_DEPTH, MAX_ITEMS, MAX_VALUES))
    except TooLong as error:
        raise _too_long(error.path, error.line) from None
    except yaml.YAMLError:
        return None  # malformed: the full loader reports it
    finally:
        parser.dispose()


class _Malformed(YamlProblem):
    """Text that is not YAML."""


def _load(text: str, cls: type) -> tuple[Any, dict[tuple, int]]:
    loader = cls(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None, {}
        lines = _index_nodes(root)
        return loader.construct_document(root), lines
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "scenario"
        raise _Malformed(where, f"malformed YAML: {_problem(error)}") from None
    except yaml.reader.ReaderError as error:  # raised while reading further into the text
        raise _Malformed(
            _position(text, error.position), f"malformed YAML: {_reader_problem(error)}"
        ) from None
    except yaml.YAMLError as error:
        raise _Malformed("scenario", f"malformed YAML: {' '.join(str(error).split())}") from None
    finally:
        loader.dispose()


def _position(text: str, index: int) -> str:
    """``line L, column C`` of a character index of ``text``."""
    line = text.count("\n", 0, index) + 1
    return f"line {line}, column {index - (text.rfind(chr(10), 0, index) + 1) + 1}"


def _reader_problem(error: yaml.reader.ReaderError) -> str:
    character = error.character if isinstance(error.character, int) else ord(error.character)
    return f"the character #x{character:04x} is not allowed ({error.reason})"


def _problem(error: yaml.MarkedYAMLError) -> str:
    """PyYAML's problem and context as one phrase."""
    problem, context = error.problem or "", error.context or ""
    if problem.startswith("but ") and context:
        return f"{context} {problem}"
    if problem and context:
        return f"{problem} ({context})"
    return problem or context or "not YAML"


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, str | int | float | bool)


def _flowable(value: Any) -> bool:
    """A scalar, a list of scalars (or of such lists), or a mapping of flowable values."""
    if _scalar(value):
        return True
    if isinstance(value, list):
        return all(_scalar(v) or (isinstance(v, list) and all(map(_scalar, v))) for v in value)
    return isinstance(value, dict) and all(_flowable(v) for v in value.values())


class _Block(dict):
    """A mapping always written in block style (the document's root)."""


def _represent_dict(dumper: yaml.SafeDumper, data: dict) -> yaml.Node:
    flow = _flowable(data) and len(json.dumps(data, ensure_ascii=False)) <= _FLOW_WIDTH
    return dumper.represent_mapping("tag:yaml.org,2002:map", data.items(), flow_style=flow)


def _represent_block(dumper: yaml.SafeDumper, data: dict) -> yaml.Node:
    return dumper.represent_mapping("tag:yaml.org,2002:map", data.items(), flow_style=False)


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = _flowable(data) and not any(isinstance(v, dict) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


def _represent_str(dumper: yaml.SafeDumper, data: str) -> yaml.Node:
    """Long text folded (``>``), text with line breaks literal (``|``), else PyYAML's choice.

    Text with a line break other than ``\\n`` (which YAML would normalize or fold) is double-quoted, where
    it is escaped.
    """
    if any(c in data for c in _OTHER_BREAKS):
        style = '"'
    else:
        style = "|" if "\n" in data.rstrip("\n") else ">" if len(data) > _FLOW_WIDTH else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", data, style=style)


_Dumper.add_representer(dict, _represent_dict)
_Dumper.add_representer(_Block, _represent_block)
_Dumper.add_representer(list, _represent_list)
_Dumper.add_representer(str, _represent_str)


def dump(data: Any, header: str = "") -> str:
    """YAML text of plain data (mappings keep their order), with ``header`` as a comment line on top."""
    root = _Block(data) if isinstance(data, dict) else data
    text = yaml.dump(root, Dumper=_Dumper, allow_unicode=True, sort_keys=False, width=100, indent=2)
    return (f"# {header}\n" if header else "") + text

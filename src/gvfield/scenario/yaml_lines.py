"""YAML for scenario files (internal): a safe loader with line numbers, and the dumper that writes them back.

The loader is PyYAML's ``SafeLoader`` (no Python objects, only mappings, lists, strings, numbers,
booleans and null) with three changes:

- numbers in exponent form without a dot (``1e-3``) are floats, as in YAML 1.2 and JSON (PyYAML
  follows YAML 1.1 and would read a string);
- a key that appears twice in one mapping is an error (PyYAML keeps the last silently);
- a document whose aliases expand to more than :data:`MAX_VALUES` values is refused (YAML "billion
  laughs").

It returns the document and, for every key path (a tuple of keys and list indices), the line where its
value starts, so that later errors can say where they are. The dumper uses the same resolver (a string
that this loader would read as a number is quoted) and writes short lists and mappings of scalars in
flow style (``center: [0, -2]``).
"""

from __future__ import annotations

import json
import re
from typing import Any

import yaml

__all__ = ["MAX_VALUES", "YamlProblem", "dump", "load"]

#: The largest number of values (scalars, lists and mappings, aliases expanded) a document may hold.
MAX_VALUES = 1_000_000
#: Mappings of scalars up to this width (as JSON) are written on one line.
_FLOW_WIDTH = 76

#: Characters YAML reads as line breaks (besides \n) or drops: written escaped.
_OTHER_BREAKS = "\r\x85\u2028\u2029\ufeff"
_FLOAT_12 = re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")


class YamlProblem(Exception):
    """A problem found while reading the YAML text: where (a key path or a line) and what."""

    def __init__(self, where: str, message: str) -> None:
        super().__init__(f"{where}: {message}")
        self.where, self.message = where, message


def _with_float_resolver(cls: type) -> type:
    """Give ``cls`` its own copy of the implicit resolvers, plus floats in exponent form without a dot."""
    cls.yaml_implicit_resolvers = {k: list(v) for k, v in cls.yaml_implicit_resolvers.items()}
    cls.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789"))
    return cls


@_with_float_resolver
class _Loader(yaml.SafeLoader):
    """SafeLoader reading ``1e-3`` as a float."""


@_with_float_resolver
class _Dumper(yaml.SafeDumper):
    """SafeDumper quoting the strings :class:`_Loader` would read as numbers; lists indented under keys."""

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

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key not in sizes:
            sizes[key] = 0  # a recursive alias counts once
            children = node.value if isinstance(node, yaml.SequenceNode) else ()
            if isinstance(node, yaml.MappingNode):
                children = [n for pair in node.value for n in pair]
            sizes[key] = 1 + sum(size(child) for child in children)
        return sizes[key]

    def visit(node: yaml.Node, path: tuple, seen: set[int]) -> None:
        if id(node) in seen:
            return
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


def _dotted(path: tuple) -> str:
    text = ""
    for key in path:
        text += f"[{key}]" if isinstance(key, int) else (f".{key}" if text else str(key))
    return text or "scenario"


def load(text: str) -> tuple[Any, dict[tuple, int]]:
    """Parse one YAML document: (the data, the line of each key path's value).

    Raises :class:`YamlProblem` for malformed YAML (with its line and column), more than one document,
    duplicate keys and oversized documents.
    """
    try:
        loader = _Loader(text)
    except yaml.reader.ReaderError as error:
        raise YamlProblem(
            _position(text, error.position), f"malformed YAML: {_reader_problem(error)}"
        ) from None
    try:
        root = loader.get_single_node()
        if root is None:
            return None, {}
        lines = _index_nodes(root)
        return loader.construct_document(root), lines
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "scenario"
        raise YamlProblem(where, f"malformed YAML: {_problem(error)}") from None
    except yaml.reader.ReaderError as error:  # raised while reading further into the text
        raise YamlProblem(
            _position(text, error.position), f"malformed YAML: {_reader_problem(error)}"
        ) from None
    except yaml.YAMLError as error:
        raise YamlProblem("scenario", f"malformed YAML: {' '.join(str(error).split())}") from None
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

"""Fuzzing scenario documents (issue 15): the built-in scenarios, mutated — a leaf replaced by a wrong
value (NaN, ±inf, huge, negative, a string, a list, a mapping, a YAML 1.1 surprise), a key deleted or
added, a list emptied or nested deep — and their YAML text mutated character by character. Loading
either builds a scenario or raises ScenarioError (a GvfieldError) with one line naming the key; the
command line (``gvfield show``) exits 0 or 2 with one line on stderr, never a traceback (exit 3).
Formulas are left as they are in the documents that build a switching field (a new structure would be
compiled); numbers are parameters, so those mutations compile nothing. ``HYPOTHESIS_PROFILE=nightly``
runs thousands of examples."""

from __future__ import annotations

import contextlib
import copy
import io
import math

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from gvfield.cli import main
from gvfield.errors import GvfieldError, ScenarioError
from gvfield.scenario.files import BUILTIN_SCENARIOS, builtin_scenario, loads_scenario, scenario_from_dict

SPECS = {name: builtin_scenario(name).as_dict() for name in BUILTIN_SCENARIOS}

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from([0, -1, 1e308, -1e308, 1e-320, 2**63, "", "x", "nan", "yes", "1:30", "010", None, True]),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.dictionaries(st.sampled_from(["a", "k", "c", "phi"]), st.integers(), max_size=2),
)


def _paths(node, prefix=()) -> list[tuple]:
    """Every key path of a nested document (mapping keys and list indices)."""
    found = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            found += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node[:4]):
            found += _paths(value, (*prefix, index))
    return found


def _set(document, path: tuple, value) -> None:
    node = document
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value


_DELETE = object()


@st.composite
def mutated(draw) -> dict:
    """A built-in document with one to three of its keys changed, deleted, or a key added."""
    name = draw(st.sampled_from(sorted(SPECS)))
    document = copy.deepcopy(SPECS[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(document) if not (name == "simulation2" and _is_formula(document, p))]
        path = draw(st.sampled_from(paths))
        change = draw(st.sampled_from(["value", "delete", "add", "nest"]))
        if change == "value":
            _set(document, path, draw(VALUES))
        elif change == "delete":
            _set(document, path, _DELETE)
        elif change == "add":
            parent = _node(document, path[:-1])
            if isinstance(parent, dict):
                parent[draw(st.sampled_from(["extra", "kk", "0"]))] = draw(VALUES)
            else:
                parent.append(draw(VALUES))
        else:
            nested: object = 1.0
            for _ in range(draw(st.integers(1, 80))):
                nested = [nested]
            _set(document, path, nested)
        if not _paths(document):
            break
    return document


def _node(document, path: tuple):
    node = document
    for key in path:
        node = node[key]
    return node


def _is_formula(document, path: tuple) -> bool:
    node = _node(document, path)
    return (isinstance(node, str) and path[-1] in ("phi", "reactive")) or isinstance(node, dict)


def _loads(text: str):
    try:
        return loads_scenario(text)
    except GvfieldError as error:
        assert "\n" not in str(error), str(error)
        return None


@settings(max_examples=max(20, settings.default.max_examples))
@given(document=mutated())
def test_mutated_documents_load_or_name_the_key(document: dict) -> None:
    try:
        scenario = scenario_from_dict(document)
    except ScenarioError as error:
        assert "\n" not in str(error) and error.path, str(error)
        return
    except GvfieldError as error:  # not a scenario error: must still be one line
        pytest.fail(f"a {type(error).__name__} instead of a ScenarioError: {error}")
    assert math.isfinite(scenario.t_final) and scenario.t_final > 0
    text = yaml.safe_dump(document, allow_unicode=True, sort_keys=False)
    again = _loads(text)
    assert again is not None and again.system == scenario.system  # the text says the same


@given(name=st.sampled_from(sorted(SPECS)), cut=st.integers(0, 10_000), junk=st.text(max_size=6))
def test_texts_mutated_by_characters_load_or_give_one_line(name: str, cut: int, junk: str) -> None:
    text = yaml.safe_dump(SPECS[name], allow_unicode=True, sort_keys=False)
    if name == "simulation2":  # formulas stay: only the lines after them are touched
        cut = max(cut % max(1, len(text)), text.index("c:"))
    cut %= max(1, len(text))
    _loads(text[:cut] + junk + text[cut + len(junk) :])
    _loads(text[:cut])


@settings(max_examples=max(10, settings.default.max_examples // 4))
@given(document=mutated())
def test_the_command_line_shows_or_refuses_with_one_line(tmp_path_factory, document: dict) -> None:
    path = tmp_path_factory.mktemp("fuzz") / "scenario.yaml"
    path.write_text(yaml.safe_dump(document, allow_unicode=True, sort_keys=False), encoding="utf-8")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["show", str(path)])
    assert code in (0, 2), err.getvalue()
    assert code == 0 or err.getvalue().count("\n") == 1

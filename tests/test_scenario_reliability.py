"""Issue 15, scenario files: nesting, YAML 1.1 forms, keys, the size limit, paths without a zero set, and
numerical failures reported at the key of the function at fault (items 2, 4, 6, 8)."""

from __future__ import annotations

import sys
from importlib import resources

import pytest

from gvfield.errors import ScenarioError
from gvfield.scenario import (
    BUILTIN_SCENARIOS,
    MAX_STARTS,
    build,
    dump_scenario,
    loads_scenario,
    scenario_from_dict,
    yaml_lines,
)
from gvfield.scenario.yaml_lines import MAX_DEPTH, MAX_ITEMS

#: Simulation II as shipped (its switching field is built in a few tenths of a second).
SIM2 = resources.files("gvfield.scenario").joinpath("scenarios", "simulation2.yaml").read_text("utf-8")
#: A planar scenario without obstacles (cheap: no switching field, no kernels built at load).
PLAIN = 'name: a\ndimension: 2\npath: {phi: "x**2 + y**2 - 4"}\ninitial: [[1, 1]]\nt_final: 5\n'


def _error(text: str) -> str:
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text)
    return str(caught.value)


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


# -- item 2: nesting --------------------------------------------------------------------------------------
def _deep_flow_lists(depth: int) -> str:
    return "[" * depth + "]" * depth


def _deep_flow_maps(depth: int) -> str:
    return "{a: " * depth + "1" + "}" * depth


def _deep_block_maps(key: str, depth: int) -> str:
    return f"{key}:\n" + "".join(" " * i + "b:\n" for i in range(1, depth)) + " " * depth + "1\n"


@pytest.mark.parametrize(
    ("text", "where"),
    [
        (_edit(PLAIN, "initial: [[1, 1]]", "initial: " + _deep_flow_lists(1000)), "initial[0][0][0]…"),
        (_edit(PLAIN, "name: a", "name: " + _deep_flow_maps(3000)), "name.a.a.a…"),
        (PLAIN + _deep_block_maps("robot", 1500), "robot.b.b.b…"),
    ],
    ids=["flow lists 1000", "flow maps 3000", "block maps 1500"],
)
def test_deep_nesting_is_refused_at_its_key_and_line(text: str, where: str) -> None:
    limit = sys.getrecursionlimit()
    message = _error(text)
    assert message.startswith(where)
    assert f"nests lists and mappings more than {MAX_DEPTH} deep" in message
    assert "line " in message and "column " in message
    assert sys.getrecursionlimit() == limit  # refused before recursing, not by raising the limit


def test_nesting_stacked_through_aliases_is_refused() -> None:
    """Each alias adds the depth of what it names: 24 anchors 60 deep each would recurse 1440 deep."""
    lines = ["a0: &x0 1", *(f"a{i}: &x{i} " + "[" * 60 + f"*x{i - 1}" + "]" * 60 for i in range(1, 25))]
    assert _error("\n".join(lines) + "\n") == (
        f"line 3: nests lists and mappings more than {MAX_DEPTH} deep through YAML aliases (a scenario needs "
        "at most 6), from the value at this line"
    )


def test_a_deeply_nested_mapping_from_python_is_refused() -> None:
    deep: list = []
    for _ in range(3000):
        deep = [deep]
    spec = {"name": "a", "dimension": 2, "path": {"phi": "x**2 + y**2 - 4"}, "t_final": 5, "initial": deep}
    with pytest.raises(
        ScenarioError, match=rf"^initial\[0\]\[0\]\[0\]: nests lists and mappings more than {MAX_DEPTH}"
    ):
        scenario_from_dict(spec)


@pytest.mark.parametrize("fast", [True, False], ids=["libyaml events", "full loader"])
def test_the_nesting_limit_is_exact(fast: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    """MAX_DEPTH lists and mappings nest (the root mapping counts); one more is refused — by both paths."""
    if not fast:  # an anchor sends the document to the full loader
        monkeypatch.setattr(yaml_lines, "events_to_data", lambda *args: None)
    data, _ = yaml_lines.load("a: " + _deep_flow_lists(MAX_DEPTH - 1))
    depth, value = 1, data["a"]
    while value != []:
        depth, value = depth + 1, value[0]
    assert depth + 1 == MAX_DEPTH
    with pytest.raises(yaml_lines.YamlProblem, match=f"more than {MAX_DEPTH} deep"):
        yaml_lines.load("a: " + _deep_flow_lists(MAX_DEPTH))


# -- item 8: YAML 1.1 forms and keys ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "start", "read"),
    [
        ("t_final: 5", "t_final: 1:30", "t_final: must not be 1:30, a sexagesimal (base 60) number", "90"),
        ("t_final: 5", "t_final: 010", "t_final: must not be 010, an octal number", "8"),
        ("t_final: 5", "t_final: 0b101", "t_final: must not be 0b101, a binary number", "5"),
        ("t_final: 5", "t_final: on", "t_final: must not be on, a boolean", "true"),
        ("name: a", "name: no", "name: must not be no, a boolean", "false"),
        ("[[1, 1]]", "[[1, off]]", "initial[0][1]: must not be off, a boolean", "false"),
    ],
)
def test_yaml11_forms_are_refused_at_their_key(old: str, new: str, start: str, read: str) -> None:
    message = _error(_edit(PLAIN, old, new))
    assert message.startswith(start)
    assert f"in YAML 1.1 ({read}) but text in YAML 1.2" in message
    line = 1 + next(i for i, text in enumerate(_edit(PLAIN, old, new).splitlines()) if new in text)
    assert f"(at line {line}, column " in message
    assert "quote it" in message


@pytest.mark.parametrize(
    ("key", "read"), [("on", "(a boolean in YAML 1.1)"), ("~", "(null)"), ("yes", "(a boolean in YAML 1.1)")]
)
def test_a_key_that_is_not_a_string_gives_its_line_and_how_to_quote_it(key: str, read: str) -> None:
    message = _error(PLAIN + f"{key}: 1\n")
    assert message == (
        f"scenario: keys must be strings; got the key {key} {read} at line 6, column 1; quote it if you mean "
        f"the text: '{key}':"
    )


def test_quoted_yaml11_forms_are_text_and_written_back_quoted() -> None:
    for name in ("1:30", "010", "09", "yes", "on", "0b1", "1e3", "=", "True"):
        scenario = loads_scenario(_edit(PLAIN, "name: a", f"name: '{name}'"))
        assert scenario.name == name
        assert loads_scenario(dump_scenario(scenario)).name == name


def test_yaml12_numbers_and_booleans_still_read() -> None:
    data, _ = yaml_lines.load("a: [1e-3, 1_000, 0x1f, .5, -2, true, False, null, ~, 0]\n")
    assert data["a"] == [0.001, 1000, 31, 0.5, -2, True, False, None, None, 0]


@pytest.mark.parametrize("name", BUILTIN_SCENARIOS)
def test_the_event_path_reads_what_the_full_loader_reads(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    text = resources.files("gvfield.scenario").joinpath("scenarios", f"{name}.yaml").read_text("utf-8")
    fast = yaml_lines.load(text)
    monkeypatch.setattr(yaml_lines, "events_to_data", lambda *args: None)
    assert yaml_lines.load(text) == fast  # the same data and the same lines


def test_anchors_aliases_and_tags_go_to_the_full_loader() -> None:
    text = "x: &a [1, 2]\ny: *a\nz: !!str 3\nw: '2'\nv: \"\\u00e9\"\nu: |\n  two\n  lines\n"
    data, lines = yaml_lines.load(text)
    assert data == {"x": [1, 2], "y": [1, 2], "z": "3", "w": "2", "v": "é", "u": "two\nlines\n"}
    assert lines[("u",)] == 6 and lines[("x", 1)] == 1


# -- item 6: the size limit ---------------------------------------------------------------------------
def test_a_list_longer_than_the_limit_is_refused_with_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    assert MAX_STARTS == MAX_ITEMS == 100_000
    monkeypatch.setattr(yaml_lines, "MAX_ITEMS", 5)
    monkeypatch.setattr(build, "MAX_STARTS", 5)
    five = _edit(PLAIN, "[[1, 1]]", "[" + ", ".join(["[1, 1]"] * 5) + "]")
    assert len(loads_scenario(five).initial) == 5
    six = _edit(PLAIN, "[[1, 1]]", "\n" + "".join(["  - [1, 1]\n"] * 6))
    assert _error(six) == (
        "initial: must hold at most 5 items (a list of a scenario file; for more initial states, give a "
        "batch grid, batch: {grid: …}); the list at line 5 holds more"
    )
    spec = loads_scenario(five).as_dict() | {"initial": [[1.0, 1.0]] * 6}
    with pytest.raises(ScenarioError, match=r"^initial: must hold at most 5 initial states .* got 6$"):
        scenario_from_dict(spec)


# -- item 8: a path must have a zero set -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("phi", "word", "value"),
    [
        ("1", "positive", "1"),
        ("x**2 + y**2 + 1", "positive", "1"),
        ("-x**2 - (y - 1)**2 - 3", "negative", "-3"),
    ],
)
def test_a_path_without_a_zero_set_is_refused(phi: str, word: str, value: str) -> None:
    message = _error(_edit(PLAIN, "x**2 + y**2 - 4", phi))
    assert message.startswith(
        "path.phi: must have a zero level set (the desired path is φ = 0), but φ is " + word
    )
    assert f"value found is {value} at (" in message and message.endswith("(line 3)")


def test_a_surface_without_a_zero_set_is_refused() -> None:
    text = 'name: a\ndimension: 3\npath: {surfaces: ["z", "x**2 + y**2 + z**2 + 2"]}\n'
    text += "initial: [[1, 1, 1]]\nt_final: 1\n"
    assert _error(text).startswith("path.surfaces[1]: must have a zero level set")


@pytest.mark.parametrize(
    "phi",
    ["(x - 500)**2 + (y + 700)**2 - 1", "x**2 + y**2 - 316228.0**2", "y - 1e5", "exp(x) - 1e-30", "x*y + 1"],
)
def test_paths_with_a_zero_set_far_away_or_thin_are_accepted(phi: str) -> None:
    assert loads_scenario(_edit(PLAIN, "x**2 + y**2 - 4", phi)).composite.path is not None


# -- item 4: numerical failures at the key of the function at fault ------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "start"),
    [
        ("    k: 0.4\n", "    k: 1e308\n", "obstacles[0].k: must be at most 1e6 (a gain"),
        ("k: 1.0, direction", "k: 1e308, direction", "path.k: must be at most 1e6 (a gain"),
        (
            "{epsilon: 0.1, delta: 0.5, k: 0.4,",
            "{epsilon: 0.1, delta: 0.5, k: 2e6,",
            "switching.k: must be at most",
        ),
        ('"x**2/9 + y**2 - 1"', '"log(x) + y**2"', "path.phi: must be finite"),
        ('"x**2/9 + y**2 - 1"', '"x**1000000 + y**2 - 1"', "path.phi: must be finite"),
        ('"x**2/9 + y**2 - 1"', '"exp(1000*x) + y**2 - 1"', "path.phi: must be finite"),
        ('"x**2/9 + y**2 - 1"', '"1e308*x**2 + y**2 - 1"', "path.phi: must be finite"),
        (
            '"x**2/9 + y**2 - 1"',
            '"' + "exp(" * 30 + "x" + ")" * 30 + ' + y**2 - 1"',
            "path.phi: must be finite",
        ),
        (
            '{phi: "x**2/9 + y**2 - 1", k: 1.0, direction: 1}',
            "{superellipse: {center: [0, 0], axes: [3, 1], exponent: 1e308}}",
            "path.superellipse: must be finite",
        ),
    ],
    ids=["obstacle k", "path k", "switching k", "log", "power", "exp", "1e308", "nested exp", "superellipse"],
)
def test_numerical_failures_are_reported_at_the_key_at_fault(old: str, new: str, start: str) -> None:
    message = _error(_edit(SIM2, old, new))
    assert message.startswith(start), message
    assert not message.startswith("switching:")
    if "must be finite" in message:  # the point and the value where it is not finite, and the box searched
        assert " at (" in message and "where the field is built (the box [" in message
        assert "building the field failed" in message


def test_a_huge_closed_path_has_a_zero_set() -> None:
    """An ellipse of axes 1e5 is negative at every point out to radius 1000 and flat there: found by the
    round-trip property test, it was refused as having no zero level set."""
    text = """
name: far
dimension: 2
path: {ellipse: {center: [0, 0], axes: [100000.0, 100000.0]}}
initial: [[0, 0]]
t_final: 1
"""
    assert loads_scenario(text).composite.obstacles == ()

"""The paper's assumptions checked on good and deliberately bad planar scenarios (conditions.py)."""

from __future__ import annotations

import json

import pytest

from gvfield import CompositeField, Obstacle, ParameterError
from gvfield.conditions import Check, check, check_assumptions, check_theorem1, check_theorem2
from gvfield.paper import SIMULATION2_STARTS, simulation1, simulation2, simulation2_switching, simulation4
from gvfield.primitives import cassini, circle, ellipse


def verdicts(checks: tuple[Check, ...]) -> dict[str, str]:
    return {c.name: c.verdict for c in checks}


@pytest.mark.parametrize("build", [simulation1, simulation2])
def test_the_papers_scenarios_meet_the_assumptions(build) -> None:
    checks = check_assumptions(build())
    assert set(verdicts(checks).values()) == {"holds"}
    json.dumps([c.as_dict() for c in checks])  # JSON-ready
    distances = [c.figures["distance"] for c in checks if c.name.startswith("assumption 1")]
    assert all(d > 0.0 for d in distances)


def test_simulation1_distances_are_the_geometric_ones() -> None:
    checks = {c.name: c for c in check_assumptions(simulation1())}
    # the narrow ellipses at x = −2.6 and −1.4 (semi-axis 0.5 along x): reactive boundaries 0.2 apart
    assert checks["assumption 3, obstacles 2 and 3"].figures["distance"] == pytest.approx(0.2, abs=1e-3)
    # circle-like levels of the ellipse (0, −2), a = 1, b = 0.5, c = −0.72: along y, 0.5 − 0.5·√0.28
    assert checks["assumption 1, obstacle 0"].figures["distance"] == pytest.approx(
        0.5 - 0.5 * 0.28**0.5, abs=1e-3
    )


def test_a_path_covered_by_an_obstacle_fails_assumption_2() -> None:
    field = CompositeField(circle((0, 0), 1), [Obstacle(circle((0, 0), 3), c=-4.0)])
    check = next(c for c in check_assumptions(field) if c.name == "assumption 2")
    assert check.verdict == "fails" and check.figures["fraction of the path's vertices outside"] == 0.0


def test_overlapping_reactive_areas_fail_assumption_3() -> None:
    a = Obstacle(ellipse((0, -2), (1, 0.5)), c=-0.5)
    b = Obstacle(ellipse((1.2, -2), (1, 0.5)), c=-0.5)
    check = next(c for c in check_assumptions(CompositeField(circle((0, 0), 2), [a, b])) if "3" in c.name)
    assert check.verdict == "fails" and check.figures["distance"] == pytest.approx(0.0, abs=1e-9)


def test_a_repulsive_boundary_in_two_pieces_fails() -> None:
    # Cassini oval with foci (±0.9, 2): below the saddle level 0.9⁴ − 0.9 the level set has two ovals
    split = Obstacle(cassini((0.9, 2.0), (-0.9, 2.0), 0.9), c=-0.3)
    checks = verdicts(check_assumptions(CompositeField(circle((0, 0), 2), [split])))
    assert checks["boundaries 0"] == "fails"


def test_only_planar_fields() -> None:
    with pytest.raises(ParameterError, match=r"^composite: must be a planar CompositeField"):
        check_assumptions(simulation4())
    with pytest.raises(ValueError, match=r"^verdict: must be one of"):
        Check("x", "maybe")


def test_simulation1_the_composite_field_suffices() -> None:
    report = check(simulation1())
    assert report.verdict == "composite field suffices"
    names = [c.name for c in report.checks]
    assert all(f"theorem 1 C.{k}, obstacle {i}" in names for k in (1, 2, 3) for i in range(5))
    text = str(report)
    assert "verdict: composite field suffices" in text and "theorem 1 C.3, obstacle 4" in text
    json.dumps(report.as_dict())


def test_simulation2_switching_is_needed_where_the_stable_node_is() -> None:
    report = check(simulation2())
    assert report.verdict == "switching needed" and "[-1.0144, -1.608]" in report.explanation
    c2 = next(c for c in report.checks if c.name == "theorem 1 C.2, obstacle 0")
    assert c2.verdict == "fails" and len(c2.figures["equilibria"]) == 3


def test_a_path_singular_point_in_the_reactive_area_fails_c2() -> None:
    # the no-saddle case: the reactive area holds the path's critical point (0, 0)
    field = CompositeField(circle((0, 0), 2), [Obstacle(circle((0, -1), 1.8), c=-2.5)])
    c2 = next(c for c in check_theorem1(field) if c.name == "theorem 1 C.2, obstacle 0")
    assert c2.verdict == "fails" and c2.figures["path singular points inside"] == [[0.0, 0.0]]
    assert check(field).verdict == "conditions not met"


def test_starting_at_the_paths_singular_point_fails_c1() -> None:
    c1 = check_theorem1(simulation1(), x0=(0.0, 0.0))[0]
    assert c1.verdict == "fails" and "ξ(0)" in c1.explanation


def test_theorem2_holds_for_the_simulation2_switching_field() -> None:
    system = simulation2_switching()
    report = check(system, x0=SIMULATION2_STARTS[2])
    assert report.verdict == "switching field suffices"
    names = {c.name: c for c in report.checks}
    assert names["theorem 2 E is one closed curve, obstacle 0"].figures["components"] == 1
    assert names["theorem 2 ε_o balls, obstacle 0"].figures["eps_o"] > 0.0
    # the curved square's only critical point (0, −1) is a quartic minimum: degenerate, yet it repels
    assert names["theorem 2 C.2, obstacle 0"].verdict == "holds"
    inside = check_theorem2(system, x0=(0.0, -1.2))[-1]  # a start in the reactive area breaks C.3
    assert inside.name == "theorem 2 C.3" and inside.verdict == "fails"

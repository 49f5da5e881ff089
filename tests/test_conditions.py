"""The paper's assumptions checked on good and deliberately bad planar scenarios (conditions.py)."""

from __future__ import annotations

import json

import pytest

from gvfield import CompositeField, Obstacle, ParameterError
from gvfield.conditions import Check, check_assumptions
from gvfield.paper import simulation1, simulation2, simulation4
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

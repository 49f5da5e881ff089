"""The paper's assumptions checked on good and deliberately bad planar scenarios (gvfield.verify)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import lifted_simulation2

from gvfield import CompositeField, Implicit, Obstacle, ParameterError, find_equilibria
from gvfield.baselines import PotentialFieldFollower
from gvfield.model.primitives import cassini, circle, ellipse
from gvfield.paper import (
    SIMULATION2_STARTS,
    SIMULATION3_START,
    simulation1,
    simulation2,
    simulation2_switching,
    simulation3,
    simulation4,
)
from gvfield.verify.assumptions import ADVICE as ASSUMPTION_ADVICE
from gvfield.verify.assumptions import path_bounds
from gvfield.verify.checks import (
    Check,
    Report,
    check,
    check_assumption_yuri,
    check_assumptions,
    check_assumptions_over,
    check_limitation,
    check_theorem1,
    check_theorem2,
)
from gvfield.verify.report import ReportVerdict, Verdict, advised
from gvfield.verify.theorems import ADVICE as THEOREM_ADVICE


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
    with pytest.raises(ParameterError, match=r"^field: must be a planar CompositeField"):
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


# -- each failing assumption from a deliberately bad scenario, with its figure --------------------------
def test_an_annulus_shaped_reactive_area_fails_the_boundaries_and_assumption_1() -> None:
    # φ = (r² − 16)² − 4 < 0 on the annulus 12 < r² < 20: both boundaries are pairs of circles, and the
    # outer repulsive circle is not inside the inner reactive one
    field = CompositeField(circle((0, 0), 2), [Obstacle(Implicit("(x**2+y**2-16)**2 - 4"), c=-2.0)])
    checks = {c.name: c for c in check_assumptions(field)}
    assert checks["boundaries 0"].figures == {"reactive components": 2, "repulsive components": 2}
    a1 = checks["assumption 1, obstacle 0"]
    assert a1.verdict == "fails" and a1.figures["repulsive inside reactive"] is False
    assert a1.advice.startswith("choose cᵢ < 0")


def test_a_reactive_boundary_through_a_critical_point_is_not_a_regular_value() -> None:
    # the lemniscate: the Cassini oval at its node level a⁴ crosses itself at the critical point (0, 2)
    field = CompositeField(circle((0, 0), 2), [Obstacle(cassini((0.9, 2.0), (-0.9, 2.0), 0.9**4), c=-0.3)])
    check = next(c for c in check_assumptions(field) if c.name == "regular value, reactive boundary 0")
    assert check.verdict == "fails" and np.allclose(check.figures["at"], (0.0, 2.0), atol=1e-6)
    assert check.figures["min gradient norm"] < 1e-6


def test_a_path_through_a_critical_point_is_not_a_regular_value() -> None:
    lemniscate = CompositeField(
        cassini((1.5, 0.0), (-1.5, 0.0), 1.5**4), [Obstacle(circle((3, 0), 0.5), c=-0.2)]
    )
    checks = {c.name: c for c in check_assumptions(lemniscate, bounds=((-4, 4), (-3, 3)))}
    assert checks["regular value, path"].verdict == "fails"
    assert "[-0.0, -0.0]" in checks["regular value, path"].figures["error"]
    assert checks["assumption 2"].verdict == "undecided"


def test_assumption_yuri_fails_where_phi_decays_far_away() -> None:
    obstacle = Obstacle(circle((0, -2), 0.5), c=-0.2)
    decaying = CompositeField(Implicit("(x**2 + y**2 - 4)/(1 + (x**2 + y**2)**2)"), [obstacle])
    value, gradient = check_assumption_yuri(decaying, singular=[(0.0, 0.0)])
    assert value.verdict == "fails" and gradient.verdict == "fails"
    assert np.linalg.norm(value.figures["decays along the ray through"]) > 100.0
    assert "another φ" in value.advice
    for good in ("x**2 + y**2 - 4", "y - exp(-x)", "y - sin(x)"):  # y − e⁻ˣ decays only near its path
        field = CompositeField(Implicit(good), [obstacle])
        assert {c.verdict for c in check_assumption_yuri(field, singular=[(0.0, 0.0)])} == {"holds"}


# -- moving obstacles: a time grid over the horizon ---------------------------------------------------
def test_moving_obstacles_that_meet_fail_assumption_3_at_the_time_they_overlap() -> None:
    # a circle of radius 1 moving along +x at speed 0.5 towards a static one at (3, 3): they touch at t = 8,
    # overlap from then on (the first grid time with an overlap is the worst)
    mover = Obstacle(Implicit("(x + 3 - 0.5*t)**2 + (y - 3)**2 - 1"), c=-0.5, l=5.0)
    still = Obstacle(circle((3, 3), 1.0), c=-0.5)
    field = CompositeField(circle((0, 0), 3), [mover, still])
    early = {c.name: c for c in check_assumptions_over(field, [0.0, 2.0, 4.0])}
    assert early["assumption 3, obstacles 0 and 1"].verdict == "holds"
    assert early["assumption 3, obstacles 0 and 1"].figures["distance"] == pytest.approx(2.0, abs=1e-3)
    assert early["assumption 3, obstacles 0 and 1"].figures["t"] == 4.0  # the smallest distance
    late = {c.name: c for c in check_assumptions_over(field, np.linspace(0.0, 12.0, 7))}
    a3 = late["assumption 3, obstacles 0 and 1"]
    assert a3.verdict == "fails" and a3.figures["t"] == 10.0 and a3.figures["times checked"] == 7


def test_simulation3_is_checked_over_its_horizon() -> None:
    report = check(simulation3(), times=np.linspace(0.0, 12.0, 11), x0=SIMULATION3_START[:2])
    names = {c.name: c for c in report.checks}
    assert names["assumption 2"].verdict == "holds" and names["assumption 2"].figures["times checked"] == 11
    assert names["theorem 1 C.1, obstacle 0"].verdict == "holds"  # the ellipse's centre: φH = −H < 0
    # at the frozen time 6 the moving field has a stable node: not a deadlock (the obstacle moves on),
    # so the verdict is "conditions not met", not "switching needed"
    c2 = names["theorem 1 C.2, obstacle 0"]
    assert c2.verdict == "fails" and c2.figures["t"] == 6.0
    assert report.verdict == "conditions not met"
    with pytest.raises(ParameterError, match=r"^times: must be a non-empty sequence of finite times; got 12"):
        check(simulation3(), times=12.0)
    assert isinstance(report.verdict, ReportVerdict) and isinstance(c2.verdict, Verdict)


# -- Lemma "A common limitation", ℝⁿ and the report ---------------------------------------------------
def test_the_lemma_bookkeeping_holds_with_and_without_a_path_singular_point_inside() -> None:
    report = check(simulation1())
    lemma = [c for c in report.checks if c.name.startswith("lemma limitation")]
    assert len(lemma) == 5 and {c.verdict for c in lemma} == {"holds"}
    assert lemma[0].figures["index along the repulsive boundary"] == 1
    assert lemma[0].figures["index along the reactive boundary"] == 0
    assert (lemma[0].figures["saddles"], lemma[0].figures["nodes, foci and centres"]) == (1, 0)
    no_saddle = CompositeField(circle((0, 0), 2), [Obstacle(circle((0, -1), 1.8), c=-2.5)])
    (lemma,) = check_limitation(no_saddle, find_equilibria(no_saddle))
    assert lemma.verdict == "holds" and lemma.figures["saddles"] == 0
    assert lemma.figures["index along the reactive boundary"] == 1
    assert lemma.figures["indices of the zeros in the mixed area"] == [0]  # the path's centre, inside


def test_a_missed_equilibrium_breaks_the_lemma_bookkeeping() -> None:
    field = CompositeField(circle((0.0, 0.0), 2.0), simulation1().obstacles[:1])
    found = find_equilibria(field)
    (complete,) = check_limitation(field, found)
    assert complete.verdict == "holds"
    (lemma,) = check_limitation(field, [e for e in found if e.singular])  # the saddle dropped on purpose
    assert lemma.verdict == "fails" and lemma.figures["saddles"] == 0
    assert lemma.advice.startswith("refine the equilibrium search")


def test_in_space_the_report_gives_the_hessian_conditions() -> None:
    report = check(simulation4())
    names = {c.name: c for c in report.checks}
    hessian = names["hessian condition, obstacle 0"]
    assert hessian.verdict == "holds" and np.allclose(hessian.figures["critical points"], [(-2.8, 0.0, 0.0)])
    assert np.allclose(hessian.figures["eigenvalues of φH"], [[-2.0, -2.0, -2.0]])
    # the flat RBF has a critical point at (−1.957, 0, 0) inside the ball's reactive area
    assert names["path singular points, obstacle 0"].verdict == "fails"
    assert report.verdict == "conditions not met"
    assert check(lifted_simulation2()).verdict == "switching needed"


def test_the_report_prints_and_serializes() -> None:
    report = check(simulation2())
    data = json.loads(report.to_json())
    assert data == json.loads(json.dumps(report.as_dict()))
    assert data["verdict"] == "switching needed" and len(data["equilibria"]) == len(report.equilibria)
    kinds = sorted(e["kind"] for e in data["equilibria"] if not e["singular"])
    assert kinds == ["saddle", "saddle", "stable node"]
    text = str(report)
    assert text.splitlines()[0].startswith("check") and "stable node (equilibrium)" in text
    with pytest.raises(ValueError, match=r"^verdict: must be one of"):
        Report((), "fine", "")


# -- one advice lookup, every system simulate takes -----------------------------------------------------
def test_advice_is_looked_up_for_any_check_name() -> None:
    # one function gives the assumptions' and the theorems' advice; a name without advice leaves its check
    # as it is (one of the two copies it replaces raised StopIteration there)
    unknown = Check("a check without advice", "fails", {"x": 1.0}, "why")
    for table in (ASSUMPTION_ADVICE, THEOREM_ADVICE):
        assert advised(unknown, table) == unknown
    failed = advised(Check("assumption 2", "fails"), ASSUMPTION_ADVICE)
    assert failed.advice == ASSUMPTION_ADVICE["assumption 2"]
    assert advised(Check("theorem 1 C.3, obstacle 0", "undecided"), THEOREM_ADVICE).advice.startswith(
        "simulate longer"
    )
    held = Check("assumption 2", "holds")
    assert advised(held, ASSUMPTION_ADVICE) is held


def test_the_checks_take_every_system_simulate_takes() -> None:
    switching = simulation2_switching()
    composite = switching.composite
    baseline = PotentialFieldFollower(composite)
    # the assumptions concern the path and the obstacles, which every such system shares
    expected = [c.as_dict() for c in check_assumptions(composite)]
    for system in (switching, baseline):
        assert [c.as_dict() for c in check_assumptions(system)] == expected
    yuri = [c.as_dict() for c in check_assumption_yuri(composite)]
    assert [c.as_dict() for c in check_assumption_yuri(baseline)] == yuri
    # the conditions of χ_c: a switching field's mode-1 field; a baseline is another method's field
    found = find_equilibria(composite)
    limitation = [c.as_dict() for c in check_limitation(composite, found)]
    assert [c.as_dict() for c in check_limitation(switching, found)] == limitation
    refused = r"^system: must be a CompositeField or a SwitchingField: a PotentialFieldFollower is a field"
    for function in (check, lambda s: check_theorem1(s, found=found), lambda s: check_limitation(s, found)):
        with pytest.raises(ParameterError, match=refused):
            function(baseline)
    with pytest.raises(ParameterError, match=r"^system: must be a SwitchingField \(Theorem 2"):
        check_theorem2(composite)
    with pytest.raises(ParameterError, match=r"^field: must be a CompositeField or SwitchingField"):
        check("not a system")


def test_the_search_box_is_bounds_of_shape_n_2() -> None:
    field = CompositeField(circle((0, 0), 2), [Obstacle(circle((3, 0), 0.5), c=-0.2)])
    given = {c.name: c.verdict for c in check_assumptions(field, bounds=((-4, 4), (-3, 3)))}
    assert given == {c.name: c.verdict for c in check_assumptions(field)}
    assert path_bounds(field).shape == (2, 2)
    for function in (check_assumptions, check_assumption_yuri):
        with pytest.raises(ParameterError, match=r"^bounds: must be an array of shape \(2, 2\)"):
            function(field, bounds=(-4, 4, -3, 3))  # a flat box is refused

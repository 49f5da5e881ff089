"""``gvfield bench interactive`` (issue 14): the rows' structure and the consistency of their numbers.

No time is asserted: the tests check that every row carries the issue's old figure and target, that
new / old and "met" follow from the figures, that a measurement that fails says so in its row, and that the
unseen structure of row 5 is a valid, deterministic obstacle.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from gvfield.bench import COMMANDS
from gvfield.bench import interactive as bench
from gvfield.bench import interactive_rows as rows_module
from gvfield.bench.interactive import Row, markdown, measure, table
from gvfield.bench.interactive_measures import batch_accuracy, largest_step
from gvfield.bench.interactive_rows import GROUPS, Figure, Group, Sizes
from gvfield.bench.interactive_timers import MeasurementError, cli_seconds, unseen_formula
from gvfield.model.implicit import Implicit


def _row(new, target=1.0, higher=False, condition=None, old=2.0) -> Row:
    return Row(1, "a figure", "s", old, new, target, higher, "measured", "by hand", condition)


def test_met_follows_the_target_rule_and_its_condition() -> None:
    assert _row(1.0).met and _row(0.5).met and not _row(1.5).met  # ≤ 1 s
    assert _row(1.0, higher=True).met and not _row(0.5, higher=True).met  # ≥ 1×
    assert not _row(0.5, condition=("at equal accuracy", False)).met
    assert _row(0.5, condition=("at equal accuracy", True)).met
    assert _row(0.5, target=None).met is None  # no target on this line
    assert _row(None).met is False  # not measured: the target is not shown to hold
    assert _row(0.5).ratio == 0.25 and _row(0.5, old=None).ratio is None and _row(None).ratio is None


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> tuple[dict, str]:
    """One quick run of two cheap rows (4: simulate vs solve_ivp, 6: import), its JSON and its output."""
    folder = tmp_path_factory.mktemp("interactive")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert bench.main(["--quick", "--rows", "6", "4", "--out", str(folder)]) == 0
    report = json.loads((folder / "interactive.json").read_text())
    assert (folder / "interactive.md").read_text().startswith("| # | what |")
    return report, out.getvalue()


def test_a_quick_run_reports_every_line_of_its_rows(quick) -> None:
    report, printed = quick
    assert report["issue"] == 14 and report["quick"] is True
    rows = report["rows"]
    assert [r["group"] for r in rows] == [4, 4, 4, 6]  # sorted by the issue's row
    for r in rows:
        assert r["status"] == "measured" and r["new"] > 0 and r["method"]
        assert r["name"] in printed
        assert math.isclose(r["ratio"], r["new"] / r["old"])  # every line here has an old figure
        if r["target"] is None:
            assert r["met"] is None and r["target_rule"] is None
        else:
            holds = r["new"] >= r["target"] if r["target_rule"] == ">=" else r["new"] <= r["target"]
            assert r["met"] is holds


def test_the_old_figures_and_targets_are_the_issues(quick) -> None:
    rows = {r["name"]: r for r in quick[0]["rows"]}
    speedup = rows["speed-up solve_ivp / simulate"]
    assert (speedup["old"], speedup["target"], speedup["target_rule"]) == (0.17, 5.0, ">=")
    assert (rows["import gvfield"]["old"], rows["import gvfield"]["target"]) == (1.8, 0.4)
    assert rows["import gvfield"]["target_rule"] == "<="


def test_the_speedup_is_the_ratio_of_the_two_times_of_one_trajectory(quick) -> None:
    rows = {r["name"]: r for r in quick[0]["rows"]}
    found = rows["simulate (exact events)"]["details"]
    assert math.isclose(
        rows["speed-up solve_ivp / simulate"]["new"], found["solve_ivp_s"] / found["simulate_s"]
    )
    assert rows["solve_ivp on field.at"]["new"] == found["solve_ivp_s"]
    assert (found["rtol"], found["atol"]) == (1e-9, 1e-12)  # simulate's defaults, read from its signature
    assert found["status"] == "completed" and found["difference"] < 1e-6  # the same trajectory


def test_import_is_timed_against_the_bare_interpreter(quick) -> None:
    found = next(r for r in quick[0]["rows"] if r["group"] == 6)["details"]
    assert found["interpreter"] < found["wall"] and found["import"] < found["wall"]


def test_a_row_that_cannot_be_measured_says_why(monkeypatch) -> None:
    def timeout(sizes):
        raise MeasurementError("timeout: no exit after 900 s")

    def broken(sizes):
        raise ValueError("no such thing")

    monkeypatch.setitem(GROUPS, 2, Group(GROUPS[2].title, GROUPS[2].lines, timeout))
    monkeypatch.setitem(GROUPS, 3, Group(GROUPS[3].title, GROUPS[3].lines, broken))
    rows = measure([2, 3], Sizes.of(quick=True))
    assert [r.status for r in rows] == ["timeout: no exit after 900 s"] + 2 * [
        "failed: ValueError('no such thing')"
    ]
    assert [r.name for r in rows] == [line.name for g in (2, 3) for line in GROUPS[g].lines]
    assert [r.old for r in rows] == [5.7, 7.7, 8.8] and [r.target for r in rows] == [2.0, 1.5, 1.5]
    for r in rows:
        assert r.new is None and r.ratio is None and r.met is False  # the issue's figures, no new one
    assert "timeout: no exit after 900 s" in table(rows) and "no such thing" in markdown(rows)


def test_a_line_the_measurement_does_not_return_says_so(monkeypatch) -> None:
    def partial(sizes):
        return [Figure("gvfield run simulation2 (warm)", 1.0, "by hand")]

    monkeypatch.setitem(GROUPS, 3, Group(GROUPS[3].title, GROUPS[3].lines, partial))
    warm, cold = measure([3], Sizes.of(quick=True))
    assert warm.status == "measured" and warm.met and math.isclose(warm.ratio, 1.0 / 7.7)
    assert cold.status == "failed: no figure measured" and cold.new is None and cold.met is False


def test_a_command_line_that_fails_raises_with_its_exit_code_and_message() -> None:
    with pytest.raises(MeasurementError, match=r"failed: exit 2: .*no-such-scenario"):
        cli_seconds(["check", "no-such-scenario"], repeats=1, warmups=0)


def test_the_unseen_structure_is_deterministic_and_a_bounded_obstacle() -> None:
    assert unseen_formula(14) == unseen_formula(14)
    assert unseen_formula(14) != unseen_formula(15)  # row 5's two structures differ in their functions
    angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    for seed in range(14, 20):
        phi = Implicit(unseen_formula(seed))
        centre = phi.value(np.array([[3.0, 0.5]]))[0]
        assert centre < -0.3  # the repulsive area {φ ≤ c = −0.3} is not empty
        far = phi.value((3.0, 0.5) + 50.0 * ring)
        assert np.all(far > 2000.0)  # u² + v² dominates the bounded products (|sum| ≤ 0.09)
        near = phi.value((3.0, 0.5) + 0.7 * ring)
        assert np.all(np.abs(near) <= 0.09 + 1e-12)  # the circle of radius 0.7, bent by at most 0.09


def test_the_benchmark_is_a_bench_command() -> None:
    assert COMMANDS["interactive"] == "interactive"
    assert sorted(GROUPS) == list(range(1, 9))  # every row of the issue's table


def test_the_largest_step_is_the_largest_candidate_within_the_bound_tried_from_the_largest() -> None:
    errors = {0.02: 3.0, 0.01: 2.5, 0.008: 1.0, 0.006: 0.5, 0.004: 2.0, 0.002: 0.1}  # not monotone in dt
    tried = []

    def error(dt):
        tried.append(dt)
        return errors[dt]

    assert largest_step(error, list(errors)[::-1], 1.0) == 0.008  # the bound itself passes
    assert tried == [0.02, 0.01, 0.008]  # from the largest down, no further than the first that passes
    assert largest_step(errors.__getitem__, errors, 0.6) == 0.006  # 0.004 fails, 0.002 is smaller
    assert largest_step(errors.__getitem__, errors, 0.05) is None  # none within the bound


def _found(step, step_error, loop_error=4.7e-6, rtol=1e-8, dop_error=3e-6) -> dict:
    """What batch_accuracy returns, made up: the loop 300 ms a trajectory, the batch 10 ms at dt 0.002,
    RK4 3 ms at its equal-accuracy dt, DOP853 1 ms at its rtol."""
    dop = {
        "dop_rtol": rtol, "dop_equal": rtol is not None, "dop_tried": [[1e-6, 2e-4], [1e-8, dop_error]],
        "dop_s": 1.0, "per_dop_s": 0.001, "dop_ratio": 300.0, "dop_error_max": dop_error,
        "dop_error_median": 1e-7, "dop_completed": 1000, "dop_steps": 1500.0, "dop_rejected": 300.0,
        "dop_status_changes": 0,
    }  # fmt: skip
    return dop | {
        "starts": 1000, "subset": 20, "per_loop_s": 0.3, "loop_error_max": loop_error,
        "loop_error_median": 1e-7, "batch_s": 10.0, "per_batch_s": 0.01, "ratio": 30.0,
        "batch_error_max": 2e-8, "batch_error_median": 1e-8, "completed": 1000, "step": step,
        "equal": step is not None, "tried": [[0.02, 1e-4], [0.006, step_error]], "step_batch_s": 3.0,
        "per_step_s": 0.003, "step_ratio": 100.0, "step_error_max": step_error, "step_error_median": 1e-7,
        "step_completed": 1000, "status_changes": 0, "stop_difference": 0.0,
        "step_statuses": {"completed": 1000},
    }  # fmt: skip


@pytest.mark.parametrize(
    ("rtol", "dop_error", "holds"), [(1e-8, 4.1e-6, True), (None, 5e-6, False), (1e-8, 5e-6, False)]
)
def test_row_8_reports_rk4_at_both_steps_and_dop853_meeting_the_target_only_at_equal_accuracy(
    monkeypatch, rtol, dop_error, holds
) -> None:
    found = _found(0.006, 4.1e-6, rtol=rtol, dop_error=dop_error)
    monkeypatch.setattr(rows_module, "batch_accuracy", lambda *args: found)
    rows = measure([8], Sizes.of(quick=True))
    assert [r.name for r in rows] == [line.name for line in GROUPS[8].lines]
    by_name = {r.name: r for r in rows}
    assert by_name["simulate_batch, per trajectory (dt 0.002)"].new == 10.0  # ms
    assert by_name["solve_ivp loop / batch, per trajectory (dt 0.002)"].met is None  # the old figure's line
    rk4 = by_name["solve_ivp loop / batch at equal accuracy"]
    assert (rk4.old, rk4.target, rk4.new, rk4.met) == (22.0, None, 100.0, None)  # kept, without the target
    assert by_name["simulate_batch DOP853, per trajectory (equal accuracy)"].new == 1.0  # ms
    equal = by_name["solve_ivp loop / DOP853 batch at equal accuracy"]
    assert (equal.old, equal.target, equal.new) == (22.0, 100.0, 300.0)
    assert equal.condition[1] is holds and equal.met is holds  # 300x meets the target only at equal accuracy
    assert "equal-accuracy dt 0.006" in equal.method and "0.02: 1.0e-04" in equal.method  # RK4's choice
    assert f"at rtol {'none' if rtol is None else '1e-08'}" in equal.method
    assert "1e-06: 2.0e-04" in equal.method  # the tolerances tried, with their errors


def test_the_chosen_step_is_within_the_loops_error_and_its_timed_batch_has_that_error() -> None:
    found = batch_accuracy(6, 2.0, 0.01, 3, 1e-4, (0.01, 0.2, 0.05, 0.02))  # solve_ivp's error ~1.6e-4
    assert [dt for dt, _ in found["tried"]][:2] == [0.2, 0.05] and found["step"] in (0.02, 0.01)
    assert all(error > found["loop_error_max"] for dt, error in found["tried"][:-1])  # larger ones fail
    assert found["tried"][-1] == [found["step"], found["step_error_max"]]  # the full batch's error: the same
    assert found["step_error_max"] <= found["loop_error_max"] and found["equal"]
    assert found["status_changes"] == 0 and found["step_completed"] == found["completed"] == 6
    # DOP853 at the loop's own rtol (no candidates given): the loop's error or less, the same statuses
    assert [r for r, _ in found["dop_tried"]] == [1e-4] and found["dop_rtol"] == 1e-4
    assert found["dop_error_max"] <= found["loop_error_max"] and found["dop_equal"]
    assert found["dop_status_changes"] == 0 and found["dop_completed"] == 6 and found["dop_steps"] > 0

"""The quality benchmark's runner: classification, chunks, resuming, workers (a small version)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from gvfield import ParameterError, simulate_batch
from gvfield.baselines import WeightedBlend
from gvfield.bench.quality import (
    OUTCOMES,
    QualityConfig,
    build_method,
    classify,
    rejoined,
    run_chunk,
    run_scenario,
    step,
    switching_field,
)
from gvfield.bench.quality_files import gallery_cases
from gvfield.bench.quality_report import QualityReport
from gvfield.bench.quality_run import run_quality
from gvfield.bench.scenarios import BenchScenario, draw_scenario
from gvfield.bench.tuning import tune_baselines
from gvfield.cli import main
from gvfield.paper.simulations import simulation2

SMALL = QualityConfig(
    scenarios=2, starts=12, seed=1, families=("circle",), methods=("composite", "switching"), chunk=2, dt=0.02
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("quality")
    return run_quality(SMALL, out), out


def test_the_report_has_a_row_per_family_and_method(report) -> None:
    result, _ = report
    assert [(r["family"], r["method"]) for r in result.rows] == [
        ("circle", "composite"),
        ("circle", "switching"),
    ]
    for row in result.rows:
        assert row["trajectories"] == 24
        rates = [row[k] for k in ("success", "safety violation", "deadlock", "other failure")]
        assert sum(rates) == pytest.approx(1.0) and row["safety violation"] == 0.0
    switching = result.rows[1]
    assert switching["deadlock"] == 0.0 and switching["min_dwell"] > 0.0  # no Zeno: a positive dwell time
    table = result.markdown()
    assert table.splitlines()[0].startswith("| family | method |") and "| circle | switching |" in table
    json.dumps(result.as_dict())
    failures = {(f["scenario"], f["method"], f["start"]) for f in result.failures}
    assert len(failures) == sum(round(r["trajectories"] * (1 - r["success"])) for r in result.rows)


def test_a_run_resumes_from_its_chunks_and_workers_do_not_change_it(report) -> None:
    result, out = report
    chunks = sorted((out / "chunks").glob("*.json"))
    assert chunks and all(p.name.startswith(SMALL.key()) for p in chunks)
    again = run_quality(SMALL, out)  # every chunk is read back: nothing is simulated
    assert again.rows == result.rows and again.scenarios == result.scenarios
    alone = run_chunk(SMALL, "circle", [0, 1])
    first = json.loads(chunks[0].read_text())
    assert [s["key"] for s in alone["scenarios"]] == [s["key"] for s in first["scenarios"]]
    for a, b in zip(alone["scenarios"], first["scenarios"], strict=True):
        assert a["switching"]["outcome"] == b["switching"]["outcome"]
        assert np.allclose(a["composite"]["clearance"], b["composite"]["clearance"])


def test_two_workers_give_the_same_report(report) -> None:
    result, _ = report
    parallel = run_quality(SMALL, None, workers=2)
    strip = [{k: v for k, v in r.items() if k != "steps per second"} for r in parallel.rows]
    assert strip == [{k: v for k, v in r.items() if k != "steps per second"} for r in result.rows]


def test_the_switching_field_is_on_for_every_obstacle_it_can_be() -> None:
    scenario = draw_scenario("circle", 1, 0)
    field = switching_field(scenario.composite)
    assert all(s.enabled for s in field.switching)
    assert build_method("composite", scenario.composite) is scenario.composite


def test_bad_configurations() -> None:
    with pytest.raises(ParameterError, match=r"^families: must be names from"):
        QualityConfig(families=("spiral",))
    with pytest.raises(ParameterError, match=r"^methods: must be names from"):
        QualityConfig(methods=("magic",))
    with pytest.raises(ParameterError, match=r"^starts: must be a positive integer"):
        QualityConfig(starts=0)


def test_a_dask_cluster_gives_the_same_report(report) -> None:
    distributed = pytest.importorskip("distributed")
    result, _ = report
    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        remote = run_quality(SMALL, None, client=client)
    strip = [{k: v for k, v in r.items() if k != "steps per second"} for r in remote.rows]
    assert strip == [{k: v for k, v in r.items() if k != "steps per second"} for r in result.rows]


def test_the_command_writes_the_table_the_json_and_the_figure(tmp_path, capsys) -> None:
    argv = ["bench", "quality", "--scenarios", "1", "--starts", "6", "--seed", "1", "--families", "circle"]
    argv += ["--methods", "composite", "switching", "blend"]
    assert main([*argv, "--dt", "0.02", "--gallery", "2", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "| circle | switching |" in printed
    table = (tmp_path / "quality.md").read_text()
    assert "| circle | composite |" in table and "Rejected draws" in table
    data = json.loads((tmp_path / "quality.json").read_text())
    assert data["config"]["starts"] == 6 and [r["method"] for r in data["rows"]] == [
        "composite",
        "switching",
        "blend",
    ]
    assert (tmp_path / "quality.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for row in data["rows"]:  # a method with failures has its gallery
        assert (tmp_path / f"gallery_{row['method']}.png").exists() == (row["success"] < 1.0)
    assert main(["bench", "quality", "--workers", "0", "--out", str(tmp_path)]) == 2


def _records(out: Path) -> dict[str, dict]:
    """The per-scenario records of a run's chunk files, by scenario key."""
    chunks = [json.loads(p.read_text()) for p in sorted((out / "chunks").glob("*.json"))]
    return {s["key"]: s for c in chunks for s in c["scenarios"]}


def test_a_gallery_case_is_reproduced_from_its_seed(report) -> None:
    result, out = report
    failures = [f for f in result.failures if f["method"] == "composite"]
    assert failures  # circle/1/1 traps the composite field: its starts end at an equilibrium
    ((system, run, title),) = gallery_cases(result, "composite", 1)
    first, k = failures[0], failures[0]["start"]
    assert title.startswith(f"{first['scenario']} start {first['start']}")
    family, seed, index = first["scenario"].split("/")
    scenario = draw_scenario(family, int(seed), int(index))
    start = scenario.starts(SMALL.starts)[k]
    assert np.array_equal(run.states[0], start)  # the same start, re-drawn from the seed
    # the event-accurate run reproduces the benchmark's figures for the case: outcome, clearance, end
    figures = _records(out)[first["scenario"]]["composite"]
    assert OUTCOMES[figures["outcome"][k]] == first["outcome"] == "deadlock"
    assert run.status == "stalled" and run.metrics.stalled
    assert min(run.metrics.min_clearance) == pytest.approx(figures["clearance"][k], abs=1e-3)
    path = scenario.composite.path
    x = run.final_state
    distance = abs(float(path.value(x))) / float(np.linalg.norm(path.gradient(x)))
    assert distance == pytest.approx(figures["distance"][k], abs=1e-6)
    batch = simulate_batch(
        system, start[None], scenario.t_final, dt=step(SMALL, scenario), stall_speed=SMALL.stall_speed,
        stall_time=SMALL.stall_time, progress=False,
    )  # fmt: skip
    assert np.allclose(batch.final_states[0, :2], x, atol=1e-3)


def test_tuning_picks_the_best_setting_of_the_grid_on_other_scenarios() -> None:
    config = QualityConfig(
        scenarios=1, starts=6, seed=1, families=("circle",), methods=("composite", "blend")
    )
    tuned = tune_baselines(config, scenarios=1, starts=4)
    assert set(tuned) == {"blend"}  # only the baselines are tuned
    tried = tuned["blend"]["tried"]
    assert [t[0] for t in tried] == list(WeightedBlend.settings())
    best = max(t[1] for t in tried)
    assert tuned["blend"]["best"] in [t[0] for t in tried if t[1] == best]


def _fake(**figures):
    """A BatchResult-like record of three trajectories with the given figures."""
    base = {
        "min_clearance": np.full((3, 1), 0.5), "stalled": np.zeros(3, dtype=bool),
        "status": np.array(["completed"] * 3), "max_idle": np.full(3, 1.0), "t_stop": np.full(3, 60.0),
        "last_on_path": np.full(3, 59.0), "rejoined": np.ones(3, dtype=bool), "passes": np.ones(3, int),
        "rejoin_time": np.full(3, 1.5), "final_states": np.zeros((3, 2)), "switches": np.zeros(3, int),
        "min_dwell_time": np.full(3, np.inf),
    }  # fmt: skip
    return SimpleNamespace(**(base | figures))


def test_each_outcome_follows_from_the_kernel_figures() -> None:
    scenario = draw_scenario("circle", 1, 0)
    cases = {
        "success": _fake(),
        "safety violation": _fake(min_clearance=np.array([[0.5], [-1e-6], [0.5]])),
        "deadlock": _fake(stalled=np.array([False, True, False]), max_idle=np.array([1.0, 1.0, 25.0])),
        "other failure": _fake(last_on_path=np.array([59.0, 30.0, np.nan])),
    }
    expected = {
        "success": [0, 0, 0], "safety violation": [0, 1, 0], "deadlock": [0, 2, 2],
        "other failure": [0, 3, 3],
    }  # fmt: skip
    for name, result in cases.items():
        outcome = classify(result, scenario, idle_time=20.0)
        assert outcome["outcome"] == expected[name], name
        assert OUTCOMES[max(expected[name])] == name or name == "success"
    assert classify(cases["success"], scenario, 20.0)["rejoin"] == [1.5] * 3
    assert rejoined(_fake(last_on_path=np.array([40.0, 39.9, np.nan])), 20.0).tolist() == [True, False, False]


def test_the_baselines_can_run_on_a_subset_and_a_method_not_built_is_na() -> None:
    config = QualityConfig(
        scenarios=1, starts=6, seed=4, families=("moving",), methods=("composite", "switching", "blend"),
        baseline_starts=3, dt=0.05, chunk=1,
    )  # fmt: skip
    report = run_quality(config)
    rows = {r["method"]: r for r in report.rows}
    assert rows["composite"]["trajectories"] == 6 and rows["blend"]["trajectories"] == 3
    assert rows["switching"]["trajectories"] == 0 and "moves" in rows["switching"]["why not built"]
    assert "| moving | switching | 0 | n/a:" in report.markdown()
    family, seed, index = report.scenarios["moving"][0].split("/")
    assert step(config, draw_scenario(family, int(seed), int(index))) == pytest.approx(0.005)
    assert step(SMALL, draw_scenario("circle", 1, 0)) == SMALL.dt  # normalized: the configured step
    with pytest.raises(ParameterError, match=r"^baseline_starts: must be a positive integer"):
        QualityConfig(baseline_starts=0)


@dataclass(frozen=True)
class FixedStarts(BenchScenario):
    """A scenario with given starts (instead of drawn ones)."""

    points: tuple = ()

    def starts(self, count: int, rng: np.random.Generator | None = None) -> np.ndarray:
        return np.array(self.points[:count], dtype=float)


def test_simulation_two_is_a_deadlock_of_the_composite_field_and_a_success_of_the_switching_one() -> None:
    # the paper's Simulation II: from (2, 0) the composite field runs into the stable equilibrium of its
    # mixed area; the switching field escapes it and rejoins the path
    config = QualityConfig(scenarios=1, starts=1, methods=("composite", "switching"), dt=0.02)
    scenario = FixedStarts("simulation2", 0, 0, simulation2(), ("square",), (-4, 4, -3, 3), 30.0, ((2, 0),))
    record = run_scenario(config, scenario)
    composite, switching = record["composite"], record["switching"]
    assert [OUTCOMES[o] for o in composite["outcome"]] == ["deadlock"]
    assert composite["idle"][0] >= config.idle_time and composite["distance"][0] > 0.1  # stuck off the path
    assert [OUTCOMES[o] for o in switching["outcome"]] == ["success"]
    assert switching["switches"][0] >= 2 and switching["distance"][0] < config.path_tolerance
    chunk = {"family": "simulation2", "indices": [0], "rejected": [], "scenarios": [record]}
    report = QualityReport.collect(config, {"simulation2": [chunk]})
    rows = {r["method"]: r for r in report.rows}
    assert rows["composite"]["deadlock"] == 1.0 and rows["switching"]["success"] == 1.0
    assert [(f["method"], f["outcome"]) for f in report.failures] == [("composite", "deadlock")]

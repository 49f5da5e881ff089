"""The quality benchmark's runner: classification, chunks, resuming, workers (a small version)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gvfield import ParameterError
from gvfield.bench.quality import QualityConfig, build_method, run_chunk, switching_field
from gvfield.bench.quality_run import run_quality
from gvfield.bench.scenarios import draw_scenario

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
    from gvfield.cli import main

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


def test_a_gallery_case_is_reproduced_from_its_seed(report) -> None:
    from gvfield.bench.quality_files import gallery_cases

    result, _ = report
    failures = [f for f in result.failures if f["method"] == "composite"]
    if not failures:
        pytest.skip("no failure of the composite field in this small run")
    ((system, run, title),) = gallery_cases(result, "composite", 1)
    first = failures[0]
    assert title.startswith(f"{first['scenario']} start {first['start']}")
    assert system is not None and run.t[-1] > 0.0


def test_tuning_picks_the_best_setting_of_the_grid_on_other_scenarios() -> None:
    from gvfield.baselines import WeightedBlend
    from gvfield.bench.tuning import tune_baselines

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
    from types import SimpleNamespace

    base = {
        "min_clearance": np.full((3, 1), 0.5), "stalled": np.zeros(3, dtype=bool),
        "status": np.array(["completed"] * 3), "max_idle": np.full(3, 1.0), "t_stop": np.full(3, 60.0),
        "last_on_path": np.full(3, 59.0), "rejoined": np.ones(3, dtype=bool), "passes": np.ones(3, int),
        "rejoin_time": np.full(3, 1.5), "final_states": np.zeros((3, 2)), "switches": np.zeros(3, int),
        "min_dwell_time": np.full(3, np.inf),
    }  # fmt: skip
    return SimpleNamespace(**(base | figures))


def test_each_outcome_follows_from_the_kernel_figures() -> None:
    from gvfield.bench.quality import OUTCOMES, classify, rejoined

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
    from gvfield.bench.quality import step

    family, seed, index = report.scenarios["moving"][0].split("/")
    assert step(config, draw_scenario(family, int(seed), int(index))) == pytest.approx(0.005)
    assert step(SMALL, draw_scenario("circle", 1, 0)) == SMALL.dt  # normalized: the configured step
    with pytest.raises(ParameterError, match=r"^baseline_starts: must be a positive integer"):
        QualityConfig(baseline_starts=0)

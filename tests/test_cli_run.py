"""gvfield run, check, show and bench: files, exit codes, error lines (in-process, through main)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gvfield.cli import main
from gvfield.scenario import builtin_scenario, loads_scenario
from gvfield.scenario.run import TRAJECTORY_KEYS

SMALL = """
name: one ellipse on a circle
dimension: 2
path: {circle: {center: [0, 0], radius: 2}}
obstacles:
  - reactive: {ellipse: {center: [0, -2], axes: [1, 0.5]}}
    c: -0.72
blending: {l1: 0.1, l2: 0.1}
initial: [[1, -1], [2.5, 1]]
t_final: 20
"""

DEADLOCK = """
name: Simulation II without switching
dimension: 2
path: {phi: "x**2/9 + y**2 - 1", k: 1.0}
obstacles:
  - reactive: "2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"
    c: -1.5
    k: 0.4
initial: [[2, 0]]
t_final: 80
"""


def write(tmp_path, text: str, name: str = "scenario.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_run_writes_metrics_and_csv_trajectories(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    code = main(
        ["run", write(tmp_path, SMALL), "--out", str(out), "--format", "csv", "--no-figures", "--quiet"]
    )
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "one ellipse on a circle" and metrics["mode"] == "single"
    assert metrics["summary"]["trajectories"] == 2 and metrics["summary"]["failed"] == 0
    for record, start in zip(metrics["trajectories"], ([1, -1], [2.5, 1]), strict=True):
        assert set(TRAJECTORY_KEYS) <= set(record) and record["start"] == start
        assert record["status"] == "completed" and not record["entered_repulsive"]
        assert len(record["min_clearance"]) == 1 and record["min_clearance"][0] > 0.0
        assert record["final_path_error"] < 1e-3
    table = np.loadtxt(out / "trajectory_0.csv", delimiter=",", skiprows=1)
    assert (out / "trajectory_0.csv").read_text().splitlines()[0] == "t,x,y,sigma"
    assert table[0, 1:3].tolist() == [1.0, -1.0] and table[-1, 0] == pytest.approx(20.0)
    assert np.allclose(table[-1, 1:3], metrics["trajectories"][0]["final_state"])
    printed = capsys.readouterr().out
    assert "2 trajectories over 20 s" in printed and str(out / "metrics.json") in printed


def test_a_deadlock_exits_with_1_and_names_the_trajectory(tmp_path, capsys) -> None:
    out = tmp_path / "out"
    assert main(["run", write(tmp_path, DEADLOCK), "--out", str(out), "--no-figures", "--json"]) == 1
    captured = capsys.readouterr()
    printed = json.loads(captured.out)
    assert printed["trajectories"][0]["status"] == "stalled" and printed["trajectories"][0]["failed"]
    assert "gvfield: failure: trajectory 0 from [2.0, 0.0]: stalled" in captured.err
    with np.load(out / "trajectories.npz") as data:
        assert data["start_0"].tolist() == [2.0, 0.0] and data["states_0"].shape[1] == 2


def test_a_batch_grid_runs_in_the_batch_kernels(tmp_path) -> None:
    text = SMALL.replace("initial: [[1, -1], [2.5, 1]]\n", "") + (
        "batch: {grid: {bounds: [[-3, 3], [-3, 3]], counts: [4, 4]}, dt: 0.01}\n"
    )
    out = tmp_path / "out"
    assert main(["run", write(tmp_path, text), "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["mode"] == "batch" and metrics["summary"]["trajectories"] == 16
    with np.load(out / "batch.npz") as data:
        assert data["initial"].shape == (16, 2) and data["status"].tolist().count("completed") == 16


def test_check_exits_with_the_verdict(tmp_path, capsys) -> None:
    assert main(["check", write(tmp_path, DEADLOCK), "--json", "--out", str(tmp_path / "r")]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["verdict"] == "switching needed"
    assert json.loads((tmp_path / "r" / "report.json").read_text()) == report
    assert main(["check", "simulation2"]) == 0  # the built-in switches: Theorem 2 holds
    text = capsys.readouterr().out
    assert "verdict: switching field suffices" in text and "theorem 2 C.3, start 2" in text


def test_show_prints_a_scenario_that_loads_back(capsys) -> None:
    assert main(["show", "simulation3"]) == 0
    assert loads_scenario(capsys.readouterr().out) == builtin_scenario("simulation3")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "nothing-here"], "gvfield: error: SCENARIO: must be a scenario file or a built-in"),
        (["check", "{bad}"], "gvfield: error: SCENARIO: must be a scenario file or a built-in"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, message, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_a_malformed_file_names_its_line(tmp_path, capsys) -> None:
    path = write(tmp_path, "name: x\npath: [unclosed\n")
    assert main(["run", path, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gvfield: error: ") and "line" in err and err.count("\n") == 1
    bad_c = SMALL.replace("c: -0.72", "c: 0.5")
    assert main(["check", write(tmp_path, bad_c, "c.yaml")]) == 2
    assert capsys.readouterr().err.startswith("gvfield: error: obstacles[0].c: must be negative")


def test_help_everywhere(capsys) -> None:
    for argv in (["run", "--help"], ["check", "--help"], ["show", "--help"], ["bench", "--help"]):
        assert main(argv) == 0
    assert main(["bench", "field", "--help"]) == 0
    assert "--points" in capsys.readouterr().out
    assert main(["bench", "interactive", "--help"]) == 0  # every benchmark of gvfield.bench is a choice
    assert "--rows" in capsys.readouterr().out
    assert main(["bench", "all", "--points", "3"]) == 2
    assert "interactive" in capsys.readouterr().err


def test_run_draws_the_trajectories_and_animates_them(tmp_path) -> None:
    from PIL import Image

    out = tmp_path / "out"
    assert main(["run", write(tmp_path, SMALL), "--out", str(out), "--animate", "--quiet"]) == 0
    assert (out / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames > 10

"""The command line: exit codes and the demo's output."""

from __future__ import annotations

import json
import math

import pytest

from gvfield.cli import main
from gvfield.paper import simulation4


def test_demo_writes_the_figures_and_the_metrics(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    for name in (
        "simulation1_field",
        "simulation1_trajectories",
        "simulation2_composite",
        "simulation2_switching",
        "simulation3_snapshots",
        "simulation4_3d",
    ):
        figure = tmp_path / f"{name}.png"
        assert figure.stat().st_size > 10_000
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert str(figure) in printed
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert [run["status"] for run in metrics["simulation1"]] == ["completed"] * 8
    assert not any(run["entered_repulsive"] for run in metrics["simulation1"])
    assert metrics["simulation2_composite"][0]["start"] == [2.0, 0.0]
    assert metrics["simulation2_composite"][0]["status"] == "stalled"
    escaped = metrics["simulation2_switching"][0]
    assert escaped["status"] == "completed" and not escaped["entered_repulsive"]
    assert escaped["min_dwell_time"] > 0.1
    assert [run["status"] for run in metrics["simulation3"]] == ["completed", "completed"]
    point, car = metrics["simulation4"]
    assert point["start"] == [2.0, 1.0, 1.0] and car["start"] == [0.5, -1.0, 0.3, -math.pi / 2]
    for run in (point, car):  # both bypass the ball and come back to the path
        assert run["status"] == "completed" and not run["entered_repulsive"]
        assert len(run["min_clearance"]) == 1 and 0.0 < run["min_clearance"][0] < 0.72  # φ − c
        assert len(run["final_state"]) == len(run["start"])
        path_error = simulation4().path_error(run["final_state"][:3])  # ‖(φ₁, φ₂)‖
        assert run["final_path_error"] == pytest.approx(float(path_error), rel=1e-6, abs=1e-12)
    assert point["final_path_error"] < 0.01 and car["final_path_error"] < 0.2


def test_usage_errors_exit_with_2(capsys):
    assert main([]) == 2
    assert main(["no-such-command"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_help_exits_with_0(capsys):
    assert main(["--help"]) == 0
    assert "demo" in capsys.readouterr().out

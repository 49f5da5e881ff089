"""Huber et al.'s protocol: the starts, the unit-speed scheme and its figures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from gvfield import simulate
from gvfield.bench.huber import huber_protocol, huber_starts, unit_speed_paths
from gvfield.bench.quality import switching_field
from gvfield.cli import main
from gvfield.paper import simulation1


def test_the_starts_leave_out_the_repulsive_areas() -> None:
    field = simulation1()
    starts = huber_starts(field, 0.5)
    assert starts.shape[1] == 2 and np.all(np.abs(starts[:, 0]) <= 4) and np.all(np.abs(starts[:, 1]) <= 3)
    assert len(starts) < 17 * 13  # (0, −2), (2, 0), … lie inside obstacles
    for obstacle in field.obstacles:
        assert np.all(obstacle.reactive.value(starts) > obstacle.c)


def test_the_unit_speed_scheme_moves_at_unit_speed_and_stops_at_a_zero() -> None:
    field = simulation1()
    starts = np.array([[2.0, 2.0], [0.0, 0.0]])  # the second: the path's singular point, a zero of χ_c
    positions, norms = unit_speed_paths(field, starts, dt=0.01, steps=50)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=-1)
    assert np.allclose(steps[:, 0], 0.01) and np.all(steps[:, 1] == 0.0)
    assert norms[-1, 1] == 0.0 and norms[-1, 0] > 0.5


def test_the_switching_automaton_runs_in_the_scheme() -> None:
    composite = simulation1()
    system = switching_field(composite)
    start = np.array([[1.0, -1.0]])
    positions, _ = unit_speed_paths(system, start, dt=0.01, steps=700)
    clearance = [o.reactive.value(positions[:, 0]) - o.c for o in composite.obstacles]
    assert np.min(clearance) > 0.0  # safe
    # from (1, −1) the exact run switches into mode 2 and back twice (σ = 2 at 1.16–1.96 s, 3.19–4.11 s)
    exact = simulate(system, start[0], 6.0)
    assert exact.metrics.switches >= 4 and np.any(exact.sigma == 2)

    def off(points: np.ndarray) -> float:  # the largest distance of the points to the exact run's samples
        gaps = np.linalg.norm(points[:, None, :] - exact.states[None, :, :2], axis=-1)
        return float(np.max(np.min(gaps, axis=1)))

    # the scheme switches as the exact run does: it follows the same curve (not in time: χ_Rδ is not
    # unit speed), while without switching (the composite field alone) it leaves that curve
    alone, _ = unit_speed_paths(composite, start, dt=0.01, steps=700)
    assert off(positions[:, 0]) < 0.05 and off(alone[:, 0]) > 0.3


def test_the_protocol_figures(tmp_path, capsys) -> None:
    rows = huber_protocol(("composite", "blend"), spacing=1.0, steps=200)
    assert [r["method"] for r in rows] == ["composite", "blend"]
    for r in rows:
        assert 0.0 <= r["converged"] <= 1.0 and 0.0 <= r["local minima"] <= 1.0
        assert 0.9 < r["smoothness"] <= 1.0 and r["mean squared distance"] > 0.0
    # the start (0, 0) is the path's singular point: a local minimum for the composite field
    assert rows[0]["local minima"] == pytest.approx(1 / rows[0]["starts"])
    assert main(["bench", "huber", "--spacing", "2", "--methods", "composite", "--out", str(tmp_path)]) == 0
    assert json.loads((tmp_path / "huber.json").read_text())[0]["method"] == "composite"
    assert "| composite |" in capsys.readouterr().out

"""A start inside a closed repulsive area (issue 15, item 7): outside the safety guarantee, which assumes
ξ(0) outside them, but simulated as the paper does (Simulation I has one; by Corollary 2 almost every
such trajectory leaves). It used to report a negative clearance with nothing that explained it; now
``started_in_repulsive`` says so, in simulate's metrics and message and in the batch, while
``entered_repulsive`` keeps its meaning — crossed in from outside, a safety violation."""

from __future__ import annotations

import pytest

import gvfield as gv
from gvfield.paper.simulations import simulation1

#: Simulation I's obstacle 0 is the circle of radius 0.4 (reactive) about (0, −2), c = −0.12: (0.3, −2)
#: lies in its closed repulsive area (φ − c = −0.19).
INSIDE = (0.3, -2.0)


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_simulate_says_the_start_was_inside_and_the_trajectory_leaves(engine: str) -> None:
    field = simulation1()
    run = gv.simulate(field, INSIDE, 5.0, engine=engine)
    assert run.status == "completed" and "started in a closed repulsive area" in run.message
    assert run.metrics.started_in_repulsive and not run.metrics.entered_repulsive
    assert run.metrics.min_clearance[0] == pytest.approx(-0.19)
    obstacle = field.obstacles[0]
    assert float(obstacle.reactive.value(run.states[-1, :2])) > obstacle.c  # it left (Corollary 2)


def test_a_start_outside_is_not_flagged() -> None:
    run = gv.simulate(simulation1(), (0.3, -2.6), 1.0)
    assert not run.metrics.started_in_repulsive and "started in" not in run.message


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_the_batch_flags_the_starts_inside(method: str) -> None:
    batch = gv.simulate_batch(simulation1(), [INSIDE, (0.3, -2.6)], 2.0, dt=0.01, method=method)
    assert batch.started_in_repulsive.tolist() == [True, False]
    assert batch.entered_repulsive.tolist() == [False, False]
    assert batch.min_clearance[0, 0] == pytest.approx(-0.19) and batch.min_clearance[1, 0] > 0.0


def test_a_scenario_run_records_it() -> None:
    from gvfield.scenario.files import builtin_scenario, dump_scenario, loads_scenario
    from gvfield.scenario.run import run_scenario

    text = dump_scenario(builtin_scenario("simulation1"))
    start = text.index("initial:")
    text = text[:start] + "initial: [[0.3, -2.0], [0.3, -2.6]]\nt_final: 2\n"
    result = run_scenario(loads_scenario(text))
    assert [r["started_in_repulsive"] for r in result.records] == [True, False]
    assert [r["failed"] for r in result.records] == [False, False]
    assert result.summary()["started_in_repulsive"] == 1

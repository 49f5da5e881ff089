"""The benchmark's random scenario families: reproducible, verified, sharing compiled structures."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from gvfield import ParameterError
from gvfield.bench.scenarios import FAMILIES, BenchScenario, draw_scenario, random_scenarios
from gvfield.verify.assumptions import check_assumptions


def parameters(scenario: BenchScenario) -> list:
    composite = scenario.composite
    return [composite.path.params, *[(o.reactive.params, o.c, o.k, o.direction) for o in composite.obstacles]]


def test_a_scenario_is_rebuilt_from_its_family_seed_and_index() -> None:
    kept = random_scenarios(2, 7, "circle")
    again = random_scenarios(3, 7, "circle")  # asking for more does not change the first ones
    for a, b in zip(kept.scenarios, again.scenarios, strict=False):
        assert a.key == b.key and parameters(a) == parameters(b)
        alone = draw_scenario(a.family, a.seed, a.index)
        assert isinstance(alone, BenchScenario) and parameters(alone) == parameters(a)
        assert np.array_equal(a.starts(20), alone.starts(20))
    assert parameters(random_scenarios(1, 8, "circle").scenarios[0]) != parameters(kept.scenarios[0])


@pytest.mark.parametrize("family", [f for f in FAMILIES if f != "moving"])
def test_every_kept_scenario_meets_the_assumptions(family: str) -> None:
    kept = random_scenarios(1, 3, family)
    assert len(kept.scenarios) == 1 and kept.drawn >= 1
    for scenario in kept.scenarios:
        assert all(c.holds for c in check_assumptions(scenario.composite))
        starts = scenario.starts(200)
        assert starts.shape == (200, 2)
        for obstacle in scenario.composite.obstacles:  # outside every closed repulsive area
            assert np.all(obstacle.reactive.value(starts) > obstacle.c)
        low, high = starts.min(axis=0), starts.max(axis=0)
        box = scenario.box
        assert box[0] <= low[0] and high[0] <= box[1] and box[2] <= low[1] and high[1] <= box[3]


def test_rejections_are_counted_by_the_first_failing_assumption() -> None:
    kept = random_scenarios(2, 2, "ellipse")  # seed 2: draw 0 fails assumption 3, draws 1 and 2 are kept
    assert [s.index for s in kept.scenarios] == [1, 2] and kept.drawn == 3
    draws = [draw_scenario("ellipse", 2, index) for index in range(kept.drawn)]  # each draw alone
    assert kept.rejected == dict(Counter(d for d in draws if isinstance(d, str))) == {"assumption 3": 1}
    assert set(kept.rejected) <= {
        "boundaries",
        "assumption 1",
        "assumption 2",
        "assumption 3",
        "regular value",
    }


def test_obstacles_of_every_kind_share_one_compiled_structure() -> None:
    kept = random_scenarios(3, 5, ("ellipse", "closed"))
    templates = {o.reactive.template for s in kept.scenarios for o in s.composite.obstacles}
    assert len(templates) == 1  # ellipses, superellipses, Cassini ovals and squares as quartics
    kinds = {k for s in kept.scenarios for k in s.kinds}
    assert len(kinds) >= 3
    assert len({s.composite.path.template for s in kept.scenarios}) == 1


def test_the_moving_family_translates_its_ellipses() -> None:
    (scenario,) = random_scenarios(1, 4, "moving").scenarios  # seed 4: its first draw is kept
    assert scenario.composite.moving and not scenario.composite.normalized
    obstacle = scenario.composite.obstacles[0]
    assert obstacle.reactive.time_varying and obstacle.l == 5.0


def test_bad_arguments() -> None:
    with pytest.raises(ParameterError, match=r"^family: must be one of circle"):
        random_scenarios(1, 0, "square")
    with pytest.raises(ParameterError, match=r"^n: must be a non-negative integer"):
        random_scenarios(-1, 0)

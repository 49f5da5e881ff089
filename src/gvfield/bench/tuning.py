"""Tuning the baselines fairly: every setting of each baseline's ``PARAMETER_GRID`` on other scenarios
than those it is then measured on (the same families and ranges, another seed)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..baselines import BASELINES
from .quality import QualityConfig, run_scenario
from .scenarios import random_scenarios

__all__ = ["TUNING_SEED_OFFSET", "tune_baselines"]

#: The seed offset of the tuning scenarios: the baselines are tuned on other scenarios than those
#: they are then measured on (the same families and ranges).
TUNING_SEED_OFFSET = 10_000


def tune_baselines(config: QualityConfig, scenarios: int = 2, starts: int = 20) -> dict[str, dict]:
    """Per baseline of ``config.methods``, the setting of its ``PARAMETER_GRID`` with the highest
    success rate (ties: the fewest safety violations, then the first) on ``scenarios`` scenarios per
    family drawn with the seed ``config.seed + TUNING_SEED_OFFSET``, ``starts`` starts each (the
    scenarios are drawn once; every setting runs on the same starts).

    Returns ``{method: {"best": setting, "tried": [(setting, success, violations), …]}}``.
    """
    tuning = replace(
        config,
        scenarios=scenarios,
        starts=starts,
        seed=config.seed + TUNING_SEED_OFFSET,
        baseline_starts=None,
    )
    drawn = random_scenarios(scenarios, tuning.seed, tuning.families, max_draws=50 * scenarios).scenarios
    result = {}
    for method in (m for m in config.methods if m in BASELINES):
        tried = []
        for setting in BASELINES[method].settings():
            trial = replace(tuning, methods=(method,), settings={method: setting})
            runs = [run_scenario(trial, scenario)[method] for scenario in drawn]
            outcome = np.array([o for r in runs for o in r.get("outcome", [])], dtype=int)
            total = max(len(outcome), 1)
            tried.append((setting, float(np.sum(outcome == 0) / total), float(np.sum(outcome == 1) / total)))
        best = max(tried, key=lambda item: (item[1], -item[2]))[0]
        result[method] = {"best": best, "tried": tried}
    return result

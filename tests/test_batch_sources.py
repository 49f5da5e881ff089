"""The generated batch modules, rendered for representative structures: valid Python, clean under ruff.

The batch loops are string templates in src/gvfield/batch (:mod:`gvfield.batch.loops`, ``switching``,
``cars``) that ruff never sees there; here their rendered sources — composite fields in ℝ² and ℝ³, a moving
obstacle, switching fields in ℝ² and ℝ³ (unnormalized and normalized χ_Rδ), the unicycle and the 3D Dubins
car on both, baselines — are compiled to bytecode and linted (pyflakes, syntax errors, bugbear, unused
unpacked variables). Only the text is rendered: the kernel modules it imports from are loaded, numba
compiles nothing, so the tests are fast.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pytest
from helpers import lifted_switching, sim

from gvfield import SwitchingField
from gvfield.baselines import BarrierFilter, WeightedBlend
from gvfield.batch.cars import car_module, car_module_source, switching_car_module_source
from gvfield.batch.loops import batch_module, batch_module_source
from gvfield.batch.switching import switching_module, switching_module_source
from gvfield.paper import simulation2_switching, simulation3, simulation4

RUFF = Path(sys.executable).parent / "ruff"
#: Pyflakes (undefined and unused names, redefinitions), syntax errors, bugbear, unused unpacked variables.
RULES = "F,E9,B,RUF059"


#: The fields, built once per module.
sim3, sim4, switching2 = cache(simulation3), cache(simulation4), cache(simulation2_switching)


@cache
def _normalized_switching() -> SwitchingField:
    """Simulation II's switching field with χ_Rδ normalized (its kernels call ``normalize_jac_2``)."""
    return dataclasses.replace(switching2(), normalized=True)


def _baseline_batch(make: Callable) -> Callable[[], str]:
    """The single integrator's batch source of the baseline ``make(Simulation I)``."""

    def render() -> str:
        baseline = make(sim())
        return batch_module_source(baseline.composite, baseline.compiled)[0]

    return render


def _baseline_cars() -> str:
    """The unicycle's batch source of the CBF filter on Simulation I."""
    baseline = BarrierFilter(sim())
    return car_module_source(baseline.composite, baseline.compiled)[0]


SOURCES: dict[str, Callable[[], str]] = {
    "composite-2d": lambda: batch_module_source(sim())[0],
    "composite-3d": lambda: batch_module_source(sim4())[0],
    "moving-obstacle": lambda: batch_module_source(sim3())[0],
    "switching-2d": lambda: switching_module_source(switching2())[0],
    "switching-2d-normalized": lambda: switching_module_source(_normalized_switching())[0],
    "switching-3d": lambda: switching_module_source(lifted_switching())[0],
    "unicycle": lambda: car_module_source(sim())[0],
    "unicycle-moving-obstacle": lambda: car_module_source(sim3())[0],
    "dubins3d": lambda: car_module_source(sim4())[0],
    "unicycle-switching": lambda: switching_car_module_source(switching2())[0],
    "unicycle-switching-normalized": lambda: switching_car_module_source(_normalized_switching())[0],
    "dubins3d-switching": lambda: switching_car_module_source(lifted_switching())[0],
    "baseline-blend": _baseline_batch(WeightedBlend),
    "baseline-barrier": _baseline_batch(BarrierFilter),
    "baseline-unicycle": _baseline_cars,
}


def ruff_findings(source: str) -> str:
    """What ruff reports on ``source`` with :data:`RULES` (no project configuration); empty when clean."""
    command = [str(RUFF), "check", "--isolated", "--no-cache", "--select", RULES, "--output-format=concise"]
    command += ["--stdin-filename", "generated.py", "-"]
    done = subprocess.run(command, input=source, capture_output=True, text=True)
    assert done.returncode in (0, 1), done.stderr  # 1: findings; anything else: ruff failed
    return done.stdout if done.returncode else ""


@pytest.mark.parametrize("name", SOURCES)
def test_the_generated_batch_source_compiles_and_is_clean_under_ruff(name: str) -> None:
    source = SOURCES[name]()
    compile(source, f"<generated batch module: {name}>", "exec")
    assert ruff_findings(source) == ""


def test_the_linter_sees_what_is_wrong_in_a_generated_source() -> None:
    source = SOURCES["composite-2d"]() + "\n\ndef broken():\n    unused = 1\n    return undefined_name\n"
    findings = ruff_findings(source)
    assert "F841" in findings and "F821" in findings


@pytest.mark.parametrize(
    ("load", "render"),
    [
        (lambda: batch_module(sim())[0], lambda: batch_module_source(sim())[0]),
        (lambda: car_module(sim4())[0], lambda: car_module_source(sim4())[0]),
        (
            lambda: switching_module(switching2())[0],
            lambda: switching_module_source(switching2())[0],
        ),
    ],
    ids=["composite", "cars", "switching"],
)
def test_the_rendered_source_is_the_loaded_module(load: Callable, render: Callable) -> None:
    """The linted text is the module the batch runs (loading imports it; numba compiles on first call)."""
    assert Path(load().__file__).read_text() == render()

"""The generated batch modules, rendered for representative structures: valid Python, clean under ruff.

The batch loops are string templates in src/gvfield/batch (:mod:`gvfield.batch.loops`, ``switching``,
``cars``) that ruff never sees there; here their rendered sources are compiled to bytecode and linted
(pyflakes, syntax errors, bugbear, unused unpacked variables): the loop modules of every kind — the single
integrator, the switching field, the unicycle / 3D Dubins car on a composite and on a switching field — in
ℝ², ℝ³ and ℝ⁴ (the loops depend on the dimension and the scheme only: RK4, and DOP853 for every kind),
and the structure modules the loops take their functions from — composite fields in ℝ² and ℝ³, a moving
obstacle, switching fields in ℝ² and ℝ³ (unnormalized and normalized χ_Rδ). Only the text is rendered:
the kernel modules it imports from are loaded, numba compiles nothing, so the tests are fast. The last
tests check that the loaded modules are the linted text and that a baseline's batch binds the
composite's loops and structure module to the baseline's own point functions (which compiles those,
first-class).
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
from gvfield.batch.cars import car_loop_module, car_loop_source, car_module
from gvfield.batch.loops import batch_module, loop_module, loop_module_source
from gvfield.batch.switching import (
    switching_loop_module,
    switching_loop_source,
    switching_module,
    switching_module_source,
)
from gvfield.batch.values import values_module_source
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


#: The loop modules, by kind and dimension (the unicycle in ℝ², the 3D Dubins car in ℝ³: no car in ℝ⁴).
LOOPS: dict[str, Callable[[], str]] = {
    **{f"single-{n}d": (lambda n=n: loop_module_source(n)) for n in (2, 3, 4)},
    **{f"switching-{n}d": (lambda n=n: switching_loop_source(n)) for n in (2, 3, 4)},
    **{f"car-{n}d": (lambda n=n: car_loop_source(n)) for n in (2, 3)},
    **{f"car-switching-{n}d": (lambda n=n: car_loop_source(n, True)) for n in (2, 3)},
    **{f"single-dop853-{n}d": (lambda n=n: loop_module_source(n, "dop853")) for n in (2, 3, 4)},
    **{f"switching-dop853-{n}d": (lambda n=n: switching_loop_source(n, "dop853")) for n in (2, 3, 4)},
    **{f"car-dop853-{n}d": (lambda n=n: car_loop_source(n, False, "dop853")) for n in (2, 3)},
    **{f"car-switching-dop853-{n}d": (lambda n=n: car_loop_source(n, True, "dop853")) for n in (2, 3)},
}
#: The structure modules.
STRUCTURES: dict[str, Callable[[], str]] = {
    "composite-2d": lambda: values_module_source(sim())[0],
    "composite-3d": lambda: values_module_source(sim4())[0],
    "moving-obstacle": lambda: values_module_source(sim3())[0],
    "switching-2d": lambda: switching_module_source(switching2())[0],
    "switching-2d-normalized": lambda: switching_module_source(_normalized_switching())[0],
    "switching-3d": lambda: switching_module_source(lifted_switching())[0],
}
SOURCES = {**{f"loops-{k}": v for k, v in LOOPS.items()}, **STRUCTURES}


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
        (lambda: loop_module(2), lambda: loop_module_source(2)),
        (lambda: switching_loop_module(3), lambda: switching_loop_source(3)),
        (lambda: car_loop_module(3), lambda: car_loop_source(3)),
        (lambda: car_loop_module(2, True), lambda: car_loop_source(2, True)),
        (lambda: loop_module(3, "dop853"), lambda: loop_module_source(3, "dop853")),
        (lambda: switching_loop_module(2, "dop853"), lambda: switching_loop_source(2, "dop853")),
        (lambda: car_loop_module(3, True, "dop853"), lambda: car_loop_source(3, True, "dop853")),
        (lambda: batch_module(sim())[0].values, lambda: values_module_source(sim())[0]),
        (lambda: car_module(sim4())[0].values, lambda: values_module_source(sim4())[0]),
        (lambda: switching_module(switching2())[0].values, lambda: switching_module_source(switching2())[0]),
    ],
    ids=[
        "loops",
        "switching-loops",
        "car-loops",
        "car-switching-loops",
        "dop853-loops",
        "dop853-switching-loops",
        "dop853-car-switching-loops",
        "composite",
        "cars",
        "switching",
    ],
)
def test_the_rendered_source_is_the_loaded_module(load: Callable, render: Callable) -> None:
    """The linted text is the module the batch runs (loading imports it; numba compiles on first call)."""
    assert Path(load().__file__).read_text() == render()


@pytest.mark.parametrize("make", [WeightedBlend, BarrierFilter], ids=["blend", "barrier"])
def test_a_baseline_runs_the_loops_of_its_composite_on_its_own_point_functions(make: Callable) -> None:
    """A baseline's batch: the composite's structure module and loops, the baseline's ``point_field`` and
    ``point_derivatives`` (the single integrator's and the car's first argument)."""
    baseline, field = make(sim()), sim()
    single, composite = batch_module(baseline.composite, baseline.compiled)[0], batch_module(field)[0]
    cars = car_module(baseline.composite, baseline.compiled)[0]
    assert single.values is composite.values and single.loop is composite.loop
    assert single.functions[0].function is baseline.compiled.point_field
    assert composite.functions[0].function is field.compiled.point_field
    assert cars.functions[0].function is baseline.compiled.point_derivatives
    assert single.functions[1:] == composite.functions[1:]  # the same obstacles, path and tangent

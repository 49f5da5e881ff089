"""Scenario files: one YAML format for a whole experiment, loaded into the library's frozen objects.

A scenario names the path, the obstacles, the blending, the field, an optional switching field, the
robot, its initial states, the horizon and optionally a batch grid (reference: ``docs/scenarios.md``;
JSON Schema: ``gvfield/scenario/scenario.schema.json``, :func:`scenario_schema`)::

    name: Simulation II — switching to escape deadlock
    dimension: 2
    path: {phi: "x**2/9 + y**2 - 1", k: 1.0, direction: 1}
    obstacles:
      - reactive: "2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"
        c: -1.5
        k: 0.4
    switching: {epsilon: 0.1, delta: 0.5, k: 0.4}
    initial: [[2, 0], [-1.4, 1], [-2.8, -4]]
    t_final: 50

:func:`load_scenario` reads a file, YAML text or a mapping in three stages — YAML (line and column of
a syntax error, duplicate keys), structure (the JSON Schema: types, required and unknown keys, enums,
ranges; NaN and infinities refused), then the objects (the library's own validation) — and reports the
first problem as one :class:`~gvfield.errors.ScenarioError` line that starts with the key path, e.g.
``obstacles[0].c: must be negative (the repulsive boundary lies inside the reactive one); got 0.5
(line 7)``. :func:`dump_scenario` writes a scenario back: ``load(dump(load(x)))`` builds equal objects.

>>> scenario = builtin_scenario("simulation1")
>>> scenario.dimension, len(scenario.composite.obstacles), scenario.initial.shape
(2, 5, (8, 2))
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .. import validation
from ..batch.simulator import BatchResult, simulate_batch
from ..errors import ParameterError, ScenarioError
from ..model.composite import CompositeField
from ..simulation.robots import Dubins3D, SingleIntegrator, Unicycle
from ..simulation.simulator import Trajectory, simulate
from ..switching.field import SwitchingField
from . import yaml_lines
from .build import MAX_STARTS, build_initial, build_robot, build_system
from .schema import Fail, check_schema, dotted, plain, schema

__all__ = [
    "BUILTIN_SCENARIOS",
    "MAX_BATCH",
    "MAX_STARTS",
    "BatchSpec",
    "Scenario",
    "SimulationOptions",
    "builtin_scenario",
    "dump_scenario",
    "load_scenario",
    "loads_scenario",
    "scenario_from_dict",
    "scenario_schema",
]

#: The names of the built-in scenarios (the paper's Simulations I–IV).
BUILTIN_SCENARIOS = ("simulation1", "simulation2", "simulation3", "simulation4")
#: The largest number of starts a batch grid may hold.
MAX_BATCH = 10**8
_HEADER = "gvfield scenario (reference: docs/scenarios.md)"


@dataclass(frozen=True)
class BatchSpec:
    """A grid of initial states for :func:`~gvfield.batch.simulator.simulate_batch`.

    Attributes
    ----------
    bounds
        ``[lo, hi]`` per state coordinate (``state_dim`` pairs, lo ≤ hi).
    counts
        The number of grid values per state coordinate (≥ 1; count 1 gives lo).
    dt, stall_speed, stall_time
        ``simulate_batch``'s fixed RK4 step and stall detection.
    """

    bounds: tuple[tuple[float, float], ...]
    counts: tuple[int, ...]
    dt: float = 1e-3
    stall_speed: float = 1e-6
    stall_time: float = 5.0

    def starts(self) -> np.ndarray:
        """The grid ``(∏ counts, state_dim)``: the product of ``linspace(lo, hi, count)`` (last fastest)."""
        axes = [np.linspace(lo, hi, count) for (lo, hi), count in zip(self.bounds, self.counts, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))

    def kwargs(self) -> dict[str, float]:
        """The keyword arguments of ``simulate_batch``: ``dt``, ``stall_speed``, ``stall_time``."""
        return {"dt": self.dt, "stall_speed": self.stall_speed, "stall_time": self.stall_time}


@dataclass(frozen=True)
class SimulationOptions:
    """The options of :func:`~gvfield.simulation.simulator.simulate` (its defaults unless the scenario sets
    them)."""

    rtol: float = 1e-9
    atol: float = 1e-12
    max_step: float = math.inf
    max_steps: int = 1_000_000
    output_dt: float = 0.01
    stall_speed: float = 1e-6
    stall_time: float = 5.0

    def kwargs(self) -> dict[str, float]:
        """The keyword arguments of ``simulate``."""
        return dataclasses.asdict(self)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A whole experiment: the field, the robot, its initial states and the horizon.

    Built by :func:`load_scenario` (and :func:`loads_scenario`, :func:`scenario_from_dict`,
    :func:`builtin_scenario`) from a scenario mapping, which it keeps as ``spec`` so that
    :func:`dump_scenario` writes it back exactly.

    Attributes
    ----------
    name, description
        The scenario's title and free text.
    system
        The field: a :class:`~gvfield.model.composite.CompositeField`, or a
        :class:`~gvfield.switching.field.SwitchingField` on one.
    robot
        ``SingleIntegrator()``, ``Unicycle(...)`` or ``Dubins3D(...)``.
    initial
        The initial states, ``(k, state_dim)`` (read-only; k = 0 when only a batch grid is given).
    t_final
        The horizon T > 0.
    batch
        The batch grid (:class:`BatchSpec`), or None.
    simulation
        The options of ``simulate`` (:class:`SimulationOptions`).
    spec
        The normalized scenario mapping it was built from (plain data; see :meth:`as_dict`).
    """

    name: str
    system: CompositeField | SwitchingField
    robot: SingleIntegrator | Unicycle | Dubins3D
    initial: np.ndarray
    t_final: float
    batch: BatchSpec | None = None
    simulation: SimulationOptions = SimulationOptions()
    description: str = ""
    spec: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.system, CompositeField | SwitchingField):
            raise ParameterError("system", "a CompositeField or a SwitchingField", type(self.system).__name__)
        object.__setattr__(self, "initial", _states(self.initial, self.robot.state_dim(self.system.dim)))
        object.__setattr__(self, "t_final", validation.positive_float("t_final", self.t_final))

    @property
    def dimension(self) -> int:
        """n, the dimension of the space."""
        return self.system.dim

    @property
    def composite(self) -> CompositeField:
        """The composite field χ_c (the switching field's, when ``system`` switches)."""
        return self.system.composite if isinstance(self.system, SwitchingField) else self.system

    @property
    def state_dim(self) -> int:
        """The length of the robot's state (n, 3 for the unicycle, 4 for the 3D Dubins car)."""
        return self.robot.state_dim(self.dimension)

    def as_dict(self) -> dict:
        """The scenario mapping (a deep copy of ``spec``): ``scenario_from_dict(s.as_dict()) == s``."""
        return copy.deepcopy(self.spec)

    def simulate(self) -> tuple[Trajectory, ...]:
        """One :func:`~gvfield.simulation.simulator.simulate` run per initial state, with the scenario's
        options."""
        options = self.simulation.kwargs()
        return tuple(
            simulate(self.system, x0, self.t_final, robot=self.robot, **options) for x0 in self.initial
        )

    def simulate_batch(self, progress: bool | None = None) -> BatchResult:
        """:func:`~gvfield.batch.simulator.simulate_batch` over the batch grid (an error if the scenario has
        none)."""
        if self.batch is None:
            raise ParameterError("batch", "given in the scenario (batch: {grid: …}) to run a batch", None)
        starts = self.batch.starts()
        return simulate_batch(
            self.system, starts, self.t_final, robot=self.robot, progress=progress, **self.batch.kwargs()
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        same = ("name", "description", "system", "robot", "t_final", "batch", "simulation")
        return all(getattr(self, a) == getattr(other, a) for a in same) and np.array_equal(
            self.initial, other.initial
        )

    __hash__ = None  # type: ignore[assignment]


def _states(value: Any, size: int) -> np.ndarray:
    """Initial states as a read-only float array ``(k, size)`` (one state ``(size,)`` becomes one row)."""
    rule = f"finite states of {size} numbers, shape (k, {size})"
    try:
        states = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError("initial", rule, value) from None
    states = (
        np.empty((0, size)) if states.size == 0 else states.reshape(1, -1) if states.ndim == 1 else states
    )
    if states.ndim != 2 or states.shape[1] != size or not np.all(np.isfinite(states)):
        raise ParameterError("initial", rule, value)
    states.setflags(write=False)
    return states


# -- loading ------------------------------------------------------------------------------------
def load_scenario(source: str | os.PathLike | Mapping) -> Scenario:
    """A scenario from a file path, YAML text or a mapping.

    A ``str`` is a path if it is one line that names an existing file or ends with ``.yaml``, ``.yml``
    or ``.json``; otherwise it is YAML text. Raises :class:`~gvfield.errors.ScenarioError` (one line
    starting with the key path) for any problem of the input.
    """
    if isinstance(source, Mapping):
        return scenario_from_dict(source)
    if isinstance(source, os.PathLike) or (isinstance(source, str) and _names_file(source)):
        path = Path(source)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            reason = error.strerror if isinstance(error, OSError) and error.strerror else str(error)
            raise ScenarioError(str(path), f"cannot read the scenario file ({reason})") from None
        return loads_scenario(text)
    if isinstance(source, str):
        return loads_scenario(source)
    raise ScenarioError("scenario", f"must be a path, YAML text or a mapping; got a {type(source).__name__}")


def _names_file(text: str) -> bool:
    """Whether a string is a file name: one line naming a file, or ending in .yaml/.yml/.json and not YAML."""
    if "\n" in text or not text.strip():
        return False
    if Path(text).is_file():
        return True
    looks_like_yaml = ": " in text or text.lstrip().startswith(("{", "#"))
    return text.strip().lower().endswith((".yaml", ".yml", ".json")) and not looks_like_yaml


def loads_scenario(text: str) -> Scenario:
    """A scenario from YAML text; errors name the key path and the line (``ScenarioError``)."""
    try:
        data, lines = yaml_lines.load(text)
    except yaml_lines.YamlProblem as problem:
        raise ScenarioError(problem.where, problem.message) from None
    return _from_data(data, lines)


def scenario_from_dict(mapping: Mapping) -> Scenario:
    """A scenario from a mapping (plain data as YAML gives it; tuples and NumPy arrays are accepted)."""
    return _from_data(mapping, {})


def _from_data(data: Any, lines: dict[tuple, int]) -> Scenario:
    try:
        if data is None:
            raise Fail(
                (), "is empty (a scenario is a mapping with the keys name, dimension, path, t_final, …)"
            )
        spec = plain(data)
        check_schema(spec)
        return _build(spec)
    except Fail as fail:
        raise ScenarioError(dotted(fail.keys), fail.message + _line(fail.keys, lines)) from None


def _line(keys: tuple, lines: dict[tuple, int]) -> str:
    """`` (line N)`` of the deepest part of ``keys`` found in the document, or nothing."""
    for end in range(len(keys), 0, -1):
        if keys[:end] in lines:
            return f" (line {lines[keys[:end]]})"
    return ""


def _build(spec: dict) -> Scenario:
    system = build_system(spec)
    robot = build_robot(spec)
    initial, states = build_initial(spec, robot)
    if states is not None:
        spec["initial"] = states
    batch = _batch(spec.get("batch"), robot.state_dim(system.dim))
    options = {key: value for key, value in spec.get("simulation", {}).items()}
    if "max_steps" in options:
        options["max_steps"] = int(options["max_steps"])
    return Scenario(
        name=spec["name"],
        system=system,
        robot=robot,
        initial=initial,
        t_final=float(spec["t_final"]),
        batch=batch,
        simulation=SimulationOptions(**options),
        description=spec.get("description", ""),
        spec=_ordered(spec),
    )


def _batch(spec: dict | None, size: int) -> BatchSpec | None:
    if spec is None:
        return None
    bounds, counts = spec["grid"]["bounds"], spec["grid"]["counts"]
    for key, values in (("bounds", bounds), ("counts", counts)):
        if len(values) != size:
            raise Fail(
                ("batch", "grid", key),
                f"must have {size} entries (one per state coordinate); got {len(values)}",
            )
    for i, ((lo, hi), count) in enumerate(zip(bounds, counts, strict=True)):
        if lo > hi or (lo == hi and count > 1):
            rule = "[lo, hi] with lo < hi (or lo = hi with count 1)"
            raise Fail(("batch", "grid", "bounds", i), f"must be {rule}; got {[lo, hi]}")
    if math.prod(int(c) for c in counts) > MAX_BATCH:
        raise Fail(
            ("batch", "grid", "counts"), f"must give at most {MAX_BATCH:.0e} starts in all; got {counts}"
        )
    options = {key: spec[key] for key in ("dt", "stall_speed", "stall_time") if key in spec}
    pairs = tuple((float(lo), float(hi)) for lo, hi in bounds)
    return BatchSpec(bounds=pairs, counts=tuple(int(c) for c in counts), **options)


def _ordered(spec: dict) -> dict:
    """``spec`` with its top-level keys in the schema's order (nested mappings keep the user's order)."""
    order = list(schema()["properties"])
    return {key: spec[key] for key in sorted(spec, key=order.index)}


# -- writing, built-ins, schema ---------------------------------------------------------------------
def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML text (its ``spec``): ``load_scenario(dump_scenario(s)) == s``."""
    if not scenario.spec:
        raise ParameterError("scenario", "built from a scenario mapping (its spec is empty)", scenario.name)
    return yaml_lines.dump(scenario.spec, header=_HEADER)


def builtin_scenario(name: str) -> Scenario:
    """One of the paper's Simulations I–IV (:data:`BUILTIN_SCENARIOS`), from the packaged YAML files.

    ``simulation1``: :func:`gvfield.paper.simulation1` and its eight starts; ``simulation2``:
    :func:`~gvfield.paper.simulation2_switching` and its three starts; ``simulation3``:
    :func:`~gvfield.paper.simulation3` (unnormalized, moving obstacle) with the single integrator;
    ``simulation4``: :func:`~gvfield.paper.simulation4` with the single integrator.
    """
    if name not in BUILTIN_SCENARIOS:
        raise ParameterError("name", f"one of {', '.join(BUILTIN_SCENARIOS)}", name)
    text = resources.files("gvfield.scenario").joinpath("scenarios", f"{name}.yaml").read_text("utf-8")
    return loads_scenario(text)


def scenario_schema() -> dict:
    """The JSON Schema (draft 2020-12) of scenario files, as a new mapping."""
    return copy.deepcopy(schema())

"""Scenario files: YAML with line numbers, the shipped JSON Schema and its one-line errors, building the
model objects at key paths, the built-in scenarios, and running a scenario and writing its outputs.

Imports :mod:`gvfield.plot`, :mod:`gvfield.verify`, :mod:`gvfield.batch` and below.
"""

from .files import BUILTIN_SCENARIOS as BUILTIN_SCENARIOS
from .files import MAX_BATCH as MAX_BATCH
from .files import MAX_STARTS as MAX_STARTS
from .files import BatchSpec as BatchSpec
from .files import Scenario as Scenario
from .files import SimulationOptions as SimulationOptions
from .files import builtin_scenario as builtin_scenario
from .files import dump_scenario as dump_scenario
from .files import load_scenario as load_scenario
from .files import loads_scenario as loads_scenario
from .files import scenario_from_dict as scenario_from_dict
from .files import scenario_schema as scenario_schema

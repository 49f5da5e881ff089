"""gvfield — guiding vector fields for following occluded paths.

An implementation, in general form, of Yao, Lin, Anderson and Cao, "Guiding Vector Fields for Following
Occluded Paths", IEEE Transactions on Automatic Control, 2022.

The public names (``__all__``) are imported on first use (PEP 562): ``import gvfield`` loads none of
numba, sympy, scipy, matplotlib, yaml or jsonschema, and ``gvfield.NAME`` (or ``from gvfield import
NAME``) imports the module that defines NAME, as ``from gvfield.MODULE import NAME`` would, and keeps
NAME here. The table :data:`_EXPORTS` says which module that is; type checkers and editors read the same
imports in the ``TYPE_CHECKING`` block below. Each name is the object of its defining module
(``gvfield.circle is gvfield.model.primitives.circle``). The subpackages load on first use too:
``gvfield.scenario.load_scenario`` works after ``import gvfield`` alone.
"""

from __future__ import annotations

import importlib
import sys
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: ``gvfield.NAME`` is ``from gvfield.MODULE import NAME``, imported on first use: NAME → MODULE (relative
#: to gvfield; an entry may name a submodule, as ``primitives`` does). One line a name, in the order of
#: the ``TYPE_CHECKING`` imports below, which tests/test_lazy_import.py keeps equal to this table.
_EXPORTS: dict[str, str] = {
    "BatchResult": "batch.simulator",
    "simulate_batch": "batch.simulator",
    "Controller": "control.controller",
    "EvaluationError": "errors",
    "ExpressionError": "errors",
    "GvfieldError": "errors",
    "ParameterError": "errors",
    "ScenarioError": "errors",
    "SingularPointError": "errors",
    "curve_intersections": "geometry.curve_zeros",
    "Equilibrium": "geometry.equilibria",
    "EquilibriumKind": "geometry.equilibria",
    "find_equilibria": "geometry.equilibria",
    "LevelCurve": "geometry.level_curves",
    "trace_level": "geometry.level_curves",
    "poincare_index": "geometry.poincare",
    "SpaceCurve": "geometry.space_curves",
    "trace_curve": "geometry.space_curves",
    "TangentZeros": "geometry.tangent_zeros",
    "tangent_zeros": "geometry.tangent_zeros",
    "primitives": "model",
    "Blending": "model.blending",
    "equal_level": "model.blending",
    "zero_in": "model.blending",
    "zero_in_derivative": "model.blending",
    "zero_out": "model.blending",
    "CompositeField": "model.composite",
    "Region": "model.composite",
    "Regions": "model.composite",
    "cross": "model.cross_product",
    "CurvePath": "model.curve_path",
    "parse": "model.expr",
    "GuidingField": "model.guiding",
    "Guard": "model.hybrid",
    "HybridField": "model.hybrid",
    "Mode": "model.hybrid",
    "Implicit": "model.implicit",
    "ImplicitFunction": "model.implicit",
    "nonfinite_allowed": "model.implicit",
    "MovingReactiveField": "model.moving",
    "Obstacle": "model.obstacle",
    "cassini": "model.primitives",
    "circle": "model.primitives",
    "cylinder": "model.primitives",
    "ellipse": "model.primitives",
    "ellipsoid": "model.primitives",
    "lift": "model.primitives",
    "line": "model.primitives",
    "plane": "model.primitives",
    "rotation_matrix": "model.primitives",
    "sinusoid": "model.primitives",
    "sphere": "model.primitives",
    "superellipse": "model.primitives",
    "RBFImplicit": "model.rbf",
    "Scenario": "scenario.files",
    "builtin_scenario": "scenario.files",
    "dump_scenario": "scenario.files",
    "load_scenario": "scenario.files",
    "run_scenario": "scenario.run",
    "Metrics": "simulation.metrics",
    "Dubins3D": "simulation.robots",
    "SingleIntegrator": "simulation.robots",
    "Unicycle": "simulation.robots",
    "Event": "simulation.simulator",
    "Trajectory": "simulation.simulator",
    "simulate": "simulation.simulator",
    "Status": "simulation.status",
    "SwitchingField": "switching.field",
    "ObstacleSwitching": "switching.setup",
    "Report": "verify.checks",
    "check": "verify.checks",
    "ReportVerdict": "verify.report",
    "Verdict": "verify.report",
}

#: The subpackages and modules that ``gvfield.NAME`` imports on first use (``import gvfield.NAME``).
_SUBMODULES = (
    "baselines",
    "batch",
    "bench",
    "cli",
    "control",
    "errors",
    "geometry",
    "kernels",
    "model",
    "paper",
    "plot",
    "scenario",
    "simulation",
    "switching",
    "validation",
    "verify",
)

__all__ = [
    "BatchResult",
    "Blending",
    "CompositeField",
    "Controller",
    "CurvePath",
    "Dubins3D",
    "Equilibrium",
    "EquilibriumKind",
    "EvaluationError",
    "Event",
    "ExpressionError",
    "Guard",
    "GuidingField",
    "GvfieldError",
    "HybridField",
    "Implicit",
    "ImplicitFunction",
    "LevelCurve",
    "Metrics",
    "Mode",
    "MovingReactiveField",
    "Obstacle",
    "ObstacleSwitching",
    "ParameterError",
    "RBFImplicit",
    "Region",
    "Regions",
    "Report",
    "ReportVerdict",
    "Scenario",
    "ScenarioError",
    "SingleIntegrator",
    "SingularPointError",
    "SpaceCurve",
    "Status",
    "SwitchingField",
    "TangentZeros",
    "Trajectory",
    "Unicycle",
    "Verdict",
    "builtin_scenario",
    "cassini",
    "check",
    "circle",
    "cross",
    "curve_intersections",
    "cylinder",
    "dump_scenario",
    "ellipse",
    "ellipsoid",
    "equal_level",
    "find_equilibria",
    "lift",
    "line",
    "load_scenario",
    "nonfinite_allowed",
    "parse",
    "plane",
    "poincare_index",
    "primitives",
    "rotation_matrix",
    "run_scenario",
    "simulate",
    "simulate_batch",
    "sinusoid",
    "sphere",
    "superellipse",
    "tangent_zeros",
    "trace_curve",
    "trace_level",
    "zero_in",
    "zero_in_derivative",
    "zero_out",
]

if TYPE_CHECKING:  # what type checkers and editors see: the real imports, nothing resolved at run time
    from . import baselines as baselines
    from . import batch as batch
    from . import bench as bench
    from . import cli as cli
    from . import control as control
    from . import errors as errors
    from . import geometry as geometry
    from . import kernels as kernels
    from . import model as model
    from . import paper as paper
    from . import plot as plot
    from . import scenario as scenario
    from . import simulation as simulation
    from . import switching as switching
    from . import validation as validation
    from . import verify as verify
    from .batch.simulator import BatchResult as BatchResult
    from .batch.simulator import simulate_batch as simulate_batch
    from .control.controller import Controller as Controller
    from .errors import EvaluationError as EvaluationError
    from .errors import ExpressionError as ExpressionError
    from .errors import GvfieldError as GvfieldError
    from .errors import ParameterError as ParameterError
    from .errors import ScenarioError as ScenarioError
    from .errors import SingularPointError as SingularPointError
    from .geometry.curve_zeros import curve_intersections as curve_intersections
    from .geometry.equilibria import Equilibrium as Equilibrium
    from .geometry.equilibria import EquilibriumKind as EquilibriumKind
    from .geometry.equilibria import find_equilibria as find_equilibria
    from .geometry.level_curves import LevelCurve as LevelCurve
    from .geometry.level_curves import trace_level as trace_level
    from .geometry.poincare import poincare_index as poincare_index
    from .geometry.space_curves import SpaceCurve as SpaceCurve
    from .geometry.space_curves import trace_curve as trace_curve
    from .geometry.tangent_zeros import TangentZeros as TangentZeros
    from .geometry.tangent_zeros import tangent_zeros as tangent_zeros
    from .model import primitives as primitives
    from .model.blending import Blending as Blending
    from .model.blending import equal_level as equal_level
    from .model.blending import zero_in as zero_in
    from .model.blending import zero_in_derivative as zero_in_derivative
    from .model.blending import zero_out as zero_out
    from .model.composite import CompositeField as CompositeField
    from .model.composite import Region as Region
    from .model.composite import Regions as Regions
    from .model.cross_product import cross as cross
    from .model.curve_path import CurvePath as CurvePath
    from .model.expr import parse as parse
    from .model.guiding import GuidingField as GuidingField
    from .model.hybrid import Guard as Guard
    from .model.hybrid import HybridField as HybridField
    from .model.hybrid import Mode as Mode
    from .model.implicit import Implicit as Implicit
    from .model.implicit import ImplicitFunction as ImplicitFunction
    from .model.implicit import nonfinite_allowed as nonfinite_allowed
    from .model.moving import MovingReactiveField as MovingReactiveField
    from .model.obstacle import Obstacle as Obstacle
    from .model.primitives import cassini as cassini
    from .model.primitives import circle as circle
    from .model.primitives import cylinder as cylinder
    from .model.primitives import ellipse as ellipse
    from .model.primitives import ellipsoid as ellipsoid
    from .model.primitives import lift as lift
    from .model.primitives import line as line
    from .model.primitives import plane as plane
    from .model.primitives import rotation_matrix as rotation_matrix
    from .model.primitives import sinusoid as sinusoid
    from .model.primitives import sphere as sphere
    from .model.primitives import superellipse as superellipse
    from .model.rbf import RBFImplicit as RBFImplicit
    from .scenario.files import Scenario as Scenario
    from .scenario.files import builtin_scenario as builtin_scenario
    from .scenario.files import dump_scenario as dump_scenario
    from .scenario.files import load_scenario as load_scenario
    from .scenario.run import run_scenario as run_scenario
    from .simulation.metrics import Metrics as Metrics
    from .simulation.robots import Dubins3D as Dubins3D
    from .simulation.robots import SingleIntegrator as SingleIntegrator
    from .simulation.robots import Unicycle as Unicycle
    from .simulation.simulator import Event as Event
    from .simulation.simulator import Trajectory as Trajectory
    from .simulation.simulator import simulate as simulate
    from .simulation.status import Status as Status
    from .switching.field import SwitchingField as SwitchingField
    from .switching.setup import ObstacleSwitching as ObstacleSwitching
    from .verify.checks import Report as Report
    from .verify.checks import check as check
    from .verify.report import ReportVerdict as ReportVerdict
    from .verify.report import Verdict as Verdict
else:  # hidden from type checkers, so that a misspelt ``gvfield.NAME`` stays an error for them

    def __getattr__(name: str) -> Any:
        """``gvfield.NAME`` on first use: import NAME's module (:data:`_EXPORTS`), keep NAME here."""
        if name in _SUBMODULES:
            return importlib.import_module(f"{__name__}.{name}")  # the import binds it here
        if name not in _EXPORTS:
            module = sys.modules[__name__]
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}", name=name, obj=module)
        owner = importlib.import_module(f"{__name__}.{_EXPORTS[name]}")
        if not hasattr(owner, name):  # a submodule not imported yet, as ``primitives`` of gvfield.model
            importlib.import_module(f"{owner.__name__}.{name}")
        value = globals()[name] = getattr(owner, name)
        return value


def __dir__() -> list[str]:
    """The module's names: what is loaded, every public name and every submodule, loaded or not."""
    return sorted(set(globals()) | set(__all__) | set(_SUBMODULES))

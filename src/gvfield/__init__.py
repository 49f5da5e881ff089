"""gvfield — guiding vector fields for following occluded paths.

An implementation, in general form, of Yao, Lin, Anderson and Cao, "Guiding Vector Fields for Following
Occluded Paths", IEEE Transactions on Automatic Control, 2022.
"""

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

__version__ = "0.1.0"

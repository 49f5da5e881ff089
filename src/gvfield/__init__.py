"""gvfield — guiding vector fields for following occluded paths.

An implementation, in general form, of Yao, Lin, Anderson and Cao, "Guiding Vector Fields for Following
Occluded Paths", IEEE Transactions on Automatic Control, 2022.
"""

from . import primitives as primitives
from .analysis import Equilibrium as Equilibrium
from .analysis import find_equilibria as find_equilibria
from .analysis import poincare_index as poincare_index
from .batch import BatchResult as BatchResult
from .batch import simulate_batch as simulate_batch
from .blending import Blending as Blending
from .blending import equal_level as equal_level
from .blending import zero_in as zero_in
from .blending import zero_in_derivative as zero_in_derivative
from .blending import zero_out as zero_out
from .composite import CompositeField as CompositeField
from .composite import Region as Region
from .composite import Regions as Regions
from .conditions import Report as Report
from .conditions import check as check
from .controller import Controller as Controller
from .cross import cross as cross
from .curve import CurvePath as CurvePath
from .errors import EvaluationError as EvaluationError
from .errors import ExpressionError as ExpressionError
from .errors import GvfieldError as GvfieldError
from .errors import ParameterError as ParameterError
from .errors import ScenarioError as ScenarioError
from .errors import SingularPointError as SingularPointError
from .experiment import run_scenario as run_scenario
from .expr import parse as parse
from .fields import GuidingField as GuidingField
from .hybrid import Guard as Guard
from .hybrid import HybridField as HybridField
from .hybrid import Mode as Mode
from .implicit import Implicit as Implicit
from .implicit import ImplicitFunction as ImplicitFunction
from .levelset import LevelCurve as LevelCurve
from .levelset import curve_intersections as curve_intersections
from .levelset import trace_level as trace_level
from .metrics import Metrics as Metrics
from .moving import MovingReactiveField as MovingReactiveField
from .obstacle import Obstacle as Obstacle
from .primitives import cassini as cassini
from .primitives import circle as circle
from .primitives import cylinder as cylinder
from .primitives import ellipse as ellipse
from .primitives import ellipsoid as ellipsoid
from .primitives import lift as lift
from .primitives import line as line
from .primitives import plane as plane
from .primitives import rotation_matrix as rotation_matrix
from .primitives import sinusoid as sinusoid
from .primitives import sphere as sphere
from .primitives import superellipse as superellipse
from .rbf import RBFImplicit as RBFImplicit
from .robots import Dubins3D as Dubins3D
from .robots import SingleIntegrator as SingleIntegrator
from .robots import Unicycle as Unicycle
from .scenario import Scenario as Scenario
from .scenario import builtin_scenario as builtin_scenario
from .scenario import dump_scenario as dump_scenario
from .scenario import load_scenario as load_scenario
from .simulate import Event as Event
from .simulate import Trajectory as Trajectory
from .simulate import simulate as simulate
from .spacecurve import SpaceCurve as SpaceCurve
from .spacecurve import trace_curve as trace_curve
from .surfaces import TangentZeros as TangentZeros
from .surfaces import tangent_zeros as tangent_zeros
from .switching import ObstacleSwitching as ObstacleSwitching
from .switching import SwitchingField as SwitchingField

__version__ = "0.1.0"

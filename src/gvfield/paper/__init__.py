"""The paper: its four simulations as model objects, its figures, and the built-in demonstration.

Imports :mod:`gvfield.scenario` and below.
"""

from .simulations import JOINT_SPACE_START as JOINT_SPACE_START
from .simulations import SIMULATION1_STARTS as SIMULATION1_STARTS
from .simulations import SIMULATION2_STARTS as SIMULATION2_STARTS
from .simulations import SIMULATION3_SNAPSHOTS as SIMULATION3_SNAPSHOTS
from .simulations import SIMULATION3_START as SIMULATION3_START
from .simulations import SIMULATION4_CAR_START as SIMULATION4_CAR_START
from .simulations import SIMULATION4_POINTS as SIMULATION4_POINTS
from .simulations import SIMULATION4_ROUNDED_WEIGHTS as SIMULATION4_ROUNDED_WEIGHTS
from .simulations import SIMULATION4_START as SIMULATION4_START
from .simulations import joint_space as joint_space
from .simulations import simulation1 as simulation1
from .simulations import simulation2 as simulation2
from .simulations import simulation2_switching as simulation2_switching
from .simulations import simulation3 as simulation3
from .simulations import simulation4 as simulation4
from .simulations import simulation4_path as simulation4_path

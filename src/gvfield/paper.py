"""The paper's scenarios, built from the library's objects (parameters: the paper and the published code).

Where the paper leaves a number open, the value of the authors' published MATLAB code is used
(see ``docs/paper.md``).
"""

from __future__ import annotations

import math

from .composite import CompositeField
from .obstacle import Obstacle
from .primitives import cassini, circle, ellipse

__all__ = ["SIMULATION1_STARTS", "simulation1"]

#: The eight initial positions of Simulation I.
SIMULATION1_STARTS = (
    (1.0, -1.0),
    (2.0, 2.0),
    (-1.0, 1.0),
    (-3.0, 1.5),
    (-3.0, -2.0),
    (0.35, -2.0),
    (0.5, 0.5),
    (-0.4, -0.8),
)


def simulation1(normalized: bool = True) -> CompositeField:
    """Simulation I: the circle R = 2 and five reactive boundaries (six obstacles).

    Two ellipses with semi-axes 1 and 0.5 at (0, −2) and at (2, 0) (the latter rotated by π/4), two
    ellipses with semi-axes 0.5 (x) and 1 (y) at (−2.6, 0) and (−1.4, 0) forming a narrow passage, and
    the Cassini oval ((x−0.9)² + (y−2)²)((x+0.9)² + (y−2)²) − 0.9 around two obstacles;
    c = −0.72, −0.72, −0.2, −0.2, −0.23; k_p = k_r = 1; l₁ = l₂ = 0.1.
    """
    boundaries = [
        (ellipse((0.0, -2.0), (1.0, 0.5)), -0.72),
        (ellipse((2.0, 0.0), (1.0, 0.5), angle=math.pi / 4), -0.72),
        (ellipse((-2.6, 0.0), (0.5, 1.0)), -0.2),
        (ellipse((-1.4, 0.0), (0.5, 1.0)), -0.2),
        (cassini((0.9, 2.0), (-0.9, 2.0), 0.9), -0.23),
    ]
    obstacles = [Obstacle(phi, c=c, k=1.0) for phi, c in boundaries]
    return CompositeField(circle((0.0, 0.0), 2.0), obstacles, k=1.0, l1=0.1, l2=0.1, normalized=normalized)

"""The paper's scenarios, built from the library's objects (parameters: the paper and the published code).

Where the paper leaves a number open, the value of the authors' published MATLAB code is used
(see ``docs/paper.md``).
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from ..model.composite import CompositeField
from ..model.curve_path import CurvePath
from ..model.implicit import Implicit
from ..model.obstacle import Obstacle
from ..model.primitives import cassini, circle, ellipse, ellipsoid, sinusoid, sphere
from ..switching.field import SwitchingField

__all__ = [
    "JOINT_SPACE_START",
    "SIMULATION1_STARTS",
    "SIMULATION2_STARTS",
    "SIMULATION3_SNAPSHOTS",
    "SIMULATION3_START",
    "SIMULATION4_CAR_START",
    "SIMULATION4_POINTS",
    "SIMULATION4_ROUNDED_WEIGHTS",
    "SIMULATION4_START",
    "joint_space",
    "simulation1",
    "simulation2",
    "simulation2_switching",
    "simulation3",
    "simulation4",
    "simulation4_path",
]

#: Simulation III's start: (x, y) for the single integrator, (x, y, θ) for the unicycle.
SIMULATION3_START = (0.8, -0.6, 0.0)
#: The times of the paper's Simulation III snapshots.
SIMULATION3_SNAPSHOTS = (0.0, 4.47, 5.67, 6.57, 7.82, 10.32)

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


#: The three initial positions of Simulation II (published code).
SIMULATION2_STARTS = ((2.0, 0.0), (-1.4, 1.0), (-2.8, -4.0))


def simulation2() -> CompositeField:
    """Simulation II's composite field: the ellipse x²/9 + y² − 1 and the "curved square" obstacle.

    Reactive boundary 2x⁴ + 2(y+1)⁴ − 3x²(y+1)² − 2 = 0, c = −1.5, k_p = 1, k_r = 0.4, l₁ = l₂ = 0.1.
    Its mixed area holds a stable equilibrium, so the composite field alone deadlocks; the switching
    field (ε = 0.1, δ = 0.5, k_δ = 0.4 in the published code) escapes it.
    """
    square = Obstacle(Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"), c=-1.5, k=0.4)
    return CompositeField(Implicit("x**2/9 + y**2 - 1"), [square], k=1.0, l1=0.1, l2=0.1)


def simulation2_switching() -> SwitchingField:
    """Simulation II's switching field: ε = 0.1, δ = 0.5, k_δ = 0.4 and the unnormalized χ_Rδ of the
    published code (``normalized=False``; the default would follow the normalized composite)."""
    return SwitchingField(simulation2(), epsilon=0.1, delta=0.5, k_delta=0.4, normalized=False)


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


def simulation3(normalized: bool | None = None) -> CompositeField:
    """Simulation III: the path y − sin x and the ellipse (x + 5 − 0.5t)²/4 + y² − 1 moving along +x.

    c = −0.72, k_p = k_r = 1, l = 10 (the ϖ gain), l₁ = l₂ = 0.1. By default the fields are not normalized
    (eq. eqcompvf_original, as the paper's remark prescribes); the published run normalized both,
    ``normalized=True`` reproduces it. Unicycle: s = 1, k_θ = 3.
    """
    moving = Obstacle(Implicit("(x + 5 - 0.5*t)**2/4 + y**2 - 1"), c=-0.72, k=1.0, l=10.0)
    return CompositeField(sinusoid(), [moving], k=1.0, l1=0.1, l2=0.1, normalized=normalized)


#: Simulation IV's six sample points of the path, in the plane z = 0.
SIMULATION4_POINTS = ((1.5, 0.0), (1.5, 2.6), (-0.75, 1.3), (-3.0, 0.0), (-0.75, -1.3), (1.5, -2.6))
#: The paper's rounded RBF weights ω (used by the published code).
SIMULATION4_ROUNDED_WEIGHTS = (-0.048, 0.035, -0.048, 0.035, -0.048, 0.035)
#: Simulation IV's starts: (x, y, z) of the single integrator, (x, y, z, θ) of the 3D Dubins car.
SIMULATION4_START = (2.0, 1.0, 1.0)
SIMULATION4_CAR_START = (0.5, -1.0, 0.3, -math.pi / 2)


def simulation4_path(weights: str = "published", k_z: float = 2.0, k_rbf: float = 5.0) -> CurvePath:
    """Simulation IV's path: the intersection of φ₁ = z and the RBF surface φ₂ = 0 (a vertical cylinder).

    φ₂(q) = −1 + Σₖ ωₖ f(‖q − q⁽ᵏ⁾‖) with f(r) = r² ln(r + 1), the distance measured in the plane (x, y),
    through :data:`SIMULATION4_POINTS`. ``weights="published"`` uses the paper's rounded ω (as the
    authors' code does; φ₂ is so flat that the rounding moves the curve by up to 0.39 from the sample
    points: length 16.9 instead of 17.8), ``"exact"`` solves ω = G⁻¹1 (φ₂ = 0 at every sample point).

    Gains: the paper's text reads k₁ = 5 on φ₁ = z and k₂ = 2 on φ₂; the published code puts 5 on the
    RBF surface and 2 on z, which is the default here (``k_z``, ``k_rbf`` change them). The surfaces are
    ordered (z, φ₂) with γ = +1 as in eq. eq3dpvf, so the tangent is ∇z × ∇φ₂ = (−∂φ₂/∂y, ∂φ₂/∂x, 0):
    φ₂ is positive inside the curve, so the path is travelled clockwise seen from +z.
    """
    if weights not in ("published", "exact"):
        raise ParameterError("weights", "'published' or 'exact'", weights)
    omega = SIMULATION4_ROUNDED_WEIGHTS if weights == "published" else None
    rbf = Implicit.rbf(SIMULATION4_POINTS, dim=3, coordinates=(0, 1), weights=omega)
    return CurvePath([Implicit("z"), rbf], k=(k_z, k_rbf), direction=1)


def simulation4(weights: str = "published", k_z: float = 2.0, k_rbf: float = 5.0) -> CompositeField:
    """Simulation IV: the planar RBF path in ℝ³ (:func:`simulation4_path`) and a ball on it.

    Reactive surface (x + 2.8)² + y² + z² − 1 = 0 with v = (1, 0, 0) (eq. eq3drvf: the field goes around
    the ball in planes x = const), repulsive surface c = −0.72, k_r = 2, l₁ = l₂ = 0.1, normalized fields.
    Robots (published code): the single integrator from (2, 1, 1), the 3D Dubins car with s = 1, k_θ = 3
    from (0.5, −1, 0.3, −π/2); 30 s.
    """
    ball = Obstacle(sphere((-2.8, 0.0, 0.0), 1.0), c=-0.72, k=2.0, v=(1.0, 0.0, 0.0))
    return CompositeField(simulation4_path(weights, k_z, k_rbf), [ball], l1=0.1, l2=0.1)


#: The start of the joint-space example (q₁, q₂, q₃, q₄).
JOINT_SPACE_START = (1.2, -0.3, 0.2, 0.1)


def joint_space(direction: int = 1) -> CompositeField:
    """A 4-D example of the paper's contribution 4 (not one of its simulations): a path in joint space.

    The joints q = (q₁, q₂, q₃, q₄) of an arm follow the closed curve q₁² + q₂² = 1, q₃ = q₁/2,
    q₄ = 0.4 q₁q₂ (three hypersurfaces, gains 3), travelled counter-clockwise in the (q₁, q₂) plane. An
    ellipsoidal obstacle in joint space (a configuration to avoid: centre (0, 1, 0, 0), semi-axes 0.35,
    0.3, 0.3, 0.3, c = −0.5, k_r = 1) sits on it. The bypass vectors v₁ = (−0.5, 0, 1, 0) and
    v₂ = (−0.4, 0, 0, 1) span the complement of the plane of the path's tangent (1, 0, 0.5, 0.4) at the
    obstacle and the radial direction (0, 1, 0, 0), so χ_R = γ⊗(∇φ, v₁, v₂) − k_rφ∇φ goes around the
    obstacle in that plane, as a planar reactive field would (γ = ``direction`` picks the side).
    """
    path = CurvePath(["x1**2 + x2**2 - 1", "x3 - 0.5*x1", "x4 - 0.4*x1*x2"], k=3.0)
    bypass = [(-0.5, 0.0, 1.0, 0.0), (-0.4, 0.0, 0.0, 1.0)]
    avoid = ellipsoid((0.0, 1.0, 0.0, 0.0), (0.35, 0.3, 0.3, 0.3))
    return CompositeField(
        path, [Obstacle(avoid, c=-0.5, k=1.0, v=bypass, direction=direction)], l1=0.1, l2=0.1
    )

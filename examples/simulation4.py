"""Simulation IV of the paper: a planar path in ℝ³ occluded by a ball, a single integrator and a 3D car.

The path is the intersection of φ₁ = z and an RBF surface φ₂ = 0 through six sample points (the
paper's rounded weights ω, as in the published code); the ball (x + 2.8)² + y² + z² − 1 = 0 is
bypassed in planes x = const (v = (1, 0, 0)). The single integrator starts at (2, 1, 1), the 3D Dubins
car (s = 1, k_θ = 3) at (0.5, −1, 0.3, −π/2); 30 s each. Writes ``simulation4.png``.
Run: ``.venv/bin/python examples/simulation4.py``.
"""

import math

import matplotlib

matplotlib.use("Agg")

import gvfield as gv
from gvfield.paper.figures import simulation4_figure

points = [(1.5, 0.0), (1.5, 2.6), (-0.75, 1.3), (-3.0, 0.0), (-0.75, -1.3), (1.5, -2.6)]
weights = [-0.048, 0.035, -0.048, 0.035, -0.048, 0.035]
rbf = gv.Implicit.rbf(points, dim=3, coordinates=(0, 1), weights=weights)  # distances in the plane (x, y)
path = gv.CurvePath([gv.Implicit("z"), rbf], k=(2.0, 5.0))  # gains of the published code
ball = gv.Obstacle(gv.sphere((-2.8, 0.0, 0.0), 1.0), c=-0.72, k=2.0, v=(1.0, 0.0, 0.0))
field = gv.CompositeField(path, [ball], l1=0.1, l2=0.1)

point = gv.simulate(field, (2.0, 1.0, 1.0), 30.0)
car = gv.simulate(field, (0.5, -1.0, 0.3, -math.pi / 2), 30.0, robot=gv.Dubins3D(speed=1.0, k_theta=3.0))
for name, trajectory in (("single integrator", point), ("3D Dubins car", car)):
    m = trajectory.metrics
    print(f"{name}: {trajectory.status}, min clearance φ − c {m.min_clearance[0]:+.3f}, "
          f"entered the repulsive sphere: {m.entered_repulsive}, "
          f"final path error ‖(φ₁, φ₂)‖ {m.final_path_error:.1e}")  # fmt: skip
simulation4_figure(field, point, car).savefig("simulation4.png", dpi=130, bbox_inches="tight")
print("wrote simulation4.png")

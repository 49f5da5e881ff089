"""A path in the joint space of a 4-joint arm, with a configuration to avoid (the paper's contribution 4).

The path is the intersection of three hypersurfaces in ℝ⁴ and the obstacle an ellipsoid in joint space;
the single integrator q̇ = χ_c(q) is the joint-velocity command of a kinematically controlled arm.
Run: ``.venv/bin/python examples/joint_space.py``.
"""

from __future__ import annotations

import numpy as np

from gvfield import simulate
from gvfield.paper import JOINT_SPACE_START, joint_space


def main() -> None:
    field = joint_space()
    run = simulate(field, JOINT_SPACE_START, 40.0)
    avoid = field.obstacles[0]
    phi = avoid.reactive.value(run.states)
    loops = np.ptp(np.unwrap(np.arctan2(run.states[:, 1], run.states[:, 0]))) / (2 * np.pi)
    far = (run.states[:, 1] <= -0.5) & (run.t >= 20.0)  # the side of the path away from the obstacle
    print(f"status: {run.status}; {loops:.1f} loops along the path in 40 s")
    print(f"closest approach: φ = {phi.min():.3f} (repulsive surface at c = {avoid.c})")
    print(f"path error after 20 s, across from the obstacle: {field.path_error(run.states[far]).max():.2e}")


if __name__ == "__main__":
    main()

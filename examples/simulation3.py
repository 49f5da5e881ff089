"""Simulation III of the paper: a moving obstacle, a single integrator and a unicycle.

The single integrator follows the unnormalized composite field (eq. eqcompvf_original); the unicycle
(s = 1, k_θ = 3) the normalized one, as in the published run (a constant-speed robot cannot pass through
the zeros of the unnormalized field). Writes ``simulation3.png``.
Run: ``.venv/bin/python examples/simulation3.py``.
"""

import matplotlib

matplotlib.use("Agg")

import gvfield as gv
from gvfield.paper import SIMULATION3_START, simulation3
from gvfield.paper.figures import snapshots_figure

point = gv.simulate(simulation3(), SIMULATION3_START[:2], 50.0)
car = gv.simulate(simulation3(normalized=True), SIMULATION3_START, 50.0, robot=gv.Unicycle(1.0, 3.0))
for name, trajectory in (("single integrator", point), ("unicycle", car)):
    m = trajectory.metrics
    print(f"{name}: {trajectory.status}, min clearance {m.min_clearance[0]:+.3f}, "
          f"{m.time_in_reactive[0]:.2f} s in the reactive area, "
          f"final path error {m.final_path_error:.1e}")  # fmt: skip
snapshots_figure(simulation3(), point, car).savefig("simulation3.png", dpi=130, bbox_inches="tight")
print("wrote simulation3.png")

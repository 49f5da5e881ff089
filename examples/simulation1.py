"""Simulation I of the paper: a circular path occluded by six obstacles (five reactive boundaries).

Eight single-integrator trajectories of the composite field over 100 s; prints each outcome and writes
``simulation1.png`` next to the working directory. Run: ``.venv/bin/python examples/simulation1.py``.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import gvfield as gv
from gvfield.paper import SIMULATION1_STARTS, simulation1
from gvfield.plot.boundaries import plot_boundaries
from gvfield.plot.fields import plot_field
from gvfield.plot.trajectories import plot_trajectory

field = simulation1()
view = ((-4, 4), (-4, 4))  # bounds: rows (low, high) of x and y
fig, ax = plt.subplots(figsize=(7, 7))
plot_field(field, view, density=25, ax=ax)
plot_boundaries(field, view, ax=ax)
for start in SIMULATION1_STARTS:
    trajectory = gv.simulate(field, start, 100.0)
    plot_trajectory(trajectory, ax=ax, color="tab:purple")
    clearance = min(trajectory.metrics.min_clearance)
    print(f"{start}: {trajectory.status}, min clearance {clearance:+.3f}, {trajectory.message}")
fig.savefig("simulation1.png", dpi=130, bbox_inches="tight")
print("wrote simulation1.png")

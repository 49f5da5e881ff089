"""Simulation II of the paper: the composite field deadlocks, the switching field escapes.

Prints the equilibria on the set E, the switching construction and both outcomes from (2, 0); writes
``simulation2.png``. Run: ``.venv/bin/python examples/simulation2.py``.
"""

import matplotlib

matplotlib.use("Agg")

import gvfield as gv
from gvfield.paper import simulation2, simulation2_switching
from gvfield.paper.figures import switching_figure

composite, switching = simulation2(), simulation2_switching()
info = switching.switching[0]
for equilibrium in info.equilibria:
    print(f"equilibrium on E at {equilibrium.point.round(5).tolist()}: {equilibrium.kind}")
print(f"switching: {info.reason}; exit points {info.exits.round(4).tolist()}, eps_o = {info.eps_o:.4f}")
stuck = gv.simulate(composite, (2.0, 0.0), 50.0)
escape = gv.simulate(switching, (2.0, 0.0), 50.0)
print(f"composite field: {stuck.status} — {stuck.message}")
m = escape.metrics
print(f"switching field: {escape.status}, {m.switches} switches, min dwell {m.min_dwell_time:.3f} s, "
      f"min clearance {m.min_clearance[0]:+.3f}, final path error {m.final_path_error:.1e}")  # fmt: skip
switching_figure(switching, stuck, escape).savefig("simulation2.png", dpi=130, bbox_inches="tight")
print("wrote simulation2.png")

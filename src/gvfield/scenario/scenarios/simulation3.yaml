# The paper's Simulation III (gvfield.paper.simulation3): an obstacle moving along +x across the path
# y = sin x. Reference: docs/scenarios.md.
name: Simulation III — a moving obstacle
description: >-
  The sinusoid y = sin x and the ellipse (x + 5 − 0.5t)²/4 + y² = 1 moving at 0.5 along +x. The
  reactive field carries the term ϖ with the gain l = 10; the fields are not normalized (eq.
  eqcompvf_original, as the paper's remark prescribes for moving obstacles). A single integrator
  from (0.8, −0.6), 50 s. (The same obstacle as a primitive with a velocity:
  reactive: {ellipse: {center: [-5, 0], axes: [2, 1]}}, velocity: [0.5, 0].)
dimension: 2
path: {sinusoid: {amplitude: 1, frequency: 1, phase: 0, offset: 0}, k: 1.0, direction: 1}
obstacles:
  - reactive: "(x + 5 - 0.5*t)**2/4 + y**2 - 1"
    c: -0.72
    k: 1.0
    moving: {l: 10}
blending: {l1: 0.1, l2: 0.1}
field: {normalized: false}
robot: {model: single_integrator}
initial: [[0.8, -0.6]]
t_final: 50

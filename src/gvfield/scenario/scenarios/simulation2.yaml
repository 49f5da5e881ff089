# The paper's Simulation II (gvfield.paper.simulation2_switching): the composite field deadlocks at a
# stable equilibrium on the set E; the switching field escapes it. Reference: docs/scenarios.md.
name: Simulation II — switching to escape deadlock
description: >-
  The ellipse x²/9 + y² = 1 and a "curved square" obstacle whose mixed area holds a stable
  equilibrium of the composite field. The switching field (ε = 0.1, δ = 0.5, k_δ = 0.4, as in the
  published code) drives the robot out along 𝓡_δ and back to the path. 50 s from three starts.
dimension: 2
path: {phi: "x**2/9 + y**2 - 1", k: 1.0, direction: 1}
obstacles:
  - reactive: "2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2"
    c: -1.5
    k: 0.4
    direction: 1
blending: {l1: 0.1, l2: 0.1}
field: {normalized: true}
switching: {epsilon: 0.1, delta: 0.5, k: 0.4, normalized: false}  # the published code's unnormalized χ_Rδ
robot: {model: single_integrator}
initial: [[2, 0], [-1.4, 1], [-2.8, -4]]
t_final: 50

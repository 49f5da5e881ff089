# The paper's Simulation IV (gvfield.paper.simulation4): a planar RBF path in 3D occluded by a ball.
# Reference: docs/scenarios.md.
name: Simulation IV — an RBF path in 3D and a ball
description: >-
  The path is the intersection of φ₁ = z and the RBF surface φ₂ = −1 + Σ ωₖ f(‖q − q⁽ᵏ⁾‖),
  f(r) = r² ln(r + 1), through six points of the plane z = 0 (distances in x, y: a vertical
  cylinder), with the paper's rounded weights ω and the published code's gains (2 on z, 5 on φ₂). The
  ball (x + 2.8)² + y² + z² = 1 is bypassed in planes x = const (v = e_x). A single integrator from
  (2, 1, 1), 30 s; for the 3D Dubins car write robot: {model: dubins3d, speed: 1, k_theta: 3} and
  initial: [[0.5, -1, 0.3, -1.5707963267948966]].
dimension: 3
path:
  surfaces:
    - "z"
    - rbf:
        points: [[1.5, 0], [1.5, 2.6], [-0.75, 1.3], [-3, 0], [-0.75, -1.3], [1.5, -2.6]]
        kernel: "r**2*log(r+1)"
        coordinates: [0, 1]
        weights: [-0.048, 0.035, -0.048, 0.035, -0.048, 0.035]
  k: [2, 5]
  direction: 1
obstacles:
  - reactive: {sphere: {center: [-2.8, 0, 0], radius: 1}}
    c: -0.72
    k: 2.0
    v: [1, 0, 0]
blending: {l1: 0.1, l2: 0.1}
field: {normalized: true}
robot: {model: single_integrator}
initial: [[2, 1, 1]]
t_final: 30

# The paper's Simulation I (gvfield.paper.simulation1): a circular path occluded by six obstacles.
# Reference of the format: docs/scenarios.md.
name: Simulation I — a circle occluded by six obstacles
description: >-
  The circle of radius 2 and five reactive boundaries: two ellipses on the path, two narrow ellipses
  forming a passage, and a Cassini oval around two obstacles. Eight single-integrator trajectories of
  the normalized composite field, 100 s each.
dimension: 2
path: {circle: {center: [0, 0], radius: 2}, k: 1.0, direction: 1}
obstacles:
  - reactive: {ellipse: {center: [0, -2], axes: [1, 0.5]}}
    c: -0.72
    k: 1.0
  - reactive: {ellipse: {center: [2, 0], axes: [1, 0.5], angle: 0.7853981633974483}}  # β = π/4
    c: -0.72
    k: 1.0
  - reactive: {ellipse: {center: [-2.6, 0], axes: [0.5, 1]}}
    c: -0.2
    k: 1.0
  - reactive: {ellipse: {center: [-1.4, 0], axes: [0.5, 1]}}
    c: -0.2
    k: 1.0
  - reactive: {cassini: {focus1: [0.9, 2], focus2: [-0.9, 2], constant: 0.9}}
    c: -0.23
    k: 1.0
blending: {l1: 0.1, l2: 0.1}
field: {normalized: true}
robot: {model: single_integrator}
initial: [[1, -1], [2, 2], [-1, 1], [-3, 1.5], [-3, -2], [0.35, -2], [0.5, 0.5], [-0.4, -0.8]]
t_final: 100

"""Geometry of the model's sets and fields: search boxes, seed grids and Newton's method (``points``);
predictor–corrector continuation (``continuation``, the NumPy reference; ``compiled_tracing`` and
``compiled_tracing_distance``, the same in numba); planar level curves (``level_curves``), zeros along
traced curves (``curve_zeros``), path curves in ℝⁿ (``space_curves``), ray samples of level surfaces
(``level_surfaces``); tangent zeros of reactive fields (``tangent_zeros``); the equilibria of a field
(``equilibria``) and Poincaré indices (``poincare``), for every system the simulator takes (``systems``);
level lines on a grid for the figures (``contours``).

Imports :mod:`gvfield.model` and :mod:`gvfield.kernels`.
"""

"""Geometry of the model's sets and fields: predictor–corrector continuation, planar level curves, path
curves in ℝⁿ, tangent zeros of reactive fields, and the equilibria and Poincaré indices of a field.

Imports :mod:`gvfield.model` and :mod:`gvfield.kernels`.
"""

"""The model: formulas (the whitelist parser), implicit functions with exact derivatives, primitives, RBF
interpolants, obstacles, the guiding, reactive, moving and composite fields, the blending functions and
the hybrid-field protocol (modes and guards).

Imports :mod:`gvfield.kernels` only (for the compiled evaluation).
"""

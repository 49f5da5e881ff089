"""The hybrid switching field of the paper (eq. eqswitch): the bands E^ε, 𝓡_δ, the exit sets J_int^o and
their ε_o balls, the guards; the planar set-up on traced curves and the ℝⁿ set-up on sampled surfaces.

Imports :mod:`gvfield.geometry` and below.
"""

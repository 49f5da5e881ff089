"""The hybrid switching field of the paper (eq. eqswitch): the field and its modes (``field``), the
construction per obstacle — the bands E^ε, 𝓡_δ, the exit sets J_int^o and their ε_o balls — with one
entry point (``setup``) on the plane's traced curves (``planar``) or ℝⁿ's sampled surfaces
(``spatial``), and the automaton's guards (``guards``).

Imports :mod:`gvfield.geometry` and below.
"""

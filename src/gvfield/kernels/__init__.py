"""Compiled kernels: code generation from the sympy model, the numba kernel library, generated point
functions and loops, compiled fields and the on-disk cache.

The lowest layer: it imports nothing of gvfield but :mod:`gvfield.errors` and :mod:`gvfield.validation`;
the model objects hand it their structure (duck-typed) and get compiled functions back.
"""

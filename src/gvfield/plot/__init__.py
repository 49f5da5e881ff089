"""Presentation: planar and 3D figures, whole figures and GIF animations. The only subpackage that
imports matplotlib. Computation lives below; this package draws what it is given.

Imports :mod:`gvfield.switching`, :mod:`gvfield.geometry` and below.
"""

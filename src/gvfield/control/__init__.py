"""Deploying a field: :class:`Controller`, one state in and one command out per control tick, on the
compiled kernels.

Imports :mod:`gvfield.simulation` and below.
"""

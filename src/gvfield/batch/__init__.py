"""Simulating many robots at once: :func:`simulate_batch` and its generated, compiled RK4 loops for
composite fields, switching fields, baselines, single integrators and cars.

Imports :mod:`gvfield.simulation` and below.
"""

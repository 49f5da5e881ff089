"""Simulating many robots at once: :func:`simulate_batch` and its generated, compiled loops (fixed-step RK4
or adaptive DOP853) for composite fields, switching fields, baselines, single integrators and cars.

Imports :mod:`gvfield.simulation` and below.
"""

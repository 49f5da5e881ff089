"""Simulating one robot: robot models and their control laws, the DOP853 stepper with located events,
:func:`simulate` and its :class:`Trajectory`, per-trajectory metrics.

Imports :mod:`gvfield.switching`, :mod:`gvfield.baselines` and below.
"""

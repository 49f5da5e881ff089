"""Simulating one robot: robot models and their control laws, DOP853 with located events — compiled
(``dop853*``, the generated callbacks ``*_callbacks``, ``compiled_segment``) and the Python stepper, the
reference (``stepper``) — :func:`simulate` and its :class:`Trajectory`, per-trajectory metrics.

Imports :mod:`gvfield.switching`, :mod:`gvfield.baselines` and below.
"""

"""Numerical verification of the paper's assumptions and theorem conditions: the report types, the
assumption checks, Theorems 1 and 2 and the Lemma's index bookkeeping, and :func:`check`.

Imports :mod:`gvfield.batch`, :mod:`gvfield.simulation` and below.
"""

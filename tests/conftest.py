"""Shared test settings: hypothesis profiles (``ci`` by default; ``HYPOTHESIS_PROFILE=thorough``, or
``nightly`` for the fuzz suites' few thousand examples a test)."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")  # no screen: figures are checked by their data

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("thorough", max_examples=500, deadline=None)
settings.register_profile(
    "nightly", max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

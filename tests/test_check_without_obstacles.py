"""`check` of a field without obstacles (issue 15, item 1): it used to fail on every such scenario,
blaming an internal parameter (``bounds: must be given …``). The box it searches is now the path's
own (around a closed path) or the starts' (an open path)."""

from __future__ import annotations

import numpy as np
import pytest

import gvfield as gv


def test_a_closed_path_alone_is_checked_around_itself() -> None:
    report = gv.check(gv.CompositeField(gv.circle((1.0, -1.0), 2.0), []), x0=[[1.0, 1.0]], t_final=5.0)
    assert report.verdict == "composite field suffices"
    (singular,) = report.equilibria
    assert np.allclose(singular["point"], [1.0, -1.0], atol=1e-9)  # the circle's centre: χ_P's zero


@pytest.mark.parametrize("formula", ["y - 0.5*x", "y - sin(x)", "x**2 - y - 3"])
def test_an_open_path_alone_is_checked_around_the_starts(formula: str) -> None:
    report = gv.check(gv.CompositeField(gv.Implicit(formula), []), x0=[[1.0, 1.0]])
    assert report.verdict == "composite field suffices", report
    assert all(c.verdict == "holds" for c in report.checks)


def test_an_open_path_with_a_critical_point_is_found() -> None:
    report = gv.check(gv.CompositeField(gv.Implicit("x*y - 1"), []), x0=[[2.0, 2.0]])
    assert any(np.allclose(e["point"], 0.0, atol=1e-9) for e in report.equilibria)  # ∇φ = 0 at the origin

"""``backend="auto"``: the NumPy reference until the background compilation is ready, then the kernels."""

from __future__ import annotations

import gc
import threading
import warnings

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from gvfield import CompositeField, ParameterError
from gvfield.kernels import background
from gvfield.paper import simulation1

POINTS = np.random.default_rng(3).uniform(-4.0, 4.0, size=(40, 2))


def _fresh() -> CompositeField:
    """A new field object of Simulation I's structure (the kernels are compiled once, by the suite)."""
    paper = simulation1()
    return CompositeField(paper.path, paper.obstacles, k=paper.k, l1=paper.l1, l2=paper.l2)


def _gated(field: CompositeField, error: Exception | None = None) -> threading.Event:
    """Hold the field's background compilations until the returned event is set (then raise ``error``)."""
    gate, warm = threading.Event(), field._warm

    def held(mode: str) -> None:
        assert gate.wait(120.0)
        if error is not None:
            raise error
        warm(mode)

    object.__setattr__(field, "_warm", held)
    return gate


def test_auto_is_the_reference_until_the_kernels_are_ready_then_the_kernels() -> None:
    field = _fresh()
    gate = _gated(field)
    assert background.task(field, "field") is None
    first = field(POINTS, backend="auto", on_singular="nan")
    assert_array_equal(first, field(POINTS, backend="numpy", on_singular="nan"))
    assert background.task(field, "jacobian") is None  # each mode on its own
    gate.set()
    background.task(field, "field").result(timeout=120.0)
    later = field(POINTS, backend="auto", on_singular="nan")
    assert_array_equal(later, field(POINTS, backend="compiled", on_singular="nan"))
    np.testing.assert_allclose(later, first, rtol=0.0, atol=1e-12)
    jac = field.jacobian(POINTS, backend="auto", on_singular="nan")  # its own compilation: the reference
    assert_array_equal(jac, field.jacobian(POINTS, backend="numpy", on_singular="nan"))
    background.task(field, "jacobian").result(timeout=120.0)
    assert_array_equal(
        field.jacobian(POINTS, backend="auto", on_singular="nan"),
        field.jacobian(POINTS, backend="compiled", on_singular="nan"),
    )


def test_a_failed_background_compilation_warns_once_and_stays_on_the_reference() -> None:
    field = _fresh()
    gate = _gated(field, RuntimeError("no compiler today"))
    field(POINTS, backend="auto", on_singular="nan")
    gate.set()
    with pytest.raises(RuntimeError):
        background.task(field, "field").result(timeout=120.0)
    with pytest.warns(
        RuntimeWarning, match=r"background compilation failed \(RuntimeError: no compiler today\)"
    ):
        values = field(POINTS, backend="auto", on_singular="nan")
    assert_array_equal(values, field(POINTS, backend="numpy", on_singular="nan"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # reported once
        field(POINTS, backend="auto", on_singular="nan")


def test_auto_at_a_bad_point_is_the_reference_s_error_and_bad_backends_are_named() -> None:
    field = _fresh()
    gate = _gated(field)  # held: the reference answers
    with pytest.raises(ParameterError, match="points: must be finite"):
        field([[np.nan, 0.0]], backend="auto")
    with pytest.raises(ParameterError, match=r"^backend: must be one of 'compiled', 'numpy', 'auto'"):
        field(POINTS, backend="fast")
    gate.set()
    background.task(field, "field").result(timeout=120.0)


def test_the_task_is_dropped_with_its_field() -> None:
    field = _fresh()
    key = (id(field), "field")
    field(POINTS, backend="auto", on_singular="nan")
    background.task(field, "field").result(timeout=300.0)
    del field
    gc.collect()
    assert key not in background._TASKS

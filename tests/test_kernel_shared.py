"""The shared generated modules (gvfield.kernels.shared): one compiled copy of each library function and
kernel part for every structure that calls it, imported by name, never specialized on literal offsets."""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

import numpy as np
import pytest
from numba.core import types

from gvfield import CompositeField, Obstacle
from gvfield.kernels import cache, library, shared
from gvfield.model.primitives import circle, ellipse, line


def _kernels(field: CompositeField):
    """The field's kernel module, after one call of its point function (which calls the shared parts; the
    field's loop has them inlined)."""
    field.at([0.3, -1.7])
    return field.compiled.module


def test_the_generated_decorator_is_the_library_modules() -> None:
    # the library's functions are tested through gvfield.kernels.library: its _jit has the same options
    assert shared.JIT in inspect.getsource(library)


def test_a_module_imports_only_what_it_calls_and_the_imports_it_uses() -> None:
    body = "@_jit\ndef twice_bump(f):\n    return 2.0 * bump(f, -1.0, 1.0, 1.0)[0]\n"
    source = shared.module_source([body], [shared.library_module()])
    lib = shared.library_module().__name__
    assert f"from {lib} import bump\n" in source
    assert "_sign" not in source and "import math" not in source and "import numpy" not in source
    assert source.index("import numba") < source.index("_jit = numba.njit(") < source.index("def twice_bump")
    module = shared.linked_module(body, [shared.library_module()])
    s, _, _ = library.bump(-0.4, -1.0, 1.0, 1.0)
    assert module.twice_bump(-0.4) == 2.0 * s


@pytest.fixture
def empty_cache(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """An empty kernel cache, memo and set of generated modules (restored after): what is called compiles."""
    monkeypatch.setenv("GVFIELD_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(cache, "_MODULES", {})
    for generated in [key for key in sys.modules if key.startswith("gvfield_kernels.")]:
        monkeypatch.delitem(sys.modules, generated)


def test_structures_share_one_compiled_part_whatever_its_offsets(empty_cache: None) -> None:
    kind = ellipse((0.0, -2.0), (0.8, 0.4))
    one = CompositeField(circle((0.0, 0.0), 2.0), [Obstacle(kind, c=-0.6)])
    # another structure: another path (the obstacle's numbers sit elsewhere in p) and the kind twice
    two = CompositeField(
        line((1.0, 0.3), (1.0, 0.2)),
        [Obstacle(kind, c=-0.6), Obstacle(ellipse((1.0, 1.0), (0.5, 0.9)), c=-0.4)],
    )
    first, second = _kernels(one), _kernels(two)
    assert first is not second
    name = f"{kind.kernel_part().name}_g"
    part = getattr(first, name)
    assert getattr(second, name) is part  # one dispatcher, from the part's own module
    assert part.py_func.__module__ == shared.part_module(kind.kernel_part()).__name__
    assert part.py_func.__module__ in sys.modules and part.py_func.__module__ != first.__name__
    # called at three offsets (two structures, two obstacles): one non-literal signature, compiled once
    assert [sig[-1] for sig in part.signatures] == [types.int64]
    for field in (one, two):
        points = np.random.default_rng(3).uniform(-3.0, 3.0, size=(200, 2))
        np.testing.assert_allclose(field(points), field(points, backend="numpy"), rtol=1e-12, atol=1e-14)

"""Source-level inlining: the rewritten functions compute exactly what the calls computed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gvfield.kernels.inline import inline_calls
from gvfield.model.primitives import cassini, ellipse

SOURCE = """
def square_sum(a, b):
    '''A docstring does not stop inlining.'''
    s = a * a
    u = b * b
    return s + u, s - u


def branchy(a):
    if a > 0:
        return a
    return -a


def user(x, y):
    s = 10.0
    p, q = square_sum(x + 1, y)
    if p > 3:
        p, q = square_sum(q, s)
    r = branchy(x)
    return p, q, r, s
"""


def _run(source: str, name: str, *args):
    namespace: dict = {"math": math}
    exec(compile(source, "<test>", "exec"), namespace)  # test-only: our own generated source
    return namespace[name](*args)


def test_inlined_function_gives_the_same_results():
    rewritten = inline_calls(SOURCE, {"user"})
    for x, y in [(0.5, -2.0), (3.0, 1.0), (-1.0, 0.1)]:
        assert _run(rewritten, "user", x, y) == _run(SOURCE, "user", x, y)


def test_calls_are_replaced_but_branchy_functions_stay_calls():
    rewritten = inline_calls(SOURCE, {"user"})
    body = rewritten[rewritten.index("def user") :]
    assert "square_sum(" not in body  # inlined at both sites, including inside the if
    assert "branchy(x)" in body  # has branches: left as a call
    assert "_i1_s" in body and "_i2_s" in body  # locals renamed per call site, no clash with `s`


def test_kernel_part_functions_inline_exactly():
    parts = [
        ellipse((0.3, -1.0), (1.0, 0.5), angle=0.4).kernel_part(),
        cassini((1, 0), (-1, 0), 1.2).kernel_part(),
    ]
    for part in parts:
        call = f"f, g0, g1 = {part.name}_g(x0, x1, t, p, 0)"
        caller = f"def caller(x0, x1, t, p):\n    {call}\n    return f, g0, g1\n"
        source = "_jit = lambda f: f\n" + part.source + caller
        rewritten = inline_calls(source, {"caller"})
        assert f"{part.name}_g(" not in rewritten[rewritten.index("def caller") :]
        for point in np.random.default_rng(3).normal(size=(20, 2)):
            expected = _run(source, "caller", *point, 0.0, part.params)
            assert _run(rewritten, "caller", *point, 0.0, part.params) == pytest.approx(expected, rel=1e-15)

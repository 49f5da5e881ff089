"""The sources behind Simulation IV's faster compiled Jacobian (issue 14, row 7), checked without timing.

- The path's block of ``point_jacobian`` / ``point_derivatives`` has the shared straight-line functions
  inlined (:func:`gvfield.kernels.inline.inlined_lines`), the obstacles' blocks keep their calls.
- The RBF's ``_h`` is unrolled, and the limits at rₖ = 0 are substituted only where the closed forms do not
  already give them: the functions are run here in plain Python (no numba), at the centres and near them,
  against the NumPy reference.
"""

from __future__ import annotations

import ast
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from gvfield.kernels.compiler import kernel_source
from gvfield.kernels.inline import inlined_lines
from gvfield.model.implicit import Implicit
from gvfield.model.rbf_source import rbf_kernel_source
from gvfield.paper import simulation1, simulation4

DEFINITIONS = """
def pair(a, b):
    s = a * a
    u = b - s
    return s + u, s * u


def branchy(a):
    if a > 0:
        return a
    return -a
"""

POINTS = np.array([(1.5, 0.0), (1.5, 2.6), (-0.75, 1.3), (-3.0, 0.0), (-0.75, -1.3), (1.5, -2.6)])


def _python_functions(source: str) -> dict:
    """The generated functions as plain Python (``_jit`` the identity)."""
    namespace: dict = {"math": math, "_jit": lambda function: function}
    exec(compile(source, "<generated>", "exec"), namespace)  # test-only: our own generated source
    return namespace


def _block_result(lines: list[str], x: float, y: float) -> tuple:
    source = DEFINITIONS + "\n\ndef run(x, y):\n" + "".join(f"    {line}\n" for line in lines)
    return _python_functions(source + "    return p, q, r\n")["run"](x, y)


def test_inlined_lines_compute_what_the_calls_compute() -> None:
    lines = ["p, q = pair(x + 1.0, y)", "r = branchy(x)", "if p > 3.0:", "    p, q = pair(q, p)"]
    rewritten = inlined_lines(lines, DEFINITIONS)
    text = "\n".join(rewritten)
    assert "pair(" not in text and "branchy(x)" in text  # straight-line inlined, branches left as calls
    assert "_p1_s" in text and "_p2_s" in text  # locals renamed per call site, with the prefix
    for x, y in [(0.5, -2.0), (3.0, 1.0), (-1.0, 0.1), (2.5, 7.0)]:
        assert _block_result(rewritten, x, y) == _block_result(lines, x, y)


def _function_source(source: str, name: str) -> str:
    node = next(f for f in ast.parse(source).body if isinstance(f, ast.FunctionDef) and f.name == name)
    return ast.unparse(node)


def _path_block(function: str) -> str:
    return function[function.index("if ps > 0.0:") :]


@pytest.mark.parametrize("name", ["point_jacobian", "point_derivatives"])
def test_path_block_is_inlined_and_obstacles_keep_their_calls(name: str) -> None:
    spatial = _function_source(kernel_source(simulation4())[0], name)
    rbf = simulation4().path.surfaces[1].kernel_part().name
    path = _path_block(spatial)
    assert f"{rbf}_h(" not in spatial and "gvf_jac_3_2(" not in path and "normalize_jac_3(" not in path
    assert "math.log(" in path  # the RBF's terms are in the block
    assert spatial[: spatial.index("if ps > 0.0:")].count("gvf_jac_3_1(") == 1  # the ball's call stays
    planar = _function_source(kernel_source(simulation1())[0], name)
    head, path = planar[: planar.index("if ps > 0.0:")], _path_block(planar)
    assert head.count("gvf_jac_2_1(") == len(simulation1().obstacles) and "gvf_jac_2_1(" not in path


def _guards(source: str, function: str) -> int:
    """How many r = 0 limit substitutions a function has (selects ``... if r_k != 0.0 else`` on f, a, b and
    the loop's ``if r == 0.0`` branch), not counting the Hessian's guarded 1/rₖ."""
    text = _function_source(source, function)
    selects = sum(1 for line in text.splitlines() if "!= 0.0 else" in line and "inv" not in line)
    return selects + text.count("if r == 0.0")


@pytest.mark.parametrize(
    ("kernel", "guarded"),
    [
        ("r**2*log(r+1)", (False, False, False)),
        ("exp(-r**2)", (False, False, False)),
        ("cos(r)", (False, True, True)),  # f′(r)/r = −sin(r)/r is 0/0 at r = 0: _g and _h substitute a(0)
    ],
)
def test_limits_only_where_needed_and_values_at_the_centres(kernel: str, guarded: tuple[bool, ...]) -> None:
    rbf = Implicit.rbf(POINTS, kernel, dim=3, coordinates=(0, 1))
    params = rbf.kernel_part().params
    rng = np.random.default_rng(3)
    near = POINTS + rng.uniform(-1e-8, 1e-8, POINTS.shape)
    # plain Python raises on the 0/0 that the compiled code's selects discard: the exact centres only where
    # nothing is substituted (test_rbf's compiled tests cover the centres of the other kernels)
    xy = np.concatenate([near, rng.uniform(-4, 4, (6, 2))] + ([] if any(guarded) else [POINTS]))
    q = np.column_stack([xy, rng.uniform(-1, 1, len(xy))])
    upper = np.triu_indices(3)
    value, gradient, hessian = rbf.value(q), rbf.gradient(q), rbf.hessian(q)
    for count in (len(POINTS), None):  # unrolled, and the loop
        name, source = rbf_kernel_source(rbf.kernel_expr, 3, (0, 1), count)
        functions = _python_functions(source)
        for suffix, needed in zip(("_v", "_g", "_h"), guarded, strict=True):
            assert (_guards(source, name + suffix) > 0) == needed, (kernel, count, suffix)
        for j, point in enumerate(q):
            args = (*point, 0.0, params, 0)
            assert_allclose(functions[name + "_v"](*args), value[j], rtol=1e-12, atol=1e-14)
            expected = [value[j], *gradient[j], *hessian[j][upper]]
            assert_allclose(functions[name + "_h"](*args), expected, rtol=1e-12, atol=1e-12)

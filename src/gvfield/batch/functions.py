"""The structure's functions as first-class function arguments of the batch loops, and the loops compiled
once for every structure.

The batch loops (:mod:`gvfield.batch.loops`, ``switching``, ``cars``) live in generated modules that depend
on the dimension n and the kind of loop only. They call the structure's scalar functions — the field's
``point_field(x0, …, x{n-1}, t, p) -> (r0, …, r{n-1}, flags)``, ``point_derivatives`` (+ ∂χ/∂ξ row-major
and ∂χ/∂t), ``obstacle_values``, ``path_residual``, ``path_tangent``, ``perturbed``,
``perturbed_derivatives`` — through arguments of numba's ``FunctionType`` (:func:`function_types`): one
machine code serves every structure, which compiles only its own small functions. Each loop is compiled with
an explicit signature (:func:`compiled_loop`) under numba's compiler lock and its module's file lock, so it
is cached on disk and compiled once per installation across processes, as the compiled integrator
(:mod:`gvfield.simulation.dop853_core`). An indirect call costs some 5 ns; a field's point costs 25–200 ns.
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any

import numba
import numpy as np
from numba import types
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import Dispatcher

from ..kernels.first_class import FirstClass
from ..kernels.locks import module_lock

__all__ = [
    "FLOAT",
    "INT",
    "INT_MATRIX",
    "INT_VECTOR",
    "MASK",
    "MATRIX",
    "VECTOR",
    "compiled_loop",
    "first_class",
    "function_types",
    "writable",
]

FLOAT, INT = types.float64, types.int64
VECTOR = types.Array(types.float64, 1, "C")
MATRIX = types.Array(types.float64, 2, "C")
INT_VECTOR = types.Array(types.int64, 1, "C")
INT_MATRIX = types.Array(types.int64, 2, "C")
MASK = types.Array(types.boolean, 1, "C")


def function_types(n: int) -> dict[str, types.FunctionType]:
    """The numba types of the structure's functions in ℝⁿ, by name (x: the n scalars of a point).

    - ``point_field(x, t, p) -> (r0, …, r{n-1}, flags)``;
    - ``point_derivatives(x, t, p) -> (r…, J row-major (n²), ∂χ/∂t (n), flags)``;
    - ``obstacle_values(x, t, q, out) -> 0`` (φᵢ into ``out``), ``path_residual(x, t, q) -> ‖(φ₁, …)‖``,
      ``path_tangent(x, t, q, γ) -> (distance, τ̂0, …)``, and the three in one call after a step,
      ``step_values(x, t, q, γ, out) -> (path error, distance, τ̂0, …)`` (∞, 0, … inside an obstacle);
    - ``perturbed(j, x, t, q, sw) -> χ_Rδ`` and ``perturbed_derivatives(j, x, t, q, sw) -> (χ_Rδ, J)``.
    """
    x = (FLOAT,) * n
    point = (*x, FLOAT, VECTOR)
    mode = (INT, *x, FLOAT, VECTOR, MATRIX)
    signatures = {
        "point_field": types.Tuple((*x, INT))(*point),
        "point_derivatives": types.Tuple((FLOAT,) * (2 * n + n * n) + (INT,))(*point),
        "obstacle_values": INT(*point, VECTOR),
        "path_residual": FLOAT(*point),
        "path_tangent": types.Tuple((FLOAT,) * (n + 1))(*point, FLOAT),
        "step_values": types.Tuple((FLOAT,) * (n + 2))(*point, FLOAT, VECTOR),
        "perturbed": types.Tuple(x)(*mode),
        "perturbed_derivatives": types.Tuple((FLOAT,) * (n + n * n))(*mode),
    }
    return {name: types.FunctionType(signature) for name, signature in signatures.items()}


_FIRST_CLASS: dict[tuple[Dispatcher, str], FirstClass] = {}


def first_class(function: Dispatcher, name: str, n: int) -> FirstClass:
    """``function`` (a structure's numba function) as the first-class function ``name`` of
    :func:`function_types` ``(n)``, memoized per process."""
    key = (function, f"{name}/{n}")
    found = _FIRST_CLASS.get(key)
    if found is None:
        found = _FIRST_CLASS[key] = FirstClass(function, function_types(n)[name])
    return found


_LOOPS: dict[tuple[str, str], Dispatcher] = {}


def compiled_loop(module: ModuleType, name: str, signature: tuple) -> Dispatcher:
    """The plain Python function ``name`` of the generated loop module ``module``, compiled for
    ``signature`` (or loaded from numba's cache beside the module's file) with ``nogil`` (the batch runs
    chunks of starts on threads), under numba's compiler lock and the module's file lock (the order of
    :mod:`gvfield.kernels.locks`): processes that need it at once compile it once. Memoized per process."""
    key = (module.__name__, name)
    if key not in _LOOPS:
        lock = module_lock(Path(module.__file__).with_suffix(".lock"))
        with global_compiler_lock, lock:
            jit = numba.njit(signature, cache=True, error_model="numpy", nogil=True)
            _LOOPS[key] = jit(getattr(module, name))
    return _LOOPS[key]


def writable(array: Any, dtype: Any = float) -> np.ndarray:
    """``array`` as a C-contiguous, writable array of ``dtype`` (a copy only if needed): the loops' explicit
    signatures take no other layout and no read-only arrays."""
    return np.require(array, dtype=dtype, requirements=("C", "W"))

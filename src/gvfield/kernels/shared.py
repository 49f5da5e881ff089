"""Generated modules shared by every structure that needs them, and the import lines that link them.

A structure's kernel module (:mod:`gvfield.kernels.compiler`, :mod:`gvfield.baselines.kernels`, the batch
loops of :mod:`gvfield.batch`) no longer carries copies of the code it calls. It imports it from *shared*
generated modules, each compiled once per kernel cache and reused by every structure:

- the kernel library (:func:`library_module`: ``bump``, ``_sign``), and the baselines' exact QP;
- per dimension n, the normalization and ϖ (:func:`dimension_module`), and per (n, m, moving) the guiding
  fields ``gvf_{n}_{m}`` (:func:`guiding_module`);
- per implicit-function structure, its kernel part (:func:`part_module`): every circle of every scenario
  shares one compiled ``imp_<hash>_v/_g/_h``.

So a never-seen structure compiles only its own point functions and loops, which call compiled, cached
functions (LLVM inlines the small ones: numba keeps each cached function's bitcode for that); its one hot
loop, the field's loop over points, has the straight-line ones inlined at the source level instead
(:mod:`gvfield.kernels.inline`). Every shared module is written and imported (not compiled: numba compiles on
first call) when a source that imports from it is rendered; its file name is the hash of its source, so an
importing module's source — and hash — changes whenever the code it imports does, and numba's cache of the
importing module (which holds the inlined callees) is never stale.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from types import ModuleType

from numba.core.dispatcher import Dispatcher

from .cache import load_module
from .formulas import guiding_source, normalize_source, varpi_source
from .parts import KernelPart
from .source import library_source

__all__ = [
    "JIT",
    "baseline_library_module",
    "dimension_module",
    "guiding_module",
    "import_lines",
    "jitted_names",
    "library_module",
    "linked_module",
    "module_source",
    "part_module",
    "prelude",
]

#: The decorator of every generated function (the options of :mod:`gvfield.kernels.library`'s ``_jit``).
JIT = '_jit = numba.njit(cache=True, error_model="numpy", nogil=True)'


def prelude(body: str) -> str:
    """The first lines of a generated module whose functions are ``body``: ``import math`` and ``import
    numpy as np`` if ``body`` uses them, ``numba`` and the ``_jit`` decorator (:data:`JIT`)."""
    lines = ["import math\n\n"] if re.search(r"\bmath\.", body) else []
    lines.append("import numba\n")
    lines += ["import numpy as np\n"] if re.search(r"\bnp\.", body) else []
    return "".join(lines) + "\n" + JIT + "\n"


def jitted_names(module: ModuleType) -> list[str]:
    """The names of the numba functions ``module`` defines (not those it imports), sorted."""
    own = (
        name
        for name, value in vars(module).items()
        if isinstance(value, Dispatcher) and value.py_func.__module__ == module.__name__
    )
    return sorted(own)


def import_lines(modules: Sequence[ModuleType], body: str) -> str:
    """``from <module> import <names>`` for each of ``modules`` whose numba functions ``body`` calls (each
    name from the first module that defines it)."""
    called = set(re.findall(r"\b(\w+)\(", body))
    lines, taken = [], set()
    for module in {m.__name__: m for m in modules}.values():
        names = [name for name in jitted_names(module) if name in called and name not in taken]
        taken.update(names)
        if names:
            lines.append(f"from {module.__name__} import {', '.join(names)}\n")
    return "".join(lines)


def module_source(pieces: Sequence[str], uses: Sequence[ModuleType] = (), header: str = "") -> str:
    """A generated module's source: ``header`` (a comment line), the :func:`prelude`, the imports of the
    numba functions of ``uses`` that ``pieces`` call, then ``pieces`` (definitions), two blank lines apart."""
    body = "\n\n".join(piece.strip("\n") + "\n" for piece in pieces)
    head = (f"{header}\n" if header else "") + prelude(body) + import_lines(uses, body)
    return head + "\n\n" + body


def linked_module(body: str, uses: Sequence[ModuleType] = ()) -> ModuleType:
    """The generated module of :func:`module_source` ``([body], uses)`` (written, imported, memoized)."""
    return load_module(module_source([body], uses))


def library_module() -> ModuleType:
    """The kernel library's module (``bump``, ``_sign``)."""
    return linked_module(library_source("kernel"))


def baseline_library_module() -> ModuleType:
    """The baselines' library module: the exact QP of the barrier filter (``qp_solve``, ``qp_jacobian``)."""
    return linked_module(library_source("baseline"), [library_module()])


def dimension_module(n: int) -> ModuleType:
    """The normalization (``normalize_{n}``, its Jacobian and time derivative) and ϖ (``varpi_{n}``, …)
    in ℝⁿ."""
    return linked_module(normalize_source(n) + "\n\n" + varpi_source(n))


def guiding_module(n: int, m: int, time: bool = False) -> ModuleType:
    """The guiding field of m surfaces in ℝⁿ, ``gvf_{n}_{m}`` and its Jacobian (and ∂/∂t if ``time``)."""
    return linked_module(guiding_source(n, m, time))


def part_module(part: KernelPart) -> ModuleType:
    """The compiled functions ``<name>_v``, ``_g``, ``_h``, ``_t`` (, ``_tt``) of one kernel part."""
    return linked_module(part.source, [library_module()])

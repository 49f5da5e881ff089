"""Small helpers that write the source of generated kernel modules: numbered names, argument lists, the
non-finite test, and the sections of the kernel library (which become shared generated modules).

Generated code names its scalars by a prefix and an index (``x0, x1, …``; ``j0_0, j0_1, …`` for a
matrix row-major), so the writers of :mod:`gvfield.kernels.compiler`, :mod:`gvfield.baselines.kernels`
and the batch loops (:mod:`gvfield.batch`) agree on names without passing arrays around.
"""

from __future__ import annotations

import functools
import inspect

from . import library

__all__ = ["joined", "library_source", "not_finite_test", "numbered", "numbered_matrix"]


def numbered(prefix: str, n: int) -> list[str]:
    """The names ``{prefix}0, …, {prefix}{n-1}`` (the components of a vector)."""
    return [f"{prefix}{a}" for a in range(n)]


def numbered_matrix(prefix: str, n: int) -> list[str]:
    """The names ``{prefix}{a}_{b}`` of an n × n matrix, row-major (a the row, b the column)."""
    return [f"{prefix}{a}_{b}" for a in range(n) for b in range(n)]


def joined(names: list[str]) -> str:
    """``names`` as an argument list or a tuple target: ``"a, b, c"``."""
    return ", ".join(names)


def not_finite_test(names: list[str]) -> str:
    """A test true iff one of ``names`` is NaN or ±∞: Σ (v − v) is 0 for finite v, NaN otherwise.

    One comparison instead of one ``isfinite`` per value (no fast-math, so v − v is not folded).
    """
    return "(" + " + ".join(f"({v} - {v})" for v in names) + ") != 0.0"


@functools.cache
def library_source(section: str = "kernel") -> str:
    """The source of one section of :mod:`gvfield.kernels.library`: from its marker line ``# --- <section>
    library ---`` to the next marker (``"kernel"``: the building blocks of every kernel; ``"baseline"``: the
    baselines' exact QP), without the imports above the first marker. Memoized: every structure's source
    is rendered with it."""
    text = inspect.getsource(library)
    start = text.index(f"\n# --- {section} library ---\n") + 1
    end = text.find("\n# --- ", start)
    return text[start:] if end < 0 else text[start:end].rstrip("\n") + "\n"

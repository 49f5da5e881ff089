"""Compilation in a background thread, for ``backend="auto"``: the NumPy reference serves the calls until
the compiled kernel is ready.

A never-seen structure costs a second or two of code generation and compilation before its first compiled
value. With ``backend="auto"`` (:meth:`gvfield.model.composite.CompositeField.__call__` and its siblings)
the first call submits that work — ``warm()``, which builds the kernels and calls the mode's loop once —
to one background thread and is answered by the NumPy reference at once; each later call asks
:func:`ready` again and switches to the compiled kernel when it is. The two backends compute the same
formulas, so the values agree to round-off (not bit for bit) across the switch. Numba's compiler lock makes
a compilation the calling thread starts meanwhile wait for the background one (and then load its result).

A compilation that fails is reported once, by the next call, as a :class:`RuntimeWarning` naming the
error; the structure's ``auto`` calls then stay on the NumPy reference (its ``compiled`` calls raise the
error themselves).
"""

from __future__ import annotations

import threading
import warnings
import weakref
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

__all__ = ["ready", "task"]

_POOL: ThreadPoolExecutor | None = None
_LOCK = threading.Lock()
#: (id(owner), name) → [the background compilation, whether its failure was reported], dropped when the
#: owner is collected.
_TASKS: dict[tuple[int, str], list] = {}


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(1, thread_name_prefix="gvfield-compile")
    return _POOL


def ready(owner: Any, name: str, warm: Callable[[], object]) -> bool:
    """Whether the compilation ``name`` of ``owner`` (done by ``warm()``) has finished without error.

    The first call for ``(owner, name)`` submits ``warm`` to the background thread and returns False; later
    calls return False while it runs and True once it is done. The first call after a failure warns
    (:class:`RuntimeWarning`, in the calling thread) and every call then returns False.
    """
    key = (id(owner), name)
    with _LOCK:
        entry = _TASKS.get(key)
        if entry is None:
            entry = _TASKS[key] = [_pool().submit(warm), False]
            weakref.finalize(owner, _TASKS.pop, key, None)
        future, reported = entry
        if not future.done():
            return False
        error = future.exception()
        if error is None:
            return True
        entry[1] = True
    if not reported:
        warnings.warn(
            f"the background compilation failed ({type(error).__name__}: {error}); backend='auto' stays on "
            "the NumPy reference",
            RuntimeWarning,
            stacklevel=3,
        )
    return False


def task(owner: Any, name: str) -> Future | None:
    """The background compilation ``name`` of ``owner`` (None before the first :func:`ready` asked)."""
    with _LOCK:
        entry = _TASKS.get((id(owner), name))
    return None if entry is None else entry[0]

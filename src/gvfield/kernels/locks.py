"""One compilation per generated module across processes: a file lock per module, held while its file is
written and while numba compiles one of its functions for a new signature.

Why it works (checked against numba 0.68.1, ``numba/core/dispatcher.py`` and ``caching.py``): a dispatcher
compiles a new signature in ``Dispatcher.compile(sig)``, which first asks its on-disk cache
(``self._cache.load_overload``, whose index is read from disk at that moment) and saves the machine code
after compiling. So when two processes — two pytest-xdist workers, two workers of the quality benchmark —
need the same function at the same time, the one that waits for the lock finds the other's machine code in
the cache and loads it in a fraction of a second instead of compiling it again. The index is keyed to the
source file's modification time and size, so the file itself is written under the same lock and never
rewritten once it is there.

The lock is re-entrant within a process: compiling a loop compiles the point functions it calls (same
module, same lock) at a nesting depth > 0, where the file is not locked again. Dispatchers imported from
another generated module (a batch module's ``point_field``) keep their own module's lock; generated modules
import only modules generated before them (a module's source names the others' hashes), so file locks are
always taken in one order and cannot deadlock. POSIX ``fcntl.flock`` locks the file (released by the
operating system if a process dies); where it is missing or fails (no ``fcntl``, a file system without
locks) there is no inter-process lock: every process then compiles for itself, which is correct, only
slower.
"""

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable
from pathlib import Path
from types import ModuleType, TracebackType
from typing import Any

from numba.core import sigutils, types
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import Dispatcher

try:
    import fcntl
except ImportError:  # not POSIX: no inter-process lock (still correct, only slower)
    fcntl = None

__all__ = ["ModuleLock", "module_lock", "serialize_compilation"]


class ModuleLock:
    """An exclusive lock on a file, shared by the processes, re-entrant within a process.

    In a process a :class:`threading.RLock` and a depth counter guard it; the file is locked (``flock``)
    only by the outermost holder and unlocked when it lets go. Use as a context manager.

    Parameters
    ----------
    path
        The lock file (created if missing, never removed: removing it while another process holds it
        would let a third one in).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._lock = threading.RLock()
        self._depth = 0
        self._descriptor: int | None = None

    def __enter__(self) -> ModuleLock:
        self._lock.acquire()
        try:
            if self._depth == 0:
                self._descriptor = _lock_file(self.path)
        except BaseException:
            self._lock.release()
            raise
        self._depth += 1
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self._depth -= 1
        if self._depth == 0:
            descriptor, self._descriptor = self._descriptor, None
            _unlock_file(descriptor)
        self._lock.release()

    @property
    def depth(self) -> int:
        """How many times the lock is held in this process (0: free here)."""
        return self._depth


def _lock_file(path: Path) -> int | None:
    """Open ``path`` and lock it exclusively, waiting for other processes; None where it cannot be locked."""
    if fcntl is None:
        return None
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
    except OSError:  # a file system without locks: go on without (correct, only slower)
        os.close(descriptor)
        return None
    return descriptor


def _unlock_file(descriptor: int | None) -> None:
    if descriptor is None:
        return
    try:
        fcntl.flock(descriptor, fcntl.LOCK_UN)
    finally:
        os.close(descriptor)


_LOCKS: dict[Path, ModuleLock] = {}
_LOCKS_GUARD = threading.Lock()


def module_lock(path: Path) -> ModuleLock:
    """The one :class:`ModuleLock` of this process on the lock file ``path`` (two in one process would
    block each other: ``flock`` locks of two open descriptions of a file conflict)."""
    with _LOCKS_GUARD:
        lock = _LOCKS.get(path)
        if lock is None:
            lock = _LOCKS[path] = ModuleLock(path)
        return lock


def serialize_compilation(module: ModuleType, lock: ModuleLock) -> None:
    """Make the first compilation of each signature of every numba dispatcher *defined* in ``module`` run
    under ``lock`` (dispatchers imported from another module keep their own module's lock), and never for
    literal argument types.

    Numba types a constant argument of a call between jitted functions — the offset ``o`` of a kernel part's
    numbers, ``imp_<hash>_g(x0, x1, t, p, 19)`` — as ``Literal[int](19)`` and would compile the callee once
    per offset: every obstacle of a structure, and every structure, would get its own copy of a shared
    function. Generated code never asks for literal values, so the signature is made non-literal
    (``int64``) before compiling: one compilation serves every call site.

    Only ``compile`` is wrapped, which numba calls for a signature the dispatcher has not compiled yet (and
    while typing a caller): calls of compiled code do not go through it. Numba's own in-process compiler
    lock is taken first, as numba takes it before compiling a callee: the order is then the same in every
    thread (numba's lock, then the file locks outermost module first).
    """
    for value in vars(module).values():
        if isinstance(value, Dispatcher) and value.py_func.__module__ == module.__name__:
            value.compile = _locked_compile(value, value.compile, lock)


def _locked_compile(dispatcher: Dispatcher, compile_: Callable[[Any], Any], lock: ModuleLock) -> Callable:
    """``compile_`` (the dispatcher's bound ``compile``) of the non-literal signature, under numba's compiler
    lock and ``lock`` when that signature is new."""

    @functools.wraps(compile_)
    def compile_locked(sig: Any) -> Any:
        args, return_type = sigutils.normalize_signature(sig)
        args = tuple(types.unliteral(a) for a in args)
        sig = args if return_type is None else return_type(*args)
        if args in dispatcher.overloads:  # compiled already: numba returns it at once
            return compile_(sig)
        with global_compiler_lock, lock:
            return compile_(sig)

    return compile_locked

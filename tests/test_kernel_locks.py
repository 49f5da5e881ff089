"""One compilation per generated module across processes (gvfield.kernels.locks): two processes that need
one new structure at once compile each function once between them, and nested compiles do not deadlock.

Each test runs its processes from an empty kernel cache of its own, with a timeout: a deadlock fails the
test instead of hanging the suite.
"""

from __future__ import annotations

import multiprocessing
import os
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numba.core import event

from gvfield import CompositeField, Obstacle
from gvfield.kernels.cache import load_module
from gvfield.kernels.locks import ModuleLock, module_lock
from gvfield.model.primitives import circle, ellipse

#: Generous: one cold compile of the test's structure takes ~10 s alone on a loaded 2-core machine.
TIMEOUT = 600.0


def small_structure() -> CompositeField:
    """A circle with one elliptic obstacle: a structure of its own, cheap to compile."""
    return CompositeField(circle((0.0, 0.0), 2.0), [Obstacle(ellipse((0.0, -2.0), (0.8, 0.4)), c=-0.6)])


def compile_stats(module: Any) -> dict[str, tuple[int, int]]:
    """(cache misses, cache hits) of every numba function defined in a generated module."""
    return {
        name: (sum(value.stats.cache_misses.values()), sum(value.stats.cache_hits.values()))
        for name, value in vars(module).items()
        if hasattr(value, "stats") and getattr(value, "py_func", None) is not None
        if value.py_func.__module__ == module.__name__
    }


def reported(work: Callable[..., Any], results: Any, *args: Any) -> None:
    """A worker process: puts ``work(*args)``, or the traceback of its failure, into ``results``."""
    try:
        results.put(work(*args))
    except BaseException:
        results.put(WorkerError(traceback.format_exc()))
        raise


class WorkerError(str):
    """The traceback of a worker's failure."""


def results_of(workers: list, results: Any) -> list:
    """Start the workers, collect one result of each (failing on a worker's error or after
    :data:`TIMEOUT`: a deadlock), then join them."""
    for worker in workers:
        worker.start()
    try:
        reports = [results.get(timeout=TIMEOUT) for _ in workers]
    finally:
        for worker in workers:
            worker.join(timeout=60.0)
            if worker.is_alive():
                worker.kill()
    errors = [r for r in reports if isinstance(r, WorkerError)]
    assert not errors, errors[0]
    assert all(worker.exitcode == 0 for worker in workers)
    return reports


def evaluate_new_structure(cache_dir: str, barrier: Any) -> tuple:
    """Wait for the other worker, then compile and evaluate the structure's field and Jacobian."""
    os.environ["GVFIELD_CACHE_DIR"] = cache_dir
    field = small_structure()
    points = np.random.default_rng(7).uniform(-3.0, 3.0, size=(64, 2))
    barrier.wait(timeout=TIMEOUT)
    compiled = field.compiled
    values, flags = compiled.field(points, 0.0)
    _, jacobians, _ = compiled.jacobian(points, 0.0)
    stats = compile_stats(compiled.module)
    for name, module in list(sys.modules.items()):  # the shared modules the kernels import from
        if name.startswith("gvfield_kernels.") and module is not compiled.module:
            stats |= {f"{name}.{f}": counts for f, counts in compile_stats(module).items()}
    return os.getpid(), stats, values, flags, jacobians


def test_two_processes_compile_a_new_structure_once(tmp_path: Path) -> None:
    context = multiprocessing.get_context("spawn")
    barrier, results = context.Barrier(2), context.Queue()
    arguments = (evaluate_new_structure, results, str(tmp_path), barrier)
    workers = [context.Process(target=reported, args=arguments) for _ in range(2)]
    reports = results_of(workers, results)
    (_, first, *values), (_, second, *other) = reports
    for a, b in zip(values, other, strict=True):
        np.testing.assert_array_equal(a, b)
    assert first.keys() == second.keys()
    for name in first:
        misses = first[name][0] + second[name][0]
        assert misses <= 1, f"{name} compiled by both processes"
    # the loops both called: one process compiled each, the other loaded the machine code from the cache
    for name in ("field_loop", "jacobian_loop"):
        assert sorted([first[name], second[name]]) == [(0, 1), (1, 0)], name
    # the functions they call were compiled once, by whichever process compiled the loop
    assert first["point_jacobian"][0] + second["point_jacobian"][0] == 1
    # the shared modules' functions the loops call were compiled once too (counted above), by either process
    shared = [name for name in first if name.startswith("gvfield_kernels.")]
    assert any(first[name][0] + second[name][0] == 1 for name in shared)
    kernels = tmp_path / "kernels"
    files, locks = kernels.glob("gvk_*.py"), kernels.glob("gvk_*.lock")
    assert sorted(p.stem for p in files) == sorted(p.stem for p in locks) != []
    assert not list(kernels.glob("*.tmp"))


INNER = """import numba

_jit = numba.njit(cache=True)


@_jit
def inner(x):
    return x * x + OFFSET


@_jit
def outer(x):
    return inner(x) + inner(-x)
"""

IMPORTING = """import numba
from MODULE import inner

_jit = numba.njit(cache=True)


@_jit
def twice(x):
    return inner(x) + inner(x)
"""


def nested_compiles(cache_dir: str) -> list[int]:
    """Compiles that nest within a module, across modules, and in two threads at once; the locks' depths."""
    os.environ["GVFIELD_CACHE_DIR"] = cache_dir
    inner = load_module(INNER.replace("OFFSET", "1.0"))
    assert inner.outer(2.0) == 10.0  # outer compiles inner under the same (re-entrant) lock
    outer = load_module(IMPORTING.replace("MODULE", inner.__name__))
    assert outer.twice(3.0) == 20.0  # inner, imported, compiles under its own module's lock
    third = load_module(INNER.replace("OFFSET", "2.0"))
    fourth = load_module(IMPORTING.replace("MODULE", third.__name__))
    # two threads compiling at once, one through the other's module: no lock-order inversion
    threads = [
        threading.Thread(target=fourth.twice, args=(1.0,)),
        threading.Thread(target=third.outer, args=(1.0,)),
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert fourth.twice(1.0) == 6.0 and third.outer(1.0) == 6.0
    depths = [module_lock(Path(m.__file__).with_suffix(".lock")).depth for m in (inner, outer, third, fourth)]
    return depths


def test_nested_compiles_do_not_deadlock(tmp_path: Path) -> None:
    context = multiprocessing.get_context("spawn")
    results = context.Queue()
    worker = context.Process(target=reported, args=(nested_compiles, results, str(tmp_path)))
    assert results_of([worker], results) == [[0, 0, 0, 0]]  # a deadlock fails after the timeout
    assert len(list((tmp_path / "kernels").glob("gvk_*.lock"))) == 4


PROBE = """
import fcntl, os, sys
fd = os.open(sys.argv[1], os.O_RDWR)
try:
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
except BlockingIOError:
    print("held")
else:
    print("free")
"""


def file_state(path: Path) -> str:
    """Whether another process finds the lock file ``path`` locked (``"held"``) or not (``"free"``)."""
    done = subprocess.run(
        [sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True, timeout=60
    )
    return done.stdout.strip()


def test_the_lock_is_reentrant_and_exclusive_across_processes(tmp_path: Path) -> None:
    pytest.importorskip("fcntl")
    path = tmp_path / "gvk_test.lock"
    lock = module_lock(path)
    assert isinstance(lock, ModuleLock) and module_lock(path) is lock
    with lock:
        with lock:  # re-entrant: no second file lock, no deadlock
            assert lock.depth == 2
        assert lock.depth == 1 and file_state(path) == "held"
    assert lock.depth == 0 and file_state(path) == "free"


class LockProbe(event.Listener):
    """Records, at the start of each numba compilation, the depth of ``lock`` and the state of its file."""

    def __init__(self, lock: ModuleLock) -> None:
        self.lock = lock
        self.seen: list[tuple[int, str]] = []

    def on_start(self, data: Any) -> None:
        self.seen.append((self.lock.depth, file_state(self.lock.path)))

    def on_end(self, data: Any) -> None:
        pass


def test_a_loaded_module_compiles_under_its_lock(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("fcntl")
    monkeypatch.setenv("GVFIELD_CACHE_DIR", str(tmp_path))
    header = f"# {tmp_path.name}: a source of its own, compiled here whatever ran before\nimport numba\n"
    source = header + "\n\n@numba.njit(cache=True)\ndef square(x):\n    return x * x\n"
    module = load_module(source)
    lock = module_lock(Path(module.__file__).with_suffix(".lock"))
    probe = LockProbe(lock)
    with event.install_listener("numba:compile", probe):
        assert module.square(3.0) == 9.0
        assert module.square(4.0) == 16.0  # a compiled signature: no compilation, no lock
        assert module.square(5) == 25  # a new signature: compiled under the lock again
    assert probe.seen == [(1, "held"), (1, "held")]
    assert lock.depth == 0 and file_state(lock.path) == "free"

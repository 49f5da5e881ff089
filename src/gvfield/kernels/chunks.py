"""A compiled loop over points, run on several threads: contiguous chunks of the points, one call each.

The generated loops (:mod:`gvfield.kernels.compiler`) are plain numba loops compiled with ``nogil=True``,
so calls on disjoint chunks run in parallel in a pool of Python threads, each writing its rows of the
output arrays. This replaces numba's ``parallel=True`` (``prange``), whose compilation costs a second or
more per loop and per structure (measured: the same loop body took 1.1–1.9 s serial, 2.6–4.4 s with
``prange``), and gives the same machine code on one thread and on many, so the results do not depend on
the number of threads (every point is computed on its own). The number of threads is numba's
(:func:`numba.get_num_threads`: ``NUMBA_NUM_THREADS``, or :func:`numba.set_num_threads` in this thread),
and a call below :data:`MIN_CHUNK` points per thread runs in the calling thread.
"""

from __future__ import annotations

import itertools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

__all__ = ["MIN_CHUNK", "run_in_chunks", "thread_pool"]

#: Fewest points per thread worth a thread (a call from the pool costs some 10–50 µs).
MIN_CHUNK = 1024
#: Chunks per thread: more, smaller chunks even out points of unequal cost (obstacles' reactive areas).
_CHUNKS_PER_THREAD = 4

_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def thread_pool() -> ThreadPoolExecutor:
    """The process's pool of threads for compiled ``nogil`` loops: numba's number of threads
    (``NUMBA_NUM_THREADS``), created on first use. Its tasks are compiled loops that never submit to it."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(numba.config.NUMBA_NUM_THREADS, thread_name_prefix="gvfield-kernel")
        return _POOL


def run_in_chunks(loop: Callable[..., object], points: np.ndarray, args: tuple, outputs: tuple) -> None:
    """``loop(points, *args, *outputs)``, split over threads by rows.

    Parameters
    ----------
    loop
        A compiled loop ``loop(P, *args, *outputs)`` that writes row i of every output from row i of ``P``.
    points
        ``(N, n)``, C-contiguous.
    args
        The arguments between the points and the outputs (``t, p``).
    outputs
        Arrays with N rows, C-contiguous: each chunk gets the view of its rows.
    """
    count = len(points)
    # small calls (tracing, Newton, a few points) never ask numba: that costs ~1.6 µs a call, and the
    # first query launches numba's own thread pool, which these loops do not use
    threads = 1 if count < 2 * MIN_CHUNK else min(numba.get_num_threads(), count // MIN_CHUNK)
    if threads <= 1:
        loop(points, *args, *outputs)
        return
    cuts = np.linspace(0, count, min(threads * _CHUNKS_PER_THREAD, count // MIN_CHUNK) + 1).astype(int)
    chunks = [(points[a:b], *args, *(out[a:b] for out in outputs)) for a, b in itertools.pairwise(cuts)]
    if not loop.signatures:  # compile (or load) in this thread, on the first chunk, not in several at once
        loop(*chunks.pop(0))
    for future in [thread_pool().submit(loop, *chunk) for chunk in chunks]:
        future.result()

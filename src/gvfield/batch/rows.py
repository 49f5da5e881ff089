"""Running a compiled batch loop on several threads: the starts cut into chunks, one call each.

The batch loops (:mod:`gvfield.batch.loops`) are plain numba loops compiled with ``nogil=True``, so calls on
disjoint chunks of the starts run in parallel in a pool of Python threads, each writing its rows of the
outputs (as :mod:`gvfield.kernels.chunks` does for loops over points, whose chunks must hold a thousand
points to be worth a thread: a trajectory is worth one on its own). This replaces numba's ``prange``, whose
parfor passes made each loop's compilation slower by seconds; every trajectory is integrated on its own, so
the results do not depend on the number of threads (numba's: :func:`numba.get_num_threads`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numba
import numpy as np

from ..kernels.chunks import thread_pool

__all__ = ["run_rows"]

#: Chunks per thread: trajectories of unequal cost (some stop early) even out over more, smaller chunks.
CHUNKS_PER_THREAD = 8


def run_rows(
    loop: Callable[..., object], functions: tuple, rows: np.ndarray, args: tuple, outputs: tuple
) -> None:
    """``loop(*functions, rows, *args, *outputs)``, split over threads by rows.

    Parameters
    ----------
    loop
        A compiled, ``nogil`` loop that writes row i of every output from row i of ``rows``.
    functions
        Its leading arguments (the structure's first-class functions).
    rows
        ``(N, d)`` starts, C-contiguous.
    args
        The arguments between the starts and the outputs.
    outputs
        Arrays with N rows, C-contiguous: each chunk gets the view of its rows.
    """
    count = len(rows)
    threads = 1 if count < 2 else min(numba.get_num_threads(), count)
    if threads <= 1:
        loop(*functions, rows, *args, *outputs)
        return
    cuts = np.linspace(0, count, min(threads * CHUNKS_PER_THREAD, count) + 1).astype(int)
    chunks = [
        (*functions, rows[a:b], *args, *(out[a:b] for out in outputs)) for a, b in itertools.pairwise(cuts)
    ]
    for future in [thread_pool().submit(loop, *chunk) for chunk in chunks]:
        future.result()

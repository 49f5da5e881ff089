"""The distance from points to a traced polyline, compiled: the kernel behind
:func:`gvfield.geometry.continuation.polyline_distance`.

For each query point q the distance is minₛ ‖q − aₛ − uₛdₛ‖ over the segments aₛ → aₛ + dₛ, with
uₛ = clip((q − aₛ)·dₛ / max(‖dₛ‖², tiny), 0, 1): the NumPy reference's formula, point by point in a
loop instead of ``(256, segments, n)`` temporaries. Used by
:func:`~gvfield.geometry.level_curves.trace_level` (which seeds its components already cover), the
assumptions' distances and Assumption yuri's grid (:mod:`gvfield.verify.assumptions`). The module is
generated (:func:`gvfield.kernels.shared.linked_module`): compiled once per kernel cache, for every curve.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..kernels import shared

__all__ = ["segment_distances"]

_SOURCE = """
@_jit
def segment_distances(points, closed, query, out):
    # out[i] = min over the segments of the distance from query[i] to the segment
    m, n = points.shape
    count = m if closed else m - 1
    d = np.empty((count, n))
    dd = np.empty(count)
    for s in range(count):
        e = s + 1 if s + 1 < m else 0
        total = 0.0
        for j in range(n):
            d[s, j] = points[e, j] - points[s, j]
            total += d[s, j] * d[s, j]
        dd[s] = max(total, 2.2250738585072014e-308)
    q = np.empty(n)
    for i in range(query.shape[0]):
        best = np.inf
        for s in range(count):
            qd = 0.0
            for j in range(n):
                q[j] = query[i, j] - points[s, j]
                qd += q[j] * d[s, j]
            u = qd / dd[s]
            u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            r = 0.0
            for j in range(n):
                w = q[j] - u * d[s, j]
                r += w * w
            r = math.sqrt(r)
            if r != r:
                best = r
                break
            if r < best:
                best = r
        out[i] = best
"""


@functools.cache
def _kernel() -> Any:
    return shared.linked_module(_SOURCE).segment_distances


def segment_distances(points: np.ndarray, closed: bool, query: np.ndarray) -> np.ndarray:
    """Distance ``(k,)`` from the points ``query`` ``(k, n)`` to the polyline with vertices ``points``
    ``(m, n)`` (closed: the segment from the last vertex back to the first included); at least one
    segment."""
    vertices = np.array(points, dtype=float, order="C")
    flat = np.array(query, dtype=float, order="C")
    out = np.empty(len(flat))
    _kernel()(vertices, bool(closed), flat, out)
    return out

"""Points in a search box: the box itself (``bounds``), seed grids, deduplication, and Newton's method on
a field from many seeds at once.

A search box is given everywhere in the package as ``bounds``, shape ``(n, 2)``: one row (low, high) per
coordinate (:func:`checked_bounds`). The equilibrium search (:mod:`gvfield.geometry.equilibria`), the tangent
zeros (:mod:`gvfield.geometry.tangent_zeros`), the switching construction in ℝⁿ and the theorem checks
share the rest: a regular grid of seeds (:func:`grid`), Newton's method x ← x − J(x)⁻¹F(x) vectorized over
the seeds (:func:`newton`), and greedy deduplication of the points it converges to (:func:`unique`).

>>> grid(np.array([[0.0, 1.0], [0.0, 2.0]]), 3).shape
(9, 2)
>>> unique(np.array([[0.0, 0.0], [1e-9, 0.0], [1.0, 0.0]]), 1e-6)
array([[0., 0.],
       [1., 0.]])
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..model.implicit import nonfinite_allowed

__all__ = ["checked_bounds", "grid", "newton", "unique", "unique_indices"]


def checked_bounds(value: Any, dim: int, name: str = "bounds") -> np.ndarray:
    """``value`` as a search box ``(dim, 2)``: one row (low, high) per coordinate, finite, low < high.

    Raises
    ------
    ParameterError
        Naming ``name``, the rule and the value otherwise — a flat ``(x_min, x_max, y_min, y_max)``
        included (one shape everywhere: ``((x_min, x_max), (y_min, y_max))``).
    """
    rule = f"an array of shape ({dim}, 2): one row (low, high) per coordinate, finite, with low < high"
    box = validation.real_array(value, name, rule)
    if box.shape != (dim, 2) or not np.all(np.isfinite(box)) or not np.all(box[:, 0] < box[:, 1]):
        raise ParameterError(name, rule, value)
    return box


def grid(bounds: np.ndarray, count: int) -> np.ndarray:
    """The regular grid of ``count`` points per side of the box ``bounds`` ``(n, 2)``, shape ``(countⁿ, n)``
    (the first coordinate slowest)."""
    axes = [np.linspace(low, high, count) for low, high in bounds]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(bounds))


@nonfinite_allowed()
def newton(
    function: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    seeds: np.ndarray,
    reach: float,
    steps: int = 60,
) -> np.ndarray:
    """Newton's method on F = 0 from every seed at once; the points it converges to, ``(k, n)``.

    Parameters
    ----------
    function
        x ``(m, n)`` ↦ (F(x) ``(m, n)``, J(x) = ∂F/∂x ``(m, n, n)``).
    seeds
        The starting points, ``(m, n)``.
    reach
        A seed is dropped once its iterate is farther than this from it (or F, J or the step is not
        finite, or J is singular).
    steps
        The number of steps x ← x − J⁻¹F taken by every live seed. Only the live seeds that still move
        are evaluated: a seed whose step leaves it where it is (a fixed point of the iteration in floating
        point) would take that step again, so it stops there with the same result.

    Returns
    -------
    numpy.ndarray
        The final iterates of the live seeds where ‖F‖∞ ≤ 1e-12 (1 + max|J|), in seed order (not
        deduplicated: see :func:`unique`).
    """
    x = np.array(seeds, dtype=float)
    start = x.copy()
    alive = np.ones(len(x), dtype=bool)
    active = np.arange(len(x))  # alive and still moving: a point x − J⁻¹F = x stays there
    for _ in range(steps):
        if not len(active):
            break
        value, jac = function(x[active])
        ok, step = _newton_step(value, jac)
        now = x[active]
        moved = np.where(ok[:, None], now - step, now)
        live = ok & (np.linalg.norm(moved - start[active], axis=-1) <= reach)
        alive[active] = live
        x[active] = moved
        active = active[live & np.any(moved != now, axis=-1)]
    index = np.flatnonzero(alive)
    if not len(index):
        return x[:0]
    value, jac = function(x[index])
    with np.errstate(all="ignore"):
        scale = 1.0 + np.max(np.abs(jac), axis=(-2, -1))
        converged = np.max(np.abs(value), axis=-1) <= 1e-12 * scale
    return x[index[converged]]


def _newton_step(value: np.ndarray, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Whether a Newton step J⁻¹F ``(m, n)`` is defined (F, J and the step finite, J regular), and it."""
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(value), axis=-1) & np.all(np.isfinite(jac), axis=(-2, -1))
        ok &= np.abs(np.linalg.det(jac)) > 1e-300
        step = np.zeros_like(value)
        if np.any(ok):
            step[ok] = np.linalg.solve(jac[ok], value[ok][..., None])[..., 0]
    return ok & np.all(np.isfinite(step), axis=-1), step


def unique_indices(points: np.ndarray, distance: float | np.ndarray) -> np.ndarray:
    """Greedy deduplication in order: the indices of the points kept, each farther than ``distance`` from
    every point kept before it.

    Parameters
    ----------
    points
        ``(m, n)``.
    distance
        One radius, or one per point ``(m,)`` (the radius for that point as a candidate).
    """
    radii = np.broadcast_to(np.asarray(distance, dtype=float), (len(points),))
    kept: list[int] = []
    for i, p in enumerate(points):
        if all(np.linalg.norm(p - points[k]) > radii[i] for k in kept):
            kept.append(i)
    return np.array(kept, dtype=int)


def unique(points: np.ndarray, distance: float | np.ndarray) -> np.ndarray:
    """The points ``(m, n)`` without near-duplicates (:func:`unique_indices`), in order, ``(k, n)``."""
    points = np.asarray(points, dtype=float)
    return points[unique_indices(points, distance)].reshape(-1, points.shape[-1])

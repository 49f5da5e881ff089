"""Per-trajectory figures: clearance, time in reactive areas, path error, stalls, switches.

All figures are computed on a fine resampling of the trajectory's dense output plus the exactly
located event points, so a brief excursion between solver steps is not missed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Metrics", "compute_metrics"]

#: |φ| below this counts as "on the path" (it cannot decrease strictly any more).
ON_PATH = 1e-9


@dataclass(frozen=True)
class Metrics:
    """Figures of one trajectory.

    Attributes
    ----------
    min_clearance
        Per obstacle, min over time of φᵢ − cᵢ (negative: the trajectory was in the closed repulsive area,
        entered or started in).
    entered_repulsive
        Whether the trajectory entered a closed repulsive area (φᵢ ≤ cᵢ) from outside it: a safety
        violation (paper, objective obj1).
    started_in_repulsive
        Whether it started in a closed repulsive area — outside the safety guarantee, which assumes
        ξ(0) outside them; the paper's Corollary 2 (Simulation I) has almost every such trajectory leave.
        A negative ``min_clearance`` means one of the two.
    time_in_reactive
        Per obstacle, the time spent in the open reactive area (φᵢ < 0).
    final_path_error, max_path_error
        |φ| at the end, and its maximum over time.
    path_error_decreasing
        Whether |φ| is strictly decreasing on every time interval spent outside all closed reactive
        areas (Objective 3 of the VF-CAPF problem), up to |φ| ≤ 1e-9 (on the path).
    path_error_growth
        How much that fails: the largest rise of |φ| within one interval outside all closed reactive
        areas (0 when Objective 3 holds). A switching field can make |φ| grow between 𝓡 and 𝓡_δ.
    stalled
        Whether the speed stayed below the stall threshold until the end (stuck at an equilibrium).
    switches
        Number of mode switches.
    min_dwell_time
        The shortest time between two consecutive switches (∞ with fewer than two): the no-Zeno figure.
    time_in_mode2
        Time spent with σ = 2 (the perturbed reactive field).
    """

    min_clearance: tuple[float, ...]
    entered_repulsive: bool
    started_in_repulsive: bool
    time_in_reactive: tuple[float, ...]
    final_path_error: float
    max_path_error: float
    path_error_decreasing: bool
    path_error_growth: float
    stalled: bool
    switches: int
    min_dwell_time: float
    time_in_mode2: float

    def as_dict(self) -> dict:
        """A JSON-ready dictionary (∞ as None)."""
        finite = self.min_dwell_time if np.isfinite(self.min_dwell_time) else None
        return {**self.__dict__, "min_dwell_time": finite}


def _time_in(mask: np.ndarray, times: np.ndarray) -> float:
    """∫ 1[mask] dt with the trapezoid rule on the samples."""
    inside = mask.astype(float)
    return float(np.sum(0.5 * (inside[1:] + inside[:-1]) * np.diff(times)))


def _decreasing_outside(path_error: np.ndarray, outside: np.ndarray) -> bool:
    """Strict decrease of |φ| between consecutive samples both outside every closed reactive area."""
    both = outside[1:] & outside[:-1]
    steps = np.diff(path_error)
    allowed = (steps < 0.0) | (path_error[1:] <= ON_PATH)
    return bool(np.all(allowed[both]))


def _largest_rise(path_error: np.ndarray, outside: np.ndarray) -> float:
    """max over the runs of consecutive samples outside, of |φ|(t) − min of |φ| earlier in the run."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], np.asarray(outside, dtype=np.int8), [0]])))
    rise = 0.0
    for start, stop in zip(edges[::2], edges[1::2], strict=True):  # each run of samples outside
        run = path_error[start:stop]
        with np.errstate(invalid="ignore"):  # ∞ − ∞ where |φ| overflows: no rise there
            rises = run - np.minimum.accumulate(run)
        rise = max(rise, float(np.max(np.where(np.isnan(rises), 0.0, rises))))
    return rise


def _dwell(switch_times: Sequence[float]) -> float:
    return float(np.min(np.diff(switch_times))) if len(switch_times) >= 2 else float("inf")


def compute_metrics(
    times: np.ndarray,
    path_values: np.ndarray,
    obstacle_values: np.ndarray,
    levels: Sequence[float],
    sigma: np.ndarray,
    switch_times: Sequence[float],
    stalled: bool,
) -> Metrics:
    """The figures of a trajectory from its resampled values.

    Parameters
    ----------
    times
        Sample times, shape ``(N,)``, increasing.
    path_values
        φ at the samples, ``(N,)``.
    obstacle_values
        φᵢ at the samples, ``(N, m)``.
    levels
        cᵢ per obstacle, length m.
    sigma
        The mode σ at the samples, ``(N,)``.
    switch_times, stalled
        The times of the mode switches, and the stall verdict.
    """
    c = np.asarray(levels, dtype=float)
    m = obstacle_values.shape[1]
    clearance = obstacle_values - c if m else np.zeros((len(times), 0))
    inside_repulsive = clearance <= 0.0
    entered = bool(np.any(inside_repulsive[1:] & ~inside_repulsive[:-1])) if m else False
    started_in = bool(np.any(inside_repulsive[0])) if m and len(times) else False
    reactive = obstacle_values < 0.0
    outside = ~np.any(obstacle_values <= 0.0, axis=1) if m else np.ones(len(times), dtype=bool)
    path_error = np.abs(path_values)
    return Metrics(
        min_clearance=tuple(float(v) for v in clearance.min(axis=0)) if m else (),
        entered_repulsive=entered,
        started_in_repulsive=started_in,
        time_in_reactive=tuple(_time_in(reactive[:, i], times) for i in range(m)),
        final_path_error=float(path_error[-1]),
        max_path_error=float(path_error.max()),
        path_error_decreasing=_decreasing_outside(path_error, outside),
        path_error_growth=_largest_rise(path_error, outside),
        stalled=stalled,
        switches=len(switch_times),
        min_dwell_time=_dwell(switch_times),
        time_in_mode2=_time_in(sigma == 2, times),
    )

"""What :func:`~gvfield.batch.simulator.simulate_batch` returns: :class:`BatchResult`, its statuses and the
progress and rejoin figures the loops write per trajectory.

Statuses are those of :func:`~gvfield.simulation.simulator.simulate` — ``completed``,
``reached_singular_set``, ``entered_repulsive_area``, ``stalled`` — and ``diverged``: the fixed-step
integration produced a non-finite state (the step ``dt`` is too long for the field; reduce it), or the
adaptive step fell below 10 · spacing(t). The loops write a status as its index in :data:`BATCH_STATUSES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..simulation.status import BATCH_STATUSES, Status

__all__ = ["BATCH_STATUSES", "TRACK_FIGURES", "BatchResult", "batch_result"]
#: The progress and rejoin figures the loops write per trajectory, in the order of their ``track`` rows.
TRACK_FIGURES = (
    "progress", "max_idle", "passes", "passing", "last_exit", "rejoined", "rejoin_time", "last_on_path",
)  # fmt: skip


@dataclass(frozen=True)
class BatchResult:
    """Per-trajectory outcomes of :func:`simulate_batch` (arrays over the N initial conditions).

    Attributes
    ----------
    initial, final_states
        ``(N, n)`` positions for a field in ℝⁿ (single integrator), ``(N, n + 1)`` for cars: (x, y, θ)
        for a unicycle (n = 2), (x, y, z, θ) for a 3D Dubins car (n = 3).
    t_stop
        When each trajectory ended (t_final unless it stopped), ``(N,)``.
    status
        ``(N,)`` strings: the values of the :class:`~gvfield.simulation.status.Status` members of
        :data:`BATCH_STATUSES` (``result.status == Status.STALLED`` compares them).
    min_clearance, time_in_reactive
        ``(N, m)``: min over time of φᵢ − cᵢ (at the steps), time with φᵢ < 0.
    entered_repulsive, started_in_repulsive
        ``(N,)``: the trajectory crossed into a closed repulsive area from outside it; it started in one
        (outside the safety guarantee; as :class:`~gvfield.simulation.metrics.Metrics`).
    final_path_error, path_error_decreasing, stalled
        ``(N,)``: the path error ‖(φ₁, …, φₙ₋₁)‖ at the end (|φ| in ℝ², as
        :meth:`~gvfield.model.composite.CompositeField.path_error`), whether it strictly decreased on every
        step outside all closed reactive areas (up to 1e-9), and the status ``stalled``.
    switches, min_dwell_time, time_in_mode2
        ``(N,)``: mode switches of a switching field, the shortest time between two (∞ with fewer than
        two), and the time with σ = 2 (0, ∞, 0 for a composite field).
    progress, max_idle
        ``(N,)``: the progress along the path ∫τ̂·ẋ dt outside the obstacles (τ̂ = γ⊗(∇φ₁, …)/‖·‖, the
        unit tangent of the path's level sets in the direction of travel; trapezoidal over each step that
        starts and ends outside them: around an obstacle the curl of τ̂ would make up progress for a
        robot going round it) and the longest time over which it did not grow by ``progress_step`` (a
        robot that stalls, circles an obstacle or goes backwards is idle; so is one on a long pass).
    passes, passing, last_exit
        ``(N,)``: how often the trajectory entered an obstacle (an open reactive area φᵢ < 0; for a
        switching field also σ = 2), whether it ends passing one, and when it last left them (the start
        time for a start outside them; NaN if it never left).
    rejoined, rejoin_time, last_on_path
        ``(N,)``: whether it was on the path (first-order distance ≤ ``path_tolerance``, outside the
        obstacles) after its last exit from them; how long that exit took to reach the path (NaN if it
        did not; 0 for a start on the path, the time to converge for one outside the obstacles); the last
        time it was on the path (NaN: never).
    steps_accepted, steps_rejected
        ``(N,)``: ``method="dop853"``'s accepted and rejected steps per trajectory (a bisection's partial
        steps not counted); −1 for RK4, which does not count them (its steps are ``t_final / dt``, shortened
        at events).
    """

    initial: np.ndarray
    final_states: np.ndarray
    t_stop: np.ndarray
    status: np.ndarray
    min_clearance: np.ndarray
    time_in_reactive: np.ndarray
    entered_repulsive: np.ndarray
    started_in_repulsive: np.ndarray
    final_path_error: np.ndarray
    path_error_decreasing: np.ndarray
    stalled: np.ndarray
    switches: np.ndarray
    min_dwell_time: np.ndarray
    time_in_mode2: np.ndarray
    progress: np.ndarray
    max_idle: np.ndarray
    passes: np.ndarray
    passing: np.ndarray
    last_exit: np.ndarray
    rejoined: np.ndarray
    rejoin_time: np.ndarray
    last_on_path: np.ndarray
    steps_accepted: np.ndarray
    steps_rejected: np.ndarray

    def counts(self) -> dict[Status, int]:
        """How many trajectories ended with each status."""
        return {status: int(np.sum(self.status == status)) for status in BATCH_STATUSES}


def batch_result(starts: np.ndarray, out: dict) -> BatchResult:
    """The :class:`BatchResult` of the loops' outputs ``out`` (the arrays by name: ``final``, ``stop``,
    ``status`` (indices into :data:`BATCH_STATUSES`), ``clearance``, ``reactive``, ``path_error``,
    ``decreasing``, ``switches``, ``dwell``, ``mode2``, ``track`` ``(N, len(TRACK_FIGURES))``,
    ``started`` ``(N,)`` (absent: False) and ``counts`` ``(N, 2)``: the accepted and rejected steps;
    absent: not counted, −1) from the starts
    ``(N, d)``."""
    track, counted = out["track"], out.get("counts", np.full((len(starts), 2), -1, dtype=np.int64))
    status = np.array([str(s) for s in BATCH_STATUSES])[out["status"]]
    return BatchResult(
        initial=starts, final_states=out["final"], t_stop=out["stop"], status=status,
        min_clearance=out["clearance"], time_in_reactive=out["reactive"],
        entered_repulsive=status == Status.ENTERED_REPULSIVE_AREA, final_path_error=out["path_error"],
        started_in_repulsive=out.get("started", np.zeros(len(starts), dtype=bool)),
        path_error_decreasing=out["decreasing"], stalled=status == Status.STALLED,
        switches=out["switches"], min_dwell_time=out["dwell"], time_in_mode2=out["mode2"],
        progress=track[:, 0], max_idle=track[:, 1], passes=track[:, 2].astype(np.int64),
        passing=track[:, 3] > 0.0, last_exit=track[:, 4], rejoined=track[:, 5] > 0.0,
        rejoin_time=track[:, 6], last_on_path=track[:, 7],
        steps_accepted=counted[:, 0], steps_rejected=counted[:, 1],
    )  # fmt: skip

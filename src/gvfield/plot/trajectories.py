"""Trajectories in the plane: the path of a run (coloured by mode σ), its start and the robot's poses.

:func:`trajectory_until` cuts a run at a time (the last state interpolated), which the snapshots and the
animations draw; :func:`plot_trajectory` draws a run.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model.implicit import nonfinite_allowed
from .spatial import headings
from .style import MODE_COLORS, new_axes

__all__ = ["plot_trajectory", "trajectory_until"]


def trajectory_until(trajectory: Any, until: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, states, σ) of the samples at times ≤ ``until``, ending with the state at ``until`` itself.

    The end state is interpolated linearly between the two samples around ``until`` (σ of the earlier);
    ``until=None`` (or past the end) gives every sample.
    """
    times, states, sigma = trajectory.t, trajectory.states, trajectory.sigma
    if until is None or until >= times[-1]:
        return times, states, sigma
    keep = int(np.searchsorted(times, until, side="right"))
    if keep == 0:
        return times[:1], states[:1], sigma[:1]
    end = np.array([np.interp(until, times, states[:, j]) for j in range(states.shape[1])])
    return np.r_[times[:keep], until], np.vstack([states[:keep], end]), np.r_[sigma[:keep], sigma[keep - 1]]


def _pose_indices(times: np.ndarray, poses: int | Sequence[float]) -> np.ndarray:
    """The sample at or before each pose time (``poses`` times, or that many spread evenly in time)."""
    if isinstance(poses, (int, np.integer)):
        poses = np.linspace(times[0], times[-1], int(poses)) if poses > 0 else []
    return np.clip(np.searchsorted(times, np.asarray(poses, dtype=float) + 1e-9, side="right") - 1, 0, None)


@nonfinite_allowed()
def plot_trajectory(
    trajectory: Any,
    ax: Any = None,
    color: str | None = None,
    poses: int | Sequence[float] = 0,
    label: str | None = None,
    *,
    until: float | None = None,
    lw: float = 1.4,
    ms: float = 9,
) -> list[Any]:
    """A trajectory in the plane: its path, a dot at the start and robot poses as triangles.

    Without ``color``, a switching trajectory is coloured by its mode σ (:data:`MODE_COLORS`: σ = 1 the
    composite field, σ = 2 the perturbed reactive field χ_Rδ), one line per run of equal σ (each joined
    to the previous run's last sample); a single-mode trajectory is drawn in its mode's colour.

    Parameters
    ----------
    trajectory
        A :class:`~gvfield.simulation.simulator.Trajectory` (``t``, ``states`` ``(N, n_state)``, ``sigma``).
    poses
        Times (or a count, spread evenly over the time drawn) of pose triangles: at the last sample at
        or before each time, a triangle points along the heading θ (of a unicycle's state (x, y, θ)) or
        the direction of motion (a single integrator); coloured as the line there.
    until
        Draw only up to this time (the last point interpolated: :func:`trajectory_until`).

    Returns
    -------
    list
        The artists: the line(s), then the start marker, then one marker per pose.
    """
    ax = new_axes(ax)
    times, states, sigma = trajectory_until(trajectory, until)
    positions = states[:, :2]
    colors = _sample_colors(sigma, color)
    artists = []
    breaks = np.flatnonzero(np.diff(sigma)) + 1 if color is None else np.array([], dtype=int)
    for n, (start, stop) in enumerate(zip(np.r_[0, breaks], np.r_[breaks, len(sigma)], strict=True)):
        piece = positions[max(start - 1, 0) : stop]
        artists += ax.plot(*piece.T, color=colors[start], lw=lw, label=label if n == 0 else None)
    artists += ax.plot(*positions[0], "o", color=colors[0], ms=4)
    theta = headings(states, 2)
    for k in _pose_indices(times, poses):
        marker = (3, 0, np.degrees(theta[k]) - 90)
        artists += ax.plot(*positions[k], marker=marker, ms=ms, color=colors[k], ls="")
    return artists


def _sample_colors(sigma: np.ndarray, color: str | None) -> list[str]:
    if color is not None:
        return [color] * len(sigma)
    return [MODE_COLORS.get(int(s), "tab:purple") for s in sigma]

"""How a simulation ended: one vocabulary for :func:`~gvfield.simulate`, :func:`~gvfield.simulate_batch`,
the controller and the command line.

A :class:`Status` is a :class:`enum.StrEnum`: it compares equal to its value (``run.status ==
"completed"``), prints as it, and goes into JSON and NumPy string arrays unchanged.
"""

from __future__ import annotations

from enum import StrEnum, unique

__all__ = ["BATCH_STATUSES", "STATUSES", "Status"]


@unique
class Status(StrEnum):
    """The outcome of one trajectory.

    Members
    -------
    COMPLETED
        Integrated to the final time.
    REACHED_SINGULAR_SET
        Stopped at a point where the field (or the robot's command) is undefined: a zero of a vector the
        field normalizes, or of a car's horizontal field.
    ENTERED_REPULSIVE_AREA
        Crossed into a closed repulsive area (a safety violation).
    STALLED
        Completed, but stopped moving: the speed stayed below the stall speed for the stall time (a
        deadlock at a stable equilibrium).
    MAX_STEPS
        The adaptive integrator ran out of steps or segments, or its step fell below the spacing of t
        where the field is finite (a stiff field; :func:`~gvfield.simulate` only).
    DIVERGED
        The field stopped being finite along the trajectory: in :func:`~gvfield.simulate` every trial step
        into where the field (or a stage's state) is not finite was rejected until the step fell below the
        spacing of t; in :func:`~gvfield.simulate_batch` the fixed-step integration produced a non-finite
        state (the step is too long for the field). The trajectory so far is kept.
    """

    COMPLETED = "completed"
    REACHED_SINGULAR_SET = "reached_singular_set"
    ENTERED_REPULSIVE_AREA = "entered_repulsive_area"
    STALLED = "stalled"
    MAX_STEPS = "max_steps"
    DIVERGED = "diverged"


#: The statuses :func:`~gvfield.simulate` can end with, in the order of its docs.
STATUSES = (
    Status.COMPLETED, Status.REACHED_SINGULAR_SET, Status.ENTERED_REPULSIVE_AREA, Status.STALLED,
    Status.MAX_STEPS, Status.DIVERGED,
)  # fmt: skip
#: The statuses of :func:`~gvfield.simulate_batch`; a kernel writes the index of its status in this tuple.
BATCH_STATUSES = (
    Status.COMPLETED, Status.REACHED_SINGULAR_SET, Status.ENTERED_REPULSIVE_AREA, Status.STALLED,
    Status.DIVERGED,
)  # fmt: skip

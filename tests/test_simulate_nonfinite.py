"""Nothing is lost to an exception (issue 15, item 12): where the field stops being finite — outside its
domain, or a Runge–Kutta stage that overflows near a steep obstacle — both engines of ``simulate`` reject
the trial step, retry it shorter, and end ``diverged`` with the trajectory so far when it cannot be
shortened further; they never raise."""

from __future__ import annotations

import numpy as np
import pytest

import gvfield as gv
from gvfield.simulation.simulator import STATUSES


def _square(ox: float, oy: float, ca: float, sa: float, s: float) -> str:
    """The paper's curved square, rotated, shifted and scaled by s (steep: unscaled, minimum −2)."""
    u = f"(((x-({ox}))*({ca})+(y-({oy}))*({sa}))*({s}))"
    v = f"(((x-({ox}))*({sa})-(y-({oy}))*({ca}))*({s}))"
    return f"2*{u}**4+2*{v}**4-3*{u}**2*{v}**2-2"


def _steep_switching() -> gv.SwitchingField:
    """The reproducer of the issue: one DOP853 stage of mode (2, 1) lands far outside at t ≈ 1.27 (its
    χ_Rδ, unnormalized, has norm 15–40 there), the next ones grow to 1e19, 1e131 and NaN."""
    obstacles = [
        gv.Obstacle(
            gv.Implicit(_square(0.40813, -1.07807, 0.99998, 0.00690, 2.98987)), c=-1.38046, k=0.34999
        ),
        gv.Obstacle(
            gv.Implicit(_square(3.16963, -0.34745, -0.97220, 0.23417, 2.84385)), c=-1.53976, k=1.08466
        ),
    ]
    path = gv.Implicit("0.0987573*x**2 + 0.588077*y**2 - 1")
    composite = gv.CompositeField(path, obstacles, k=1.0, l1=0.1, l2=0.1)
    return gv.SwitchingField(
        composite, epsilon=0.1, delta=[0.34511, 0.38494], k_delta=[0.34999, 1.08466], normalized=False
    )


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_stage_that_overflows_rejects_the_step_instead_of_raising(engine: str) -> None:
    run = gv.simulate(_steep_switching(), (2.3142894675562613, -1.536870664911075), 2.0, engine=engine)
    assert run.engine == engine
    assert run.status == "completed", run.message
    assert run.t[-1] == 2.0 and np.all(np.isfinite(run.states))


def test_a_field_that_ends_gives_diverged_with_the_trajectory_so_far_on_both_engines() -> None:
    field = gv.CompositeField(gv.Implicit("y + 1e-6*sqrt(x + 3)"), [])  # defined for x ≥ −3 only
    runs = [gv.simulate(field, (0.0, 0.5), 10.0, engine=engine) for engine in ("compiled", "python")]
    for run in runs:
        assert run.status == "diverged" and run.status in STATUSES
        assert "stopped being finite after t = 3.06" in run.message
        assert np.all(np.isfinite(run.states)) and abs(run.states[-1, 0] + 3.0) < 1e-6  # up to the edge
        assert 3.0 < run.t[-1] < 3.1 and run.metrics is not None
    assert abs(runs[0].t[-1] - runs[1].t[-1]) < 1e-9


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_start_where_the_field_is_not_finite_ends_at_once(engine: str) -> None:
    field = gv.CompositeField(gv.Implicit("y + 1e-6*sqrt(x + 3)"), [])
    run = gv.simulate(field, (-4.0, 0.5), 10.0, engine=engine)
    assert run.status == "diverged"
    assert run.t[-1] == 0.0 and np.array_equal(run.states[-1], [-4.0, 0.5])

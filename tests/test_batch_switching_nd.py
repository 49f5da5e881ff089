"""The compiled switching kernels and the controller's switching mode in ℝ³: agree with simulate().

Fields: Simulation II lifted to ℝ³ (``LIFTED`` of tests/test_switching_nd.py: the composite field deadlocks
from the paper's three starts (x, y, 0), the switching field escapes) and Simulation IV with switching.
Building a 3D SwitchingField takes seconds and each kernel structure seconds of numba compilation, so the
fields, the batches and the references are built once per module.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import lifted_simulation2, lifted_switching, simulation4_switching

from gvfield import Dubins3D, SingleIntegrator, SwitchingField, simulate
from gvfield.batch.simulator import simulate_batch
from gvfield.batch.switching import switching_arrays, switching_module
from gvfield.control.controller import Controller
from gvfield.model.hybrid import COMPOSITE, Mode
from gvfield.paper import SIMULATION2_STARTS, SIMULATION4_CAR_START, SIMULATION4_START

T_LIFTED, T_SIM4, DT = 50.0, 30.0, 1e-3
REFERENCE = {"rtol": 1e-11, "atol": 1e-13}
LIFTED_STARTS = np.array([(*start, 0.0) for start in SIMULATION2_STARTS])
SIM4_STARTS = np.array([SIMULATION4_START, (-1.0, 2.5, -0.5), (-4.0, 0.3, 0.2)])
CAR = Dubins3D(speed=1.0, k_theta=3.0)


LIFTED = lifted_simulation2()


@pytest.fixture(scope="module")
def lifted() -> SwitchingField:
    return lifted_switching()


@pytest.fixture(scope="module")
def sim4() -> SwitchingField:
    return simulation4_switching()


@pytest.fixture(scope="module")
def lifted_runs(lifted):
    """The batch on the lifted field from the three starts, and the accurate references."""
    batch = simulate_batch(lifted, LIFTED_STARTS, T_LIFTED, dt=DT)
    return batch, [simulate(lifted, start, T_LIFTED, **REFERENCE) for start in LIFTED_STARTS]


@pytest.fixture(scope="module")
def sim4_runs(sim4):
    batch = simulate_batch(sim4, SIM4_STARTS, T_SIM4, dt=DT)
    return batch, [simulate(sim4, start, T_SIM4, **REFERENCE) for start in SIM4_STARTS]


def _switch_times(run) -> list[float]:
    return [e.t for e in run.events if e.kind.startswith("switch")]


def _assert_agree(batch, references, atol: float = 1e-6) -> None:
    """Statuses, final states, switches, dwell times and time in mode 2 as in the references."""
    for i, reference in enumerate(references):
        assert batch.status[i] == reference.status == "completed"
        np.testing.assert_allclose(batch.final_states[i], reference.final_state, atol=atol)
        assert batch.switches[i] == reference.metrics.switches >= 2
        assert batch.min_dwell_time[i] == pytest.approx(reference.metrics.min_dwell_time, abs=atol)
        assert batch.time_in_mode2[i] == pytest.approx(reference.metrics.time_in_mode2, abs=atol)
        np.testing.assert_allclose(batch.min_clearance[i], reference.metrics.min_clearance, atol=1e-3)
    assert not batch.entered_repulsive.any()


@pytest.mark.parametrize("runs", ["lifted_runs", "sim4_runs"])
def test_switching_batch_agrees_with_simulate(runs, request):
    _assert_agree(*request.getfixturevalue(runs))


def test_the_lifted_deadlock_escapes_in_the_batch(lifted_runs):
    stuck = simulate_batch(LIFTED, LIFTED_STARTS, T_LIFTED, dt=5e-3)
    assert list(stuck.status) == ["stalled"] * 3
    batch, _ = lifted_runs
    assert list(batch.status) == ["completed"] * 3
    assert np.all(batch.final_path_error < 1e-3)
    np.testing.assert_allclose(batch.final_states[:, 2], 0.0, atol=1e-9)  # the plane z = 0 is invariant


@pytest.mark.parametrize("runs", ["lifted_runs", "sim4_runs"])
def test_no_zeno_behaviour(runs, request):
    batch, references = request.getfixturevalue(runs)
    assert np.all(batch.switches >= 2)
    assert np.all(batch.min_dwell_time > 0.1)
    for i, reference in enumerate(references):
        assert np.min(np.diff(_switch_times(reference))) == pytest.approx(batch.min_dwell_time[i], abs=1e-6)


def test_a_coarse_step_takes_the_same_switches(lifted, lifted_runs):
    coarse = simulate_batch(lifted, LIFTED_STARTS, T_LIFTED, dt=0.02)
    fine, _ = lifted_runs
    assert list(coarse.status) == ["completed"] * 3
    np.testing.assert_array_equal(coarse.switches, fine.switches)
    assert np.all(coarse.min_dwell_time > 0.1)


@pytest.mark.parametrize(("field", "runs"), [("lifted", "lifted_runs"), ("sim4", "sim4_runs")])
def test_event_points_agree_with_simulate(field, runs, request):
    # the kernel's bisection from a reference sample shortly before each switch: the same time and point
    system, (_, references) = request.getfixturevalue(field), request.getfixturevalue(runs)
    module, q, sw = switching_module(system)
    band, exits = switching_arrays(system)
    params = system.composite.compiled.params
    c = np.array([o.c for o in system.composite.obstacles])
    values = np.empty(len(c))
    for reference in references:
        events = [e for e in reference.events if e.kind.startswith("switch")]
        for event in events:
            k = np.flatnonzero(reference.t < event.t - 1e-3)[-1]
            x, t = reference.states[k], float(reference.t[k])
            mode = -1 if reference.sigma[k] == 1 else event.obstacle
            module.obstacle_values(*x, t, q, values)
            h = event.t - t + 1e-3
            assert h < 0.05
            found = module.event_point(*x, t, h, params, q, sw, mode, band, exits, values, 0, 0, c)
            assert found[0] == pytest.approx(event.t, abs=1e-8)
            np.testing.assert_allclose(found[1:], event.state, atol=1e-8)


def test_dubins3d_batch_on_a_switching_field_agrees_with_simulate(lifted, sim4):
    for system, poses in [
        (lifted, np.column_stack([LIFTED_STARTS, np.full(3, np.pi / 2)])),
        (sim4, np.array([SIMULATION4_CAR_START])),
    ]:
        batch = simulate_batch(system, poses, T_SIM4, dt=DT, robot=CAR)
        assert batch.final_states.shape == (len(poses), 4)
        references = [simulate(system, pose, T_SIM4, robot=CAR, **REFERENCE) for pose in poses]
        _assert_agree(batch, references, atol=1e-5)


def _mode(sigma: int, obstacle: int) -> Mode:
    return COMPOSITE if sigma == 1 else Mode(2, max(obstacle, 0))


def _vector(system, x: np.ndarray, t: float, mode: Mode) -> np.ndarray:
    return system.vector(x, t, mode)


def _replay(system, robot, control, reference, law, stride: int = 1) -> int:
    """Feed the reference samples to the controller in order: its mode is the reference's, and its command
    the law in that mode; returns how many commands were compared.

    A switch is sampled twice, before and after, at a state on the guard (up to round-off), and the flow
    of the new mode leaves the guard's set at once (e.g. χ_Rδ drives φᵢ out of the band): for the sample
    before the switch the controller gets the state a step of 1e-6 further along the old mode's flow.
    """
    t, states, sigma = reference.t, reference.states, reference.sigma
    checked = 0
    for k in range(len(t)):
        state = states[k]
        if k + 1 < len(t) and t[k + 1] == t[k] and sigma[k + 1] != sigma[k]:
            mode = _mode(sigma[k], control.mode)
            command = control(state + 1e-6 * robot.derivative(system, state, t[k], mode), t[k])
            assert control.mode == (-1 if sigma[k + 1] == 1 else 0)
            continue
        command = control(state, t[k])
        assert control.mode == (-1 if sigma[k] == 1 else 0)
        if k % stride == 0:
            expected = law(system, state, t[k], _mode(sigma[k], 0))
            np.testing.assert_allclose(command, expected, rtol=1e-10, atol=1e-12)
            checked += 1
    return checked


def test_controller_on_the_lifted_switching_field(lifted, lifted_runs):
    _, references = lifted_runs
    control = Controller(lifted)
    command = control(LIFTED_STARTS[0], 0.0)
    assert isinstance(command, np.ndarray) and command.shape == (3,)
    for reference in references:
        control.reset()
        assert _replay(lifted, SingleIntegrator(), control, reference, _vector, stride=7) > 100
    assert control.mode == -1


def test_controller_on_simulation4_with_switching(sim4, sim4_runs):
    _, references = sim4_runs
    control = Controller(sim4)
    for reference in references:
        control.reset()
        assert _replay(sim4, SingleIntegrator(), control, reference, _vector, stride=7) > 100


def test_dubins3d_controller_on_a_switching_field(lifted):
    pose = (*LIFTED_STARTS[0], np.pi / 2)
    reference = simulate(lifted, pose, 25.0, robot=CAR, **REFERENCE)
    assert len(_switch_times(reference)) >= 2
    control = Controller(lifted, CAR)
    u_theta, u_z = control(pose, 0.0)
    assert isinstance(u_theta, float) and isinstance(u_z, float)
    control.reset()
    assert _replay(lifted, CAR, control, reference, CAR.commands, stride=5) > 100


def test_closed_loop_controller_switches_as_simulate(lifted):
    # explicit Euler at 1 kHz with the controller: a control loop; the switch times are the simulated ones
    control, state, t, switches, mode = Controller(lifted), LIFTED_STARTS[0].copy(), 0.0, [], -1
    while t < 25.0:
        command = control(state, t)
        if control.mode != mode:
            switches.append(t)
            mode = control.mode
        state, t = state + DT * command, t + DT
    expected = _switch_times(simulate(lifted, LIFTED_STARTS[0], 25.0))
    assert len(switches) == len(expected) == 4
    np.testing.assert_allclose(switches, expected, atol=0.01)

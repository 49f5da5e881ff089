"""The in-process measurements of ``gvfield bench interactive``: each against its baseline in the same run.

- :func:`simulate_vs_solve_ivp` — the event-exact :func:`~gvfield.simulation.simulator.simulate` against
  ``scipy.integrate.solve_ivp(method="DOP853")`` with the same tolerances (``simulate``'s defaults, read
  from its signature) driven by the compiled single-point call ``field.at``;
- :func:`kernel_rates` — Simulation IV's field and Jacobian against the NumPy reference, and the time per
  point and per term of Simulation IV against Simulation I (the timers of :mod:`gvfield.bench.field`);
- :func:`batch_accuracy` — ``simulate_batch`` on Simulation I against a ``solve_ivp`` loop on the compiled
  ``field.at``, with the final-state errors of both against a ``solve_ivp(rtol=1e-12)`` reference (the
  starts of :func:`gvfield.bench.simulate.random_starts`).

Each returns a mapping of plain numbers (seconds, rates, errors); :mod:`gvfield.bench.interactive` turns
them into rows.
"""

from __future__ import annotations

import inspect
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from ..batch.simulator import simulate_batch
from ..paper.simulations import simulation1, simulation4
from ..simulation.simulator import simulate
from .field import best_rate, best_rates
from .simulate import random_starts

__all__ = [
    "REFERENCE_TOLERANCES",
    "batch_accuracy",
    "kernel_rates",
    "simulate_vs_solve_ivp",
    "solve_ivp_final",
]

#: (rtol, atol) of the reference trajectories of :func:`batch_accuracy`.
REFERENCE_TOLERANCES = (1e-12, 1e-14)


def solve_ivp_final(field, x0, t_final: float, rtol: float, atol: float) -> np.ndarray:
    """The final state of ``solve_ivp(method="DOP853")`` on ``ẋ = field.at(x, t)`` over [0, t_final]."""
    solution = solve_ivp(
        lambda t, y: field.at(y, t), (0.0, t_final), np.asarray(x0, dtype=float),
        method="DOP853", rtol=rtol, atol=atol,
    )  # fmt: skip
    if not solution.success:
        raise RuntimeError(f"solve_ivp from {tuple(x0)}: {solution.message}")
    return solution.y[:, -1]


def simulate_vs_solve_ivp(start: tuple[float, ...], t_final: float, repeats: int) -> dict[str, float]:
    """Simulation I from ``start`` over ``t_final``: median seconds of ``simulate`` and of ``solve_ivp``
    with ``simulate``'s default rtol/atol on ``field.at`` (``repeats`` rounds, the two in turn, after a
    short untimed run of each), the largest final-state difference, the tolerances and the status."""
    parameters = inspect.signature(simulate).parameters
    rtol, atol = parameters["rtol"].default, parameters["atol"].default
    field = simulation1()
    simulate(field, start, 1.0)  # compile (or load) the kernels and the simulator's paths first
    solve_ivp_final(field, start, 1.0, rtol, atol)
    exact, plain = [], []
    for _ in range(repeats):
        began = time.perf_counter()
        trajectory = simulate(field, start, t_final)
        exact.append(time.perf_counter() - began)
        began = time.perf_counter()
        final = solve_ivp_final(field, start, t_final, rtol, atol)
        plain.append(time.perf_counter() - began)
    return {
        "simulate_s": statistics.median(exact),
        "solve_ivp_s": statistics.median(plain),
        "difference": float(np.max(np.abs(trajectory.final_state - final))),
        "rtol": rtol,
        "atol": atol,
        "status": str(trajectory.status),
        "events": len(trajectory.events),
    }


def _terms(field) -> int:
    """The terms of χ_c: the path's and one per obstacle."""
    return 1 + len(field.obstacles)


def kernel_rates(points: int, rounds: int) -> dict[str, float]:
    """Points per second of the public calls ``field(points)`` and ``field.jacobian(points)`` (compiled,
    fastest of ``rounds``) and of the NumPy reference (on a tenth of the points, a fiftieth for the
    Jacobian), for Simulation IV in [−4, 4]³ (as :func:`gvfield.bench.field.higher_dimensions`), and the
    compiled field of Simulation I in [−4, 4]² (as :func:`gvfield.bench.field.main`), the two interleaved.
    ``per_term_ratio`` is (seconds per point per term, Simulation IV) / (the same, Simulation I)."""
    rng = np.random.default_rng(2)
    planar, spatial = simulation1(), simulation4()
    flat = rng.uniform(-4.0, 4.0, (points, 2))
    cube = rng.uniform(-4.0, 4.0, (points, 3))
    for field, sample in ((planar, flat), (spatial, cube)):  # compile (or load) first
        field(sample, on_singular="zero")
        field.jacobian(sample[:1000], on_singular="zero")
        field(sample[:100], on_singular="zero", backend="numpy")
        field.jacobian(sample[:100], on_singular="zero", backend="numpy")
    rates = best_rates(
        {
            "planar": lambda: planar(flat, on_singular="zero"),
            "field": lambda: spatial(cube, on_singular="zero"),
        },
        points,
        rounds,
    )
    tenth, fiftieth = cube[: points // 10], cube[: points // 50]
    reference = best_rate(lambda: spatial(tenth, on_singular="zero", backend="numpy"), len(tenth), 3)
    jacobian = best_rate(lambda: spatial.jacobian(cube, on_singular="zero"), points, max(3, rounds // 3))
    jacobian_ref = best_rate(
        lambda: spatial.jacobian(fiftieth, on_singular="zero", backend="numpy"), len(fiftieth), 3
    )
    per_term = (1.0 / rates["field"] / _terms(spatial)) / (1.0 / rates["planar"] / _terms(planar))
    return {
        "field": rates["field"], "field_numpy": reference, "field_ratio": rates["field"] / reference,
        "jacobian": jacobian, "jacobian_numpy": jacobian_ref, "jacobian_ratio": jacobian / jacobian_ref,
        "planar": rates["planar"], "planar_terms": _terms(planar), "spatial_terms": _terms(spatial),
        "per_term_ratio": per_term,
    }  # fmt: skip


def batch_accuracy(starts: int, t_final: float, dt: float, subset: int, rtol: float) -> dict[str, float]:
    """``simulate_batch`` on Simulation I (``starts`` random starts over ``t_final``, step ``dt``) against a
    loop of ``solve_ivp(rtol, atol = rtol/100)`` on ``field.at`` over the first ``subset`` starts.

    Returns the batch's seconds and seconds per trajectory, the loop's seconds per trajectory, their ratio
    (loop / batch), the final-state errors ‖x(T) − x_ref(T)‖ of both on the subset (largest and median)
    against the reference of :data:`REFERENCE_TOLERANCES`, and the batch's completed trajectories.
    """
    field = simulation1()
    x0 = random_starts(field, starts)
    simulate_batch(field, x0[:4], 0.1, dt=dt)  # compile (or load) the kernel first
    began = time.perf_counter()
    batch = simulate_batch(field, x0, t_final, dt=dt, progress=False)
    batch_s = time.perf_counter() - began
    chosen = x0[:subset]
    solve_ivp_final(field, chosen[0], 1.0, rtol, rtol / 100)
    began = time.perf_counter()
    loop = np.array([solve_ivp_final(field, x, t_final, rtol, rtol / 100) for x in chosen])
    loop_s = (time.perf_counter() - began) / len(chosen)
    reference = np.array([solve_ivp_final(field, x, t_final, *REFERENCE_TOLERANCES) for x in chosen])
    batch_error = np.linalg.norm(batch.final_states[:subset] - reference, axis=-1)
    loop_error = np.linalg.norm(loop - reference, axis=-1)
    per_batch = batch_s / len(x0)
    return {
        "starts": len(x0), "subset": len(chosen), "batch_s": batch_s, "per_batch_s": per_batch,
        "per_loop_s": loop_s, "ratio": loop_s / per_batch,
        "batch_error_max": float(batch_error.max()), "batch_error_median": float(np.median(batch_error)),
        "loop_error_max": float(loop_error.max()), "loop_error_median": float(np.median(loop_error)),
        "completed": int(np.sum(batch.status == "completed")),
    }  # fmt: skip

"""The in-process measurements of ``gvfield bench interactive``: each against its baseline in the same run.

- :func:`simulate_vs_solve_ivp` — the event-exact :func:`~gvfield.simulation.simulator.simulate` against
  ``scipy.integrate.solve_ivp(method="DOP853")`` with the same tolerances (``simulate``'s defaults, read
  from its signature) driven by the compiled single-point call ``field.at``;
- :func:`kernel_rates` — Simulation IV's field and Jacobian against the NumPy reference, and the time per
  point and per term of Simulation IV against Simulation I (the timers of :mod:`gvfield.bench.field`);
- :func:`batch_accuracy` — ``simulate_batch`` on Simulation I against a ``solve_ivp`` loop on the compiled
  ``field.at``, with the final-state errors of both against a ``solve_ivp(rtol=1e-12)`` reference (the
  starts of :func:`gvfield.bench.simulate.random_starts`): RK4 at a fixed step and at the largest step of
  a list whose error is still the loop's or less (:func:`largest_step`), and the adaptive DOP853 batch
  (``method="dop853"``) at the loosest rtol of a list whose error is the loop's or less.

Each returns a mapping of plain numbers (seconds, rates, errors); :mod:`gvfield.bench.interactive` turns
them into rows.
"""

from __future__ import annotations

import inspect
import math
import statistics
import time
from collections.abc import Callable, Sequence
from typing import Any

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
    "largest_step",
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


def largest_step(error: Callable[[float], float], candidates: Sequence[float], bound: float) -> float | None:
    """The largest step ``dt`` of ``candidates`` with ``error(dt) ≤ bound``, or None if none has.

    The candidates are tried from the largest down and the first that passes is returned, so ``error`` is
    called only until then, and the choice depends on the errors alone (never on a time): deterministic
    where ``error`` is. The error need not be monotone in ``dt``: a larger candidate that fails does not
    exclude a smaller one.
    """
    for dt in sorted(candidates, reverse=True):
        if error(dt) <= bound:
            return dt
    return None


def _final_errors(finals: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """‖x(T) − x_ref(T)‖ per trajectory: ``(k, n)`` finals against ``(k, n)`` references → ``(k,)``."""
    return np.linalg.norm(finals - reference, axis=-1)


def _timed_batch(
    field, x0: np.ndarray, t_final: float, dt: float, reference: np.ndarray, **options: Any
) -> dict[str, Any]:
    """One timed ``simulate_batch`` of all the starts at step ``dt`` (or with ``options``, e.g. DOP853's):
    seconds, seconds per trajectory, the final-state errors on the first ``len(reference)`` starts
    (largest, median), the completed trajectories, and (key ``"result"``, not a plain number) the
    :class:`BatchResult`."""
    began = time.perf_counter()
    batch = simulate_batch(field, x0, t_final, dt=dt, progress=False, **options)
    seconds = time.perf_counter() - began
    error = _final_errors(batch.final_states[: len(reference)], reference)
    return {
        "s": seconds, "per_s": seconds / len(x0), "error_max": float(error.max()),
        "error_median": float(np.median(error)), "completed": int(np.sum(batch.status == "completed")),
        "result": batch,
    }  # fmt: skip


def _agreement(fixed, chosen) -> dict[str, Any]:
    """How the batch at the chosen step ends against the batch at the fixed step, start by start: the
    starts whose status differs, the largest difference of the stop times, the statuses' counts."""
    counts = {str(status): count for status, count in chosen.counts().items() if count}
    return {
        "status_changes": int(np.sum(fixed.status != chosen.status)),
        "stop_difference": float(np.max(np.abs(fixed.t_stop - chosen.t_stop))),
        "step_statuses": counts,
    }


def _dop853_options(rtol: float) -> dict[str, Any]:
    """``simulate_batch``'s keywords of DOP853 at ``rtol`` with the solve_ivp loop's other settings: atol =
    rtol/100 and no bound on the step (``max_step`` inf; the batch's default 0.1 bounds the sampling of its
    figures, which row 8 does not use: it compares final states)."""
    return {"method": "dop853", "rtol": rtol, "atol": rtol / 100, "max_step": math.inf}


def _adaptive(
    field, x0: np.ndarray, t_final: float, reference: np.ndarray, bound: float, tolerances: Sequence[float]
) -> dict[str, Any]:
    """The DOP853 batch at equal accuracy: the loosest rtol of ``tolerances`` (atol = rtol/100; tried from
    the loosest, :func:`largest_step`) whose max final-state error on the first ``len(reference)`` starts is
    at most ``bound``, then all the starts timed at it (at the tightest if none passes). Keys ``dop_…``: the
    chosen rtol (None if none passed), the candidates tried ([rtol, error] pairs), the timed batch's figures
    and its mean accepted and rejected steps per trajectory."""
    subset = x0[: len(reference)]
    tried: list[list[float]] = []

    def error(rtol: float) -> float:
        finals = simulate_batch(field, subset, t_final, progress=False, **_dop853_options(rtol)).final_states
        tried.append([rtol, float(_final_errors(finals, reference).max())])
        return tried[-1][1]

    chosen = largest_step(error, tolerances, bound)
    timed = _timed_batch(
        field, x0, t_final, 0.1, reference, **_dop853_options(min(tolerances) if chosen is None else chosen)
    )
    batch = timed["result"]
    return {
        "dop_rtol": chosen, "dop_equal": chosen is not None and timed["error_max"] <= bound,
        "dop_tried": tried,
        "dop_s": timed["s"], "per_dop_s": timed["per_s"], "dop_error_max": timed["error_max"],
        "dop_error_median": timed["error_median"], "dop_completed": timed["completed"],
        "dop_steps": float(np.mean(batch.steps_accepted)),
        "dop_rejected": float(np.mean(batch.steps_rejected)),
        "result": batch,
    }  # fmt: skip


def batch_accuracy(
    starts: int,
    t_final: float,
    dt: float,
    subset: int,
    rtol: float,
    candidates: Sequence[float],
    tolerances: Sequence[float] = (),
) -> dict[str, Any]:
    """``simulate_batch`` on Simulation I (``starts`` random starts over ``t_final``) at the fixed step
    ``dt`` and at the equal-accuracy step, against a loop of ``solve_ivp(rtol, atol = rtol/100)`` on
    ``field.at`` over the first ``subset`` starts.

    The equal-accuracy step (key ``"step"``) is :func:`largest_step` of ``candidates``: the largest whose
    batch has a largest final-state error ‖x(T) − x_ref(T)‖ on the subset at most the loop's (against
    the reference of :data:`REFERENCE_TOLERANCES`); ``None`` if none has (then the smallest candidate is
    timed and ``"equal"`` is false). Returns, for the fixed step (keys as before: ``batch_s``,
    ``per_batch_s``, ``ratio`` = loop / batch per trajectory, ``batch_error_max``, ``…_median``,
    ``completed``) and for the chosen step (``step_…``), the loop's seconds per trajectory and errors, the
    errors of the candidates tried (``tried``: [dt, error] pairs) and the statuses at the chosen step
    against those at the fixed step (:func:`_agreement`). With DOP853 (``method="dop853"``, keys ``dop_…``
    of :func:`_adaptive`, ``dop_ratio`` = loop / batch per trajectory, ``dop_status_changes`` against the
    fixed step): the loosest of ``tolerances`` (the loop's ``rtol`` if none is given) whose error is the
    loop's or less.
    """
    field = simulation1()
    x0 = random_starts(field, starts)
    simulate_batch(field, x0[:4], 0.1, dt=dt)  # compile (or load) the kernels first
    simulate_batch(field, x0[:4], 0.1, **_dop853_options(rtol))
    chosen = x0[:subset]
    solve_ivp_final(field, chosen[0], 1.0, rtol, rtol / 100)
    began = time.perf_counter()
    loop = np.array([solve_ivp_final(field, x, t_final, rtol, rtol / 100) for x in chosen])
    loop_s = (time.perf_counter() - began) / len(chosen)
    reference = np.array([solve_ivp_final(field, x, t_final, *REFERENCE_TOLERANCES) for x in chosen])
    loop_error = _final_errors(loop, reference)
    tried: list[list[float]] = []

    def error(step: float) -> float:
        finals = simulate_batch(field, chosen, t_final, dt=step, progress=False).final_states
        tried.append([step, float(_final_errors(finals, reference).max())])
        return tried[-1][1]

    step = largest_step(error, candidates, float(loop_error.max()))
    fixed = _timed_batch(field, x0, t_final, dt, reference)
    equal = _timed_batch(field, x0, t_final, min(candidates) if step is None else step, reference)
    adaptive = _adaptive(field, x0, t_final, reference, float(loop_error.max()), tuple(tolerances) or (rtol,))
    adaptive_result = adaptive.pop("result")
    adaptive["dop_ratio"] = loop_s / adaptive["per_dop_s"]
    adaptive["dop_status_changes"] = int(np.sum(fixed["result"].status != adaptive_result.status))
    return adaptive | {
        "starts": len(x0), "subset": len(chosen), "per_loop_s": loop_s,
        "loop_error_max": float(loop_error.max()), "loop_error_median": float(np.median(loop_error)),
        "batch_s": fixed["s"], "per_batch_s": fixed["per_s"], "ratio": loop_s / fixed["per_s"],
        "batch_error_max": fixed["error_max"], "batch_error_median": fixed["error_median"],
        "completed": fixed["completed"], "step": step, "equal": step is not None, "tried": tried,
        "step_batch_s": equal["s"], "per_step_s": equal["per_s"], "step_ratio": loop_s / equal["per_s"],
        "step_error_max": equal["error_max"], "step_error_median": equal["error_median"],
        "step_completed": equal["completed"], **_agreement(fixed["result"], equal["result"]),
    }  # fmt: skip

"""Batch-simulation benchmark on Simulation I (not a test).

10⁴ starts over 20 s: ``simulate_batch`` (compiled, parallel RK4) against a loop of ``simulate``
(DOP853 with events) and against a plain ``scipy.integrate.solve_ivp`` loop on the NumPy reference
field. The loops run on a random subset and are reported per trajectory; the ratios compare the time
per trajectory at matching accuracy (the final states of the batch and of ``simulate`` agree to
1e-6 on the subset; the agreement is printed). Target (issue 3): batch ≥ 30× the ``simulate`` loop.
Also Simulation IV in ℝ³ (the batch kernel generated for n = 3: ``--starts3d`` starts in a box around the
path against a ``simulate`` loop), the switching field of Simulation II in the batch (``--starts-switching``
starts, single integrator and unicycle) and Simulation II lifted to ℝ³ (its three starts, single integrator
and 3D Dubins car), the three baselines of :mod:`gvfield.baselines` (their generated kernels in the batch:
``--starts-baselines`` starts each against a ``simulate`` loop on ``--subset-baselines`` of them, the ratio
measured in the same run), and the median time of one deployment-controller tick (target ≤ 10 µs).

Run: ``gvfield bench simulate [--starts N] [--subset K]`` (or ``make bench``).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp

from gvfield.baselines import BASELINES
from gvfield.batch.simulator import simulate_batch
from gvfield.control.controller import Controller
from gvfield.model.composite import CompositeField
from gvfield.model.curve_path import CurvePath
from gvfield.model.implicit import Implicit
from gvfield.model.obstacle import Obstacle
from gvfield.paper.simulations import (
    SIMULATION2_STARTS,
    SIMULATION4_START,
    simulation1,
    simulation2_switching,
    simulation3,
    simulation4,
)
from gvfield.simulation.robots import Dubins3D, Unicycle
from gvfield.simulation.simulator import simulate
from gvfield.switching.field import SwitchingField

T_FINAL = 20.0


def random_starts(field, count: int, seed: int = 0) -> np.ndarray:
    """Uniform starts in [−4, 4]² outside every closed repulsive area."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(-4.0, 4.0, (3 * count, 2))
    outside = np.all([o.reactive.value(points) > o.c for o in field.obstacles], axis=0)
    return points[outside][:count]


def random_starts_3d(field, count: int, seed: int = 0) -> np.ndarray:
    """Simulation IV's start (2, 1, 1), then uniform starts in [−4.5, 3.5] × [−3.5, 3.5] × [−1.5, 1.5] outside
    the closed repulsive area."""
    rng = np.random.default_rng(seed)
    points = rng.uniform((-4.5, -3.5, -1.5), (3.5, 3.5, 1.5), (2 * count, 3))
    outside = np.all([o.reactive.value(points) > o.c for o in field.obstacles], axis=0)
    return np.vstack([SIMULATION4_START, points[outside][: count - 1]])


def batch_3d(count: int, subset: int, dt: float) -> dict[str, float]:
    """Simulation IV: the 3D batch against a loop of ``simulate``, per trajectory over T_FINAL."""
    field = simulation4()
    starts = random_starts_3d(field, count)
    simulate_batch(field, starts[:4], 0.1, dt=dt)  # compile (or load) the kernel first
    batch, batch_s = timed(lambda: simulate_batch(field, starts, T_FINAL, dt=dt, progress=False))
    loop, loop_s = timed(
        lambda: [simulate(field, s, T_FINAL, rtol=1e-10, atol=1e-12) for s in starts[:subset]]
    )
    finals = np.array([t.final_state for t in loop])
    return {
        "starts": len(starts), "batch_s": batch_s, "per_batch": batch_s / len(starts),
        "per_loop": loop_s / subset, "agree": float(np.max(np.abs(batch.final_states[:subset] - finals))),
        "entered": int(batch.entered_repulsive.sum()),
    }  # fmt: skip


def lifted_switching() -> SwitchingField:
    """Simulation II lifted to ℝ³ (path z = 0, x²/9 + y² = 1; the curved square + z², v = e_z), switching."""
    square = Implicit("2*x**4 + 2*(y+1)**4 - 3*x**2*(y+1)**2 - 2 + z**2")
    obstacle = Obstacle(square, c=-1.5, k=0.4, v=(0, 0, 1), direction=-1)
    composite = CompositeField(CurvePath(["z", "x**2/9 + y**2 - 1"], k=1.0), [obstacle], l1=0.1, l2=0.1)
    return SwitchingField(composite, epsilon=0.1, delta=0.5, k_delta=0.4, normalized=False)


def batch_switching(count: int, dt: float, lifted: SwitchingField) -> dict[str, float]:
    """Seconds of the switching batch over T_FINAL: Simulation II (``count`` random starts, single integrator
    and unicycle) and the lifted field (its three starts (x, y, 0), single integrator and 3D car)."""
    field = simulation2_switching()
    starts = random_starts(field.composite, count)
    poses = np.column_stack([starts, np.random.default_rng(0).uniform(-np.pi, np.pi, len(starts))])
    starts3 = np.array([(*start, 0.0) for start in SIMULATION2_STARTS])
    runs = {
        "2D, single integrator": (field, starts, None),
        "2D, unicycle": (field, poses, Unicycle(speed=1.0, k_theta=3.0)),
        "3D lifted, single integrator": (lifted, starts3, None),
        "3D lifted, Dubins3D": (lifted, np.column_stack([starts3, np.zeros(3)]), Dubins3D(1.0, 3.0)),
    }
    seconds = {}
    for name, (system, x0, robot) in runs.items():
        simulate_batch(system, x0[:2], 0.1, dt=dt, robot=robot)  # compile (or load) the kernel first
        start = time.perf_counter()
        simulate_batch(system, x0, T_FINAL, dt=dt, robot=robot, progress=False)
        seconds[name] = time.perf_counter() - start
    return seconds


def batch_baselines(count: int, subset: int, dt: float) -> dict[str, dict[str, float]]:
    """The baselines (default parameters) on Simulation I: the batch on ``count`` random starts against a
    ``simulate`` loop on the first ``subset`` of them (the tolerances of the composite's loop), per
    trajectory over T_FINAL, with the largest final-state difference and the statuses."""
    field = simulation1()
    starts = random_starts(field, count, seed=1)
    found = {}
    for name, cls in BASELINES.items():
        baseline = cls(field)
        simulate_batch(baseline, starts[:4], 0.1, dt=dt)  # compile (or load) the kernels first
        batch, batch_s = timed(lambda b=baseline: simulate_batch(b, starts, T_FINAL, dt=dt, progress=False))
        loop, loop_s = timed(
            lambda b=baseline: [simulate(b, x, T_FINAL, rtol=1e-10, atol=1e-12) for x in starts[:subset]]
        )
        finals = np.array([t.final_state for t in loop])
        found[f"{name} ({cls.__name__})"] = {
            "batch_s": batch_s, "per_batch": batch_s / len(starts), "per_loop": loop_s / subset,
            "agree": float(np.max(np.abs(batch.final_states[:subset] - finals))),
            "same_status": int(np.sum(batch.status[:subset] == np.array([t.status for t in loop]))),
            "counts": {k: v for k, v in batch.counts().items() if v}, "starts": len(starts),
        }  # fmt: skip
    return found


def print_baselines(baselines: dict, count: int, subset: int, dt: float) -> None:
    """The lines of :func:`batch_baselines`."""
    print(f"baselines on Simulation I, {count:,} starts over {T_FINAL:g} s, batch dt = {dt:g}")
    for name, row in baselines.items():
        print(
            f"  {name:36s} batch {row['batch_s']:6.2f} s total {row['per_batch'] * 1e3:7.3f} ms per "
            f"trajectory; simulate loop {row['per_loop'] * 1e3:7.1f} ms ({subset}); max |final state "
            f"difference| {row['agree']:.1e}, same status {row['same_status']}/{subset}; {row['counts']}"
        )


def timed(function):
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def median_call_us(function, *args, rounds: int = 200, calls: int = 100) -> float:
    """Median over ``rounds`` of the mean time of ``calls`` calls, in microseconds."""
    samples = []
    for _ in range(rounds):
        start = time.perf_counter_ns()
        for _ in range(calls):
            function(*args)
        samples.append((time.perf_counter_ns() - start) / calls / 1000)
    return float(np.median(samples))


def controller_timings(lifted: SwitchingField) -> dict[str, float]:
    """Median time per control tick: single integrator on Simulation I, unicycle on Simulation III, the
    switching fields of Simulation II and of its lift to ℝ³ (mode 1 at (2, 0, 0), mode 2 at (−1, −1.6, 0)),
    the barrier filter on Simulation I where its QP has an active constraint."""
    point = Controller(simulation1())
    car = Controller(simulation3(normalized=True), Unicycle(speed=1.0, k_theta=3.0))
    switching = Controller(simulation2_switching())
    lifted_point, lifted_car = Controller(lifted), Controller(lifted, Dubins3D(1.0, 3.0))
    in_band = Controller(lifted)
    in_band((-1.0, -1.6, 0.0), 0.0)  # inside the band: mode 2 from now on (no exit ball nearby)
    barrier = Controller(BASELINES["barrier"](simulation1()))
    return {
        "single integrator, Simulation I": median_call_us(point, (1.0, -1.0), 0.0),
        "unicycle, Simulation III (moving)": median_call_us(car, (-2.0, -0.9, 3.0), 5.0),
        "switching field, Simulation II": median_call_us(switching, (2.0, 0.0), 0.0),
        "switching field, lifted to 3D": median_call_us(lifted_point, (2.0, 0.0, 0.0), 0.0),
        "switching field, lifted to 3D, mode 2": median_call_us(in_band, (-1.0, -1.6, 0.0), 0.0),
        "switching field, lifted to 3D, Dubins3D": median_call_us(lifted_car, (2.0, 0.0, 0.0, 1.0), 0.0),
        "BarrierFilter, Simulation I, a constraint active": median_call_us(barrier, (0.3, -1.4), 0.0),
    }


def parser() -> argparse.ArgumentParser:
    """The benchmark's options (also ``gvfield bench simulate``)."""
    parser = argparse.ArgumentParser(prog="gvfield bench simulate", description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=10_000)
    parser.add_argument("--subset", type=int, default=16)
    parser.add_argument("--dt", type=float, default=2e-3)
    parser.add_argument("--starts3d", type=int, default=2_000)
    parser.add_argument("--starts-switching", type=int, default=2_000)
    parser.add_argument("--starts-baselines", type=int, default=2_000)
    parser.add_argument("--subset-baselines", type=int, default=4)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark with the command-line arguments ``argv``; prints the rates and ratios."""
    args = parser().parse_args(argv)
    field = simulation1()
    starts = random_starts(field, args.starts)
    simulate_batch(field, starts[:4], 0.1, dt=args.dt)  # compile (or load) the kernel first

    batch, batch_s = timed(lambda: simulate_batch(field, starts, T_FINAL, dt=args.dt, progress=False))
    subset = starts[: args.subset]
    loop, loop_s = timed(lambda: [simulate(field, s, T_FINAL, rtol=1e-10, atol=1e-12) for s in subset])

    def scipy_one(start):
        rhs = lambda t, y: field(y, t, backend="numpy")  # noqa: E731
        return solve_ivp(rhs, (0.0, T_FINAL), start, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]

    plain, plain_s = timed(lambda: [scipy_one(s) for s in subset[:4]])
    finals = np.array([t.final_state for t in loop])
    agree = np.max(np.abs(batch.final_states[: args.subset] - finals))
    agree_plain = np.max(np.abs(np.array(plain) - finals[:4]))
    per_batch = batch_s / len(starts)
    per_loop = loop_s / len(subset)
    per_plain = plain_s / 4
    print(f"Simulation I, {len(starts):,} starts over {T_FINAL:g} s, batch dt = {args.dt:g}")
    print(f"  simulate_batch          {batch_s:8.2f} s total   {per_batch * 1e3:9.3f} ms per trajectory")
    print(f"  simulate loop           {per_loop * 1e3:9.1f} ms per trajectory ({len(subset)} trajectories)")
    print(f"  solve_ivp, NumPy field  {per_plain * 1e3:9.1f} ms per trajectory (4 trajectories)")
    print(f"  statuses: {batch.counts()}")
    print(
        f"  max |final state difference|: batch vs simulate {agree:.1e}, "
        f"solve_ivp vs simulate {agree_plain:.1e}"
    )
    three = batch_3d(args.starts3d, args.subset, args.dt)
    print(f"Simulation IV (3D), {three['starts']:,} starts over {T_FINAL:g} s, batch dt = {args.dt:g}")
    print(
        f"  simulate_batch          {three['batch_s']:8.2f} s total   {three['per_batch'] * 1e3:9.3f} ms per "
        f"trajectory; simulate loop {three['per_loop'] * 1e3:.1f} ms per trajectory ({args.subset})"
    )
    print(
        f"  entered a repulsive area: {three['entered']}; max |final state difference| {three['agree']:.1e}"
    )
    lifted = lifted_switching()
    count = f"{args.starts_switching:,} starts in 2D, 3 in 3D"
    print(f"switching fields over {T_FINAL:g} s, batch dt = {args.dt:g} ({count})")
    for name, seconds in batch_switching(args.starts_switching, args.dt, lifted).items():
        print(f"  simulate_batch, {name:30s} {seconds:8.2f} s total")
    baselines = batch_baselines(args.starts_baselines, args.subset_baselines, args.dt)
    print_baselines(baselines, args.starts_baselines, args.subset_baselines, args.dt)
    for name, microseconds in controller_timings(lifted).items():
        print(f"  controller tick, {name}: median {microseconds:.2f} us   (target <= 10 us)")
    print("ratios (time per trajectory)")
    print(f"  simulate loop / batch        {per_loop / per_batch:8.0f}x   (target >= 30x)")
    print(f"  solve_ivp loop / batch       {per_plain / per_batch:8.0f}x")
    print(f"  3D: simulate loop / batch    {three['per_loop'] / three['per_batch']:8.0f}x")
    for name, row in baselines.items():
        print(f"  {name}: simulate loop / batch {row['per_loop'] / row['per_batch']:8.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())

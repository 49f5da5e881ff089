"""Field-evaluation benchmark on the Simulation I composite field (not a test).

Prints points per second and the ratios, all measured in this one run:

- the compiled kernel (generated from the sympy model) on 10⁶ points, and the public call
  ``field(points)`` around it (validation, flags, the singular-point policy);
- the NumPy reference (``backend="numpy"``);
- a naive per-point Python loop (the NumPy reference called once per point);
- a hand-written fused numba kernel of this one field (the ceiling), allocating its output as the
  compiled kernel does;
- the single-point call ``field.at`` (median);
- the compile time of a new structure (cold, empty cache, in a subprocess) and its warm-cache load.

Targets (issue 2): compiled ≥ 20× the NumPy reference, ≥ 70% of the hand-written ceiling, single-point
call ≤ 5 µs median. Run: ``gvfield bench field [--points N]`` (or ``make bench``).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence

import numba
import numpy as np

from gvfield.paper.simulations import joint_space, simulation1, simulation4

# ---------------------------------------------------------------------------------------------
# The ceiling: Simulation I's normalized composite field written by hand, constants folded in.
# ---------------------------------------------------------------------------------------------
_C45 = math.cos(math.pi / 4)
_ELLIPSES = (  # (ox, oy, cos β, sin β, 1/a², 1/b², c)
    (0.0, -2.0, 1.0, 0.0, 1.0, 4.0, -0.72),
    (2.0, 0.0, _C45, _C45, 1.0, 4.0, -0.72),
    (-2.6, 0.0, 1.0, 0.0, 4.0, 1.0, -0.2),
    (-1.4, 0.0, 1.0, 0.0, 4.0, 1.0, -0.2),
)
_ELL = np.array(_ELLIPSES)


@numba.njit(inline="always", error_model="numpy")
def _blend(f, c):
    if f <= c:
        return 0.0, 1.0
    u = 0.1 / (c - f) - 0.1 / f
    e = math.exp(-abs(u))
    return (1.0 / (1.0 + e), e / (1.0 + e)) if u >= 0.0 else (e / (1.0 + e), 1.0 / (1.0 + e))


@numba.njit(inline="always", error_model="numpy")
def _unit(v0, v1):
    n = math.sqrt(v0 * v0 + v1 * v1)
    return v0 / n, v1 / n


@numba.njit(inline="always", error_model="numpy")
def _hand_point(x, y, ell):
    ps, r0, r1 = 1.0, 0.0, 0.0
    for i in range(4):
        ox, oy, cb, sb, ia, ib, c = ell[i]
        u, v = x - ox, y - oy
        a, b = u * cb + v * sb, u * sb - v * cb
        f = a * a * ia + b * b * ib - 1.0
        if f < 0.0:
            g0 = 2.0 * (a * cb * ia + b * sb * ib)
            g1 = 2.0 * (a * sb * ia - b * cb * ib)
            s, z = _blend(f, c)
            w0, w1 = _unit(-g1 - f * g0, g0 - f * g1)
            r0 += z * w0
            r1 += z * w1
            ps *= s
    d1 = (x - 0.9) ** 2 + (y - 2.0) ** 2
    d2 = (x + 0.9) ** 2 + (y - 2.0) ** 2
    f = d1 * d2 - 0.9
    if f < 0.0:
        g0 = 2.0 * (x - 0.9) * d2 + 2.0 * (x + 0.9) * d1
        g1 = 2.0 * (y - 2.0) * (d1 + d2)
        s, z = _blend(f, -0.23)
        w0, w1 = _unit(-g1 - f * g0, g0 - f * g1)
        r0 += z * w0
        r1 += z * w1
        ps *= s
    if ps > 0.0:
        f = x * x + y * y - 4.0
        w0, w1 = _unit(-2.0 * y - f * 2.0 * x, 2.0 * x - f * 2.0 * y)
        r0 += ps * w0
        r1 += ps * w1
    return r0, r1


@numba.njit(parallel=True, error_model="numpy")
def hand_written(points, ell, out):
    for i in numba.prange(points.shape[0]):
        out[i, 0], out[i, 1] = _hand_point(points[i, 0], points[i, 1], ell)


# ---------------------------------------------------------------------------------------------


def best_rate(function, count: int, repeats: int = 5) -> float:
    """Points per second of the fastest of ``repeats`` runs."""
    return best_rates({"f": function}, count, repeats)["f"]


def best_rates(functions: dict, count: int, rounds: int = 15) -> dict:
    """Points per second of each function, fastest of ``rounds`` runs taken in turn.

    Interleaving the runs exposes every function to the same machine load, so their ratios are fair.
    """
    best = dict.fromkeys(functions, math.inf)
    for _ in range(rounds):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            best[name] = min(best[name], time.perf_counter() - start)
    return {name: count / seconds for name, seconds in best.items()}


_COLD = """
import time, numpy as np
from gvfield import CompositeField, Obstacle, circle, ellipse, Implicit
field = CompositeField(Implicit("x**2/9 + y**2 - 1"),
    [Obstacle(ellipse((0, -1), (1, 0.5)), c=-0.5), Obstacle(circle((3, 0), 0.7), c=-0.3)])
points = np.random.default_rng(0).uniform(-4, 4, (5000, 2))
start = time.perf_counter(); field(points); field(points[:10])
mid = time.perf_counter(); field.jacobian(points); field.jacobian(points[:10])
print(mid - start, time.perf_counter() - mid)
"""


def compile_times() -> tuple[float, float, float]:
    """(field kernels, Jacobian kernels) compile time of a new structure, then the warm load time."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "GVFIELD_CACHE_DIR": cache}
        cold = subprocess.run(
            [sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=True
        )
        warm = subprocess.run(
            [sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=True
        )
    field_s, jac_s = map(float, cold.stdout.split())
    warm_field, warm_jac = map(float, warm.stdout.split())
    return field_s, jac_s, warm_field + warm_jac


def parser() -> argparse.ArgumentParser:
    """The benchmark's options (also ``gvfield bench field``)."""
    parser = argparse.ArgumentParser(prog="gvfield bench field", description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark with the command-line arguments ``argv``; prints the rates and ratios."""
    args = parser().parse_args(argv)
    n = args.points
    field = simulation1()
    points = np.random.default_rng(1).uniform(-4.0, 4.0, (n, 2))
    points[0] = (0.0, 0.0)  # the path's singular point is handled (on_singular="zero")

    public = lambda: field(points, on_singular="zero")  # noqa: E731
    kernel = lambda: field.compiled.field(points, 0.0)  # noqa: E731
    hand = lambda: hand_written(points, _ELL, np.empty_like(points))  # noqa: E731
    public()
    out = np.empty_like(points)
    hand_written(points, _ELL, out)
    naive_points = points[:300]

    rates = best_rates({"kernel": kernel, "public": public, "hand": hand}, n)
    rate_compiled, rate_public, rate_hand = rates["kernel"], rates["public"], rates["hand"]
    rate_numpy = best_rate(lambda: field(points, on_singular="zero", backend="numpy"), n, 3)
    rate_naive = best_rate(
        lambda: [field(p, on_singular="zero", backend="numpy") for p in naive_points], len(naive_points), 1
    )
    agree = np.max(np.abs(public()[1:1000] - out[1:1000]))
    jac_points = points[:200_000]
    field.jacobian(jac_points, on_singular="zero")
    rate_jac = best_rate(lambda: field.jacobian(jac_points, on_singular="zero"), len(jac_points))
    rate_jac_numpy = best_rate(
        lambda: field.jacobian(jac_points[:20_000], on_singular="zero", backend="numpy"), 20_000, 3
    )

    single = (1.0, -1.0)
    field.at(single)
    samples = []
    for _ in range(200):
        start = time.perf_counter_ns()
        for _ in range(100):
            field.at(single)
        samples.append((time.perf_counter_ns() - start) / 100 / 1000)
    single_us = statistics.median(samples)
    field_s, jac_s, warm_s = compile_times()

    print(f"Simulation I composite field, {n:,} points, {numba.get_num_threads()} threads")
    print(f"  compiled kernel        {rate_compiled:14,.0f} points/s   (field.compiled.field)")
    print(f"  public call field()    {rate_public:14,.0f} points/s   (validation, singular-point policy)")
    print(f"  hand-written ceiling   {rate_hand:14,.0f} points/s   (max |Δ| vs compiled {agree:.1e})")
    print(f"  NumPy reference        {rate_numpy:14,.0f} points/s")
    print(f"  naive per-point loop   {rate_naive:14,.0f} points/s")
    print(f"  Jacobian compiled      {rate_jac:14,.0f} points/s   NumPy {rate_jac_numpy:,.0f} points/s")
    print("ratios")
    print(f"  compiled / NumPy reference    {rate_compiled / rate_numpy:8.1f}x   (target >= 20x)")
    print(f"  compiled / hand-written       {rate_compiled / rate_hand:8.1%}    (target >= 70%)")
    print(f"  public call / hand-written    {rate_public / rate_hand:8.1%}")
    print(f"  compiled / naive loop         {rate_compiled / rate_naive:8.0f}x")
    print(f"  Jacobian compiled / NumPy     {rate_jac / rate_jac_numpy:8.1f}x")
    print(f"single-point field.at: median {single_us:.2f} us   (target <= 5 us)")
    print(
        f"new structure: compile {field_s:.1f} s (field) + {jac_s:.1f} s (Jacobian); "
        f"warm cache {warm_s:.2f} s"
    )
    higher_dimensions(n // 4)
    return 0


def higher_dimensions(n: int) -> None:
    """The same ratios in ℝ³ (Simulation IV: an RBF path surface, a ball) and ℝ⁴ (the joint-space example)."""
    rng = np.random.default_rng(2)
    for name, field, box in (
        ("Simulation IV (R^3)", simulation4(), 4.0),
        ("joint space (R^4)", joint_space(), 1.5),
    ):
        points = rng.uniform(-box, box, (n, field.dim))
        field(points, on_singular="zero")
        field.jacobian(points[:1000], on_singular="zero")
        compiled = best_rate(lambda f=field, p=points: f(p, on_singular="zero"), n)
        reference = best_rate(
            lambda f=field, p=points[: n // 10]: f(p, on_singular="zero", backend="numpy"), n // 10, 3
        )
        jac = best_rate(lambda f=field, p=points: f.jacobian(p, on_singular="zero"), n, 3)
        jac_ref = best_rate(
            lambda f=field, p=points[: n // 50]: f.jacobian(p, on_singular="zero", backend="numpy"),
            n // 50,
            3,
        )
        single = tuple(points[0])
        field.at(single)
        start = time.perf_counter_ns()
        for _ in range(2000):
            field.at(single)
        at_us = (time.perf_counter_ns() - start) / 2000 / 1000
        print(f"{name}, {n:,} points")
        print(f"  field: compiled {compiled:12,.0f} points/s, compiled / NumPy {compiled / reference:6.1f}x")
        print(f"  Jacobian: compiled {jac:12,.0f} points/s, compiled / NumPy {jac / jac_ref:6.1f}x")
        print(f"  single-point field.at: mean {at_us:.2f} us")


if __name__ == "__main__":
    sys.exit(main())

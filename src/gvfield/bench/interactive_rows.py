"""The rows of ``gvfield bench interactive``: issue 14's table, its old figures and targets, and how each
row is measured.

:data:`GROUPS` holds, per row of the issue's table (1–8), its title, its :class:`Line` s (name, unit, the
issue's old figure, the issue's target) and the function that measures them, which returns one
:class:`Figure` per line. The old figures and targets are constants here, each with the issue's wording
beside it; a line is declared before it is measured, so a measurement that fails still shows what it
would have compared (:func:`gvfield.bench.interactive.measure`).
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from .interactive_measures import REFERENCE_TOLERANCES, batch_accuracy, kernel_rates, simulate_vs_solve_ivp
from .interactive_timers import (
    cli_command,
    cli_seconds,
    fresh_caches,
    import_seconds,
    new_structure_seconds,
    unseen_formula,
)

__all__ = [
    "BATCH_DT",
    "BATCH_STEPS",
    "GROUPS",
    "LOOP_RTOL",
    "SWITCHING_SCENARIO",
    "UNSEEN_SEEDS",
    "Figure",
    "Group",
    "Line",
    "Sizes",
]

#: The built-in scenario of Simulation II's switching field (src/gvfield/scenario/scenarios/).
SWITCHING_SCENARIO = "simulation2"
#: Seeds of the unseen structures of row 5 (:func:`~gvfield.bench.interactive_timers.unseen_formula`).
UNSEEN_SEEDS = (14, 15, 16)
#: Row 8: the issue's step of the batch, and the tolerance of the solve_ivp loop it is compared with.
BATCH_DT, LOOP_RTOL = 0.002, 1e-8
#: Row 8: the candidate steps of the batch at equal accuracy (the largest whose error is the loop's or less).
BATCH_STEPS = (0.02, 0.015, 0.0125, 0.01, 0.008, 0.007, 0.006, 0.005, 0.004, 0.003, 0.002)
#: Row 8: the candidate rtols of the DOP853 batch (atol = rtol/100; the loosest whose error is the loop's or
#: less), around the loop's own.
BATCH_RTOLS = (1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 7e-9, 5e-9, 3e-9, 2e-9, 1e-9)


@dataclass(frozen=True)
class Line:
    """A line of the table as the issue states it: ``old`` and ``target`` are ``None`` where it states none;
    the target is a lower bound when ``higher_is_better``, an upper bound otherwise."""

    name: str
    unit: str
    old: float | None
    target: float | None = None
    higher_is_better: bool = False


@dataclass(frozen=True)
class Figure:
    """A line's measured figure: its value, how it was measured, a further condition of its target (its
    text and whether it holds) and further figures of the measurement."""

    name: str
    new: float
    method: str
    condition: tuple[str, bool] | None = None
    details: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Sizes:
    """The sizes of a run (:meth:`of`: the issue's, or small ones for tests)."""

    quick: bool
    repeats: int  # timed runs of each command line (after one untimed warm-up unless quick)
    imports: int  # processes of row 6
    horizon: float  # row 4
    rounds: int  # timed rounds of row 4 (five times as many for the rates of row 7)
    points: int  # row 7
    starts: int  # row 8
    batch_horizon: float
    subset: int  # row 8's solve_ivp loop and its references

    @classmethod
    def of(cls, quick: bool) -> Sizes:
        """The issue's sizes, or (``quick``) small ones."""
        if quick:
            return cls(True, 1, 3, 10.0, 1, 20_000, 50, 10.0, 5)
        return cls(False, 3, 5, 100.0, 3, 250_000, 1000, 100.0, 20)


@dataclass(frozen=True)
class Group:
    """A row of the issue's table: its title, its lines, and the function measuring one figure per line."""

    title: str
    lines: tuple[Line, ...]
    measure: Callable[[Sizes], list[Figure]]


def _shown() -> str:
    """How the command line is run, as the method says it."""
    return "python -m gvfield" if cli_command()[0] == "-m" else "python -c 'gvfield.cli:main()'"


def _warmups(sizes: Sizes) -> int:
    return 0 if sizes.quick else 1


def _check(scenario: str, sizes: Sizes) -> list[Figure]:
    timing = cli_seconds(["check", scenario], repeats=sizes.repeats, warmups=_warmups(sizes))
    method = f"wall time of `{_shown()} check {scenario}` (a new process), median of {len(timing.seconds)}"
    method += f" after {timing.warmups} untimed warm-up run(s) (warm cache); exit code {timing.exit_code}"
    return [Figure(f"gvfield check {scenario}", timing.median, method, details={"seconds": timing.seconds})]


def _run(sizes: Sizes) -> list[Figure]:
    with tempfile.TemporaryDirectory(prefix="gvfield-bench-") as root:
        args = ["run", SWITCHING_SCENARIO, "--out", str(Path(root) / "out")]
        warm = cli_seconds(args, repeats=sizes.repeats, warmups=_warmups(sizes))
        cold = cli_seconds(args, repeats=1, warmups=0, env=fresh_caches(Path(root) / "cache"))
    what = f"`{_shown()} run {SWITCHING_SCENARIO} --out TMP` (figures included; a new process)"
    found = []
    for label, timing in (("warm", warm), ("cold", cold)):
        method = f"wall time of {what}, median of {len(timing.seconds)}, exit code {timing.exit_code}; "
        method += "empty GVFIELD_CACHE_DIR and NUMBA_CACHE_DIR" if label == "cold" else "warm cache"
        method += f" after {timing.warmups} untimed warm-up run(s)" if label == "warm" else ""
        name = f"gvfield run {SWITCHING_SCENARIO} ({label})"
        found.append(Figure(name, timing.median, method, details={"seconds": timing.seconds}))
    return found


def _simulate(sizes: Sizes) -> list[Figure]:
    found = simulate_vs_solve_ivp((2.0, 2.0), sizes.horizon, sizes.rounds)
    tolerances = f"rtol {found['rtol']:g}, atol {found['atol']:g} (simulate's defaults)"
    method = (
        f"simulate(simulation1(), (2, 2), {sizes.horizon:g}) against solve_ivp(DOP853, {tolerances}) on "
        f"field.at, median of {sizes.rounds} round(s), the two in turn; status {found['status']}, "
        f"{found['events']} events, max |final-state difference| {found['difference']:.1e}"
    )
    speedup = found["solve_ivp_s"] / found["simulate_s"]
    return [
        Figure("simulate (exact events)", found["simulate_s"], method, details=found),
        Figure("solve_ivp on field.at", found["solve_ivp_s"], method),
        Figure("speed-up solve_ivp / simulate", speedup, method),
    ]


def _new_structure(sizes: Sizes) -> list[Figure]:
    with tempfile.TemporaryDirectory(prefix="gvfield-bench-") as root:
        env = fresh_caches(root)
        cold = new_structure_seconds(UNSEEN_SEEDS[0], env)
        warm = new_structure_seconds(UNSEEN_SEEDS[1], env)  # the caches the first process filled
        auto = new_structure_seconds(UNSEEN_SEEDS[2], env, backend="auto")
    found = []
    for label, times, seed in (
        ("empty caches", cold, UNSEEN_SEEDS[0]),
        ("warm installation", warm, UNSEEN_SEEDS[1]),
        ("warm installation, backend='auto'", auto, UNSEEN_SEEDS[2]),
    ):
        method = (
            f"new process, {label}: path x²/9 + y² = 1, an ellipse and the obstacle `{unseen_formula(seed)}`"
            f" (seed {seed}); first call on a 71x71 grid, then on 10 points (construction "
            f"{times['build']:.2f} s, not counted); the process added {times['new_files']} files to the "
            "caches"
        )
        found += [
            Figure(f"new structure, first field ({label})", times["field"], method, details=times),
            Figure(f"new structure, first Jacobian ({label})", times["jacobian"], method),
        ]
    return found


def _import(sizes: Sizes) -> list[Figure]:
    found = import_seconds(sizes.imports)
    method = (
        f'wall time of `python -c "import gvfield"`, median of {sizes.imports} (`python -c pass`: '
        f"{found['interpreter']:.3f} s; the import alone, timed inside: {found['import']:.3f} s)"
    )
    return [Figure("import gvfield", found["wall"], method, details=found)]


def _kernels(sizes: Sizes) -> list[Figure]:
    rounds = 5 * sizes.rounds
    found = kernel_rates(sizes.points, rounds)
    method = (
        f"public calls field(points) / field.jacobian(points), {sizes.points:,} uniform points in [-4, 4]^3, "
        f"fastest of {rounds} (the NumPy reference on a tenth, a fiftieth of them: fastest of 3)"
    )
    per_term = (
        f"(s per point / {found['spatial_terms']} terms, Simulation IV) / (s per point / "
        f"{found['planar_terms']} terms, Simulation I in [-4, 4]^2; terms: the path and each obstacle), the "
        f"two timed in turn; Simulation I {found['planar']:,.0f} points/s"
    )
    return [
        Figure("Simulation IV field", found["field"], method, details=found),
        Figure("Simulation IV field / NumPy", found["field_ratio"], method),
        Figure("Simulation IV Jacobian / NumPy", found["jacobian_ratio"], method),
        Figure("per point per term, Simulation IV / I", found["per_term_ratio"], per_term),
    ]


def _batch_method(found: dict, sizes: Sizes) -> str:
    """Row 8's method line: the sizes, the loop, the errors at both steps, the choice and the statuses."""
    step = "none" if found["step"] is None else f"{found['step']:g}"
    tried = ", ".join(f"{dt:g}: {error:.1e}" for dt, error in found["tried"])
    return (
        f"simulate_batch(simulation1(), {found['starts']} random starts, {sizes.batch_horizon:g} s) against "
        f"a loop of solve_ivp(DOP853, rtol {LOOP_RTOL:g}, atol {LOOP_RTOL / 100:g}) on field.at over "
        f"{found['subset']} of the starts; max final-state error against solve_ivp(rtol "
        f"{REFERENCE_TOLERANCES[0]:g}, atol {REFERENCE_TOLERANCES[1]:g}): solve_ivp "
        f"{found['loop_error_max']:.1e}, batch at dt {BATCH_DT:g} {found['batch_error_max']:.1e}, at the "
        f"equal-accuracy dt {step} {found['step_error_max']:.1e} (the largest of the candidates whose max "
        f"error on those starts <= solve_ivp's, tried from the largest: {tried}); completed "
        f"{found['completed']} (dt {BATCH_DT:g}), {found['step_completed']} (dt {step}); statuses at dt "
        f"{step}: {found['step_statuses']}, {found['status_changes']} differ from dt {BATCH_DT:g}'s, stop "
        f"times within {found['stop_difference']:.1e} s; {_dop853_method(found)}"
    )


def _dop853_method(found: dict) -> str:
    """Row 8's DOP853 part: the tolerance chosen, the candidates' errors, the steps and the statuses."""
    rtol = "none" if found["dop_rtol"] is None else f"{found['dop_rtol']:g}"
    tried = ", ".join(f"{r:g}: {error:.1e}" for r, error in found["dop_tried"])
    return (
        f"simulate_batch(method='dop853', max_step inf as solve_ivp's) at rtol {rtol} (atol rtol/100; the "
        f"loosest candidate whose max error <= solve_ivp's, tried from the loosest: {tried}): max error "
        f"{found['dop_error_max']:.1e}, median {found['dop_error_median']:.1e}, "
        f"{found['dop_steps']:.0f} accepted and {found['dop_rejected']:.0f} rejected steps a trajectory "
        f"(12 evaluations each), completed {found['dop_completed']}, {found['dop_status_changes']} statuses "
        f"differ from dt {BATCH_DT:g}'s"
    )


def _batch(sizes: Sizes) -> list[Figure]:
    found = batch_accuracy(
        sizes.starts, sizes.batch_horizon, BATCH_DT, sizes.subset, LOOP_RTOL, BATCH_STEPS, BATCH_RTOLS
    )
    method = _batch_method(found, sizes)
    equal = (
        "the DOP853 batch's max final-state error <= solve_ivp(rtol=1e-8)'s",
        found["dop_equal"] and found["dop_error_max"] <= found["loop_error_max"],
    )
    return [
        Figure(f"simulate_batch, total (dt {BATCH_DT:g})", found["batch_s"], method, details=found),
        Figure(f"simulate_batch, per trajectory (dt {BATCH_DT:g})", 1e3 * found["per_batch_s"], method),
        Figure(f"solve_ivp loop / batch, per trajectory (dt {BATCH_DT:g})", found["ratio"], method),
        Figure("simulate_batch, per trajectory (equal accuracy)", 1e3 * found["per_step_s"], method),
        Figure("solve_ivp loop / batch at equal accuracy", found["step_ratio"], method),
        Figure("simulate_batch DOP853, per trajectory (equal accuracy)", 1e3 * found["per_dop_s"], method),
        Figure("solve_ivp loop / DOP853 batch at equal accuracy", found["dop_ratio"], method, equal),
    ]


# The old figures ("now" in issue 14's table) and the targets (its "Targets"), quoted beside each line.
#: Per row of issue 14's table (1–8): its title, its lines and the function that measures them.
GROUPS: dict[int, Group] = {
    1: Group(  # `gvfield check simulation1` | 15.8 s; target: `gvfield check simulation1` ≤ 2 s
        "gvfield check simulation1",
        (Line("gvfield check simulation1", "s", 15.8, 2.0),),
        lambda sizes: _check("simulation1", sizes),
    ),
    2: Group(  # `gvfield check simulation2` | 5.7 s; target: `check simulation2` ≤ 2 s
        "gvfield check simulation2",
        (Line("gvfield check simulation2", "s", 5.7, 2.0),),
        lambda sizes: _check("simulation2", sizes),
    ),
    3: Group(  # `gvfield run` of Simulation II's switching scenario | 7.7 s warm, 8.8 s cold; target ≤ 1.5 s
        "gvfield run of Simulation II's switching scenario",
        (
            Line(f"gvfield run {SWITCHING_SCENARIO} (warm)", "s", 7.7, 1.5),
            Line(f"gvfield run {SWITCHING_SCENARIO} (cold)", "s", 8.8, 1.5),
        ),
        _run,
    ),
    4: Group(  # `simulate(simulation1, (2, 2), 100)` | 1.87 s, solve_ivp 0.31 s (0.17×); target ≥ 5× faster
        "simulate(simulation1, (2, 2), 100), exact events",
        (
            Line("simulate (exact events)", "s", 1.87),
            Line("solve_ivp on field.at", "s", 0.31),
            Line("speed-up solve_ivp / simulate", "x", 0.17, 5.0, True),
        ),
        _simulate,
    ),
    5: Group(  # first evaluation of a never-seen structure | 4.9 s (field) + 3.5 s (Jacobian); ≤ 1.5 s, ≤ 2 s
        "first evaluation of a never-seen structure",
        (
            Line("new structure, first field (empty caches)", "s", 4.9, 1.5),
            Line("new structure, first Jacobian (empty caches)", "s", 3.5, 2.0),
            Line("new structure, first field (warm installation)", "s", None, 1.5),  # not in the issue
            Line("new structure, first Jacobian (warm installation)", "s", None, 2.0),
            Line("new structure, first field (warm installation, backend='auto')", "s", None, 1.5),
            Line("new structure, first Jacobian (warm installation, backend='auto')", "s", None, 2.0),
        ),
        _new_structure,
    ),
    6: Group(  # `import gvfield` | 1.8 s; target ≤ 0.4 s
        "import gvfield", (Line("import gvfield", "s", 1.8, 0.4),), _import
    ),
    # Simulation IV's RBF field | 7.0 M points/s, 7.4× NumPy, Jacobian 15.8×; ≥ 30× each, within 2× per term
    7: Group(
        "Simulation IV's RBF field (R^3)",
        (
            Line("Simulation IV field", "points/s", 7.0e6),
            Line("Simulation IV field / NumPy", "x", 7.4, 30.0, True),
            Line("Simulation IV Jacobian / NumPy", "x", 15.8, 30.0, True),
            Line("per point per term, Simulation IV / I", "x", None, 2.0),  # "within 2×": no old figure
        ),
        _kernels,
    ),
    # simulate_batch, 1000 × 100 s, dt 0.002 | 14.4 s, 14 ms a trajectory, 22× (unequal accuracy); target
    # ≥ 100× at equal accuracy (the old 22× is the figure the equal-accuracy lines improve on; the target is
    # the DOP853 batch's, RK4's equal-accuracy dt is kept beside it)
    8: Group(
        "simulate_batch, Simulation I, 1000 starts x 100 s: RK4 (dt 0.002, equal-accuracy dt), DOP853",
        (
            Line(f"simulate_batch, total (dt {BATCH_DT:g})", "s", 14.4),
            Line(f"simulate_batch, per trajectory (dt {BATCH_DT:g})", "ms", 14.0),
            Line(f"solve_ivp loop / batch, per trajectory (dt {BATCH_DT:g})", "x", 22.0),
            Line("simulate_batch, per trajectory (equal accuracy)", "ms", None),  # the issue gives none
            Line("solve_ivp loop / batch at equal accuracy", "x", 22.0),
            Line("simulate_batch DOP853, per trajectory (equal accuracy)", "ms", None),
            Line("solve_ivp loop / DOP853 batch at equal accuracy", "x", 22.0, 100.0, True),
        ),
        _batch,
    ),
}

"""The guidance-quality benchmark: the paper's fields and the baselines on random scenarios.

:func:`run_quality` draws the scenarios of :mod:`gvfield.bench.scenarios` family by family, in chunks of
draw indices (each chunk is a pure function of the configuration and its indices, so the results for a
seed do not depend on the number of workers), runs every method on the same starts with the compiled
batch simulator, and classifies each trajectory (:func:`classify`):

- **safety violation** — it entered a closed repulsive area from outside (min over time of φᵢ − cᵢ below
  −:data:`CLEARANCE_TOLERANCE`; the starts lie outside every closed repulsive area);
- **deadlock** — it stalled (speed below ``stall_speed`` for ``stall_time``), or it made no progress
  along the path for long: its progress ∫τ̂·ẋ dt outside the obstacles (τ̂ the unit tangent of the
  path's level sets, in the direction of travel) did not grow by ``progress_step`` during
  ``idle_time`` — a robot circling an obstacle, trapped between two, or going backwards;
- **success** — neither, it completed, and it is back on the path: on it (the first-order distance
  |φ|/‖∇φ‖ at most ``path_tolerance``, outside every obstacle) at some time in the last ``idle_time``
  (:func:`rejoined`). Passing an obstacle means being in its open reactive area (or, for the switching
  field, in mode σ = 2). On a closed path the robot meets the obstacles again and again, and where they
  stand close along it the gap between two passes may be too short to come within the tolerance; so
  the horizon may end during a pass, or after a gap, without the robot having failed;
- **other failure** — completed and safe, but not on the path in its last ``idle_time`` (still far
  away, or lost), or the simulation ended at a singular point or diverged.

Among the successes, the **rejoin time** is how long the last exit from an obstacle took to reach the
path (the trajectories that passed one and rejoined after it).

A finished chunk is written to ``out/chunks/`` and skipped when the run is resumed. :class:`QualityReport`
aggregates per family and method: the rates, the median and 5th-percentile clearance (in level units:
every φᵢ is scaled so that its minimum is −1), the median final path error, the switches and the minimum
dwell time, and the throughput (trajectory-steps per second).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from ..batch.simulator import simulate_batch
from ..errors import ParameterError
from ..model.composite import CompositeField
from ..switching.field import SwitchingField
from .scenarios import FAMILIES, BenchScenario, draw_scenario

__all__ = [
    "CLEARANCE_TOLERANCE",
    "METHODS",
    "QualityConfig",
    "QualityReport",
    "build_method",
    "classify",
    "main",
    "rejoined",
    "run_chunk",
    "run_quality",
    "step",
    "switching_field",
]

#: The methods compared: the paper's composite and switching fields, then the baselines.
METHODS = ("composite", "switching", "potential", "barrier", "blend")
#: Clearance (φᵢ − cᵢ) below −this counts as having entered a closed repulsive area.
CLEARANCE_TOLERANCE = 1e-9
#: The δ tried, in order, for an obstacle whose perturbed boundary 𝓡_δ does not cross the path.
DELTAS = (0.5, 0.3, 0.8, 0.2, 1.2, 0.1, 2.0)
OUTCOMES = ("success", "safety violation", "deadlock", "other failure")


@dataclass(frozen=True)
class QualityConfig:
    """What a benchmark run measures.

    Attributes
    ----------
    scenarios
        Kept scenarios per family.
    starts
        Starts per scenario (the same for every method).
    seed
        The seed of the families (:func:`~gvfield.bench.scenarios.draw_scenario`).
    families, methods
        Which families and methods.
    dt, stall_speed, stall_time
        The batch simulator's RK4 step (of the normalized fields; :func:`step`) and stall detection.
    path_tolerance
        The first-order distance to the path within which a trajectory is on it.
    progress_step, idle_time
        No gain of ``progress_step`` in progress along the path for ``idle_time`` is a deadlock.
    baseline_starts
        Starts per scenario for the baselines (the first of the same starts; default all): a large run
        can measure the paper's fields on many trajectories and the baselines on a subset.
    chunk
        Draw indices per chunk (the unit of parallel work and of resuming).
    settings
        Per baseline, its parameters (e.g. ``{"barrier": {"alpha": 1.0}}``); default the baseline's.
    """

    scenarios: int = 10
    starts: int = 100
    seed: int = 0
    families: tuple[str, ...] = ("circle", "ellipse", "closed", "sinusoid")
    methods: tuple[str, ...] = METHODS
    dt: float = 0.01
    stall_speed: float = 1e-4
    stall_time: float = 5.0
    path_tolerance: float = 0.01
    progress_step: float = 0.5
    idle_time: float = 20.0
    baseline_starts: int | None = None
    chunk: int = 4
    settings: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("scenarios", "starts", "chunk", "baseline_starts"):
            value = getattr(self, name)
            if name == "baseline_starts" and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(name, "a positive integer", value)
        for family in self.families:
            if family not in FAMILIES:
                raise ParameterError("families", f"names from {', '.join(FAMILIES)}", family)
        for method in self.methods:
            if method not in METHODS:
                raise ParameterError("methods", f"names from {', '.join(METHODS)}", method)
        object.__setattr__(self, "families", tuple(self.families))
        object.__setattr__(self, "methods", tuple(self.methods))

    def key(self) -> str:
        """A short hash of everything that changes the results (names the chunk files)."""
        return hashlib.sha256(json.dumps(asdict(self), sort_keys=True).encode()).hexdigest()[:12]


# -- methods --------------------------------------------------------------------------------------
def switching_field(composite: CompositeField) -> SwitchingField:
    """The switching field on a composite field: ε = min(0.1, 0.45·(the band's room)), k_δ = 0.4, and
    per obstacle the first δ of :data:`DELTAS` whose 𝓡_δ crosses the path (switching on)."""
    levels = composite.equal_levels
    epsilon = [
        min(0.1, 0.45 * min(abs(e), abs(o.c - e))) for e, o in zip(levels, composite.obstacles, strict=True)
    ]
    deltas = [DELTAS[0]] * len(composite.obstacles)
    field = SwitchingField(composite, epsilon=epsilon, delta=deltas, k_delta=0.4)
    for i in range(len(deltas)):
        for delta in DELTAS[1:]:
            if field.switching[i].enabled:
                break
            trial = [*deltas[:i], delta, *deltas[i + 1 :]]
            try:
                candidate = SwitchingField(composite, epsilon=epsilon, delta=trial, k_delta=0.4)
            except ParameterError:
                continue
            deltas, field = trial, candidate
    return field


def build_method(method: str, composite: CompositeField, settings: dict | None = None) -> Any:
    """The system a method simulates on a scenario's composite field."""
    if method == "composite":
        return composite
    if method == "switching":
        return switching_field(composite)
    from ..baselines import BASELINES

    if method not in BASELINES:
        raise ParameterError("method", f"one of {', '.join(METHODS)}", method)
    return BASELINES[method](composite, **(settings or {}).get(method, {}))


# -- one chunk ------------------------------------------------------------------------------------
def run_chunk(config: QualityConfig, family: str, indices: Sequence[int]) -> dict:
    """Draw the scenarios ``indices`` of a family and run every method on the kept ones.

    Returns a JSON-ready dictionary: ``rejected`` ([draw index, reason] pairs), and per kept scenario its key,
    obstacle kinds and per method the per-trajectory outcome arrays (:func:`classify`) and the time.
    """
    rejected: list[list] = []
    kept = []
    for index in indices:
        drawn = draw_scenario(family, config.seed, index)
        if isinstance(drawn, str):
            rejected.append([index, drawn])
            continue
        kept.append(_run_scenario(config, drawn))
    return {"family": family, "indices": list(indices), "rejected": rejected, "scenarios": kept}


def _run_scenario(config: QualityConfig, scenario: BenchScenario) -> dict:
    starts = scenario.starts(config.starts)
    record: dict[str, Any] = {"key": scenario.key, "index": scenario.index, "kinds": list(scenario.kinds)}
    dt = step(config, scenario)
    steps = math.ceil(scenario.t_final / dt)
    options = {
        "dt": dt, "stall_speed": config.stall_speed, "stall_time": config.stall_time,
        "path_tolerance": config.path_tolerance, "progress_step": config.progress_step, "progress": False,
    }  # fmt: skip
    for method in config.methods:
        try:
            system = build_method(method, scenario.composite, config.settings)
            simulate_batch(system, starts[:1], 2 * dt, **options)  # compiles: not in the timing
            begin = time.perf_counter()
            own = starts if method in ("composite", "switching") else starts[: config.baseline_starts]
            result = simulate_batch(system, own, scenario.t_final, **options)
        except ParameterError as error:
            record[method] = {"error": str(error)}
            continue
        seconds = time.perf_counter() - begin
        outcome = classify(result, scenario, config.idle_time)
        outcome["seconds"] = seconds
        outcome["steps"] = steps * len(own)
        record[method] = outcome
    return record


#: The step of the unnormalized fields (moving obstacles) relative to ``QualityConfig.dt``: they move
#: up to ~10 times faster than unit speed in the box, and at the normalized fields' step their fixed-step
#: trajectories cut into repulsive areas that the exact ones keep out of.
UNNORMALIZED_STEP = 0.1


def step(config: QualityConfig, scenario: BenchScenario) -> float:
    """The RK4 step of a scenario: ``config.dt`` for a normalized composite field, ``config.dt`` ×
    :data:`UNNORMALIZED_STEP` for an unnormalized one (the moving family), for every method alike."""
    return config.dt if scenario.composite.normalized else config.dt * UNNORMALIZED_STEP


def classify(result: Any, scenario: BenchScenario, idle_time: float) -> dict:
    """Per trajectory of a :class:`~gvfield.batch.simulator.BatchResult`: its outcome (the index in
    :data:`OUTCOMES`), min clearance, final distance to the path, rejoin time after the last obstacle (−1:
    none), longest idle time, switches and minimum dwell time (−1: fewer than two switches); JSON-ready.
    """
    clearance = np.min(result.min_clearance, axis=1)
    violation = clearance < -CLEARANCE_TOLERANCE
    deadlock = (np.asarray(result.stalled) | (result.max_idle >= idle_time)) & ~violation
    completed = np.asarray(result.status) == "completed"
    success = completed & ~violation & ~deadlock & rejoined(result, idle_time)
    outcome = np.where(success, 0, np.where(violation, 1, np.where(deadlock, 2, 3)))
    rejoin = np.where(result.rejoined & (result.passes > 0), result.rejoin_time, -1.0)
    return {
        "outcome": outcome.tolist(),
        "clearance": clearance.tolist(),
        "distance": _path_distance(scenario, result.final_states[:, :2]).tolist(),
        "rejoin": np.where(np.isfinite(rejoin), rejoin, -1.0).tolist(),
        "idle": np.asarray(result.max_idle).tolist(),
        "switches": np.asarray(result.switches).tolist(),
        "dwell": np.where(np.isfinite(result.min_dwell_time), result.min_dwell_time, -1.0).tolist(),
    }


def rejoined(result: Any, window: float) -> np.ndarray:
    """Whether each trajectory was on the path (outside every obstacle) in its last ``window`` of time,
    ``(N,)``: back on it after its last obstacle, or, ending during or just after a pass, before it."""
    return result.last_on_path >= result.t_stop - window


def _path_distance(scenario: BenchScenario, points: np.ndarray) -> np.ndarray:
    """The first-order distance |φ|/‖∇φ‖ to the path."""
    phi = scenario.composite.path
    with np.errstate(divide="ignore", invalid="ignore"):
        distance = np.abs(phi.value(points)) / np.linalg.norm(phi.gradient(points), axis=-1)
    return np.where(np.isfinite(distance), distance, np.inf)


# -- the whole run --------------------------------------------------------------------------------
def run_quality(
    config: QualityConfig, out: str | Path | None = None, *, workers: int = 1, client: Any = None
) -> QualityReport:
    """Run the benchmark: chunks of draw indices per family until ``config.scenarios`` are kept.

    ``out`` keeps finished chunks (``out/chunks/<key>-<family>-<first>.json``) and resumes from them;
    ``workers`` > 1 runs chunks in a process pool; ``client`` (a ``dask.distributed.Client``) sends them
    to a Dask cluster instead. Chunks are submitted as workers free up, in index order, until the chunks
    finished in order hold enough scenarios; the kept scenarios are the first ``config.scenarios`` by draw
    index, so the report is the same for any number of workers.
    """
    folder = None if out is None else Path(out) / "chunks"
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    with _executor(workers, client) as submit:
        chunks = {
            family: _family_chunks(config, family, folder, submit, workers) for family in config.families
        }
    return QualityReport.collect(config, chunks)


@contextmanager
def _executor(workers: int, client: Any) -> Iterator[Callable]:
    """``submit(config, family, indices)`` → a future of :func:`run_chunk`: on the Dask ``client``, in a
    pool of ``workers`` spawned processes (one pool for the whole run), or inline."""
    if client is not None:
        yield lambda *args: client.submit(run_chunk, *args, pure=False)
    elif workers > 1:
        # spawn, not fork: the numba kernels' OpenMP threads do not survive a fork
        context = get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_one_thread) as pool:
            yield lambda *args: pool.submit(run_chunk, *args)
    else:
        yield _Done.of


@dataclass(frozen=True)
class _Done:
    """A finished computation with a future's ``result()``."""

    value: Any

    @classmethod
    def of(cls, *args: Any) -> _Done:
        return cls(run_chunk(*args))

    def result(self) -> Any:
        return self.value


def _family_chunks(config: QualityConfig, family: str, folder: Path | None, submit: Callable, workers: int):
    """The chunks of a family, in order, up to the first whose prefix holds ``config.scenarios``."""
    limit = 50 * config.scenarios  # draws: a family whose draws keep failing stops here
    firsts = iter(range(0, limit, config.chunk))
    running: dict[int, Any] = {}
    done: dict[int, dict] = {}
    while True:
        kept, ready = 0, 0
        for first in range(0, limit, config.chunk):  # the finished prefix
            if first not in done:
                break
            kept, ready = kept + len(done[first]["scenarios"]), first + config.chunk
        if kept >= config.scenarios or ready >= limit:
            return [done[first] for first in range(0, ready, config.chunk)]
        while len(running) < max(1, workers):
            first = next(firsts, None)
            if first is None:
                break
            indices = list(range(first, min(first + config.chunk, limit)))
            saved = _load(folder, config, family, first)
            if saved is not None:
                done[first] = saved
            else:
                running[first] = submit(config, family, indices)
        if running:  # the earliest submitted: chunks finish roughly in order
            first = min(running)
            done[first] = running.pop(first).result()
            _save(folder, config, family, first, done[first])


def _one_thread() -> None:
    """A worker process's kernels run on one thread: the processes share the cores."""
    import numba

    numba.set_num_threads(1)


def _chunk_path(folder: Path, config: QualityConfig, family: str, first: int) -> Path:
    return folder / f"{config.key()}-{family}-{first:06d}.json"


def _load(folder: Path | None, config: QualityConfig, family: str, first: int) -> dict | None:
    if folder is None:
        return None
    path = _chunk_path(folder, config, family, first)
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None


def _save(folder: Path | None, config: QualityConfig, family: str, first: int, result: dict) -> None:
    if folder is not None:
        path = _chunk_path(folder, config, family, first)
        partial = path.with_suffix(".tmp")
        partial.write_text(json.dumps(result), encoding="utf-8")
        partial.replace(path)  # a chunk file is whole or absent: resuming never reads half a chunk


# -- the report -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class QualityReport:
    """Per family and method, the aggregated figures; the scenarios kept and the rejections."""

    config: QualityConfig
    rows: tuple[dict, ...]
    rejected: dict
    scenarios: dict
    failures: tuple[dict, ...]

    @classmethod
    def collect(cls, config: QualityConfig, chunks: dict[str, list[dict]]) -> QualityReport:
        rows, failures, rejected, kept = [], [], {}, {}
        for family, results in chunks.items():
            scenarios = sorted((s for c in results for s in c["scenarios"]), key=lambda s: s["index"])
            scenarios = scenarios[: config.scenarios]
            last = scenarios[-1]["index"] if len(scenarios) == config.scenarios else math.inf
            counts: dict[str, int] = {}
            for c in results:  # the rejections among the draws up to the last scenario kept
                for index, reason in c["rejected"]:
                    if index <= last:
                        counts[reason] = counts.get(reason, 0) + 1
            rejected[family] = counts
            kept[family] = [s["key"] for s in scenarios]
            for method in config.methods:
                rows.append(_row(family, method, scenarios))
                failures += _failures(family, method, scenarios)
        return cls(config, tuple(rows), rejected, kept, tuple(failures))

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "config": asdict(self.config),
            "rows": list(self.rows),
            "rejected": self.rejected,
            "scenarios": self.scenarios,
            "failures": list(self.failures),
        }

    def markdown(self) -> str:
        """The table: one row per family and method."""
        head = (
            "| family | method | trajectories | success | safety violations | deadlocks | other failures "
            "| clearance median | clearance p5 | final distance median | rejoin median | rejoin p95 "
            "| switches (mean) | min dwell | steps/s |"
        )
        lines = [head, "|" + "---|" * 15]
        for r in self.rows:
            if r["trajectories"] == 0:
                lines.append(f"| {r['family']} | {r['method']} | 0 | n/a: {r['why not built']} |" + " |" * 11)
                continue
            dwell = "–" if r["min_dwell"] is None else f"{r['min_dwell']:.3g}"
            lines.append(
                f"| {r['family']} | {r['method']} | {r['trajectories']} | {_pct(r['success'])} "
                f"| {_pct(r['safety violation'])} | {_pct(r['deadlock'])} | {_pct(r['other failure'])} "
                f"| {r['clearance median']:.3g} | {r['clearance p5']:.3g} | {r['distance median']:.2g} "
                f"| {r['rejoin median']:.3g} | {r['rejoin p95']:.3g} "
                f"| {r['switches mean']:.2f} | {dwell} | {r['steps per second']:.3g} |"
            )
        return "\n".join(lines)


def _pct(rate: float) -> str:
    return f"{100 * rate:.2f}%"


def _row(family: str, method: str, scenarios: list[dict]) -> dict:
    runs = [s[method] for s in scenarios if method in s and "outcome" in s[method]]
    errors = [s[method]["error"] for s in scenarios if method in s and "error" in s[method]]
    outcome = np.array([o for r in runs for o in r["outcome"]], dtype=int)
    clearance = np.array([c for r in runs for c in r["clearance"]])
    distance = np.array([d for r in runs for d in r["distance"]])
    switches = np.array([w for r in runs for w in r["switches"]])
    rejoin = np.array(
        [v for r in runs for v, o in zip(r["rejoin"], r["outcome"], strict=True) if v >= 0 and o == 0]
    )
    dwell = np.array([d for r in runs for d in r["dwell"] if d >= 0])
    total = max(len(outcome), 1)
    row = {"family": family, "method": method, "trajectories": len(outcome), "not built": len(errors)}
    row["why not built"] = errors[0] if errors else None
    for k, name in enumerate(OUTCOMES):
        row[name] = float(np.sum(outcome == k) / total)
    row["clearance median"] = float(np.median(clearance)) if len(clearance) else math.nan
    row["clearance p5"] = float(np.percentile(clearance, 5)) if len(clearance) else math.nan
    row["distance median"] = float(np.median(distance)) if len(distance) else math.nan
    row["rejoin median"] = float(np.median(rejoin)) if len(rejoin) else math.nan
    row["rejoin p95"] = float(np.percentile(rejoin, 95)) if len(rejoin) else math.nan
    row["switches mean"] = float(np.mean(switches)) if len(switches) else 0.0
    row["min_dwell"] = float(dwell.min()) if len(dwell) else None
    seconds = sum(r["seconds"] for r in runs)
    row["steps per second"] = float(sum(r["steps"] for r in runs) / seconds) if seconds > 0 else math.nan
    return row


def _failures(family: str, method: str, scenarios: list[dict]) -> list[dict]:
    found = []
    for s in scenarios:
        run = s.get(method, {})
        for k, code in enumerate(run.get("outcome", [])):
            if code != 0:
                found.append(
                    {
                        "scenario": s["key"],
                        "method": method,
                        "start": k,
                        "outcome": OUTCOMES[code],
                        "family": family,
                        "cause": _cause(code, run, k),
                    }
                )
    return found


def _cause(code: int, run: dict, k: int) -> str:
    """What the batch figures say about failure ``code`` of trajectory k."""
    if code == 1:
        return f"min clearance {run['clearance'][k]:.3g}"
    if code == 2:
        return f"no progress for {run['idle'][k]:.1f} s"
    return f"final distance {run['distance'][k]:.3g}, not on the path lately"


# -- the command line -----------------------------------------------------------------------------
def parser() -> Any:
    """The options of ``gvfield bench quality``."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="gvfield bench quality", description="The guidance-quality benchmark on random scenarios."
    )
    parser.add_argument("--scenarios", type=int, default=10, help="scenarios kept per family (default 10)")
    parser.add_argument("--starts", type=int, default=100, help="starts per scenario (default 100)")
    parser.add_argument(
        "--baseline-starts",
        type=int,
        default=None,
        help="starts per scenario for the baselines (default all)",
    )
    parser.add_argument("--seed", type=int, default=0, help="the seed of the scenario families")
    parser.add_argument("--families", nargs="+", default=list(QualityConfig.families), choices=FAMILIES)
    parser.add_argument("--methods", nargs="+", default=list(QualityConfig.methods), choices=METHODS)
    parser.add_argument("--dt", type=float, default=QualityConfig.dt, help="the batch RK4 step")
    parser.add_argument("--out", default="out/quality", help="output folder (chunks are kept for resuming)")
    parser.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    parser.add_argument("--gallery", type=int, default=6, help="failure cases drawn per method (default 6)")
    parser.add_argument(
        "--tune",
        action="store_true",
        help="pick each baseline's best grid setting first (on other scenarios)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="the address of a Dask distributed scheduler to send chunks to")
    where.add_argument(
        "--dask", action="store_true", help="run on a local Dask cluster (--workers processes)"
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark with the command-line arguments ``argv``; prints the table."""
    from .quality_files import write_report
    from .tuning import tune_baselines

    args = parser().parse_args(argv)
    config = QualityConfig(
        scenarios=args.scenarios,
        starts=args.starts,
        seed=args.seed,
        families=tuple(args.families),
        methods=tuple(args.methods),
        dt=args.dt,
        baseline_starts=args.baseline_starts,
    )
    if args.workers < 1:
        raise ParameterError("--workers", "a positive integer", args.workers)
    if args.tune:
        tuned = tune_baselines(config)
        config = replace(config, settings={m: t["best"] for m, t in tuned.items()})
        for method, t in tuned.items():
            print(f"{method}: best setting {t['best']} of {len(t['tried'])}")
    if args.scheduler or args.dask:
        report = _on_dask(config, args)
    else:
        report = run_quality(config, args.out, workers=args.workers)
    print(report.markdown())
    for path in write_report(report, args.out, gallery=args.gallery):
        print(f"wrote {path}")
    return 0


def _on_dask(config: QualityConfig, args: Any) -> QualityReport:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--dask", "used with Dask installed (pip install 'gvfield[dask]')", "") from None
    if args.scheduler:
        with Client(args.scheduler) as client:
            return run_quality(config, args.out, client=client)
    with (
        LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        return run_quality(config, args.out, client=client)

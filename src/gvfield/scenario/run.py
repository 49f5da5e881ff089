"""Running a scenario: every initial state (or the batch grid) simulated, the metrics, the files written.

:func:`run_scenario` is the job behind ``gvfield run``: it simulates each initial state with
:func:`~gvfield.simulation.simulator.simulate` (event-accurate, modes σ for a switching field) or, with
``batch``, the scenario's grid with :func:`~gvfield.batch.simulator.simulate_batch`, and collects per
trajectory the figures of ``metrics.json`` (:data:`TRAJECTORY_KEYS`). :func:`write_run` writes
``metrics.json``, the trajectories (``trajectories.npz`` or one ``trajectory_<k>.csv`` each; ``batch.npz`` for
a batch) and the figures. A run *fails* when a trajectory entered a closed repulsive area or ended other than
``"completed"`` (stalled in a deadlock, reached a singular point, ran out of steps, diverged).
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from ..batch.simulator import BatchResult
from ..errors import ParameterError
from ..simulation.simulator import Trajectory, simulate
from ..simulation.status import Status
from .files import Scenario

__all__ = ["FORMATS", "TRAJECTORY_KEYS", "RunResult", "run_scenario", "write_run"]

#: The trajectory file formats of :func:`write_run`.
FORMATS = ("npz", "csv")
#: The keys of each trajectory's record in ``metrics.json`` (documented in docs/cli.md).
TRAJECTORY_KEYS = (
    "index",
    "start",
    "status",
    "final_state",
    "t_stop",
    "min_clearance",
    "entered_repulsive",
    "started_in_repulsive",
    "time_in_reactive",
    "final_path_error",
    "path_error_decreasing",
    "switches",
    "min_dwell_time",
    "time_in_mode2",
    "stalled",
    "failed",
)


@dataclass(frozen=True)
class RunResult:
    """The outcome of :func:`run_scenario`.

    Attributes
    ----------
    scenario
        The scenario run.
    trajectories
        One :class:`~gvfield.simulation.simulator.Trajectory` per initial state (empty for a batch run).
    batch
        The :class:`~gvfield.batch.simulator.BatchResult` of a batch run, else None.
    records
        Per trajectory, the JSON-ready dictionary of :data:`TRAJECTORY_KEYS` (plus ``message`` and
        ``max_path_error`` for single runs).
    """

    scenario: Scenario
    trajectories: tuple[Trajectory, ...]
    batch: BatchResult | None
    records: tuple[dict, ...]

    @property
    def failures(self) -> tuple[dict, ...]:
        """The records of the trajectories that failed."""
        return tuple(r for r in self.records if r["failed"])

    @property
    def failed(self) -> bool:
        """Whether any trajectory failed (entered a repulsive area, or did not complete)."""
        return bool(self.failures)

    def summary(self) -> dict:
        """Counts over the trajectories: statuses, entered (and started in) a repulsive area, stalled,
        failed; the smallest clearance."""
        statuses: dict[str, int] = {}
        for r in self.records:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        clearances = [min(r["min_clearance"]) for r in self.records if r["min_clearance"]]
        dwell = [r["min_dwell_time"] for r in self.records if r["min_dwell_time"] is not None]
        return {
            "trajectories": len(self.records),
            "statuses": statuses,
            "entered_repulsive": sum(r["entered_repulsive"] for r in self.records),
            "started_in_repulsive": sum(r["started_in_repulsive"] for r in self.records),
            "stalled": sum(r["stalled"] for r in self.records),
            "failed": len(self.failures),
            "min_clearance": min(clearances) if clearances else None,
            "max_final_path_error": max((r["final_path_error"] for r in self.records), default=None),
            "switches": sum(r["switches"] for r in self.records),
            "min_dwell_time": min(dwell) if dwell else None,
        }

    def as_dict(self) -> dict:
        """The content of ``metrics.json``."""
        scenario = self.scenario
        return {
            "scenario": scenario.name,
            "dimension": scenario.dimension,
            "robot": type(scenario.robot).__name__,
            "field": "switching" if scenario.system is not scenario.composite else "composite",
            "t_final": scenario.t_final,
            "mode": "batch" if self.batch is not None else "single",
            "summary": self.summary(),
            "trajectories": list(self.records),
        }


def run_scenario(scenario: Scenario, *, batch: bool | None = None, progress: bool | None = None) -> RunResult:
    """Simulate a scenario's initial states (or, with ``batch``, its batch grid).

    ``batch=None`` runs the grid when the scenario has one and no initial states; ``progress`` shows a
    progress bar (None: only on a terminal).
    """
    use_batch = (scenario.batch is not None and len(scenario.initial) == 0) if batch is None else batch
    if use_batch:
        result = scenario.simulate_batch(progress=progress)
        return RunResult(scenario, (), result, tuple(_batch_records(result)))
    if len(scenario.initial) == 0:
        raise ParameterError("initial", "given (at least one initial state) unless a batch grid is run", "[]")
    runs = tuple(_simulate_each(scenario, progress))
    records = tuple(
        _record(k, x0, run) for k, (x0, run) in enumerate(zip(scenario.initial, runs, strict=True))
    )
    return RunResult(scenario, runs, None, records)


def _simulate_each(scenario: Scenario, progress: bool | None) -> Any:
    starts = scenario.initial
    show = _show_progress(progress, len(starts))
    options = scenario.simulation.kwargs()
    for x0 in tqdm(starts, desc="simulate", unit="trajectory", disable=not show, leave=False):
        yield simulate(scenario.system, x0, scenario.t_final, robot=scenario.robot, **options)


def _show_progress(progress: bool | None, count: int) -> bool:
    if progress is not None:
        return bool(progress)
    return count > 1 and sys.stderr.isatty()


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _record(k: int, x0: np.ndarray, run: Trajectory) -> dict:
    m = run.metrics
    return {
        "index": k,
        "start": np.asarray(x0, dtype=float).tolist(),
        "status": run.status,
        "message": run.message,
        "final_state": run.final_state.tolist(),
        "t_stop": float(run.t[-1]),
        "min_clearance": list(m.min_clearance),
        "entered_repulsive": bool(m.entered_repulsive),
        "started_in_repulsive": bool(m.started_in_repulsive),
        "time_in_reactive": list(m.time_in_reactive),
        "final_path_error": float(m.final_path_error),
        "max_path_error": float(m.max_path_error),
        "path_error_decreasing": bool(m.path_error_decreasing),
        "switches": int(m.switches),
        "min_dwell_time": _finite(m.min_dwell_time),
        "time_in_mode2": float(m.time_in_mode2),
        "stalled": bool(m.stalled),
        "failed": bool(m.entered_repulsive or run.status != Status.COMPLETED),
    }


def _batch_records(result: BatchResult) -> Any:
    for k in range(len(result.initial)):
        status = Status(str(result.status[k]))
        yield {
            "index": k,
            "start": result.initial[k].tolist(),
            "status": status,
            "final_state": result.final_states[k].tolist(),
            "t_stop": float(result.t_stop[k]),
            "min_clearance": result.min_clearance[k].tolist(),
            "entered_repulsive": bool(result.entered_repulsive[k]),
            "started_in_repulsive": bool(result.started_in_repulsive[k]),
            "time_in_reactive": result.time_in_reactive[k].tolist(),
            "final_path_error": float(result.final_path_error[k]),
            "path_error_decreasing": bool(result.path_error_decreasing[k]),
            "switches": int(result.switches[k]),
            "min_dwell_time": _finite(float(result.min_dwell_time[k])),
            "time_in_mode2": float(result.time_in_mode2[k]),
            "stalled": bool(result.stalled[k]),
            "failed": bool(result.entered_repulsive[k] or status != Status.COMPLETED),
        }


# -- files ----------------------------------------------------------------------------------------
def write_run(
    result: RunResult, out: str | Path, *, fmt: str = "npz", figures: bool = True, animate: bool = False
) -> list[Path]:
    """Write ``metrics.json``, the trajectories and (``figures``) the figures to the folder ``out``.

    Trajectories: ``trajectories.npz`` (arrays ``t_<k>``, ``states_<k>``, ``sigma_<k>``, ``start_<k>``)
    or ``trajectory_<k>.csv`` (columns t, the state's coordinates, σ); a batch run writes ``batch.npz``
    (every array of the :class:`~gvfield.batch.simulator.BatchResult`). Figures: ``trajectories.png`` (planar
    and 3D scenarios) and, with ``animate``, ``animation.gif`` (planar). Returns the files written.
    """
    if fmt not in FORMATS:
        raise ParameterError("fmt", f"one of {', '.join(FORMATS)}", fmt)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    files = [folder / "metrics.json"]
    files[0].write_text(json.dumps(result.as_dict(), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    if result.batch is not None:
        files.append(_write_batch(result.batch, folder))
    elif fmt == "npz":
        files.append(_write_npz(result, folder))
    else:
        files += _write_csv(result, folder)
    if figures and result.trajectories:
        files += _write_figures(result, folder, animate)
    return files


def _write_npz(result: RunResult, folder: Path) -> Path:
    arrays = {}
    for k, run in enumerate(result.trajectories):
        arrays.update({f"t_{k}": run.t, f"states_{k}": run.states, f"sigma_{k}": run.sigma})
        arrays[f"start_{k}"] = np.asarray(result.scenario.initial[k], dtype=float)
    path = folder / "trajectories.npz"
    np.savez_compressed(path, **arrays)
    return path


def state_names(scenario: Scenario) -> list[str]:
    """The names of the state's coordinates: x, y(, z) or x1…xn, then θ for cars."""
    n = scenario.dimension
    names = ["x", "y", "z"][:n] if n <= 3 else [f"x{i + 1}" for i in range(n)]
    return names + ["theta"] * (scenario.state_dim - n)


def _write_csv(result: RunResult, folder: Path) -> list[Path]:
    header = ",".join(["t", *state_names(result.scenario), "sigma"])
    files = []
    width = len(str(max(len(result.trajectories) - 1, 0)))
    for k, run in enumerate(result.trajectories):
        path = folder / f"trajectory_{k:0{width}d}.csv"
        table = np.column_stack([run.t, run.states, run.sigma])
        np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.17g")
        files.append(path)
    return files


def _write_batch(batch: BatchResult, folder: Path) -> Path:
    path = folder / "batch.npz"
    np.savez_compressed(
        path, **{name: np.asarray(getattr(batch, name)) for name in batch.__dataclass_fields__}
    )
    return path


def _write_figures(result: RunResult, folder: Path, animate: bool) -> list[Path]:
    from ..plot.figures import save_scenario_animation, save_scenario_figure

    scenario = result.scenario
    if scenario.dimension > 3:
        return []
    files = [
        save_scenario_figure(scenario.system, result.trajectories, folder / "trajectories.png", scenario.name)
    ]
    if animate and scenario.dimension == 2:
        files.append(save_scenario_animation(scenario.system, result.trajectories, folder / "animation.gif"))
    return files


def failure_lines(result: RunResult, limit: int = 10) -> Sequence[str]:
    """One line per failed trajectory (at most ``limit``): its index, start, status and clearance."""
    lines = []
    for r in result.failures[:limit]:
        why = "entered a repulsive area" if r["entered_repulsive"] else r["status"]
        lines.append(f"trajectory {r['index']} from {np.round(r['start'], 4).tolist()}: {why}")
    if len(result.failures) > limit:
        lines.append(f"… and {len(result.failures) - limit} more")
    return lines

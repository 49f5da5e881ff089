"""The guidance-quality benchmark: the paper's fields and the baselines on random scenarios.

:func:`~gvfield.bench.quality_run.run_quality` draws the scenarios of :mod:`gvfield.bench.scenarios`
family by family, in chunks of draw indices (each chunk, :func:`run_chunk`, is a pure function of the
configuration and its indices, so the results for a seed do not depend on the number of workers), runs
every method on the same starts with the compiled batch simulator, and classifies each trajectory
(:func:`classify`):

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

This module holds the configuration, the methods, one chunk and the classification; the runner (workers,
Dask, resuming, the command line) is :mod:`gvfield.bench.quality_run`, the aggregated report
:mod:`gvfield.bench.quality_report`, its files and galleries :mod:`gvfield.bench.quality_files`.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..baselines import BASELINES
from ..batch.simulator import simulate_batch
from ..errors import ParameterError
from ..model.composite import CompositeField
from ..switching.field import SwitchingField
from .scenarios import FAMILIES, BenchScenario, draw_scenario

__all__ = [
    "CLEARANCE_TOLERANCE",
    "METHODS",
    "OUTCOMES",
    "QualityConfig",
    "build_method",
    "classify",
    "rejoined",
    "run_chunk",
    "run_scenario",
    "step",
    "switching_field",
]

#: The methods compared: the paper's composite and switching fields, then the baselines.
METHODS = ("composite", "switching", "potential", "barrier", "blend")
#: Clearance (φᵢ − cᵢ) below −this counts as having entered a closed repulsive area.
CLEARANCE_TOLERANCE = 1e-9
#: The δ tried, in order, for an obstacle whose perturbed boundary 𝓡_δ does not cross the path.
DELTAS = (0.5, 0.3, 0.8, 0.2, 1.2, 0.1, 2.0)
#: The outcomes of a trajectory, by the index :func:`classify` gives it.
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
    per obstacle the first δ of :data:`DELTAS` whose 𝓡_δ crosses the path (switching on); χ_Rδ unnormalized,
    as the published code and the tables of docs/quality.md."""
    levels = composite.equal_levels
    epsilon = [
        min(0.1, 0.45 * min(abs(e), abs(o.c - e))) for e, o in zip(levels, composite.obstacles, strict=True)
    ]
    deltas = [DELTAS[0]] * len(composite.obstacles)
    field = SwitchingField(composite, epsilon=epsilon, delta=deltas, k_delta=0.4, normalized=False)
    for i in range(len(deltas)):
        for delta in DELTAS[1:]:
            if field.switching[i].enabled:
                break
            trial = [*deltas[:i], delta, *deltas[i + 1 :]]
            try:
                candidate = SwitchingField(
                    composite, epsilon=epsilon, delta=trial, k_delta=0.4, normalized=False
                )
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
        kept.append(run_scenario(config, drawn))
    return {"family": family, "indices": list(indices), "rejected": rejected, "scenarios": kept}


def run_scenario(config: QualityConfig, scenario: BenchScenario) -> dict:
    """Run every method of ``config`` on one scenario's ``config.starts`` starts (the baselines on the first
    ``config.baseline_starts``) with the batch simulator, and classify the trajectories.

    Returns a JSON-ready record: the scenario's ``key``, ``index`` and obstacle ``kinds``, and per method
    its :func:`classify` figures with ``seconds`` (the simulation, compilation excluded) and ``steps``
    (trajectory-steps), or ``{"error": …}`` when the method cannot be built on the scenario.
    """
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

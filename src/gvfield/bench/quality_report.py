"""The quality benchmark's report: per family and method, the aggregated figures of the chunks.

:class:`QualityReport` aggregates the per-trajectory records of :func:`~gvfield.bench.quality.run_chunk`:
the outcome rates, the median and 5th-percentile clearance (in level units: every φᵢ is scaled so that
its minimum is −1), the median final path error, the rejoin times, the switches and the minimum dwell
time, and the throughput (trajectory-steps per second); and every failure with its cause.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .quality import OUTCOMES, QualityConfig

__all__ = ["QualityReport"]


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

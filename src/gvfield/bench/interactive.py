"""Interactive speed (issue 14): every row of the issue's table, old figure and new, in one run.

``gvfield bench interactive [--quick] [--rows N ...] [--out DIR]`` measures, against the code as it is:

1. ``gvfield check simulation1`` — wall time of the command line in a new process, warm kernel cache;
2. ``gvfield check simulation2`` — the same;
3. ``gvfield run simulation2`` (Simulation II's switching scenario, its three starts, figures included,
   written to a temporary folder) — warm, and cold (empty caches);
4. ``simulate(simulation1(), (2, 2), 100)`` (exact events) against ``solve_ivp(method="DOP853")`` with the
   same rtol/atol on the compiled ``field.at``: the speed-up solve_ivp / simulate;
5. the first field and Jacobian evaluations of a structure no cache holds, in a new process: with empty
   caches (a new installation), then with the caches the first process filled (a warm installation, a
   second unseen structure), and a third unseen structure with ``backend="auto"`` (the NumPy reference
   answers while the kernels compile in the background);
6. ``import gvfield`` — wall time of ``python -c "import gvfield"``, median of 5;
7. Simulation IV's (ℝ³, RBF) field and Jacobian against the NumPy reference, and its time per point per
   term against Simulation I's planar kernel;
8. ``simulate_batch`` on Simulation I, 1000 starts × 100 s, dt 0.002, against a ``solve_ivp(rtol=1e-8)``
   loop, both measured against a ``solve_ivp(rtol=1e-12)`` reference: the speed-up per trajectory and
   the final-state errors.

Each table line is a :class:`Row`: the old figure (the issue's, a constant below), the new one (this run),
the target (the issue's Targets), new / old, and whether the target is met. A line that could not be
measured says why in its status and has no new figure. The subprocess timers are in
:mod:`gvfield.bench.interactive_timers`, the in-process measurements in
:mod:`gvfield.bench.interactive_measures`; the method of each row is in ``docs/performance.md``.
``--quick`` runs small sizes (not comparable with the old figures: for tests).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numba

from .interactive_rows import GROUPS, Figure, Line, Sizes
from .interactive_timers import MeasurementError

__all__ = ["Row", "main", "markdown", "measure", "parser", "row", "table"]


@dataclass(frozen=True)
class Row:
    """One line of the table.

    Attributes
    ----------
    group
        The row of the issue's table it belongs to (1–8).
    name, unit
        What is measured and its unit (``s``, ``ms``, ``x`` for a ratio, ``points/s``).
    old
        The issue's figure (``None``: the issue states none).
    new
        This run's figure (``None``: not measured, see ``status``).
    target, higher_is_better
        The issue's target (``None``: none on this line) and its direction (≥ when true, ≤ otherwise).
    status
        ``"measured"``, or why not (``"failed: …"``, ``"timeout: …"``).
    method
        How it was measured, in one line.
    condition
        A further condition of the target (e.g. "at equal accuracy"): its text and whether it holds.
    details
        Further figures of the measurement (seconds, errors, counts).
    """

    group: int
    name: str
    unit: str
    old: float | None
    new: float | None
    target: float | None
    higher_is_better: bool
    status: str
    method: str
    condition: tuple[str, bool] | None = None
    details: dict = field(default_factory=dict)

    @property
    def ratio(self) -> float | None:
        """new / old (``None`` without both)."""
        return None if self.new is None or self.old is None else self.new / self.old

    @property
    def met(self) -> bool | None:
        """Whether the target (and its condition) holds: ``None`` without a target, false if not measured."""
        if self.target is None:
            return None
        if self.new is None:
            return False
        holds = self.new >= self.target if self.higher_is_better else self.new <= self.target
        return holds and (self.condition is None or self.condition[1])

    def as_dict(self) -> dict:
        """JSON-ready, with ``ratio`` and ``met``."""
        return {
            "group": self.group, "name": self.name, "unit": self.unit, "old": self.old, "new": self.new,
            "target": self.target, "target_rule": self.rule, "ratio": self.ratio, "met": self.met,
            "status": self.status, "method": self.method,
            "condition": None if self.condition is None else list(self.condition), "details": self.details,
        }  # fmt: skip

    @property
    def rule(self) -> str | None:
        """``">="`` or ``"<="``, the sense of the target (``None`` without one)."""
        return None if self.target is None else (">=" if self.higher_is_better else "<=")


def row(group: int, line: Line, figure: Figure | None, status: str = "measured") -> Row:
    """The table line of ``line`` with its measured ``figure`` (``None``: not measured, see ``status``)."""
    if figure is None:
        return Row(
            group, line.name, line.unit, line.old, None, line.target, line.higher_is_better, status, ""
        )
    return Row(
        group, line.name, line.unit, line.old, figure.new, line.target, line.higher_is_better, status,
        figure.method, figure.condition, figure.details,
    )  # fmt: skip


def measure(groups: Sequence[int], sizes: Sizes) -> list[Row]:
    """The rows of ``groups`` (of :data:`~gvfield.bench.interactive_rows.GROUPS`) measured with ``sizes``.

    Every declared line gets a row: a group whose measurement raises gives its lines no figure and the
    reason as their status; a line the measurement did not return says so.
    """
    rows = []
    for group in groups:
        spec = GROUPS[group]
        try:
            figures = {figure.name: figure for figure in spec.measure(sizes)}
        except Exception as error:  # the row reports why it was not measured
            status = str(error) if isinstance(error, MeasurementError) else f"failed: {error!r}"
            rows += [row(group, line, None, status) for line in spec.lines]
            continue
        for line in spec.lines:
            figure = figures.get(line.name)
            rows.append(row(group, line, figure, "measured" if figure else "failed: no figure measured"))
    return rows


def _figure(value: float | None, unit: str) -> str:
    if value is None:
        return "-"
    if unit == "points/s":
        return f"{value / 1e6:.2f} M/s"
    if unit == "x":
        return f"{value:.3g}x"
    return f"{value:.3g} {unit}"


def _short(text: str, width: int = 60) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."


def _cells(row: Row) -> list[str]:
    target = "-" if row.target is None else f"{row.rule} {_figure(row.target, row.unit)}"
    met = {None: "-", True: "yes", False: "NO"}[row.met]
    ratio = "-" if row.ratio is None else f"{row.ratio:.3g}"
    status = "" if row.status == "measured" else _short(row.status)
    return [str(row.group), row.name, _figure(row.old, row.unit), _figure(row.new, row.unit), target, ratio,
            met, status]  # fmt: skip


_HEADER = ["#", "what", "old", "new", "target", "new/old", "met", "status"]


def table(rows: Sequence[Row]) -> str:
    """The rows as a text table, then the method of each group."""
    cells = [_HEADER, *(_cells(row) for row in rows)]
    widths = [max(len(line[i]) for line in cells) for i in range(len(_HEADER))]
    lines = [
        "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip()
        for line in cells
    ]
    lines.insert(1, "  ".join("-" * width for width in widths))
    methods, seen = ["", "method:"], set()
    for row in rows:
        note = row.method or row.status
        if (row.group, note) not in seen:
            seen.add((row.group, note))
            methods.append(f"  {row.group}. {note}")
        if row.condition is not None:
            methods.append(f"     condition: {row.condition[0]}: {'holds' if row.condition[1] else 'fails'}")
    return "\n".join(lines + methods)


def markdown(rows: Sequence[Row]) -> str:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(_HEADER) + " |", "|" + "---|" * len(_HEADER)]
    lines += ["| " + " | ".join(cell.replace("|", "/") for cell in _cells(row)) + " |" for row in rows]
    return "\n".join(lines)


def _machine() -> dict:
    return {
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
    }


def parser() -> argparse.ArgumentParser:
    """The benchmark's options (also ``gvfield bench interactive``)."""
    parser = argparse.ArgumentParser(prog="gvfield bench interactive", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (not comparable with the old)")
    parser.add_argument(
        "--rows", type=int, nargs="+", choices=sorted(GROUPS), default=sorted(GROUPS), metavar="N",
        help="rows of the issue's table to measure (1-8, default all)",
    )  # fmt: skip
    parser.add_argument("--out", help="also write interactive.json and interactive.md to this folder")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Measure, print the table; returns 0 (targets missed or rows not measured are reported, not errors)."""
    args = parser().parse_args(argv)
    sizes = Sizes.of(args.quick)
    rows = measure(sorted(set(args.rows)), sizes)
    machine = _machine()
    sizing = "quick sizes: not comparable with the old figures" if sizes.quick else "the issue's sizes"
    print(
        f"Interactive speed (issue 14), {sizing}; {machine['cpus']} CPUs, {machine['numba_threads']} threads"
    )
    print(table(rows))
    if args.out:
        folder = Path(args.out)
        folder.mkdir(parents=True, exist_ok=True)
        report = {"issue": 14, "quick": sizes.quick, "machine": machine, "rows": [r.as_dict() for r in rows]}
        (folder / "interactive.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
        (folder / "interactive.md").write_text(markdown(rows) + "\n", encoding="utf-8")
        print(f"wrote {folder / 'interactive.json'}\nwrote {folder / 'interactive.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

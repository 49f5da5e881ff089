"""The result of checking a scenario: named checks with verdicts, and the report that combines them.

A :class:`Check` is one assumption or condition of the paper: its name, a verdict (``"holds"``,
``"fails"`` or ``"undecided"``), the figures behind it (distances, points, eigenvalues, indices) as plain
JSON-ready values, one sentence of explanation and, when it does not hold, what to change. A
:class:`Report` is the tuple of checks of a scenario and the verdict they give
(:func:`gvfield.verify.checks.check`).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum, unique

from .. import validation

__all__ = [
    "REPORT_VERDICTS", "VERDICTS", "Check", "Report", "ReportVerdict", "Verdict", "advised", "severity",
    "worst",
]  # fmt: skip


@unique
class Verdict(StrEnum):
    """The verdict of one :class:`Check` (a :class:`~enum.StrEnum`: equal to its value, e.g. ``"holds"``)."""

    HOLDS = "holds"
    FAILS = "fails"
    UNDECIDED = "undecided"


@unique
class ReportVerdict(StrEnum):
    """The verdict of a :class:`Report` on a scenario (equal to its value, e.g. ``"switching needed"``)."""

    COMPOSITE_SUFFICES = "composite field suffices"
    SWITCHING_NEEDED = "switching needed"
    SWITCHING_SUFFICES = "switching field suffices"
    CONDITIONS_NOT_MET = "conditions not met"


VERDICTS = tuple(Verdict)
REPORT_VERDICTS = tuple(ReportVerdict)
_SEVERITY = {Verdict.HOLDS: 0, Verdict.UNDECIDED: 1, Verdict.FAILS: 2}
_LISTED = 20  # equilibria printed by str(report)


@dataclass(frozen=True)
class Check:
    """One assumption or condition: its verdict, the figures behind it and why.

    Attributes
    ----------
    name
        E.g. ``"assumption 1, obstacle 0"``.
    verdict
        A :class:`Verdict`: ``"holds"``, ``"fails"`` or ``"undecided"`` (a string is converted).
    figures
        Named numbers (distances, gradients, points) as plain Python values (JSON-ready).
    explanation
        One sentence.
    advice
        What to change when the check does not hold (the paper's Remark after Corollary 3), else ``""``.
    """

    name: str
    verdict: Verdict
    figures: dict = field(default_factory=dict)
    explanation: str = ""
    advice: str = ""

    def __post_init__(self) -> None:
        validation.choice("verdict", self.verdict, VERDICTS)
        object.__setattr__(self, "verdict", Verdict(self.verdict))

    @property
    def holds(self) -> bool:
        """Whether the verdict is ``"holds"``."""
        return self.verdict == "holds"

    def as_dict(self) -> dict:
        """The check as a JSON-ready dictionary."""
        result = {
            "name": self.name,
            "verdict": self.verdict,
            "figures": self.figures,
            "explanation": self.explanation,
        }
        if self.advice:
            result["advice"] = self.advice
        return result


def advised(check: Check, advice: Mapping[str, str]) -> Check:
    """The check with the advice of the first key of ``advice`` its name starts with, when it does not hold.

    A check that holds, or whose name starts with none of the keys, is returned as it is (with the advice
    it already has).

    >>> advised(Check("assumption 2", "fails"), {"assumption 2": "shrink the areas"}).advice
    'shrink the areas'
    >>> advised(Check("a new check", "fails"), {"assumption 2": "shrink the areas"}).advice
    ''
    """
    if check.holds:
        return check
    key = next((k for k in advice if check.name.startswith(k)), None)
    return check if key is None else replace(check, advice=advice[key])


def severity(check: Check) -> int:
    """0 for holds, 1 for undecided, 2 for fails."""
    return _SEVERITY[check.verdict]


def worst(checks: Iterable[Check]) -> Check:
    """The check with the worst verdict (fails > undecided > holds); the first of equals."""
    return max(checks, key=severity)


@dataclass(frozen=True)
class Report:
    """The checks of a scenario and the verdict they give.

    Attributes
    ----------
    checks
        Every check, in the order assumptions, conditions of the theorem, consistency checks.
    verdict
        A :class:`ReportVerdict` (a string is converted): ``"composite field suffices"``,
        ``"switching needed"`` (a stable equilibrium in a mixed area: ``explanation`` says where),
        ``"switching field suffices"`` (a :class:`~gvfield.switching.field.SwitchingField` meeting Theorem 2)
        or ``"conditions not met"`` (``explanation`` says which, and what to change).
    explanation
        One sentence (with the advice of the failed checks, if any).
    equilibria
        The equilibria found, as ``{"kind", "point", "obstacle", "region", "singular", "eigenvalues"}``
        dictionaries (JSON-ready).
    """

    checks: tuple[Check, ...]
    verdict: ReportVerdict
    explanation: str
    equilibria: tuple[dict, ...] = ()

    def __post_init__(self) -> None:
        validation.choice("verdict", self.verdict, REPORT_VERDICTS)
        object.__setattr__(self, "verdict", ReportVerdict(self.verdict))

    @property
    def failed(self) -> tuple[Check, ...]:
        """The checks that do not hold (failed or undecided)."""
        return tuple(c for c in self.checks if not c.holds)

    def as_dict(self) -> dict:
        """JSON-ready: ``{"verdict", "explanation", "checks": [...], "equilibria": [...]}``."""
        return {
            "verdict": self.verdict,
            "explanation": self.explanation,
            "checks": [c.as_dict() for c in self.checks],
            "equilibria": list(self.equilibria),
        }

    def to_json(self, indent: int | None = 2) -> str:
        """The report as JSON text."""
        return json.dumps(self.as_dict(), indent=indent, ensure_ascii=False)

    def __str__(self) -> str:
        width = max((len(c.name) for c in self.checks), default=4)
        lines = [f"{'check':<{width}}  {'verdict':<9}  explanation", "-" * (width + 24)]
        for c in self.checks:
            lines.append(f"{c.name:<{width}}  {c.verdict:<9}  {c.explanation}")
            if c.advice:
                lines.append(f"{'':<{width}}  {'':<9}  → {c.advice}")
        if self.equilibria:
            lines.append("equilibria:")
            for e in self.equilibria[:_LISTED]:
                where = "path" if e["obstacle"] is None else f"obstacle {e['obstacle']}"
                point = ", ".join(f"{v:.6g}" for v in e["point"])
                kind = f"{e['kind']} ({'singular point' if e['singular'] else 'equilibrium'})"
                lines.append(f"  ({point})  {kind}, {where}, {e['region']} area")
            if len(self.equilibria) > _LISTED:
                lines.append(f"  … and {len(self.equilibria) - _LISTED} more (as_dict() lists them all)")
        lines.append(f"verdict: {self.verdict} — {self.explanation}")
        return "\n".join(lines)

"""The paper's assumptions and theorem conditions for a scenario, as one report with a verdict.

:func:`check` runs, for a planar :class:`~gvfield.model.composite.CompositeField` of static obstacles, the
assumptions (:mod:`gvfield.verify.assumptions`: boundaries, Assumptions 1–3, regular values, Assumption yuri),
Theorem 1's C.1–C.3 and Lemma "A common limitation" (:mod:`gvfield.verify.theorems`); for a planar
:class:`~gvfield.switching.field.SwitchingField` the assumptions and Theorem 2's conditions; for moving
obstacles the assumptions on a time grid over the horizon and Theorem 1 at frozen times of it; in ℝⁿ (n ≥ 3)
the equilibria and the Hessian conditions (the paper proves nothing there: Poincaré–Bendixson fails). Every
check is a :class:`~gvfield.verify.report.Check`; the :class:`~gvfield.verify.report.Report` prints as a table
and serializes to JSON.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import validation
from ..errors import ParameterError
from ..geometry.equilibria import find_equilibria, path_box
from ..geometry.level_curves import shared_traces
from ..geometry.systems import analysed_field
from ..model.composite import CompositeField
from ..model.implicit import nonfinite_allowed
from ..switching.field import SwitchingField
from .assumptions import check_assumption_yuri, check_assumptions, check_assumptions_over
from .report import VERDICTS, Check, Report, worst
from .theorems import check_limitation, check_theorem1, check_theorem2, starts

__all__ = [
    "VERDICTS",
    "Check",
    "Report",
    "check",
    "check_assumption_yuri",
    "check_assumptions",
    "check_assumptions_over",
    "check_hessian",
    "check_limitation",
    "check_theorem1",
    "check_theorem2",
]

#: Times of the grid over the horizon for moving obstacles (assumptions), and frozen times (Theorem 1).
GRID_TIMES, FROZEN_TIMES = 11, 3


@nonfinite_allowed()
def check(system: Any, *, x0: Any = None, times: Any = None, t_final: float = 50.0) -> Report:
    """The assumptions and theorem conditions of a scenario, and the verdict.

    Parameters
    ----------
    system
        A :class:`~gvfield.model.composite.CompositeField` (any dimension) or a planar
        :class:`~gvfield.switching.field.SwitchingField`. A baseline (which :func:`gvfield.simulate` also
        takes) is refused with the reason: the paper's conditions are about χ_c and the switching field,
        not another method's field (its ``.composite`` can be checked).
    x0
        The initial state ``(n_state,)`` or states ``(k, n_state)``, if any (checked against the path's
        singular points and, for a switching field, the reactive areas; a car's heading is ignored).
    times
        For moving obstacles: the times ``(k,)`` at which the assumptions are checked (Theorem 1 at the
        first, middle and last of them); default: 11 times of [0, ``t_final``]. Ignored for static
        obstacles.
    t_final
        The horizon: of the simulations of Theorem 1's C.3, and of the default ``times``.

    Returns
    -------
    Report
        ``"switching needed"`` if a stable equilibrium lies in a mixed area; else ``"composite field
        suffices"`` (``"switching field suffices"``) when every check holds, ``"conditions not met"`` with
        the failed checks and what to change otherwise.

    Each level set is traced once per call (:func:`~gvfield.geometry.level_curves.shared_traces`): the
    boundaries that the assumptions, Theorem 1's C.3 and the lemma's indices use, the path's curve.
    """
    with shared_traces():
        return _check(system, x0, times, t_final)


def _check(system: Any, x0: Any, times: Any, t_final: float) -> Report:
    if isinstance(system, SwitchingField):
        return _switching_report(system, x0)
    composite = analysed_field(system, "assumptions and theorem conditions")  # a baseline: why not
    if composite is not system:
        raise ParameterError("system", "a CompositeField or a SwitchingField", type(system).__name__)
    if composite.dim != 2:
        return _nd_report(composite)
    if composite.moving:
        return _moving_report(composite, x0, times, t_final)
    box = None if composite.obstacles else _obstacle_free_box(composite, x0)
    found = find_equilibria(composite, box)
    checks = check_assumptions(composite, bounds=box)
    checks += check_assumption_yuri(composite, bounds=box, singular=_path_singular(found))
    checks += check_theorem1(composite, x0=x0, found=found, t_final=t_final)
    checks += check_limitation(composite, found)
    return _verdict(checks, found, "every assumption and condition of Theorem 1 holds")


def _obstacle_free_box(composite: CompositeField, x0: Any) -> np.ndarray:
    """The box ``(2, 2)`` checked for a field without obstacles: around a closed path
    (:func:`~gvfield.geometry.equilibria.path_box`), else around the starts and the origin, 5 units
    beyond them on every side."""
    try:
        return path_box(composite)
    except ParameterError:
        points = np.vstack([np.zeros((1, 2)), *(s[:2][None] for s in starts(x0))])
        return np.stack([points.min(axis=0) - 5.0, points.max(axis=0) + 5.0], axis=-1)


def _path_singular(found: list) -> list[np.ndarray]:
    return [e.point for e in found if e.singular and e.obstacle is None]


def _equilibria(found: list) -> tuple[dict, ...]:
    return tuple(e.as_dict() for e in found)


def _verdict(
    checks: tuple[Check, ...],
    found: list,
    success: str,
    *,
    switchable: bool = True,
    suffices: str = "composite field suffices",
) -> Report:
    """The report's verdict: a stable mixed-area equilibrium means switching (``switchable``: static
    obstacles and no switching field yet; a moving obstacle's frozen-time equilibria are only a failed
    C.2), then any failed check, else ``suffices`` with the explanation ``success``."""
    stable = [e for e in found if not e.singular and e.stable]
    if stable and switchable:
        where = ", ".join(f"{validation.rounded(e.point, 4)} (obstacle {e.obstacle})" for e in stable)
        why = f"a stable equilibrium in a mixed area at {where}: use a SwitchingField"
        return Report(checks, "switching needed", why, _equilibria(found))
    failed = [c for c in checks if not c.holds]
    if failed:
        names = "; ".join(c.name for c in failed)
        advice = " ".join(dict.fromkeys(f"{c.advice}." for c in failed if c.advice))
        why = f"not shown to hold: {names}" + (f". To change: {advice}" if advice else "")
        return Report(checks, "conditions not met", why, _equilibria(found))
    return Report(checks, suffices, success, _equilibria(found))


def _switching_report(system: SwitchingField, x0: Any) -> Report:
    composite = system.composite
    if composite.dim != 2 or composite.moving:
        raise ParameterError("system", "a planar SwitchingField of static obstacles (Theorem 2)", composite)
    found = find_equilibria(composite)
    checks = check_assumptions(composite)
    checks += check_assumption_yuri(composite, singular=_path_singular(found))
    checks += check_theorem2(system, x0=x0, found=found)
    return _verdict(
        checks,
        found,
        "every assumption and condition of Theorem 2 holds",
        switchable=False,  # the switching field is there to escape χ_c's stable equilibria
        suffices="switching field suffices",
    )


# -- moving obstacles ---------------------------------------------------------------------------------
def _moving_report(composite: CompositeField, x0: Any, times: Any, t_final: float) -> Report:
    times = _time_grid(times, t_final)
    frozen = sorted({times[0], times[len(times) // 2], times[-1]}) if len(times) > 3 else times
    checks = check_assumptions_over(composite, times)
    found_at = {s: find_equilibria(composite, t=s) for s in frozen}
    checks += check_assumption_yuri(composite, singular=_path_singular(found_at[frozen[0]]))
    per_time = [check_theorem1(composite, x0=x0, found=found_at[s], t=s, t_final=t_final) for s in frozen]
    checks += _frozen(per_time, frozen)
    found = [e for s in frozen for e in found_at[s]]
    return _verdict(
        checks,
        found,
        f"every assumption holds on {len(times)} times of [{times[0]:g}, {times[-1]:g}] and Theorem 1's "
        f"conditions at the frozen times {', '.join(f'{s:g}' for s in frozen)} (Remark remark_moving_obs)",
        switchable=False,
    )


def _time_grid(times: Any, t_final: float) -> list[float]:
    """The times at which moving obstacles are checked: the given ones, or 11 of [0, t_final]."""
    if times is None:
        horizon = validation.positive_float("t_final", t_final)
        return [float(s) for s in np.linspace(0.0, horizon, GRID_TIMES)]
    grid = np.asarray(times, dtype=float) if np.ndim(times) == 1 else None
    if grid is None or len(grid) == 0 or not np.all(np.isfinite(grid)):
        raise ParameterError("times", "a non-empty sequence of finite times", times)
    return sorted(float(s) for s in grid)


def _frozen(per_time: list[tuple[Check, ...]], times: list[float]) -> tuple[Check, ...]:
    """Per check, the worst of the frozen times (C.3 is simulated once, from t = 0)."""
    result = []
    for k, first in enumerate(per_time[0]):
        if first.name.startswith("theorem 1 C.3"):
            result.append(first)
            continue
        chosen = worst(checks[k] for checks in per_time)
        at = times[[checks[k] for checks in per_time].index(chosen)]
        explanation = f"{chosen.explanation} (worst of the frozen times, at t = {at:g})"
        result.append(
            Check(chosen.name, chosen.verdict, {**chosen.figures, "t": at}, explanation, chosen.advice)
        )
    return tuple(result)


# -- ℝⁿ -----------------------------------------------------------------------------------------------
@nonfinite_allowed()
def check_hessian(system: Any, found: list) -> tuple[Check, ...]:
    """The Hessian conditions in any dimension (Lemma lemma_inset, Corollary 3).

    Per obstacle: φᵢ(q)H(q) negative definite at every critical point q of φᵢ (its inset is then {q});
    the other singular points of χ_Rᵢ (in ℝⁿ, the tangent zeros where ⊗(∇φᵢ, v…) = 0 on a level) are
    listed with their type. The path: no singular point of χ_P is stable (its inset has measure zero).
    ``system``: a composite field or a switching field (its χ_c); ``found``: its
    :func:`~gvfield.geometry.equilibria.find_equilibria`.
    """
    composite = analysed_field(system, "Hessian conditions")
    checks = []
    for i, obstacle in enumerate(composite.obstacles):
        phi = obstacle.reactive
        own = [e for e in found if e.singular and e.obstacle == i]
        critical = [e for e in own if np.linalg.norm(phi.gradient(e.point)) <= 1e-8]
        spectra = [
            sorted(np.linalg.eigvalsh(float(phi.value(e.point)) * phi.hessian(e.point)).tolist())
            for e in critical
        ]
        others = [e.kind for e in own if e not in critical]
        figures = {
            "critical points": [e.point.tolist() for e in critical],
            "eigenvalues of φH": spectra,
            "other singular points of χ_R": {k: others.count(k) for k in dict.fromkeys(others)},
        }
        name = f"hessian condition, obstacle {i}"
        if all(max(s) < 0.0 for s in spectra):
            checks.append(
                Check(name, "holds", figures, "φᵢH is negative definite at every critical point of φᵢ")
            )
        else:
            checks.append(
                Check(
                    name,
                    "undecided",
                    figures,
                    "φᵢH is not negative definite at a critical point",
                    "reshape φᵢ",
                )
            )
    path = [e for e in found if e.singular and e.obstacle is None]
    figures = {"singular points": [(e.kind, e.point.tolist()) for e in path]}
    if any(e.stable for e in path):
        checks.append(Check("hessian condition, path", "fails", figures, "a singular point of χ_P attracts"))
    elif any(e.kind in ("degenerate", "center") for e in path):
        checks.append(
            Check("hessian condition, path", "undecided", figures, "a degenerate singular point of χ_P")
        )
    else:
        checks.append(
            Check("hessian condition, path", "holds", figures, "every singular point of χ_P repels somewhere")
        )
    return tuple(checks)


def _nd_report(composite: CompositeField) -> Report:
    if composite.moving:
        raise ParameterError("system", "static obstacles in ℝⁿ (n ≥ 3)", "a moving obstacle")
    found = find_equilibria(composite)
    checks = list(check_hessian(composite, found))
    path_points = [e.point for e in found if e.singular and e.obstacle is None]
    for i, obstacle in enumerate(composite.obstacles):
        inside = [p.tolist() for p in path_points if float(obstacle.reactive.value(p)) < 0.0]
        name = f"path singular points, obstacle {i}"
        if inside:
            why = "a singular point of the path lies in the reactive area (χ̂_P is undefined there)"
            advice = "move or shrink the reactive area, or describe the path by other surfaces"
            checks.append(Check(name, "fails", {"inside": inside}, why, advice))
        else:
            checks.append(Check(name, "holds", {"inside": []}, "no singular point of the path inside"))
        mixed = [e for e in found if not e.singular and e.obstacle == i]
        figures = {"equilibria": [(e.kind, e.point.tolist()) for e in mixed]}
        verdict = "fails" if any(e.stable for e in mixed) else "holds"
        why = (
            "a stable equilibrium in the mixed area"
            if verdict == "fails"
            else "no stable equilibrium in the mixed area"
        )
        checks.append(Check(f"mixed-area equilibria, obstacle {i}", verdict, figures, why))
    return _verdict(
        tuple(checks),
        found,
        f"no stable equilibrium in the mixed areas and the Hessian conditions hold (in ℝ{composite.dim} "
        "this is evidence: the paper's theorems are planar)",
    )

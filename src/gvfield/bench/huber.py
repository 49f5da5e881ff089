"""The published head-to-head, replicated: Huber et al.'s comparison protocol on Simulation I's world.

Huber et al. compared their rotational obstacle avoidance with this paper's field on the circle world
with Simulation I's six obstacles: a grid of start positions over [−4, 4] × [−3, 3] (starts inside an
obstacle dropped: here inside a closed repulsive area, which encloses the obstacles), every robot moving
at unit speed, x_{k+1} = x_k + Δt v(x_k)/‖v(x_k)‖ with Δt = 0.01 for 500 steps. Per method:

- **mean squared distance** to the path over all steps (to the traced circle);
- **mean squared acceleration** ‖(u_{k+1} − u_k)/Δt‖² of the unit velocities u_k;
- **smoothness**, the mean dot product u_k · u_{k+1} of successive unit velocities (1: straight);
- **converged**, the fraction that end within :data:`CONVERGED` of the path;
- **local minima**, the fraction whose field ‖v‖ (before the unit-speed scaling) ends below 1e-2.

A field that vanishes holds the robot still (u = 0). The switching field runs its automaton: after each
step its guards are checked for a crossing between the two positions (and their conditions at the new
one), as :func:`gvfield.simulate` does exactly.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import GvfieldError, ParameterError
from ..geometry.level_curves import trace_level
from ..model.composite import CompositeField
from ..model.hybrid import COMPOSITE
from ..paper.simulations import simulation1
from .quality import METHODS, build_method

__all__ = ["CONVERGED", "huber_markdown", "huber_protocol", "huber_starts", "main", "unit_speed_paths"]

#: A trajectory has converged when it ends within this distance of the path.
CONVERGED = 0.05
_LOCAL_MINIMUM = 1e-2


def huber_starts(composite: CompositeField, spacing: float = 0.25) -> np.ndarray:
    """The grid over [−4, 4] × [−3, 3] with ``spacing``, without the points in a closed repulsive area."""
    if not spacing > 0:
        raise ParameterError("spacing", "positive", spacing)
    xs, ys = np.meshgrid(np.arange(-4.0, 4.0 + 1e-9, spacing), np.arange(-3.0, 3.0 + 1e-9, spacing))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=-1)
    free = np.ones(len(grid), dtype=bool)
    for obstacle in composite.obstacles:
        free &= obstacle.reactive.value(grid) > obstacle.c
    return grid[free]


def unit_speed_paths(system: Any, starts: np.ndarray, dt: float = 0.01, steps: int = 500) -> tuple:
    """Positions ``(steps + 1, N, 2)`` and field norms ``(steps + 1, N)`` of the unit-speed scheme."""
    if getattr(system, "guards", None) is not None and not _single_mode(system):
        return _hybrid_paths(system, starts, dt, steps)
    positions = np.empty((steps + 1, *starts.shape))
    norms = np.empty((steps + 1, len(starts)))
    x = np.array(starts, dtype=float)
    for k in range(steps + 1):
        v = np.asarray(system(x, on_singular="zero"), dtype=float)
        positions[k], norms[k] = x, np.linalg.norm(v, axis=-1)
        x = x + dt * _unit(v)
    return positions, norms


def _single_mode(system: Any) -> bool:
    return isinstance(system, CompositeField) or not system.guards(COMPOSITE)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(norm > 1e-12, v / np.where(norm > 1e-12, norm, 1.0), 0.0)


def _hybrid_paths(system: Any, starts: np.ndarray, dt: float, steps: int) -> tuple:
    positions = np.empty((steps + 1, *starts.shape))
    norms = np.empty((steps + 1, len(starts)))
    for j, start in enumerate(np.asarray(starts, dtype=float)):
        x, t = start.copy(), 0.0
        mode = system.initial_mode(x, 0.0)
        for k in range(steps + 1):
            try:
                v = np.asarray(system.vector(x, t, mode), dtype=float)
            except GvfieldError:  # undefined at a singular point: the robot stays
                v = np.zeros_like(x)
            positions[k, j], norms[k, j] = x, float(np.linalg.norm(v))
            new = x + dt * _unit(v)
            mode = _switch(system, mode, t, x, t + dt, new)
            x, t = new, t + dt
    return positions, norms


def _switch(system: Any, mode: Any, t0: float, x0: np.ndarray, t1: float, x1: np.ndarray) -> Any:
    for guard in system.guards(mode):
        g0, g1 = float(guard.function(x0, t0)), float(guard.function(x1, t1))
        crossed = (
            (g0 > 0 >= g1) if guard.direction < 0 else (g0 < 0 <= g1) if guard.direction > 0 else g0 * g1 <= 0
        )
        if crossed and g0 != g1 and guard.condition(x1, t1):
            return guard.target
    return mode


def huber_protocol(
    methods: Sequence[str] = METHODS,
    *,
    spacing: float = 0.25,
    dt: float = 0.01,
    steps: int = 500,
) -> list[dict]:
    """The protocol's figures per method on Simulation I's world (a list of JSON-ready rows)."""
    composite = simulation1()
    starts = huber_starts(composite, spacing)
    rows = []
    for method in methods:
        system = build_method(method, composite)
        positions, norms = unit_speed_paths(system, starts, dt, steps)
        rows.append({"method": method, "starts": len(starts), **_figures(composite, positions, norms, dt)})
    return rows


def _figures(composite: CompositeField, positions: np.ndarray, norms: np.ndarray, dt: float) -> dict:
    (path,) = trace_level(composite.path, 0.0, ((-5.0, 5.0), (-5.0, 5.0)))  # the circle, traced
    distance = path.distance(positions.reshape(-1, 2)).reshape(positions.shape[:2])
    velocity = np.diff(positions, axis=0) / dt  # u_k (unit, or 0 where the field vanished)
    acceleration = np.diff(velocity, axis=0) / dt
    return {
        "mean squared distance": float(np.mean(distance**2)),
        "mean squared acceleration": float(np.mean(np.sum(acceleration**2, axis=-1))),
        "smoothness": float(np.mean(np.sum(velocity[1:] * velocity[:-1], axis=-1))),
        "converged": float(np.mean(distance[-1] < CONVERGED)),
        "local minima": float(np.mean(norms[-1] < _LOCAL_MINIMUM)),
    }


def huber_markdown(rows: Sequence[dict]) -> str:
    """The protocol's table."""
    lines = [
        "| method | starts | mean squared distance | mean squared acceleration | smoothness | converged "
        "| local minima |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['starts']} | {r['mean squared distance']:.4g} "
            f"| {r['mean squared acceleration']:.4g} | {r['smoothness']:.4f} | {100 * r['converged']:.1f}% "
            f"| {100 * r['local minima']:.1f}% |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``gvfield bench huber [--spacing S] [--methods …] [--out DIR]``: print and write the table."""
    parser = argparse.ArgumentParser(prog="gvfield bench huber", description=__doc__.splitlines()[0])
    parser.add_argument("--spacing", type=float, default=0.25, help="of the grid of starts (default 0.25)")
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--out", default="out/quality", help="output folder (default out/quality)")
    args = parser.parse_args(argv)
    rows = huber_protocol(tuple(args.methods), spacing=args.spacing)
    table = huber_markdown(rows)
    print(table)
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "huber.md").write_text(
        f"# Huber et al.'s protocol on Simulation I\n\n{table}\n", encoding="utf-8"
    )
    (folder / "huber.json").write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {folder / 'huber.md'}\nwrote {folder / 'huber.json'}")
    return 0

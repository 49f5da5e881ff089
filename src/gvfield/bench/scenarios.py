"""Random scenarios for the guidance-quality benchmark: reproducible families, verified by the report.

Each scenario is drawn from its own generator ``numpy.random.default_rng([seed, family code, index])``,
so scenario ``index`` of a family is the same whatever ``n`` or the number of workers, and can be
rebuilt alone from ``(family, seed, index)``. A drawn scenario is kept only if the paper's assumptions
hold (:func:`gvfield.verify.assumptions.check_assumptions`; over the horizon for moving obstacles); the others
are counted by the first assumption that fails.

Families (ranges in :data:`RANGES`; all lengths in the units of the path):

- ``circle`` — the circle of radius R; ``ellipse`` — a rotated ellipse; ``closed`` — a quartic
  superellipse |u/a|⁴ + |v/b|⁴ = 1 (a smooth closed curve that is not an ellipse); ``sinusoid`` —
  y = A sin(ωx);
- obstacles: 1–5, each a rotated ellipse, a quartic superellipse, a Cassini oval around two foci or a
  scaled, rotated copy of the paper's curved square 2u⁴ + 2v⁴ − 3u²v² − 2, centred on the path (in
  stratified positions along it) or beside it (a normal offset up to its size). Each φᵢ is scaled so
  that its minimum is −1 (l₁, l₂ and ε mean the same for every kind); the repulsive level is
  cᵢ = q·(the lowest level at which the repulsive boundary is one curve), q ∈ :data:`RANGES` ["q"];
- ``moving`` — the circle and one or two translating ellipses that cross it during the horizon.

Every obstacle and every closed path is written as a quartic :func:`~gvfield.model.primitives.polynomial`
(every coefficient a parameter), so all scenarios of one family and obstacle count share one compiled
structure: the whole benchmark compiles a handful of kernels.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..model.composite import CompositeField
from ..model.implicit import Implicit
from ..model.obstacle import Obstacle
from ..model.primitives import (
    cassini,
    circle,
    ellipse,
    polynomial,
    polynomial_coefficients,
    sinusoid,
    superellipse,
)
from ..verify.assumptions import ADVICE, check_assumptions, check_assumptions_over

__all__ = [
    "FAMILIES",
    "OBSTACLE_KINDS",
    "RANGES",
    "BenchScenario",
    "ScenarioSet",
    "draw_scenario",
    "random_scenarios",
]

FAMILIES = ("circle", "ellipse", "closed", "sinusoid", "moving")
OBSTACLE_KINDS = ("ellipse", "superellipse", "cassini", "square")
_CODES = {name: k for k, name in enumerate(FAMILIES)}

#: The documented ranges the families draw from (uniform unless said otherwise).
RANGES = {
    "circle radius": (2.0, 4.0),
    "ellipse path axes": ((2.5, 4.0), (1.5, 2.5)),
    "closed path axes": ((2.5, 3.5), (1.8, 2.8)),
    "sinusoid amplitude": (0.5, 1.5),
    "sinusoid frequency": (0.4, 0.8),
    "obstacles": (1, 5),  # integers, inclusive
    "obstacle size": (0.45, 1.0),  # the larger semi-axis (ellipse, superellipse), scale (square)
    "aspect": (0.45, 1.0),  # smaller / larger semi-axis
    "cassini focus": (0.35, 0.7),  # half the distance between the foci
    "cassini constant": (1.6, 4.0),  # C / f⁴ (> 1: one oval)
    "offset": (-0.6, 0.6),  # the normal offset from the path, in units of the obstacle's size
    "q": (0.45, 0.85),  # cᵢ = q × the lowest usable level of φᵢ
    "moving obstacles": (1, 2),
    "moving speed": (0.15, 0.4),
    "path gain": (0.5, 2.0),
    "reactive gain": (0.5, 2.0),
}


@dataclass(frozen=True)
class BenchScenario:
    """One drawn scenario that meets the assumptions.

    Attributes
    ----------
    family, seed, index
        What rebuilds it: ``draw_scenario(family, seed, index)``.
    composite
        The composite field (normalized; unnormalized for moving obstacles, as the paper prescribes).
    kinds
        The obstacle kinds, in order.
    box
        ``(x_min, x_max, y_min, y_max)``: where starts are drawn and figures framed.
    t_final
        The horizon: long enough to go round a closed path once and pass every obstacle.
    """

    family: str
    seed: int
    index: int
    composite: CompositeField
    kinds: tuple[str, ...]
    box: tuple[float, float, float, float]
    t_final: float

    @property
    def key(self) -> str:
        """``family/seed/index``: a scenario's name in reports and galleries."""
        return f"{self.family}/{self.seed}/{self.index}"

    def starts(self, count: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """``count`` starts ``(count, 2)`` drawn uniformly in the box outside every closed repulsive area
        (from ``rng``; default the scenario's own generator, so the starts are reproducible too)."""
        rng = np.random.default_rng([self.seed, _CODES[self.family], self.index, 1]) if rng is None else rng
        chosen: list[np.ndarray] = []
        low = np.array([self.box[0], self.box[2]])
        high = np.array([self.box[1], self.box[3]])
        while sum(len(c) for c in chosen) < count:
            points = rng.uniform(low, high, (2 * count, 2))
            free = np.ones(len(points), dtype=bool)
            for obstacle in self.composite.obstacles:
                free &= obstacle.reactive.value(points, 0.0) > obstacle.c
            chosen.append(points[free])
        return np.concatenate(chosen)[:count]


@dataclass(frozen=True)
class ScenarioSet:
    """The scenarios kept, and the rejected draws counted by reason."""

    scenarios: tuple[BenchScenario, ...]
    rejected: dict = field(default_factory=dict)

    @property
    def drawn(self) -> int:
        """Scenarios drawn in all (kept and rejected)."""
        return len(self.scenarios) + sum(self.rejected.values())


def random_scenarios(
    n: int, seed: int, family: str | Sequence[str] = FAMILIES, *, max_draws: int | None = None
) -> ScenarioSet:
    """``n`` scenarios per family that meet the assumptions (drawing indices 0, 1, 2, …).

    ``family`` is one family or several; ``max_draws`` (default 20·n) bounds the draws per family.
    """
    families = (family,) if isinstance(family, str) else tuple(family)
    for name in families:
        if name not in FAMILIES:
            raise ParameterError("family", f"one of {', '.join(FAMILIES)}", name)
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ParameterError("n", "a non-negative integer", n)
    limit = 20 * n if max_draws is None else int(max_draws)
    kept: list[BenchScenario] = []
    rejected: Counter = Counter()
    for name in families:
        found = 0
        for index in range(limit):
            if found == n:
                break
            result = draw_scenario(name, seed, index)
            if isinstance(result, BenchScenario):
                kept.append(result)
                found += 1
            else:
                rejected[result] += 1
    return ScenarioSet(tuple(kept), dict(rejected))


def draw_scenario(family: str, seed: int, index: int) -> BenchScenario | str:
    """Scenario ``index`` of a family, or the reason it was rejected (the first failing assumption)."""
    if family not in _CODES:
        raise ParameterError("family", f"one of {', '.join(FAMILIES)}", family)
    rng = np.random.default_rng([int(seed), _CODES[family], int(index)])
    path, along, t_final = _path(family, rng)
    k_path = float(rng.uniform(*RANGES["path gain"]))
    if family == "moving":
        obstacles, kinds = _moving_obstacles(rng, along, t_final)
    else:
        obstacles, kinds = _static_obstacles(rng, along)
    try:
        composite = CompositeField(path, obstacles, k=k_path, l1=0.1, l2=0.1, normalized=family != "moving")
    except ParameterError as error:
        return f"construction ({error.name})"
    reason = _first_failure(composite, t_final)
    if reason:
        return reason
    return BenchScenario(family, int(seed), int(index), composite, kinds, _box(composite, along), t_final)


def _first_failure(composite: CompositeField, t_final: float) -> str:
    if composite.moving:
        checks = check_assumptions_over(composite, np.linspace(0.0, t_final, 11))
    else:
        checks = check_assumptions(composite)
    for check in checks:
        if not check.holds:
            return next(reason for reason in ADVICE if check.name.startswith(reason))
    return ""


# -- paths ----------------------------------------------------------------------------------------
def _path(family: str, rng: np.random.Generator) -> tuple[Implicit, np.ndarray, float]:
    """The path's function, points along it (for placing obstacles) and the horizon."""
    s = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    if family in ("circle", "moving"):
        r = rng.uniform(*RANGES["circle radius"])
        along = np.stack([r * np.cos(s), r * np.sin(s)], axis=-1)
        return _quartic(circle((0.0, 0.0), r)), along, _horizon(2 * np.pi * r)
    if family == "ellipse":
        (a0, a1), (b0, b1) = RANGES["ellipse path axes"]
        a, b, beta = rng.uniform(a0, a1), rng.uniform(b0, b1), rng.uniform(0, np.pi)
        along = _rotate(np.stack([a * np.cos(s), b * np.sin(s)], axis=-1), beta)
        return _quartic(ellipse((0.0, 0.0), (a, b), angle=beta)), along, _horizon(_length(along))
    if family == "closed":
        (a0, a1), (b0, b1) = RANGES["closed path axes"]
        a, b, beta = rng.uniform(a0, a1), rng.uniform(b0, b1), rng.uniform(0, np.pi)
        c, d = np.cos(s), np.sin(s)
        radius = 1.0 / (c**4 / a**4 + d**4 / b**4) ** 0.25
        along = _rotate(np.stack([radius * c, radius * d], axis=-1), beta)
        return _quartic(superellipse((0.0, 0.0), (a, b), 4, angle=beta)), along, _horizon(_length(along))
    amplitude = rng.uniform(*RANGES["sinusoid amplitude"])
    omega = rng.uniform(*RANGES["sinusoid frequency"])
    x = np.linspace(-2 * np.pi / omega, 2 * np.pi / omega, 720)
    along = np.stack([x, amplitude * np.sin(omega * x)], axis=-1)
    return sinusoid(amplitude, omega), along, _horizon(_length(along) / 2)


def _horizon(length: float) -> float:
    """Time to reach the path, go once round it (unit speed) past every obstacle, and settle."""
    return 1.5 * length + 30.0


def _rotate(points: np.ndarray, beta: float) -> np.ndarray:
    c, s = math.cos(beta), math.sin(beta)
    return points @ np.array([[c, s], [-s, c]])


def _length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=-1)))


def _quartic(phi: Implicit, centre: Sequence[float] = (0.0, 0.0)) -> Implicit:
    """φ as a quartic expanded about ``centre`` (small coefficients: no cancellation far from 0)."""
    return polynomial(polynomial_coefficients(phi, 4, centre), centre)


# -- obstacles ------------------------------------------------------------------------------------
def _static_obstacles(rng: np.random.Generator, along: np.ndarray) -> tuple[list[Obstacle], tuple[str, ...]]:
    count = int(rng.integers(RANGES["obstacles"][0], RANGES["obstacles"][1] + 1))
    positions = _stratified(rng, len(along), count)
    obstacles, kinds = [], []
    for k in positions:
        kind = OBSTACLE_KINDS[int(rng.integers(len(OBSTACLE_KINDS)))]
        centre = _beside(rng, along, k)
        phi, minimum, lowest = _shape(kind, centre, rng)
        q = rng.uniform(*RANGES["q"])
        direction = int(rng.choice((-1, 1)))
        k_r = float(rng.uniform(*RANGES["reactive gain"]))
        scaled = polynomial(polynomial_coefficients(phi, 4, centre) / -minimum, centre)  # min φᵢ = −1
        obstacles.append(Obstacle(scaled, c=q * lowest / -minimum, k=k_r, direction=direction))
        kinds.append(kind)
    return obstacles, tuple(kinds)


def _stratified(rng: np.random.Generator, size: int, count: int) -> list[int]:
    """``count`` indices along the path, one per equal stretch, jittered within it."""
    stretch = size / count
    start = rng.uniform(0, size)
    return [int(start + stretch * (j + rng.uniform(0.2, 0.8))) % size for j in range(count)]


def _beside(rng: np.random.Generator, along: np.ndarray, k: int) -> np.ndarray:
    tangent = along[(k + 1) % len(along)] - along[k - 1]
    normal = np.array([-tangent[1], tangent[0]]) / np.linalg.norm(tangent)
    return along[k] + rng.uniform(*RANGES["offset"]) * RANGES["obstacle size"][0] * normal


def _shape(kind: str, centre: np.ndarray, rng: np.random.Generator) -> tuple[Implicit, float, float]:
    """An obstacle's φᵢ, its minimum, and the lowest level at which its repulsive boundary is one curve.

    The caller divides φᵢ by −(its minimum), so that every obstacle's φᵢ ranges from −1 up: the blending
    widths l₁, l₂ and the switching band ε then mean the same for every kind."""
    beta = rng.uniform(0, np.pi)
    size = rng.uniform(*RANGES["obstacle size"])
    axes = (size, size * rng.uniform(*RANGES["aspect"]))
    if kind == "ellipse":
        return ellipse(centre, axes, angle=beta), -1.0, -1.0
    if kind == "superellipse":
        return superellipse(centre, axes, 4, angle=beta), -1.0, -1.0
    if kind == "cassini":
        f = rng.uniform(*RANGES["cassini focus"])
        offset = f * np.array([math.cos(beta), math.sin(beta)])
        ratio = rng.uniform(*RANGES["cassini constant"])
        # φ = d₁²d₂² − C: min −C at the foci; below the saddle value f⁴ − C the level splits in two
        return cassini(centre + offset, centre - offset, ratio * f**4), -ratio * f**4, f**4 - ratio * f**4
    scale = 0.8 * size  # the curved square's reactive boundary reaches about 1.1 scale from its centre
    c, s = math.cos(beta), math.sin(beta)
    x0, y0 = (float(v) for v in centre)
    u = f"((({c!r})*(x - ({x0!r})) + ({s!r})*(y - ({y0!r})))/{scale!r})"
    v = f"(((-({s!r}))*(x - ({x0!r})) + ({c!r})*(y - ({y0!r})))/{scale!r})"
    return Implicit(f"2*{u}**4 + 2*{v}**4 - 3*{u}**2*{v}**2 - 2"), -2.0, -2.0


def _moving_obstacles(
    rng: np.random.Generator, along: np.ndarray, t_final: float
) -> tuple[list[Obstacle], tuple[str, ...]]:
    count = int(rng.integers(RANGES["moving obstacles"][0], RANGES["moving obstacles"][1] + 1))
    obstacles = []
    for k in _stratified(rng, len(along), count):
        speed = rng.uniform(*RANGES["moving speed"])
        heading = rng.uniform(0, 2 * np.pi)
        velocity = speed * np.array([math.cos(heading), math.sin(heading)])
        crossing = rng.uniform(0.2, 0.6) * t_final  # it crosses the path point k at this time
        start = along[k] - velocity * crossing
        size = rng.uniform(*RANGES["obstacle size"])
        phi = ellipse(start, (size, size * rng.uniform(*RANGES["aspect"])), angle=rng.uniform(0, np.pi))
        q = rng.uniform(*RANGES["q"])
        k_r = float(rng.uniform(*RANGES["reactive gain"]))
        obstacles.append(
            Obstacle(phi.moving(velocity), c=-q, k=k_r, l=5.0, direction=int(rng.choice((-1, 1))))
        )
    return obstacles, ("moving ellipse",) * count


def _box(composite: CompositeField, along: np.ndarray) -> tuple[float, float, float, float]:
    low, high = along.min(axis=0), along.max(axis=0)
    pad = 0.25 * float(np.max(high - low)) + 0.5
    return (float(low[0] - pad), float(high[0] + pad), float(low[1] - pad), float(high[1] + pad))

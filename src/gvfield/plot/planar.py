"""Figures in the plane: fields coloured by region, boundaries, equilibria and trajectories.

Only the plotting modules import matplotlib: this one (the plane), :mod:`gvfield.plot.spatial` (ℝ³),
:mod:`gvfield.plot.figures` (whole figures: the paper's construction figure, a scenario run's) — both
re-exported here — :mod:`gvfield.plot.animation` (GIFs) and :mod:`gvfield.paper.figures` (the paper's
figures, which the demo saves). Functions take
``ax=None`` (a new figure) and return the artists they drew, so that tests can check the plotted data.

Conventions of the paper's figures: the desired path red, reactive boundaries solid green, repulsive
boundaries dashed black, obstacles red and translucent; arrows of the composite field green in the closed
repulsive areas (χ̂_R), blue in the mixed areas (S χ̂_P + Z χ̂_R) and red outside every reactive area
(χ̂_P) — the paper's Fig. "Construction of the composite vector field", panel (e), which
:func:`~gvfield.plot.figures.composite_construction_figure` reproduces with its panels (a)–(d). Level sets
are drawn as polylines whose vertices lie on the level to round-off (:func:`level_lines`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from contourpy import contour_generator
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, PathPatch
from matplotlib.path import Path

from ..errors import ParameterError
from ..geometry.level_curves import project
from ..model.blending import zero_in, zero_out
from ..model.composite import CompositeField, Region
from ..model.guiding import normalize
from ..switching.field import SwitchingField
from .spatial import BOX3D, PATH_COLOR, headings, plot_path3d, plot_surface, plot_trajectory3d, surface_mesh

__all__ = [
    "BOUNDARY_STYLES",
    "BOX3D",
    "COMPONENTS",
    "EQUILIBRIUM_MARKERS",
    "MODE_COLORS",
    "PATH_COLOR",
    "REGION_COLORS",
    "boundary_levels",
    "field_component",
    "headings",
    "legend_handles",
    "level_lines",
    "plot_boundaries",
    "plot_equilibria",
    "plot_field",
    "plot_path3d",
    "plot_surface",
    "plot_trajectory",
    "plot_trajectory3d",
    "surface_mesh",
    "trajectory_until",
    "update_boundaries",
]

#: Arrow colour per region.
REGION_COLORS = {Region.REPULSIVE: "tab:green", Region.MIXED: "tab:blue", Region.OUTSIDE: "tab:red"}
#: Line styles of the level sets drawn by :func:`plot_boundaries` (keyword arguments of ``ax.plot``).
BOUNDARY_STYLES = {
    "path": {"color": PATH_COLOR, "ls": "-", "lw": 1.6},
    "reactive": {"color": "green", "ls": "-", "lw": 1.5},
    "repulsive": {"color": "black", "ls": "--", "lw": 1.2},
    "equal": {"color": "tab:blue", "ls": "-.", "lw": 1.0},
    "delta": {"color": "green", "ls": (0, (5, 3)), "lw": 1.0},
}
OBSTACLE_STYLE = {"facecolor": "red", "edgecolor": "none", "alpha": 0.3}
#: The field each ``component`` of :func:`plot_field` draws (the paper's panels (a)–(e)).
COMPONENTS = {
    "path": "χ̂_P",
    "reactive": "χ̂_R",
    "S_path": "(∏ᵢSᵢ) χ̂_P",
    "Z_reactive": "Σᵢ Zᵢ χ̂_Rᵢ",
    "composite": "χ_c",
}
#: Arrow colour of each component when ``color_by=None``.
COMPONENT_COLORS = {
    "path": "tab:red",
    "reactive": "tab:green",
    "S_path": "tab:red",
    "Z_reactive": "tab:green",
    "composite": "tab:blue",
}
#: Trajectory colour per mode σ (switching fields): σ = 1 the composite field, σ = 2 χ_Rδ.
MODE_COLORS = {1: "darkorange", 2: "tab:cyan"}
#: Marker and filling per equilibrium type (:data:`gvfield.geometry.equilibria.KINDS`): filled = stable.
EQUILIBRIUM_MARKERS = {
    "saddle": ("x", True),
    "stable node": ("o", True),
    "unstable node": ("o", False),
    "stable focus": ("D", True),
    "unstable focus": ("D", False),
    "center": ("*", True),
    "degenerate": ("s", False),
}

Bounds = Sequence[float]


def _axes(ax: Any, figsize: tuple[float, float] = (6, 6)) -> Any:
    if ax is None:
        _, ax = plt.subplots(figsize=figsize)
    return ax


def _grid(bounds: Bounds, count: int) -> tuple[np.ndarray, np.ndarray]:
    """A grid of ``count`` points along x and as many along y as keep the spacing (about) equal."""
    xmin, xmax, ymin, ymax = bounds
    rows = max(2, round((count - 1) * (ymax - ymin) / (xmax - xmin)) + 1)
    return np.meshgrid(np.linspace(xmin, xmax, count), np.linspace(ymin, ymax, rows))


def _frame(ax: Any, bounds: Bounds) -> None:
    ax.set_aspect("equal")
    ax.set_xlim(bounds[0], bounds[1])
    ax.set_ylim(bounds[2], bounds[3])


def _composite(field: Any, planar: bool = True) -> CompositeField:
    """The composite field of a :class:`CompositeField`, or of a field built on one (a
    :class:`SwitchingField`, a :mod:`gvfield.baselines` method: its ``composite``), planar if asked."""
    composite = field if isinstance(field, CompositeField) else getattr(field, "composite", field)
    if not isinstance(composite, CompositeField) or (planar and composite.dim != 2):
        kind = "a planar " if planar else "a "
        raise ParameterError("field", kind + "CompositeField or SwitchingField", field)
    return composite


# -- the field and its components ------------------------------------------------------------------
def _unit(composite: CompositeField, guiding: Any, p: np.ndarray, t: float) -> np.ndarray:
    """χ̂ of a guiding field (χ if the composite field is unnormalized); 0 where undefined."""
    vector, _, _, bad = guiding.evaluate(p, t)
    vector = np.where(bad[..., None], 0.0, vector)
    return normalize(vector)[0] if composite.normalized else vector


def field_component(
    field: Any, points: Any, component: str = "composite", t: float = 0.0, obstacle: int = 0
) -> np.ndarray:
    """One term of the composite field (paper eq. eqcompvf) at points ``(..., 2)``; returns ``(..., 2)``.

    ``component`` is one of :data:`COMPONENTS`:

    - ``"path"``: χ̂_P = χ_P/‖χ_P‖, χ_P = γ₀E∇φ − k_pφ∇φ (panel (a));
    - ``"reactive"``: χ̂_R of obstacle ``obstacle`` (panel (b); χ′_R = χ_R + ϖ if it moves);
    - ``"S_path"``: (∏ᵢ Sᵢ) χ̂_P, the path term, zero in the closed repulsive areas (panel (c));
    - ``"Z_reactive"``: Σᵢ Zᵢ χ̂_Rᵢ, the reactive terms, zero outside the reactive areas (panel (d));
    - ``"composite"``: χ_c = (∏ᵢ Sᵢ) χ̂_P + Σᵢ Zᵢ χ̂_Rᵢ (panel (e)), the sum of the previous two.

    For an unnormalized field (``normalized=False``) the raw fields replace the unit ones. At a singular
    point (a unit field undefined) the vector is 0. ``field`` may be a :class:`SwitchingField` (its χ_c)
    or a baseline of :mod:`gvfield.baselines` (``"composite"`` is then the baseline's own field, the other
    components those of the composite field it wraps).
    """
    composite = _composite(field)
    if component not in COMPONENTS:
        raise ParameterError("component", f"one of {sorted(COMPONENTS)}", component)
    p = np.asarray(points, dtype=float)
    if component == "composite":
        own = field if not isinstance(field, SwitchingField | CompositeField) else composite
        return own(p, t, on_singular="zero")  # a baseline draws its own field
    if component == "reactive":
        if not 0 <= obstacle < len(composite.obstacles):
            raise ParameterError(
                "obstacle", f"an obstacle index in [0, {len(composite.obstacles)})", obstacle
            )
        return _unit(composite, composite.obstacles[obstacle].field, p, t)
    l1, l2 = composite.l1, composite.l2
    if component == "path" or component == "S_path":
        weight = np.ones(p.shape[:-1])
        if component == "S_path":
            for o in composite.obstacles:
                weight = weight * zero_in(o.reactive.value(p, t), o.c, l1, l2)
        return weight[..., None] * _unit(composite, composite.path_field, p, t)
    total = np.zeros(p.shape)
    for o in composite.obstacles:
        weight = zero_out(o.reactive.value(p, t), o.c, l1, l2)
        total += weight[..., None] * _unit(composite, o.field, p, t)
    return total


def plot_field(
    field: Any,
    bounds: Bounds = (-4, 4, -4, 4),
    density: int | None = None,
    t: float = 0.0,
    ax: Any = None,
    *,
    kind: str = "arrows",
    color_by: str | None = "region",
    component: str = "composite",
    obstacle: int = 0,
    normalize: bool = True,
    color: str | None = None,
    scale: float | None = None,
    streamline_density: float = 1.2,
    **style: Any,
) -> dict[Any, Any]:
    """Arrows or streamlines of χ_c (or of one of its terms) on a grid, coloured by region.

    Parameters
    ----------
    field
        A planar :class:`CompositeField` (or a :class:`SwitchingField`: its χ_c).
    bounds
        (x_min, x_max, y_min, y_max).
    density
        Grid points along x (along y as many as keep the spacing equal): one arrow per point (default
        31), or the grid the streamlines are integrated on (default 101).
    t
        The time (of moving obstacles).
    kind
        ``"arrows"`` (one arrow per grid point, its *tail* at the point, as in the paper) or
        ``"streamlines"``.
    color_by
        ``"region"``: green in the closed repulsive areas, blue in the mixed areas, red outside
        (:data:`REGION_COLORS`, by :meth:`CompositeField.regions` of each arrow's tail or each streamline
        segment's midpoint); None: one colour, ``color`` or the component's (:data:`COMPONENT_COLORS`).
    component
        Which term of eq. eqcompvf to draw (:func:`field_component`): ``"composite"`` (χ_c), ``"path"``
        (χ̂_P), ``"reactive"`` (χ̂_R of ``obstacle``), ``"S_path"`` (S χ̂_P) or ``"Z_reactive"`` (Z χ̂_R).
    normalize
        True: unit arrows v/‖v‖ (directions only); False: the vectors v themselves, a unit vector drawn
        ``scale`` long (default 0.7 grid spacings), so that S χ̂_P fades out towards the repulsive area.
    streamline_density
        ``density`` of :meth:`~matplotlib.axes.Axes.streamplot`.
    style
        More keyword arguments of ``ax.quiver`` or ``ax.streamplot``.

    Returns
    -------
    dict
        Arrows: one quiver per region that has arrows (keys :class:`Region`), or ``{"all": quiver}``
        for ``color_by=None``; ``quiver.get_offsets()`` are the tails ``(k, 2)`` and ``quiver.U``,
        ``quiver.V`` the drawn vectors. Zero vectors (singular points, a vanishing weight) are left out.
        Streamlines: ``{"lines": LineCollection, "arrows": [FancyArrowPatch, ...]}``.
    """
    if kind not in ("arrows", "streamlines"):
        raise ParameterError("kind", "'arrows' or 'streamlines'", kind)
    if color_by not in ("region", None):
        raise ParameterError("color_by", "'region' or None", color_by)
    ax = _axes(ax)
    count = density or (31 if kind == "arrows" else 101)
    xs, ys = _grid(bounds, count)
    values = field_component(field, np.stack([xs, ys], axis=-1), component, t, obstacle)
    color = color or COMPONENT_COLORS[component]
    if kind == "arrows":
        spacing = (bounds[1] - bounds[0]) / (count - 1)
        length = 0.7 * spacing if scale is None else scale
        artists = _arrows(ax, field, xs, ys, values, t, color_by, color, normalize, length, style)
    else:
        artists = _streamlines(ax, field, xs, ys, values, t, color_by, color, streamline_density, style)
    _frame(ax, bounds)
    return artists


def _arrows(ax, field, xs, ys, values, t, color_by, color, unit, length, style) -> dict[Any, Any]:
    """One quiver per colour: tails at the grid points, vectors v or v/‖v‖ (a unit one ``length`` long)."""
    points, vectors = np.stack([xs, ys], axis=-1).reshape(-1, 2), values.reshape(-1, 2)
    norm = np.linalg.norm(vectors, axis=-1)
    keep = norm > 0.0
    points, vectors = points[keep], vectors[keep]
    if unit:
        vectors = vectors / norm[keep, None]
    groups = {"all": (np.ones(len(points), dtype=bool), color)}
    if color_by == "region":
        kinds = _composite(field).regions(points, t).kind
        groups = {region: (kinds == region, c) for region, c in REGION_COLORS.items()}
    style = {"width": 0.0025, "headwidth": 4, **style}
    artists = {}
    for key, (mask, c) in groups.items():
        if np.any(mask):
            p, v = points[mask], vectors[mask]
            artists[key] = ax.quiver(
                p[:, 0], p[:, 1], v[:, 0], v[:, 1], color=c, angles="xy", scale_units="xy",
                scale=1.0 / length, pivot="tail", **style,
            )  # fmt: skip
    return artists


_REGION_CMAP = ListedColormap([REGION_COLORS[r] for r in Region])
_REGION_NORM = BoundaryNorm([-0.5, 0.5, 1.5, 2.5], len(Region))


def _streamlines(ax, field, xs, ys, values, t, color_by, color, density, style) -> dict[str, Any]:
    """Streamlines, as two-point segments (a colour array makes streamplot split them), then recoloured:
    each segment by its midpoint's region (or all ``color``); zero vectors are masked out."""
    speed = np.linalg.norm(values, axis=-1)
    u, v = (np.ma.masked_where(speed == 0.0, values[..., j]) for j in (0, 1))
    composite = _composite(field)
    codes = composite.regions(np.stack([xs, ys], axis=-1), t).kind.astype(float)
    options = {"density": density, "linewidth": 0.8, "arrowsize": 0.8, **style}
    before = len(ax.patches)
    stream = ax.streamplot(xs, ys, u, v, color=codes, cmap=_REGION_CMAP, norm=_REGION_NORM, **options)
    arrows = list(ax.patches[before:])
    middles = np.array([s.mean(axis=0) for s in stream.lines.get_segments()]).reshape(-1, 2)
    heads = np.array([a.get_path().vertices.mean(axis=0) for a in arrows]).reshape(-1, 2)
    stream.lines.set_array(None)
    stream.lines.set_color(_colors(composite, middles, t, color_by, color))
    for arrow, c in zip(arrows, _colors(composite, heads, t, color_by, color), strict=True):
        arrow.set_color(c)
    return {"lines": stream.lines, "arrows": arrows}


def _colors(
    composite: CompositeField, points: np.ndarray, t: float, color_by: str | None, color: str
) -> list:
    """The colour of each point ``(k, 2)``: its region's (``color_by="region"``) or ``color``."""
    if color_by != "region":
        return [color] * len(points)
    return [REGION_COLORS[Region(k)] for k in composite.regions(points, t).kind]


# -- level sets and boundaries ------------------------------------------------------------------------
def level_lines(
    phi: Any, level: float, bounds: Bounds, *, t: float = 0.0, resolution: int = 300
) -> np.ndarray:
    """The level set {ξ : φ(ξ, t) = level} in ``bounds`` as polylines.

    Marching squares (contourpy) on a ``resolution × resolution`` grid, then every vertex moved onto the
    level by Newton's method along the gradient, ξ ← ξ − (φ(ξ) − L)∇φ/‖∇φ‖²
    (:func:`gvfield.geometry.level_curves.project`), so that |φ − L| is at round-off; a vertex whose
    projection fails or moves by more than a grid cell (next to a critical point) keeps its marching-squares
    position.

    Returns
    -------
    numpy.ndarray
        The vertices ``(m, 2)``: the components one after another, separated by a row of NaN; a closed
        component repeats its first vertex at its end. ``(0, 2)`` if the level is not met.
    """
    xs, ys = _grid(bounds, resolution)
    values = phi.value(np.stack([xs, ys], axis=-1), t)
    cell = max(bounds[1] - bounds[0], bounds[3] - bounds[2]) / (resolution - 1)
    pieces = []
    for line in contour_generator(xs, ys, values, line_type="Separate").lines(level):
        moved = project(phi, line, level, t)
        far = ~np.all(np.isfinite(moved), axis=-1) | (np.linalg.norm(moved - line, axis=-1) > cell)
        moved[far] = line[far]
        pieces += [moved, np.full((1, 2), np.nan)]
    return np.vstack(pieces[:-1]) if pieces else np.empty((0, 2))


def _region_path(lines: np.ndarray) -> Path:
    """A compound path of the components of :func:`level_lines` (each closed by a straight segment)."""
    vertices, codes = [], []
    breaks = np.flatnonzero(np.isnan(lines[:, 0]))
    for piece in np.split(lines, breaks):
        piece = piece[np.isfinite(piece[:, 0])]
        if len(piece) >= 3:
            vertices += [piece, piece[:1]]
            codes += [Path.MOVETO, *[Path.LINETO] * (len(piece) - 1), Path.CLOSEPOLY]
    if not vertices:
        return Path(np.zeros((1, 2)), [Path.MOVETO])
    return Path(np.vstack(vertices), codes)


def boundary_levels(
    field: Any,
    *,
    equal_level: bool = False,
    delta_level: bool | float | None = None,
    fill: bool | Sequence[float | None] = False,
) -> dict[str, tuple[Any, float]]:
    """The level sets :func:`plot_boundaries` draws, as ``{key: (φ, level)}``.

    Keys: ``"path"`` (φ = 0); per obstacle i ``"reactive[i]"`` (φᵢ = 0), ``"repulsive[i]"`` (φᵢ = cᵢ),
    with ``equal_level`` ``"equal[i]"`` (the set 𝓔ᵢ: φᵢ = l₂cᵢ/(l₁ + l₂), where Sᵢ = Zᵢ), with
    ``delta_level`` ``"delta[i]"`` (𝓡_δ: φᵢ = δᵢ; True: the δᵢ a :class:`SwitchingField` uses, a
    number: that δ for every obstacle), and with ``fill`` ``"obstacle[i]"`` (the obstacle drawn as the
    region φᵢ ≤ level; True: the closed repulsive area, level cᵢ; a sequence: one level per obstacle,
    None for none).
    """
    composite = _composite(field)
    levels = {"path": (composite.path_field.surfaces[0], 0.0)}
    fills = _fill_levels(composite, fill)
    deltas = _delta_levels(field, composite, delta_level)
    for i, (obstacle, equal) in enumerate(zip(composite.obstacles, composite.equal_levels, strict=True)):
        phi = obstacle.reactive
        levels[f"reactive[{i}]"] = (phi, 0.0)
        levels[f"repulsive[{i}]"] = (phi, obstacle.c)
        if equal_level:
            levels[f"equal[{i}]"] = (phi, equal)
        if deltas[i] is not None:
            levels[f"delta[{i}]"] = (phi, deltas[i])
        if fills[i] is not None:
            levels[f"obstacle[{i}]"] = (phi, fills[i])
    return levels


def _fill_levels(composite: CompositeField, fill: Any) -> list[float | None]:
    m = len(composite.obstacles)
    if fill is True or fill is False:
        return [o.c if fill else None for o in composite.obstacles]
    levels = list(fill)
    if len(levels) != m:
        raise ParameterError("fill", f"True, False or one level (or None) per obstacle ({m})", fill)
    return [None if level is None else float(level) for level in levels]


def _delta_levels(field: Any, composite: CompositeField, delta: Any) -> list[float | None]:
    m = len(composite.obstacles)
    if delta is None or delta is False:
        return [None] * m
    if delta is True:
        if not isinstance(field, SwitchingField):
            raise ParameterError("delta_level", "a number δ > 0 (True needs a SwitchingField)", delta)
        return [s.delta for s in field.switching]
    return [float(delta)] * m


def plot_boundaries(
    field: Any,
    bounds: Bounds = (-4, 4, -4, 4),
    resolution: int = 300,
    t: float = 0.0,
    ax: Any = None,
    *,
    equal_level: bool = False,
    delta_level: bool | float | None = None,
    fill: bool | Sequence[float | None] = False,
) -> dict[str, Any]:
    """The path φ = 0 (red), reactive boundaries φᵢ = 0 (solid green), repulsive boundaries φᵢ = cᵢ (dashed).

    Optionally 𝓔ᵢ = φᵢ⁻¹(l₂cᵢ/(l₁ + l₂)) (``equal_level``, blue dash-dot), the perturbed reactive
    boundaries 𝓡_δ = φᵢ⁻¹(δᵢ) (``delta_level``, green dashed; with ``True`` and a
    :class:`SwitchingField` also its closed ε_o balls around the exit points J_int^o, grey) and the
    obstacles as red translucent regions (``fill``); see :func:`boundary_levels` for the levels. Each
    level set is :func:`level_lines` on a ``resolution``-point grid at time ``t``.

    Returns
    -------
    dict
        One ``Line2D`` per level set (components separated by NaN), keyed as in
        :func:`boundary_levels`; ``"obstacle[i]"`` is a ``PathPatch``; ``"exits[i]"`` a list of
        ``Circle`` patches.
    """
    ax = _axes(ax)
    artists: dict[str, Any] = {}
    for key, (phi, level) in boundary_levels(
        field, equal_level=equal_level, delta_level=delta_level, fill=fill
    ).items():
        lines = level_lines(phi, level, bounds, t=t, resolution=resolution)
        if key.startswith("obstacle"):
            artists[key] = ax.add_patch(PathPatch(_region_path(lines), **OBSTACLE_STYLE, zorder=0.5))
        else:
            artists[key] = ax.plot(*lines.T, **BOUNDARY_STYLES[key.split("[")[0]])[0]
    if delta_level is True:
        for s in field.switching:
            if s.enabled:
                balls = [Circle(q, s.eps_o, color="gray", alpha=0.4, lw=0) for q in s.exits]
                artists[f"exits[{s.index}]"] = [ax.add_patch(ball) for ball in balls]
    _frame(ax, bounds)
    return artists


def update_boundaries(
    artists: dict[str, Any], field: Any, bounds: Bounds, t: float, resolution: int = 300, **levels: Any
) -> list[Any]:
    """Redraw the time-varying level sets of :func:`plot_boundaries`' ``artists`` at time ``t``.

    ``levels`` are the options given to :func:`plot_boundaries` (``equal_level``, ``delta_level``,
    ``fill``). Only the level sets of moving obstacles change; returns the artists updated.
    """
    changed = []
    for key, (phi, level) in boundary_levels(field, **levels).items():
        if key not in artists or not phi.time_varying:
            continue
        lines = level_lines(phi, level, bounds, t=t, resolution=resolution)
        if key.startswith("obstacle"):
            artists[key].set_path(_region_path(lines))
        else:
            artists[key].set_data(*lines.T)
        changed.append(artists[key])
    return changed


# -- equilibria ---------------------------------------------------------------------------------------
def plot_equilibria(
    equilibria: Sequence[Any], ax: Any = None, *, color: str = "red", ms: float = 8, legend: bool = True
) -> dict[str, Any]:
    """The equilibria (:class:`~gvfield.geometry.equilibria.Equilibrium`), one marker per type.

    Markers (:data:`EQUILIBRIUM_MARKERS`): saddle ×, node ○, focus ◇, center ★, degenerate □; filled when
    stable, hollow when unstable — so the paper's Simulation II shows two red crosses and a red disc.
    Singular points (``singular=True``: zeros of a raw field χ_P or χ_Rᵢ, where χ_c is undefined) are
    drawn grey and labelled "… (singular point)". ``legend`` adds (or renews) the axes' legend.

    Returns
    -------
    dict
        One ``Line2D`` (markers only) per label, e.g. ``{"saddle": …, "stable node": …}``; its data are
        the points of that type.
    """
    ax = _axes(ax)
    groups: dict[str, list] = {}
    for e in equilibria:
        if e.kind not in EQUILIBRIUM_MARKERS:
            raise ParameterError("equilibria", f"equilibria of the types {list(EQUILIBRIUM_MARKERS)}", e.kind)
        groups.setdefault(e.kind + (" (singular point)" if e.singular else ""), []).append(e)
    artists = {}
    for label, members in groups.items():
        marker, filled = EQUILIBRIUM_MARKERS[members[0].kind]
        c = "gray" if members[0].singular else color
        points = np.array([e.point[:2] for e in members])
        artists[label] = ax.plot(
            points[:, 0], points[:, 1], ls="", marker=marker, ms=ms, color=c, mec=c,
            mfc=c if filled else "white", mew=2 if marker == "x" else 1.5, label=label, zorder=5,
        )[0]  # fmt: skip
    if legend and artists:
        ax.legend(fontsize=8)
    return artists


# -- trajectories -------------------------------------------------------------------------------------
def trajectory_until(trajectory: Any, until: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, states, σ) of the samples at times ≤ ``until``, ending with the state at ``until`` itself.

    The end state is interpolated linearly between the two samples around ``until`` (σ of the earlier);
    ``until=None`` (or past the end) gives every sample.
    """
    times, states, sigma = trajectory.t, trajectory.states, trajectory.sigma
    if until is None or until >= times[-1]:
        return times, states, sigma
    keep = int(np.searchsorted(times, until, side="right"))
    if keep == 0:
        return times[:1], states[:1], sigma[:1]
    end = np.array([np.interp(until, times, states[:, j]) for j in range(states.shape[1])])
    return np.r_[times[:keep], until], np.vstack([states[:keep], end]), np.r_[sigma[:keep], sigma[keep - 1]]


def _pose_indices(times: np.ndarray, poses: int | Sequence[float]) -> np.ndarray:
    """The sample at or before each pose time (``poses`` times, or that many spread evenly in time)."""
    if isinstance(poses, (int, np.integer)):
        poses = np.linspace(times[0], times[-1], int(poses)) if poses > 0 else []
    return np.clip(np.searchsorted(times, np.asarray(poses, dtype=float) + 1e-9, side="right") - 1, 0, None)


def plot_trajectory(
    trajectory: Any,
    ax: Any = None,
    color: str | None = None,
    poses: int | Sequence[float] = 0,
    label: str | None = None,
    *,
    until: float | None = None,
    lw: float = 1.4,
    ms: float = 9,
) -> list[Any]:
    """A trajectory in the plane: its path, a dot at the start and robot poses as triangles.

    Without ``color``, a switching trajectory is coloured by its mode σ (:data:`MODE_COLORS`: σ = 1 the
    composite field, σ = 2 the perturbed reactive field χ_Rδ), one line per run of equal σ (each joined
    to the previous run's last sample); a single-mode trajectory is drawn in its mode's colour.

    Parameters
    ----------
    trajectory
        A :class:`~gvfield.simulation.simulator.Trajectory` (``t``, ``states`` ``(N, n_state)``, ``sigma``).
    poses
        Times (or a count, spread evenly over the time drawn) of pose triangles: at the last sample at
        or before each time, a triangle points along the heading θ (of a unicycle's state (x, y, θ)) or
        the direction of motion (a single integrator); coloured as the line there.
    until
        Draw only up to this time (the last point interpolated: :func:`trajectory_until`).

    Returns
    -------
    list
        The artists: the line(s), then the start marker, then one marker per pose.
    """
    ax = _axes(ax)
    times, states, sigma = trajectory_until(trajectory, until)
    positions = states[:, :2]
    colors = _sample_colors(sigma, color)
    artists = []
    breaks = np.flatnonzero(np.diff(sigma)) + 1 if color is None else np.array([], dtype=int)
    for n, (start, stop) in enumerate(zip(np.r_[0, breaks], np.r_[breaks, len(sigma)], strict=True)):
        piece = positions[max(start - 1, 0) : stop]
        artists += ax.plot(*piece.T, color=colors[start], lw=lw, label=label if n == 0 else None)
    artists += ax.plot(*positions[0], "o", color=colors[0], ms=4)
    theta = headings(states, 2)
    for k in _pose_indices(times, poses):
        marker = (3, 0, np.degrees(theta[k]) - 90)
        artists += ax.plot(*positions[k], marker=marker, ms=ms, color=colors[k], ls="")
    return artists


def _sample_colors(sigma: np.ndarray, color: str | None) -> list[str]:
    if color is not None:
        return [color] * len(sigma)
    return [MODE_COLORS.get(int(s), "tab:purple") for s in sigma]


# -- figures ------------------------------------------------------------------------------------------
def legend_handles(
    *, regions: bool = True, equal_level: bool = False, delta_level: bool = False
) -> list[Any]:
    """Legend entries of the boundaries (path, reactive, repulsive; 𝓔 and 𝓡_δ if asked) and of the
    arrow colours per region (``regions``)."""
    styles = BOUNDARY_STYLES
    handles = [
        Line2D([], [], **styles["path"], label="desired path φ = 0"),
        Line2D([], [], **styles["reactive"], label="reactive boundary φᵢ = 0"),
        Line2D([], [], **styles["repulsive"], label="repulsive boundary φᵢ = cᵢ"),
    ]
    if equal_level:
        handles.append(Line2D([], [], **styles["equal"], label=r"$\mathcal{E}$: φᵢ = l₂cᵢ/(l₁+l₂), S = Z"))
    if delta_level:
        handles.append(Line2D([], [], **styles["delta"], label=r"$\mathcal{R}_\delta$: φᵢ = δ"))
    if regions:
        labels = {
            Region.OUTSIDE: r"$\hat\chi_P$ (outside the reactive areas)",
            Region.MIXED: r"$S\hat\chi_P + Z\hat\chi_R$ (mixed areas)",
            Region.REPULSIVE: r"$\hat\chi_R$ (closed repulsive areas)",
        }
        handles += [
            Line2D([], [], color=REGION_COLORS[r], marker=">", ls="", label=labels[r]) for r in labels
        ]
    return handles


#: The figure compositions of :mod:`gvfield.plot.figures`, re-exported here (loaded on first use, as that
#: module builds on this one; ``from gvfield.plot.planar import field_figure`` works, ``import *`` skips
# them).
_FIGURES = (
    "CONSTRUCTION_PANELS",
    "composite_construction_figure",
    "field_figure",
    "save_figure",
    "save_scenario_animation",
    "save_scenario_figure",
    "scenario_bounds",
    "scenario_figure",
)


def __getattr__(name: str) -> Any:
    if name in _FIGURES:
        from . import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

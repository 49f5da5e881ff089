"""Animations of planar runs as GIFs (written with Pillow): moving obstacles move, robots leave a trail.

:func:`animate` draws the boundaries (:func:`gvfield.plot.boundaries.plot_boundaries`) and, per frame k at
time t_k, redraws the level sets of the moving obstacles at t_k (their φᵢ(·, t_k) = 0 and = cᵢ, and the
obstacle itself), each robot's trail (its positions up to t_k, the last one interpolated) and the robot:
a triangle along its heading for a car (a unicycle's state (x, y, θ)), a dot for a single integrator.

A GIF is written by blitting: the figure is drawn once without the artists the frames change (the
background: axes, ticks, static boundaries), and each frame restores it and draws only the changed artists
(and the legend, so that it stays on top), in their z-order — a full draw per frame would lay out every
tick label again.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from ..errors import ParameterError
from ..geometry.contours import Bounds
from ..geometry.points import checked_bounds
from ..model.components import composite_of
from ..model.implicit import nonfinite_allowed
from .boundaries import plot_boundaries, update_boundaries
from .spatial import headings
from .style import DEFAULT_BOUNDS
from .trajectories import plot_trajectory, trajectory_until

__all__ = ["Animation", "animate"]

#: Colours of the robots, in order (the paper's Simulation III: the single integrator black, the car magenta).
ROBOT_COLORS = ("black", "magenta", "tab:blue", "tab:orange", "tab:green", "tab:purple")


@dataclass(eq=False)
class Animation:
    """What :func:`animate` made.

    Attributes
    ----------
    figure
        The matplotlib figure (close it with ``matplotlib.pyplot.close(figure)`` when done).
    times
        The time of each frame, ``(frames,)``.
    artists
        The boundaries (keys of :func:`gvfield.plot.boundaries.plot_boundaries`), ``"trail[j]"`` and
        ``"robot[j]"`` (``Line2D``) per trajectory j, and ``"clock"`` (the ``Text`` "title  t = … s" at the
        top left).
    update
        ``update(k)`` draws frame k (returns the artists it changed).
    path
        Where the GIF was written (None if not saved, or written to a file object).
    """

    figure: Any
    times: np.ndarray
    artists: dict[str, Any]
    update: Callable[[int], list]
    path: Path | None = None

    @property
    def frames(self) -> int:
        """The number of frames."""
        return len(self.times)

    def animation(self, fps: float = 15) -> FuncAnimation:
        """A :class:`~matplotlib.animation.FuncAnimation` of the frames (``.to_jshtml()`` in a notebook)."""
        return FuncAnimation(self.figure, self.update, frames=self.frames, interval=1000 / fps, blit=False)


@nonfinite_allowed()
def animate(
    field: Any,
    trajectories: Any,
    path_or_file: Any = None,
    *,
    fps: float = 15,
    t: Any = None,
    frames: int = 80,
    bounds: Bounds = DEFAULT_BOUNDS,
    colors: Sequence[str] | None = None,
    labels: Sequence[str] | None = None,
    trail: float | None = None,
    fill: Any = True,
    resolution: int = 200,
    dpi: float = 80,
    figsize: tuple[float, float] | None = None,
    title: str = "",
) -> Animation:
    """Animate trajectories in a planar field (moving obstacles move) and write a GIF.

    Parameters
    ----------
    field
        The planar :class:`~gvfield.model.composite.CompositeField` (or
        :class:`~gvfield.switching.field.SwitchingField`) whose boundaries are drawn.
    trajectories
        A :class:`~gvfield.simulation.simulator.Trajectory` or a sequence of them.
    path_or_file
        The GIF's file name, or a binary file object; None: not saved (draw frames with ``update``).
    fps
        Frames per second of the GIF.
    t
        The frame times ``(frames,)``; default ``frames`` times evenly from 0 to the last trajectory's end.
    bounds
        The view (and the box of the level sets), ``(2, 2)``: rows (x_min, x_max), (y_min, y_max).
    colors, labels
        Per trajectory (default :data:`ROBOT_COLORS`; no labels).
    trail
        The length of the trail in seconds (None: the whole trajectory so far).
    fill
        The obstacles as red regions (``fill`` of :func:`~gvfield.plot.boundaries.plot_boundaries`).
    resolution
        Grid points per side of the level sets redrawn per frame.
    dpi, figsize
        Of the frames (the default figure is 7 inches wide, tall as the view's aspect needs).
    title
        Shown before the clock ``t = … s``.

    Returns
    -------
    Animation
        The figure, the animation, the frame times, the artists and ``update(k)``.
    """
    runs = [trajectories] if hasattr(trajectories, "states") else list(trajectories)
    if not runs:
        raise ParameterError("trajectories", "a trajectory or a non-empty sequence of them", trajectories)
    times = _frame_times(t, frames, runs)
    composite = composite_of(field)
    box = checked_bounds(bounds, 2)
    width, height = box[:, 1] - box[:, 0]
    fig, ax = plt.subplots(figsize=figsize or (7.0, max(2.5, 7.0 * height / width + 0.45)))
    artists = plot_boundaries(field, box, resolution, float(times[0]), ax, fill=fill)
    colors = list(colors or ROBOT_COLORS)
    for j, run in enumerate(runs):
        label = labels[j] if labels else None
        (line, *_) = plot_trajectory(run, ax, color=colors[j % len(colors)], label=label, until=times[0])
        artists[f"trail[{j}]"] = line
        artists[f"robot[{j}]"] = ax.plot([], [], ls="", ms=10, color=colors[j % len(colors)])[0]
    artists["clock"] = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=9)
    if labels:
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.93), fontsize=8)
    fig.tight_layout()

    def update(k: int) -> list:
        changed = update_boundaries(artists, composite, box, float(times[k]), resolution, fill=fill)
        for j, run in enumerate(runs):
            changed += _move_robot(artists, j, run, composite.dim, float(times[k]), trail)
        artists["clock"].set_text(f"{title}{'  ' if title else ''}t = {times[k]:.2f} s")
        return [*changed, artists["clock"]]

    result = Animation(fig, times, artists, update)
    if path_or_file is not None:
        result.path = _save(result, path_or_file, fps, dpi)
    return result


def _frame_times(t: Any, frames: int, runs: list) -> np.ndarray:
    if t is not None:
        times = np.asarray(t, dtype=float).reshape(-1)
        if len(times) < 1 or not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
            raise ParameterError("t", "finite frame times in increasing order", t)
        return times
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1:
        raise ParameterError("frames", "a positive integer", frames)
    return np.linspace(0.0, max(float(run.t[-1]) for run in runs), int(frames))


def _move_robot(artists: dict, j: int, run: Any, dim: int, time: float, trail: float | None) -> list:
    """Frame ``time`` of trajectory j: its trail (the last ``trail`` seconds) and the robot's marker."""
    times, states, _ = trajectory_until(run, time)
    if trail is not None:
        states = states[times >= time - trail]
    line, robot = artists[f"trail[{j}]"], artists[f"robot[{j}]"]
    line.set_data(states[:, 0], states[:, 1])
    robot.set_data(states[-1:, 0], states[-1:, 1])
    if states.shape[1] > dim:  # a car: a triangle along θ
        robot.set_marker((3, 0, np.degrees(headings(states[-1:], dim)[0]) - 90))
    else:
        robot.set_marker("o")
        robot.set_markersize(6)
    return [line, robot]


def _save(result: Animation, target: Any, fps: float, dpi: float) -> Path | None:
    """Write the GIF (one draw per frame) to a file name, or through a temporary file to a file object."""
    if hasattr(target, "write"):
        with tempfile.TemporaryDirectory() as folder:
            temporary = Path(folder) / "animation.gif"
            _write(result, temporary, fps, dpi)
            with temporary.open("rb") as source:
                shutil.copyfileobj(source, target)
        return None
    path = Path(target)
    _write(result, path, fps, dpi)
    return path


def _write(result: Animation, path: Path, fps: float, dpi: float) -> None:
    """Write the frames as a GIF at ``fps`` frames per second (``dpi``: of the frames), looping."""
    frames = _frames(result, dpi)
    frames[0].save(
        path, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0
    )


def _frames(result: Animation, dpi: float) -> list[Image.Image]:
    """Every frame as an image, blitted on an Agg canvas at ``dpi`` (the figure's canvas and dpi are restored,
    and its artists drawn again by a normal draw)."""
    figure = result.figure
    canvas, dpi_before = figure.canvas, figure.dpi
    agg = FigureCanvasAgg(figure)  # becomes the figure's canvas until the end
    figure.set_dpi(dpi)
    dynamic: list = []
    try:
        changed = result.update(0)
        _animate(dynamic, [*changed, *(ax.get_legend() for ax in figure.axes)])
        agg.draw()
        background = agg.copy_from_bbox(figure.bbox)
        images = []
        for k in range(result.frames):
            _animate(dynamic, result.update(k) if k else changed)
            agg.restore_region(background)
            for artist in sorted(dynamic, key=lambda a: a.get_zorder()):
                if artist.figure is figure:  # still drawn (not removed by the update)
                    figure.draw_artist(artist)
            images.append(_image(agg))
        return images
    finally:
        for artist in dynamic:
            artist.set_animated(False)
        figure.set_dpi(dpi_before)
        figure.set_canvas(canvas)


def _animate(dynamic: list, artists: list) -> None:
    """Add the artists not yet in ``dynamic`` to it, marked animated (a normal draw skips them)."""
    for artist in artists:
        if artist is not None and not any(artist is seen for seen in dynamic):
            artist.set_animated(True)
            dynamic.append(artist)


def _image(canvas: FigureCanvasAgg) -> Image.Image:
    """The canvas as an image: RGB when it is opaque (GIF's palette converts it better), else RGBA."""
    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    return image.convert("RGB") if image.getextrema()[3][0] == 255 else image.copy()

"""The demo's figures, by their plotted data (the whole demo runs in test_cli): what each figure shows."""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba
from PIL import Image

import gvfield
from gvfield import Region
from gvfield.geometry.equilibria import find_equilibria
from gvfield.paper import (
    SIMULATION1_STARTS,
    SIMULATION2_STARTS,
    SIMULATION3_SNAPSHOTS,
    SIMULATION3_START,
    simulation1,
    simulation2,
    simulation2_switching,
    simulation3,
)
from gvfield.paper.demo import OUTPUTS, construction_scenario
from gvfield.paper.figures import (
    SIMULATION1_OBSTACLE_LEVELS,
    SIMULATION3_FRAMES,
    save_simulation3_animation,
    simulation1_figure,
    simulation2_figure,
    snapshots_figure,
    switching_figure,
)
from gvfield.plot.figures import save_figure
from gvfield.plot.style import MODE_COLORS, PATH_COLOR
from gvfield.plot.trajectories import trajectory_until
from gvfield.simulation.robots import Unicycle
from gvfield.simulation.simulator import simulate

CI_RUN = Path(__file__).parent.parent / ".ci" / "run"
PACKAGE = Path(gvfield.__file__).parent


def _lines_of_color(ax, color):
    return [line for line in ax.lines if to_rgba(line.get_color()) == to_rgba(color)]


def _solid(ax, color):
    return [line for line in _lines_of_color(ax, color) if line.get_linestyle() == "-"]


def _xy(line):
    return np.column_stack(line.get_data())


def test_ci_checks_every_file_the_demo_writes():
    (listed,) = re.findall(r"for f in (.*?); do test -s", CI_RUN.read_text())
    assert listed.split() == list(OUTPUTS)
    assert {"simulation3.gif", "construction.png"} <= set(OUTPUTS)


def test_construction_scenario_has_one_obstacle_on_the_circle():
    field = construction_scenario()
    (obstacle,) = field.obstacles
    assert obstacle.c == -0.72 and field.normalized
    on_path = 2.0 * np.stack(
        [np.cos(np.linspace(0, 2 * np.pi, 400)), np.sin(np.linspace(0, 2 * np.pi, 400))], 1
    )
    np.testing.assert_allclose(field.path.value(on_path), 0.0, atol=1e-12)
    kinds = field.regions(on_path).kind
    assert np.any(kinds == Region.MIXED) and np.any(kinds == Region.REPULSIVE)  # the path crosses it
    mixed = [e for e in find_equilibria(field) if not e.singular]
    assert mixed and all(e.region == "mixed" for e in mixed)


@pytest.fixture(scope="module")
def runs1():
    field = simulation1()
    return field, {start: simulate(field, start, 20.0) for start in SIMULATION1_STARTS}


def test_simulation1_figure_has_the_eight_trajectories_and_the_obstacles(runs1):
    field, runs = runs1
    fig = simulation1_figure(field, runs)
    (ax,) = fig.axes
    trajectories = [line for line in _lines_of_color(ax, "magenta") if len(line.get_xdata()) > 1]
    assert len(trajectories) == 8
    for line, run in zip(trajectories, runs.values(), strict=True):
        np.testing.assert_array_equal(_xy(line), run.states)
    patches = [p for p in ax.patches if hasattr(p, "get_path") and len(p.get_path().vertices) > 10]
    for i, level in enumerate(SIMULATION1_OBSTACLE_LEVELS):  # the published figure's obstacles
        vertices = patches[i].get_path().vertices
        np.testing.assert_allclose(field.obstacles[i].reactive.value(vertices), level, atol=1e-12)
    assert len(ax.get_legend().get_texts()) == 4
    plt.close(fig)


@pytest.fixture(scope="module")
def runs2():
    switching = simulation2_switching()
    start = SIMULATION2_STARTS[0]
    return switching, simulate(switching.composite, start, 50.0), simulate(switching, start, 50.0)


def _marked(ax, marker):
    lines = [line for line in ax.lines if line.get_marker() == marker and line.get_linestyle() == "None"]
    return np.vstack([_xy(line) for line in lines]) if lines else np.empty((0, 2))


def test_switching_figure_shows_the_deadlock_the_escape_by_mode_and_the_equilibria(runs2):
    switching, stuck, escape = runs2
    assert stuck.status == "stalled" and escape.status == "completed"
    fig = switching_figure(switching, stuck, escape)
    ax = fig.axes[0]
    (drawn_stuck,) = [line for line in _lines_of_color(ax, "magenta") if len(line.get_xdata()) > 1]
    np.testing.assert_array_equal(_xy(drawn_stuck), stuck.states)
    runs = np.split(np.arange(len(escape.sigma)), np.flatnonzero(np.diff(escape.sigma)) + 1)
    for sigma in (1, 2):  # the switching trajectory, one line per run of σ, in σ's colour
        lines = [line for line in _lines_of_color(ax, MODE_COLORS[sigma]) if len(line.get_xdata()) > 1]
        expected = [run for run in runs if escape.sigma[run[0]] == sigma]
        assert len(lines) == len(expected) >= 1
        for line, run in zip(lines, expected, strict=True):
            np.testing.assert_array_equal(_xy(line)[-len(run) :], escape.states[run])
    equilibria = {e.kind: [] for e in find_equilibria(switching.composite) if not e.singular}
    for e in find_equilibria(switching.composite):
        if not e.singular:
            equilibria[e.kind].append(e.point)
    np.testing.assert_allclose(sorted(map(tuple, _marked(ax, "x"))), sorted(map(tuple, equilibria["saddle"])))
    np.testing.assert_allclose(_marked(ax, "o")[-1:], equilibria["stable node"])
    node = next(line for line in ax.lines if line.get_label() == "stable node")
    assert to_rgba(node.get_markerfacecolor()) == to_rgba("red")  # filled: stable
    phi = switching.composite.obstacles[0].reactive
    (s,) = switching.switching
    delta = [
        line
        for line in ax.lines
        if line.get_linestyle() == "--" and to_rgba(line.get_color()) == to_rgba("green")
    ]
    np.testing.assert_allclose(
        phi.value(_xy(delta[0])[np.isfinite(_xy(delta[0])[:, 0])]), s.delta, atol=1e-12
    )
    assert len([p for p in ax.patches if type(p).__name__ == "Circle"]) == len(s.exits)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "saddle" in texts and "stable node" in texts and len(texts) == 11
    plt.close(fig)


def test_simulation2_figure_marks_the_equilibria_where_the_composite_field_deadlocks():
    field = simulation2()
    runs = {start: simulate(field, start, 30.0) for start in SIMULATION2_STARTS}
    fig = simulation2_figure(field, runs)
    (ax,) = fig.axes
    node = next(e.point for e in find_equilibria(field) if e.kind == "stable node")
    trajectories = [line for line in _lines_of_color(ax, "magenta") if len(line.get_xdata()) > 1]
    assert len(trajectories) == 3
    for line in trajectories:  # all end at the stable node
        assert np.linalg.norm(_xy(line)[-1] - node) < 0.05
    assert len(_marked(ax, "x")) == 2
    plt.close(fig)


@pytest.fixture(scope="module")
def runs3():
    field = simulation3()
    point = simulate(field, SIMULATION3_START[:2], 12.0)
    car = simulate(simulation3(normalized=True), SIMULATION3_START, 12.0, robot=Unicycle(1.0, 3.0))
    return field, point, car


def test_snapshots_figure_has_the_papers_six_times(runs3):
    field, point, car = runs3
    fig = snapshots_figure(field, point, car)
    panels = fig.axes
    assert [ax.get_title() for ax in panels] == [f"t = {t:g} s" for t in SIMULATION3_SNAPSHOTS]
    phi = field.obstacles[0].reactive
    for ax, t in zip(panels, SIMULATION3_SNAPSHOTS, strict=True):
        reactive = next(line for line in _lines_of_color(ax, "green") if line.get_linestyle() == "-")
        xy = _xy(reactive)
        np.testing.assert_allclose(
            phi.value(xy[np.isfinite(xy[:, 0])], t), 0.0, atol=1e-12
        )  # the obstacle at t
        assert len(_lines_of_color(ax, PATH_COLOR)) == 1
        (point_line,) = [line for line in _solid(ax, "black") if len(line.get_xdata()) > 1]
        (car_line,) = [line for line in _solid(ax, "magenta") if len(line.get_xdata()) > 1]
        np.testing.assert_array_equal(_xy(point_line), trajectory_until(point, t)[1])
        _, states, _ = trajectory_until(car, t)
        np.testing.assert_array_equal(_xy(car_line), states[:, :2])
        (pose,) = [line for line in ax.lines if isinstance(line.get_marker(), tuple)]
        np.testing.assert_array_equal(np.ravel(pose.get_data()), states[-1, :2])  # the car's pose at t
        assert pose.get_marker() == (3, 0, np.degrees(states[-1, 2]) - 90)
    plt.close(fig)


def test_simulation3_gif_has_one_frame_per_time(tmp_path, runs3):
    field, point, car = runs3
    figures = len(plt.get_fignums())
    path = save_simulation3_animation(field, point, car, tmp_path / "simulation3.gif")
    with Image.open(path) as gif:
        assert gif.n_frames == len(SIMULATION3_FRAMES) >= 60
    assert len(plt.get_fignums()) == figures  # its figure is closed


def test_save_figure_writes_and_closes(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    figures = len(plt.get_fignums())
    path = save_figure(fig, str(tmp_path / "line.png"), dpi=50)
    assert path == tmp_path / "line.png" and path.stat().st_size > 0
    assert len(plt.get_fignums()) == figures - 1

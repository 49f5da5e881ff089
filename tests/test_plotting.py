"""Plotted data (not pixels): arrow positions and colours per region, boundary contours; in ℝ³ the path
curve, the level-surface meshes and the trajectories of Simulation IV."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from gvfield import ParameterError, Region
from gvfield.demo import simulation4_figure
from gvfield.paper import SIMULATION4_CAR_START, SIMULATION4_START, simulation1, simulation4
from gvfield.plotting import (
    PATH_COLOR,
    REGION_COLORS,
    field_figure,
    plot_boundaries,
    plot_field,
    plot_path3d,
    plot_surface,
    plot_trajectory3d,
    surface_mesh,
)
from gvfield.primitives import ellipsoid, rotation_matrix, sphere
from gvfield.robots import Dubins3D
from gvfield.simulate import simulate
from gvfield.spacecurve import trace_curve


@pytest.fixture(scope="module")
def field():
    return simulation1()


def test_arrows_are_coloured_by_region_and_are_unit_field_directions(field):
    fig, ax = plt.subplots()
    artists = plot_field(field, bounds=(-4, 4, -4, 4), density=21, ax=ax)
    assert set(artists) == {Region.OUTSIDE, Region.MIXED, Region.REPULSIVE}
    total = 0
    for region, quiver in artists.items():
        points = quiver.get_offsets()
        total += len(points)
        regions = field.regions(points)
        assert np.all(regions.kind == region)
        assert to_rgba(quiver.get_facecolor()[0]) == to_rgba(REGION_COLORS[region])
        directions = np.stack([quiver.U, quiver.V], axis=-1)
        np.testing.assert_allclose(np.linalg.norm(directions, axis=-1), 1.0)
        expected = field(points)
        expected /= np.linalg.norm(expected, axis=-1, keepdims=True)
        np.testing.assert_allclose(directions, expected, atol=1e-12)
    # every grid point but the singular ones: the path's centre (0, 0), the centres of the ellipses at
    # (0, -2) and (2, 0) and the Cassini oval's saddle (0, 2), all on this grid, are left out
    xs, ys = np.meshgrid(np.linspace(-4, 4, 21), np.linspace(-4, 4, 21))
    singular = field.singular(np.stack([xs, ys], axis=-1).reshape(-1, 2))
    assert singular.sum() == 4
    assert total == 21 * 21 - 4
    plt.close(fig)


def test_boundaries_are_the_level_sets(field):
    fig, ax = plt.subplots()
    artists = plot_boundaries(field, resolution=300, ax=ax)
    assert set(artists) == {"path"} | {f"{kind}[{i}]" for kind in ("reactive", "repulsive") for i in range(5)}
    path_vertices = np.vstack(artists["path"].allsegs[0])
    np.testing.assert_allclose(np.linalg.norm(path_vertices, axis=-1), 2.0, atol=1e-3)
    for i, obstacle in enumerate(field.obstacles):
        for kind, level in (("reactive", 0.0), ("repulsive", obstacle.c)):
            vertices = np.vstack(artists[f"{kind}[{i}]"].allsegs[0])
            np.testing.assert_allclose(obstacle.reactive.value(vertices), level, atol=2e-2)
        assert artists[f"repulsive[{i}]"].get_linestyle()[0] != artists[f"reactive[{i}]"].get_linestyle()[0]
    plt.close(fig)


def test_field_figure_has_title_and_legend(field):
    fig = field_figure(field, density=11, title="Simulation I")
    ax = fig.axes[0]
    assert ax.get_title() == "Simulation I"
    assert len(ax.get_legend().get_texts()) == 6
    plt.close(fig)


# -- ℝ³: Simulation IV ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def field4():
    return simulation4()


@pytest.fixture(scope="module")
def runs4(field4):
    """Short runs (5 s) of both Simulation IV robots: enough for the plotted data."""
    point = simulate(field4, SIMULATION4_START, 5.0)
    car = simulate(field4, SIMULATION4_CAR_START, 5.0, robot=Dubins3D(1.0, 3.0))
    return point, car


def test_path3d_points_lie_on_the_path_and_close_it(field4):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    (line,) = plot_path3d(field4, ax, seed=(1.5, 0.0, 0.0))
    points = np.array(line.get_data_3d()).T
    assert len(points) > 100
    np.testing.assert_allclose(field4.path_field.values(points), 0.0, atol=1e-9)  # φ₁ = φ₂ = 0
    np.testing.assert_array_equal(points[0], points[-1])  # the closed curve is drawn closed
    assert to_rgba(line.get_color()) == to_rgba(PATH_COLOR)
    plt.close(fig)


def test_path3d_takes_a_curve_path_or_a_traced_curve_and_rejects_a_planar_path(field4):
    (line,) = plot_path3d(field4.path_field, seed=(1.5, 0.0, 0.0), color="k")
    assert line.get_color() == "k" and line.axes.name == "3d"
    curve = trace_curve(field4.path_field, (1.5, 0.0, 0.0))
    (again,) = plot_path3d(curve)
    np.testing.assert_array_equal(
        np.array(again.get_data_3d()).T, np.vstack([curve.points, curve.points[:1]])
    )
    with pytest.raises(ParameterError, match="path"):
        plot_path3d(simulation1(), seed=(2.0, 0.0, 0.0))
    with pytest.raises(ParameterError, match="seed"):
        plot_path3d(field4)
    plt.close("all")


@pytest.mark.parametrize("level", [0.0, -0.72, -0.84])
def test_surface_mesh_vertices_are_on_the_level_sphere(field4, level):
    ball = field4.obstacles[0].reactive
    mesh = surface_mesh(ball, level, resolution=(9, 17))
    assert mesh.shape == (9, 17, 3)
    np.testing.assert_allclose(ball.value(mesh), level, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(mesh - (-2.8, 0.0, 0.0), axis=-1), np.sqrt(1.0 + level))
    np.testing.assert_allclose(mesh[:, 0], mesh[:, -1], atol=1e-12)  # closed in the azimuth
    np.testing.assert_allclose(mesh[0, :, 2], np.sqrt(1.0 + level))  # the poles
    np.testing.assert_allclose(mesh[-1, :, 2], -np.sqrt(1.0 + level))


def test_surface_mesh_of_a_rotated_ellipsoid_and_a_moving_sphere():
    rotation = rotation_matrix((1.0, 1.0, 0.0), 0.7)
    phi = ellipsoid((0.5, -0.3, 0.2), (2.0, 1.0, 0.5), rotation)
    mesh = surface_mesh(phi, 0.0)  # the interior point found on a grid, not the centre
    np.testing.assert_allclose(phi.value(mesh), 0.0, atol=1e-9)
    moving = sphere((0.0, 0.0, 0.0), 1.0).moving((1.0, 0.0, 0.0))
    mesh = surface_mesh(moving, 0.0, t=2.0, center=(2.0, 0.0, 0.0))
    np.testing.assert_allclose(np.linalg.norm(mesh - (2.0, 0.0, 0.0), axis=-1), 1.0)


def test_surface_mesh_leaves_rays_that_exit_the_box_out_and_checks_its_arguments(field4):
    ball = field4.obstacles[0].reactive
    mesh = surface_mesh(ball, 0.0, box=(-4, 0, -4, 4, -0.5, 0.5), resolution=(9, 17))
    missing = np.isnan(mesh).any(axis=-1)
    assert missing[0].all() and missing[-1].all() and not missing[4].any()  # the poles are cut off
    np.testing.assert_allclose(ball.value(mesh[~missing]), 0.0, atol=1e-9)
    with pytest.raises(ParameterError, match="center"):
        surface_mesh(ball, 0.0, center=(1.0, 0.0, 0.0))  # φ > 0 there
    with pytest.raises(ParameterError, match="box"):
        surface_mesh(ball, 0.0, box=(1, 0, -1, 1, -1, 1))
    with pytest.raises(ParameterError, match="resolution"):
        surface_mesh(ball, 0.0, resolution=(1, 10))


def test_plot_surface_draws_one_face_per_grid_cell(field4):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    ball = field4.obstacles[0].reactive
    surface = plot_surface(ball, -0.72, ax, resolution=(9, 17), color="magenta", alpha=0.3)
    assert surface in ax.collections
    assert len(surface.get_facecolors()) == 8 * 16
    assert surface.get_alpha() == 0.3
    np.testing.assert_allclose(surface.get_facecolors()[:, 3], 0.3)
    plt.close(fig)


def test_trajectory3d_line_is_the_states_and_poses_point_along_the_heading(runs4):
    _, car = runs4
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    line, start, *poses = plot_trajectory3d(car, ax, color="magenta", poses=(0.0, 2.5, 5.0))
    np.testing.assert_array_equal(np.array(line.get_data_3d()).T, car.states[:, :3])
    np.testing.assert_array_equal(np.array(start.get_data_3d()).ravel(), car.states[0, :3])
    assert len(poses) == 3
    for pose, time in zip(poses, (0.0, 2.5, 5.0), strict=True):
        k = np.flatnonzero(car.t <= time + 1e-9)[-1]
        np.testing.assert_array_equal(np.array(pose.get_data_3d()).ravel(), car.states[k, :3])
        assert pose.get_marker() == (3, 0, np.degrees(car.states[k, 3]) - 90)
    assert {to_rgba(a.get_color()) for a in (line, start, *poses)} == {to_rgba("magenta")}
    plt.close(fig)


def test_trajectory3d_of_a_single_integrator_points_along_the_motion(runs4):
    point, _ = runs4
    line, _, pose = plot_trajectory3d(point, poses=(2.0,))
    np.testing.assert_array_equal(np.array(line.get_data_3d()).T, point.states)
    k = np.flatnonzero(point.t <= 2.0 + 1e-9)[-1]
    velocity = point.states[k + 1, :2] - point.states[k - 1, :2]  # np.gradient's central difference
    heading = np.degrees(np.arctan2(velocity[1], velocity[0])) - 90
    np.testing.assert_allclose(pose.get_marker()[2], heading, atol=1e-9)
    plt.close("all")


def test_simulation4_figure_has_the_3d_and_the_top_views(field4, runs4):
    fig = simulation4_figure(field4, *runs4)
    view3d, top = fig.axes
    for ax in (view3d, top):
        assert ax.name == "3d"
        # the ball (solid red), the repulsive (magenta) and the reactive sphere (orange), translucent
        assert [c.get_alpha() for c in ax.collections] == [1.0, 0.3, 0.18]
        for surface, color in zip(ax.collections, ("red", "magenta", "orange"), strict=True):
            shaded = surface.get_facecolors()[:, :3]  # the base colour times a shade per face
            expected = np.array(to_rgba(color)[:3])
            np.testing.assert_allclose(
                shaded / shaded.max(axis=1, keepdims=True), np.tile(expected, (len(shaded), 1))
            )
        (path,) = [line for line in ax.lines if to_rgba(line.get_color()) == to_rgba(PATH_COLOR)]
        np.testing.assert_allclose(field4.path_field.values(np.array(path.get_data_3d()).T), 0.0, atol=1e-9)
    assert top.elev == 90 and top.azim == -90
    assert len(fig.legends[0].get_texts()) == 6
    plt.close(fig)

"""Plotted data (not pixels): arrow positions and colours per region, boundary contours."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from gvfield import Region
from gvfield.paper import simulation1
from gvfield.plotting import REGION_COLORS, field_figure, plot_boundaries, plot_field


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

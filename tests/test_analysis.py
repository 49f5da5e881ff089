"""Equilibria, their types and Poincaré indices (geometry.equilibria, geometry.poincare), against closed forms
and the paper; every system simulate takes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import lifted_simulation2, lifted_switching

from gvfield import (
    CompositeField,
    Implicit,
    Obstacle,
    ParameterError,
    SwitchingField,
    find_equilibria,
    poincare_index,
)
from gvfield.baselines import PotentialFieldFollower
from gvfield.geometry.equilibria import KINDS, Equilibrium, classify, mixed_equilibria
from gvfield.geometry.level_curves import trace_level
from gvfield.geometry.points import checked_bounds, grid, newton, unique, unique_indices
from gvfield.model.primitives import circle, superellipse
from gvfield.paper import simulation1, simulation2, simulation3


@pytest.fixture(scope="module")
def sim2() -> tuple:
    field = simulation2()
    return field, find_equilibria(field)


@pytest.fixture(scope="module")
def sim1() -> tuple:
    field = simulation1()
    return field, find_equilibria(field)


def test_simulation2_two_saddles_and_a_stable_node_on_the_equal_level(sim2: tuple) -> None:
    field, found = sim2
    mixed = [e for e in found if e.region == "mixed"]
    assert sorted(e.kind for e in mixed) == ["saddle", "saddle", "stable node"]
    for e in mixed:
        assert not e.singular and e.obstacle == 0
        assert float(field.obstacles[0].reactive.value(e.point)) == pytest.approx(
            field.equal_levels[0], abs=1e-9
        )
        assert np.max(np.abs(field(e.point, backend="numpy"))) <= 1e-10
    assert [e.stable for e in mixed].count(True) == 1


def test_simulation1_one_saddle_in_each_mixed_area(sim1: tuple) -> None:
    _, found = sim1
    mixed = [e for e in found if e.region == "mixed"]
    assert sorted(e.obstacle for e in mixed) == [0, 1, 2, 3, 4]
    assert all(e.kind == "saddle" for e in mixed)
    assert not any(e.stable for e in found if not e.singular)


def test_critical_points_in_closed_form(sim1: tuple, sim2: tuple) -> None:
    _, found = sim1
    path = [e.point for e in found if e.singular and e.obstacle is None]
    assert np.allclose(path, [[0.0, 0.0]], atol=1e-10)  # the circle's centre
    # the Cassini oval ((x−0.9)² + (y−2)²)((x+0.9)² + (y−2)²) − 0.9: its foci (minima) and (0, 2) (a saddle)
    cassini = sorted((tuple(np.round(e.point, 9)), e.kind) for e in found if e.singular and e.obstacle == 4)
    assert [p for p, _ in cassini] == [(-0.9, 2.0), (0.0, 2.0), (0.9, 2.0)]
    assert [k for _, k in cassini][1] == "saddle"
    # the curved square 2x⁴ + 2(y+1)⁴ − 3x²(y+1)² − 2: one critical point, (0, −1), where ∇²φ = 0
    _, found2 = sim2
    square = [e for e in found2 if e.singular and e.obstacle == 0]
    assert len(square) == 1 and np.allclose(square[0].point, [0.0, -1.0], atol=1e-6)
    assert square[0].kind == "degenerate"


def test_a_superellipse_obstacle_has_its_centre_as_only_critical_point() -> None:
    obstacle = Obstacle(superellipse((1.0, -2.0), (1.0, 0.6), exponent=4, angle=0.3), c=-0.5)
    field = CompositeField(circle((0, 0), 2), [obstacle])
    singular = [e for e in find_equilibria(field) if e.singular and e.obstacle == 0]
    assert len(singular) == 1 and np.allclose(singular[0].point, [1.0, -2.0], atol=1e-5)


def test_every_equilibrium_is_a_zero_of_its_field(sim1: tuple) -> None:
    field, found = sim1
    for e in found:
        source = field.path_field if e.obstacle is None else field.obstacles[e.obstacle].field
        vector = source(e.point) if e.singular else field(e.point, backend="numpy")
        assert np.max(np.abs(vector)) <= 1e-9


def test_classify_covers_every_kind() -> None:
    cases = {
        "saddle": [-1.0, 2.0],
        "stable node": [-1.0, -2.0],
        "unstable node": [1.0, 3.0],
        "stable focus": [-1 + 2j, -1 - 2j],
        "unstable focus": [1 + 2j, 1 - 2j],
        "center": [2j, -2j],
        "degenerate": [0.0, -1.0],
    }
    assert set(cases) == set(KINDS)
    for kind, eig in cases.items():
        assert classify(np.array(eig)) == kind
    assert Equilibrium.classify([0, 0], [[0.0, 1.0], [-1.0, 0.0]]).kind == "center"


def circle_points(centre: np.ndarray, radius: float, count: int = 16) -> np.ndarray:
    angles = np.linspace(0, 2 * math.pi, count, endpoint=False)
    return centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def test_indices_of_the_equilibria(sim2: tuple) -> None:
    field, found = sim2
    for e in (e for e in found if e.region == "mixed"):
        expected = -1 if e.kind == "saddle" else 1
        assert poincare_index(field, circle_points(e.point, 1e-3)) == expected
    assert poincare_index(field, circle_points(np.array([3.0, 3.0]), 0.5)) == 0


def test_lemma_a_common_limitation_on_simulation1() -> None:
    # around the repulsive boundary the index is 1, around the reactive boundary 0 (no path singular point
    # inside): so the mixed area holds one more saddle than nodes, foci and centres (here: one saddle)
    field = simulation1()
    for obstacle in field.obstacles[:4]:
        (repulsive,) = trace_level(obstacle.reactive, obstacle.c, ((-4, 4), (-4, 4)))
        (reactive,) = trace_level(obstacle.reactive, 0.0, ((-4, 4), (-4, 4)))
        assert poincare_index(field, repulsive) == 1
        assert poincare_index(field, reactive) == 0


def test_index_errors() -> None:
    field = simulation1()
    with pytest.raises(ParameterError, match=r"^curve: must be a curve that keeps clear of the equilibria"):
        poincare_index(field, circle_points(np.zeros(2), 1e-3) - circle_points(np.zeros(2), 1e-3)[0])
    with pytest.raises(ParameterError, match=r"^curve: must be a closed polyline"):
        poincare_index(field, [[0.0, 1.0], [1.0, 0.0]])
    with pytest.raises(ParameterError, match=r"^field: must be a planar CompositeField or a callable"):
        poincare_index("field", circle_points(np.zeros(2), 1.0))
    assert poincare_index(lambda p: p, circle_points(np.zeros(2), 1.0)) == 1  # a source
    assert poincare_index(lambda p: p * [1.0, -1.0], circle_points(np.zeros(2), 1.0)) == -1  # a saddle


def test_search_arguments_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"^field: must be a CompositeField"):
        find_equilibria("x")
    with pytest.raises(ParameterError, match=r"^bounds: must be given for a field without obstacles whose"):
        find_equilibria(CompositeField(Implicit("y - 0.5*x")))  # an open path: no bounded area to search
    closed = find_equilibria(CompositeField(Implicit("x**2 + y**2 - 1")))  # searched around the circle
    assert len(closed) == 1 and closed[0].singular and np.allclose(closed[0].point, 0.0, atol=1e-9)
    with pytest.raises(
        ParameterError, match=r"^bounds: must be an array of shape \(2, 2\): one row \(low, high\)"
    ):
        find_equilibria(simulation2(), bounds=[(1, 0), (0, 1)])
    with pytest.raises(ParameterError, match=r"^bounds: must be an array of shape \(2, 2\)"):
        find_equilibria(simulation2(), bounds=(-4, 4, -4, 4))  # a flat box is refused
    with pytest.raises(ParameterError, match=r"^resolution: must be an integer in \[4, 3162\]"):
        find_equilibria(simulation2(), resolution=2)
    path_only = find_equilibria(CompositeField(Implicit("x**2 + y**2 - 1")), bounds=[(-2, 2), (-2, 2)])
    assert len(path_only) == 1 and path_only[0].singular and path_only[0].obstacle is None


def test_a_reactive_area_holding_the_paths_singular_point_has_no_saddle() -> None:
    # the paper's Fig. "no_saddle": the reactive area is enlarged until it holds the path's critical point
    # (0, 0); the mixed area then has no equilibrium, and the indices around both boundaries are 1
    obstacle = Obstacle(circle((0, -1), 1.8), c=-2.5)
    field = CompositeField(circle((0, 0), 2), [obstacle])
    found = find_equilibria(field)
    assert not [e for e in found if not e.singular]
    (centre,) = [e for e in found if e.singular and e.obstacle is None]
    assert centre.region == "mixed" and np.allclose(centre.point, 0.0)
    (repulsive,) = trace_level(obstacle.reactive, obstacle.c, ((-5, 5), (-5, 5)))
    (reactive,) = trace_level(obstacle.reactive, 0.0, ((-5, 5), (-5, 5)))
    assert poincare_index(field, repulsive) == 1 and poincare_index(field, reactive) == 1


def test_in_space_the_lifted_simulation2_equilibria() -> None:
    # the plane z = 0 carries Simulation II's field: its three equilibria are found again (with z = 0), and
    # the search agrees with the switching construction's sampled search on 𝓔
    field = lifted_simulation2()
    mixed = [e for e in find_equilibria(field) if not e.singular]
    planar = sorted(tuple(np.round(e.point, 6)) for e in find_equilibria(simulation2()) if not e.singular)
    in_plane = sorted(tuple(np.round(e.point[:2], 6)) for e in mixed if abs(e.point[2]) < 1e-9)
    assert in_plane == planar
    assert [e.kind for e in mixed].count("stable node") == 1
    switching = lifted_switching().switching[0].equilibria
    assert len(mixed) == len(switching)
    for e in mixed:
        assert min(np.linalg.norm(e.point - s.point) for s in switching) < 1e-8
        assert np.max(np.abs(field(e.point, backend="numpy"))) <= 1e-10


def test_a_moving_obstacle_is_searched_where_it_is_at_time_t() -> None:
    field = simulation3(normalized=True)  # the ellipse's centre is (−5 + 0.5t, 0)
    for t in (0.0, 10.0):
        (saddle,) = [e for e in find_equilibria(field, t=t) if not e.singular]
        assert saddle.kind == "saddle" and abs(saddle.point[0] - (-5 + 0.5 * t)) < 2.0
        value = float(field.obstacles[0].reactive.value(saddle.point, t))
        assert value == pytest.approx(field.equal_levels[0], abs=1e-9)


# -- every system simulate takes -----------------------------------------------------------------------
def test_a_switching_field_has_the_equilibria_and_indices_of_its_mode_one_field(sim2: tuple) -> None:
    # the paper's Section V: mode 1 is χ_c, so the switching field's equilibria are the composite field's
    field, found = sim2
    switching = SwitchingField(field)
    assert [e.as_dict() for e in find_equilibria(switching)] == [e.as_dict() for e in found]
    assert [e.as_dict() for e in mixed_equilibria(switching)] == [
        e.as_dict() for e in found if not e.singular
    ]
    for e in (e for e in found if e.region == "mixed"):
        ring = circle_points(e.point, 1e-3)
        assert (
            poincare_index(switching, ring)
            == poincare_index(field, ring)
            == (-1 if e.kind == "saddle" else 1)
        )


def test_a_baselines_equilibria_are_refused_with_the_reason_and_its_index_is_its_own() -> None:
    field = simulation2()
    baseline = PotentialFieldFollower(field)
    with pytest.raises(ParameterError, match=r"^system: must be a CompositeField or a SwitchingField: a "):
        find_equilibria(baseline)
    with pytest.raises(ParameterError, match=r"is a field of its own, not the composite field χ_c"):
        mixed_equilibria(baseline)
    ring = circle_points(np.array([3.0, 3.0]), 0.5)
    own = poincare_index(lambda p: baseline(p, on_singular="nan"), ring)
    assert poincare_index(baseline, ring) == own
    with pytest.raises(ParameterError, match=r"^field: must be a planar field"):
        poincare_index(lifted_simulation2(), ring)
    with pytest.raises(ParameterError, match=r"^field: must be a CompositeField or SwitchingField"):
        find_equilibria(field.path)


# -- the search's building blocks (geometry.points) ------------------------------------------------------
def test_grid_deduplication_and_newton() -> None:
    box = checked_bounds([(0, 1), (-1, 1)], 2)
    seeds = grid(box, 5)
    assert seeds.shape == (25, 2) and np.array_equal(seeds[[0, -1]], [[0, -1], [1, 1]])
    points = np.array([[0.0, 0.0], [1e-9, 0.0], [1.0, 0.0], [1.0 + 5e-7, 0.0]])
    assert unique(points, 1e-6).tolist() == [[0.0, 0.0], [1.0, 0.0]]
    assert unique_indices(points, [1e-6, 1e-6, 1e-6, 1e-7]).tolist() == [0, 2, 3]  # a radius per point
    assert unique(np.zeros((0, 3)), 1.0).shape == (0, 3)
    # the zeros of F(x, y) = (x² − 1, y) from a grid: ±1, each to round-off, none from the line x = 0
    found = newton(lambda x: (np.stack([x[:, 0] ** 2 - 1, x[:, 1]], -1), _jacobian(x)), seeds, reach=2.0)
    assert sorted({round(float(p[0]), 12) for p in found}) == [1.0]  # the seeds have x ≥ 0
    assert np.max(np.abs(found - [1.0, 0.0])) < 1e-12
    with pytest.raises(ParameterError, match=r"^bounds: must be an array of shape \(2, 2\)"):
        checked_bounds((0, 1, -1, 1), 2)


def _jacobian(x: np.ndarray) -> np.ndarray:
    jac = np.zeros((len(x), 2, 2))
    jac[:, 0, 0], jac[:, 1, 1] = 2 * x[:, 0], 1.0
    return jac

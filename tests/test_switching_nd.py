"""The switching construction in ℝ³: J_int^o on the path curve, ε_o balls, equilibria on 𝓔, escape."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import lifted_simulation2, lifted_switching, simulation4_switching

from gvfield import Implicit, SwitchingField, simulate
from gvfield.geometry.level_surfaces import ball_sample, sample_level
from gvfield.paper import SIMULATION2_STARTS, simulation2, simulation4

LIFTED = lifted_simulation2()
SQUARE = LIFTED.obstacles[0]


@pytest.fixture(scope="module")
def lifted() -> SwitchingField:
    return lifted_switching()


@pytest.fixture(scope="module")
def sim4() -> SwitchingField:
    return simulation4_switching()


def test_the_lifted_field_is_the_planar_field_on_the_plane() -> None:
    points = np.random.default_rng(1).uniform(-3, 3, (200, 2))
    lifted = LIFTED(np.column_stack([points, np.zeros(200)]), backend="numpy", on_singular="nan")
    planar = simulation2()(points, backend="numpy", on_singular="nan")
    assert np.allclose(lifted[:, :2], planar, atol=1e-12, equal_nan=True)
    assert np.allclose(np.nan_to_num(lifted[:, 2]), 0.0, atol=1e-12)


def test_the_planar_stable_equilibrium_is_found_in_space(lifted: SwitchingField) -> None:
    (setup,) = lifted.switching
    planar = next(e for e in SwitchingField(simulation2()).switching[0].equilibria if e.stable)
    stable = [e for e in setup.equilibria if e.stable]
    assert len(stable) == 1
    assert np.allclose(stable[0].point, [*planar.point, 0.0], atol=1e-8)
    for e in setup.equilibria:
        assert np.max(np.abs(LIFTED(e.point, backend="numpy"))) <= 1e-12
        assert float(SQUARE.reactive.value(e.point)) == pytest.approx(setup.level, abs=1e-9)


@pytest.mark.parametrize("switching", ["lifted", "sim4"])
def test_exits_lie_on_the_path_and_on_the_perturbed_surface(switching: str, request) -> None:
    system = request.getfixturevalue(switching)
    composite = system.composite
    for setup in system.switching:
        phi = composite.obstacles[setup.index].reactive
        assert setup.enabled and len(setup.exits) >= 1
        assert np.allclose(phi.value(setup.exits), setup.delta, atol=1e-10)
        assert np.allclose(composite.path_field.values(setup.exits), 0.0, atol=1e-10)
        chi = composite.path_field(setup.exits)
        assert np.all(np.sum(chi * setup.normals, axis=-1) > 0.0)  # χ̂_P·N_o > 0: J_int^o
        assert np.allclose(
            setup.normals, phi.gradient(setup.exits) / np.linalg.norm(phi.gradient(setup.exits))
        )


@pytest.mark.parametrize("switching", ["lifted", "sim4"])
def test_the_balls_meet_the_conditions_on_a_finer_sample(switching: str, request) -> None:
    system = request.getfixturevalue(switching)
    composite = system.composite
    for setup in system.switching:
        phi = composite.obstacles[setup.index].reactive
        for q, normal in zip(setup.exits, setup.normals, strict=True):
            rng = np.random.default_rng(0)
            offsets = rng.normal(size=(4000, 3))
            offsets *= (
                setup.eps_o
                * rng.uniform(0, 1, (4000, 1)) ** (1 / 3)
                / np.linalg.norm(offsets, axis=-1)[:, None]
            )
            sample = q + offsets
            assert np.min(phi.value(sample)) > setup.level + setup.epsilon  # out of the band
            assert np.min(composite.path_field(sample) @ normal) > 0.0


def test_the_composite_deadlocks_and_the_switching_field_escapes(lifted: SwitchingField) -> None:
    for start in SIMULATION2_STARTS:
        stuck = simulate(LIFTED, (*start, 0.0), 50.0)
        assert stuck.status == "stalled"
        escaped = simulate(lifted, (*start, 0.0), 50.0)
        assert escaped.status == "completed"
        assert LIFTED.path_error(escaped.states[-1]) < 1e-3
        assert not escaped.metrics.entered_repulsive
        switches = [e.t for e in escaped.events if e.kind.startswith("switch")]
        assert len(switches) >= 2 and np.min(np.diff(switches)) > 1e-3  # no Zeno behaviour


def test_simulation4_with_switching_bypasses_the_ball(sim4: SwitchingField) -> None:
    run = simulate(sim4, (2.0, 1.0, 1.0), 30.0)
    assert run.status == "completed" and not run.metrics.entered_repulsive
    assert simulation4().path_error(run.states[-1]) < 1e-2


def test_ray_samples_of_level_surfaces() -> None:
    ball = Implicit("(x + 2.8)**2 + y**2 + z**2 - 1")
    surface = sample_level(ball, 0.5, np.array([-2.8, 0.0, 0.0]), 300)
    assert surface.star
    assert np.allclose(ball.value(surface.points), 0.5, atol=1e-12)
    peanut = Implicit("(x**2 + y**2 + z**2)**2 - 4*x**2 + 1.5")  # two lobes: not star-shaped about x = 1.2
    assert not sample_level(peanut, 0.0, np.array([1.2, 0.0, 0.0]), 300).star
    sample = ball_sample(0.3, 3)
    assert np.max(np.linalg.norm(sample, axis=-1)) == pytest.approx(0.3)

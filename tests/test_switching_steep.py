"""The switching field's default on steep obstacles (issue 15, item 12): curved squares scaled ×2.5–3
(minimum −2, gradients ~10× Simulation II's), δ ≈ 0.35–0.4. The unnormalized χ_Rδ (the published code's)
drives the robot at 15–40 in mode 2: on the scenario below every one of 20 batch runs at dt = 0.005
entered a repulsive area (the exact simulate completes: the stepper rejects the bad steps). The default
now follows the composite field's normalization, and both integrators complete every run."""

from __future__ import annotations

import numpy as np
import pytest

import gvfield as gv


def _square(ox: float, oy: float, angle: float, s: float) -> str:
    ca, sa = np.cos(angle), np.sin(angle)
    u = f"(((x-({ox:.5f}))*({ca:.5f})+(y-({oy:.5f}))*({sa:.5f}))*({s:.5f}))"
    v = f"(((x-({ox:.5f}))*({sa:.5f})-(y-({oy:.5f}))*({ca:.5f}))*({s:.5f}))"
    return f"2*{u}**4+2*{v}**4-3*{u}**2*{v}**2-2"


def _scenario(rng: np.random.Generator) -> tuple[gv.CompositeField, list[float], np.ndarray]:
    """An ellipse path with two steep curved squares on it, the δ of each, and 20 starts near the path."""
    a, b = rng.uniform(2.5, 3.5), rng.uniform(1.0, 1.5)
    obstacles = []
    for _ in range(2):
        theta = rng.uniform(0, 2 * np.pi)
        formula = _square(a * np.cos(theta), b * np.sin(theta), rng.uniform(0, np.pi), rng.uniform(2.5, 3.0))
        obstacles.append(
            gv.Obstacle(gv.Implicit(formula), c=rng.uniform(-1.6, -1.3), k=rng.uniform(0.3, 1.1))
        )
    composite = gv.CompositeField(
        gv.Implicit(f"x**2/{a * a:.5f} + y**2/{b * b:.5f} - 1"), obstacles, l1=0.1, l2=0.1
    )
    deltas = [rng.uniform(0.35, 0.4) for _ in obstacles]
    theta = rng.uniform(0, 2 * np.pi, 20)
    r = rng.uniform(0.6, 1.4, (2, 20))
    return composite, deltas, np.stack([a * np.cos(theta) * r[0], b * np.sin(theta) * r[1]], axis=-1)


@pytest.fixture(scope="module")
def steep() -> tuple[gv.SwitchingField, np.ndarray]:
    rng = np.random.default_rng(0)
    _scenario(rng)  # the first draw of the mix: mild, both forms complete
    composite, deltas, starts = _scenario(rng)
    field = gv.SwitchingField(
        composite, epsilon=0.1, delta=deltas, k_delta=[o.k for o in composite.obstacles]
    )
    return field, starts


def test_the_default_follows_the_composite_and_completes_in_the_batch(steep) -> None:
    field, starts = steep
    assert field.normalized is True and field.composite.normalized is True
    batch = gv.simulate_batch(field, starts, 30.0, dt=0.005)
    assert batch.counts()["completed"] == 20, batch.counts()


def test_the_default_completes_in_simulate_and_agrees_with_the_batch(steep) -> None:
    field, starts = steep
    for start in starts[:4]:
        run = gv.simulate(field, start, 30.0)
        assert run.status == "completed" and not run.metrics.entered_repulsive, run.message
    batch = gv.simulate_batch(field, starts[:4], 30.0, dt=0.005)
    assert np.all(batch.status == "completed")

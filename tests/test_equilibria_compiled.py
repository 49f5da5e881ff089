"""The equilibrium search on the compiled field (geometry.equilibria, backend="compiled") against the NumPy
reference (backend="numpy"), and Newton's method on the live, moving seeds only (geometry.points.newton)
against the plain iteration of every seed.

The compiled kernels evaluate χ_c and ∂χ_c/∂ξ by the same formulas in another order, so Newton's iterates
differ by round-off: the same equilibria (kinds, obstacles, regions, singular flags, in the same order) must
come out, at the same points to round-off, with the same eigenvalues to round-off — on Simulation I
(normalized and not), on Simulation II (whose two saddles and stable node are the paper's) and on a steep
unnormalized field (|χ_c| ~ 10³, eigenvalues ~ 10⁴).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import sim

from gvfield import CompositeField, Implicit, Obstacle, ParameterError
from gvfield.geometry.equilibria import find_equilibria, mixed_equilibria
from gvfield.geometry.points import newton
from gvfield.paper import simulation2


def _plain_newton(function, seeds: np.ndarray, reach: float, steps: int = 60) -> np.ndarray:
    """Every seed iterated for every step (the algorithm before the live-seed bookkeeping)."""
    x = np.array(seeds, dtype=float)
    alive = np.ones(len(x), dtype=bool)
    for _ in range(steps):
        value, jac = function(x)
        with np.errstate(all="ignore"):
            ok = np.all(np.isfinite(value), axis=-1) & np.all(np.isfinite(jac), axis=(-2, -1))
            ok &= np.abs(np.linalg.det(jac)) > 1e-300
            step = np.zeros_like(x)
            step[ok] = np.linalg.solve(jac[ok], value[ok][..., None])[..., 0]
        alive &= ok & np.all(np.isfinite(step), axis=-1)
        x = np.where(alive[:, None], x - step, x)
        alive &= np.linalg.norm(x - seeds, axis=-1) <= reach
    value, jac = function(x)
    scale = 1.0 + np.max(np.abs(jac), axis=(-2, -1))
    return x[alive & (np.max(np.abs(value), axis=-1) <= 1e-12 * scale)]


def _cubic(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F = (u³ − 2u + 2, v − u): Newton on u³ − 2u + 2 has an attracting 2-cycle 0 ↔ 1 besides its real
    root u ≈ −1.7693, and J is singular at u = ±√(2/3)."""
    u, v = x[:, 0], x[:, 1]
    jac = np.zeros((len(x), 2, 2))
    jac[:, 0, 0], jac[:, 1, 0], jac[:, 1, 1] = 3 * u**2 - 2, -1.0, 1.0
    return np.stack([u**3 - 2 * u + 2, v - u], axis=-1), jac


def test_newton_on_the_live_moving_seeds_is_the_plain_iteration() -> None:
    u = np.concatenate([np.linspace(-3.0, 3.0, 61), [np.sqrt(2 / 3), 0.0, 1.0]])
    seeds = np.stack([u, np.zeros_like(u)], axis=-1)
    for reach in (0.5, 2.0, 10.0):
        found = newton(_cubic, seeds, reach)
        np.testing.assert_array_equal(found, _plain_newton(_cubic, seeds, reach))
    found = newton(_cubic, seeds, 10.0)
    root = found[0, 0]
    assert abs(root**3 - 2 * root + 2) < 1e-14 and np.allclose(found, root, atol=1e-14)
    assert 0 < len(found) < len(seeds)  # the seeds on the 2-cycle and at the singular J are not kept
    assert newton(_cubic, seeds[-2:], 10.0).shape == (0, 2)  # the cycle only: nothing converges


def _assert_same(compiled: list, reference: list) -> None:
    describe = [(str(e.kind), e.obstacle, e.region, e.singular) for e in reference]
    assert [(str(e.kind), e.obstacle, e.region, e.singular) for e in compiled] == describe
    for a, b in zip(compiled, reference, strict=True):
        np.testing.assert_allclose(a.point, b.point, rtol=0, atol=1e-12 * (1 + np.max(np.abs(b.point))))
        scale = np.max(np.abs(b.eigenvalues))
        eigenvalues = np.sort_complex(a.eigenvalues), np.sort_complex(b.eigenvalues)
        np.testing.assert_allclose(*eigenvalues, rtol=0, atol=1e-9 * scale)


def _steep() -> CompositeField:
    """φ scaled by 50 for the path and the obstacle, unnormalized: |χ_c| ~ 10³ in the mixed area."""
    disc = Obstacle(Implicit("50*(x**2 + (y + 2)**2 - 0.25)"), c=-9.0, k=1.0)
    return CompositeField(Implicit("50*(x**2 + y**2 - 4)"), [disc], k=1.0, normalized=False)


@pytest.mark.parametrize("case", ["simulation1", "simulation1 unnormalized", "simulation2", "steep"])
def test_the_compiled_search_finds_the_references_equilibria(case: str) -> None:
    field = {
        "simulation1": lambda: sim(),
        "simulation1 unnormalized": lambda: sim(normalized=False),
        "simulation2": simulation2,
        "steep": _steep,
    }[case]()
    compiled, reference = find_equilibria(field), find_equilibria(field, backend="numpy")
    _assert_same(compiled, reference)
    mixed = [e for e in compiled if not e.singular]
    assert mixed, "a mixed-area equilibrium to compare"
    for e in mixed:  # zeros of the reference field to round-off
        value, jac = field.value_and_jacobian(e.point, backend="numpy")
        assert np.max(np.abs(value)) <= 1e-12 * (1 + np.max(np.abs(jac)))
    expected = {
        "simulation1": ["saddle"] * 5,
        "simulation1 unnormalized": ["saddle"] * 5,
        "simulation2": ["saddle", "saddle", "stable node"],
        "steep": ["stable node"],
    }[case]
    assert sorted(str(e.kind) for e in mixed) == expected


def test_mixed_equilibria_takes_the_backend_and_a_bad_one_is_named() -> None:
    _assert_same(mixed_equilibria(simulation2(), backend="numpy"), mixed_equilibria(simulation2()))
    with pytest.raises(ParameterError, match=r"^backend: "):
        find_equilibria(simulation2(), backend="fortran")

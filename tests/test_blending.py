"""The smooth zero-in and zero-out functions (paper eqs. eq_bump, eq_zeroinoutbump) and their kernels.

S = f₁/(f₁ + f₂), Z = f₂/(f₁ + f₂) with f₁ = exp(l₁/(c − φ)) for φ > c (else 0) and f₂ = exp(l₂/φ)
for φ < 0 (else 0): S = 0, Z = 1 on the closed repulsive area φ ≤ c, S = 1, Z = 0 on the closed
non-reactive area φ ≥ 0, S = Z on the level φ = l₂c/(l₁ + l₂).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from gvfield import Blending, ParameterError, equal_level, zero_in, zero_in_derivative, zero_out
from gvfield.kernels.library import bump

TINY = 5e-324
HUGE = np.finfo(float).max

# Levels c < 0 and rates l₁, l₂ > 0 over a few orders of magnitude around the paper's (c ≈ −0.2 … −1.5,
# l₁ = l₂ = 0.1).
levels = st.floats(-100.0, -1e-3)
rates = st.floats(1e-3, 100.0)
any_phi = st.floats(allow_nan=False, allow_infinity=False)


def near_boundary_values(c: float) -> list[float]:
    """φ values at, and extremely close to, both boundaries φ = c and φ = 0, and far away."""
    values = [c, 0.0, -0.0, TINY, -TINY, 2 * TINY, -2 * TINY, 1e-300, -1e-300, 1e-310, -1e-310]
    values += [c * (1 + 1e-300), c * (1 - 1e-300), c * (1 + 1e-16), c * (1 - 1e-16)]
    values += [c * (1 + d) for d in (1e-15, 1e-12, 1e-9, 1e-6, 1e-3)]
    values += [c * (1 - d) for d in (1e-15, 1e-12, 1e-9, 1e-6, 1e-3)]
    values += [c * d for d in (1e-15, 1e-12, 1e-9, 1e-6, 1e-3)]
    x = c
    for _ in range(4):  # the floats next to c on both sides
        values += [np.nextafter(x, 0.0), np.nextafter(x, -np.inf)]
        x = np.nextafter(x, 0.0)
    values += [np.nextafter(0.0, -1.0), np.nextafter(-TINY, -1.0)]
    values += [HUGE, -HUGE, 1e300, -1e300, 1e20, -1e20, 2 * c, c / 2]
    return [float(v) for v in values]


@st.composite
def phi_arrays(draw: st.DrawFn, c: float) -> np.ndarray:
    """Arbitrary finite φ, φ inside (c, 0) and the near-boundary values."""
    anywhere = draw(st.lists(any_phi, max_size=20))
    inside = draw(st.lists(st.floats(c, 0.0, exclude_min=True, exclude_max=True), max_size=20))
    return np.array(anywhere + inside + near_boundary_values(c))


def paper_weights(phi: np.ndarray, c: float, l1: float, l2: float) -> tuple[np.ndarray, np.ndarray]:
    """The paper's S = f₁/(f₁ + f₂), Z = f₂/(f₁ + f₂), directly (may under/overflow)."""
    with np.errstate(all="ignore"):
        f1 = np.where(phi > c, np.exp(l1 / (c - phi)), 0.0)
        f2 = np.where(phi < 0.0, np.exp(l2 / phi), 0.0)
        return f1 / (f1 + f2), f2 / (f1 + f2), f1, f2


# -- the values -------------------------------------------------------------------------------------


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_zero_in_plus_zero_out_is_one_everywhere(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    phi = data.draw(phi_arrays(c))
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    assert_array_equal(s + z, 1.0)


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_exact_values_on_closed_repulsive_and_non_reactive_areas(
    c: float, l1: float, l2: float, data: st.DataObject
) -> None:
    phi = data.draw(phi_arrays(c))
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    repulsive, outside = phi <= c, phi >= 0.0
    assert repulsive.any() and outside.any()
    # exact equality: S vanishes on the closed repulsive area, equals 1 on the closed non-reactive area
    assert np.all(s[repulsive] == 0.0) and np.all(z[repulsive] == 1.0)
    assert np.all(s[outside] == 1.0) and np.all(z[outside] == 0.0)
    # and inside the mixed area both lie in [0, 1]
    mixed = ~repulsive & ~outside
    assert np.all((s[mixed] >= 0.0) & (s[mixed] <= 1.0) & (z[mixed] >= 0.0) & (z[mixed] <= 1.0))


def test_boundaries_belong_to_the_flat_parts() -> None:
    c = -0.72
    assert zero_in(c, c) == 0.0 and zero_out(c, c) == 1.0
    assert zero_in(0.0, c) == 1.0 and zero_out(0.0, c) == 0.0
    assert zero_in(-0.0, c) == 1.0 and zero_out(-0.0, c) == 0.0
    # the values just inside are not exactly flat by definition, only numerically
    assert 0.0 <= zero_in(np.nextafter(c, 0.0), c) < 1e-300
    assert 0.0 <= zero_out(np.nextafter(0.0, -1.0), c) < 1e-300


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_mixed_area_equals_paper_quotient(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    t = np.array(data.draw(st.lists(st.floats(0.0, 1.0, exclude_min=True, exclude_max=True), min_size=1)))
    phi = np.concatenate([c * (1.0 - t), c * t, [equal_level(c, l1, l2)]])
    phi = phi[(phi > c) & (phi < 0.0)]
    s_paper, z_paper, f1, f2 = paper_weights(phi, c, l1, l2)
    # compare where the paper's exponentials neither under- nor overflow
    ok = (f1 > 1e-300) & (f2 > 1e-300) & (f1 < 1e300) & (f2 < 1e300)
    assume(ok.any())
    # relative tolerance, plus the conditioning of S at a rounded φ: |dS/dφ| · a few ulps of φ and c (on
    # the level φ = l₂c/(l₁ + l₂) S is exactly 1/2, which differs from S at the rounded level by that)
    with np.errstate(all="ignore"):
        rate = l1 / (c - phi) ** 2 + l2 / phi**2
        conditioning = s_paper * z_paper * rate * 4e-16 * (abs(c) + abs(phi))
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    assert np.all(np.abs(s - s_paper)[ok] <= (1e-12 * s_paper + conditioning)[ok])
    assert np.all(np.abs(z - z_paper)[ok] <= (1e-12 * z_paper + conditioning)[ok])


def test_mixed_area_values_by_hand() -> None:
    # c = −0.5, l₁ = l₂ = 0.1, φ = −0.1: f₁ = e^(0.1/−0.4) = e^−0.25, f₂ = e^(0.1/−0.1) = e^−1
    s = math.exp(-0.25) / (math.exp(-0.25) + math.exp(-1.0))
    assert zero_in(-0.1, -0.5) == pytest.approx(s, rel=1e-15)
    assert zero_out(-0.1, -0.5) == pytest.approx(1 - s, rel=1e-15)
    # with other rates: l₁ = 0.3, l₂ = 0.05 at φ = −0.4: f₁ = e^(0.3/−0.1), f₂ = e^(0.05/−0.4)
    s = math.exp(-3.0) / (math.exp(-3.0) + math.exp(-0.125))
    assert zero_in(-0.4, -0.5, l1=0.3, l2=0.05) == pytest.approx(s, rel=1e-14)
    assert zero_in([-1.0, -0.5, -0.25, 0.0], c=-0.5).tolist() == [0.0, 0.0, 0.5, 1.0]


@given(c=levels, l1=rates, l2=rates)
def test_equal_weights_exactly_on_the_equal_level(c: float, l1: float, l2: float) -> None:
    level = equal_level(c, l1, l2)
    assert level == l2 * c / (l1 + l2)
    assert Blending(l1, l2).equal_level(c) == level
    assert c < level < 0.0
    assert zero_in(level, c, l1, l2) == 0.5
    assert zero_out(level, c, l1, l2) == 0.5
    # S < Z below the level (closer to the repulsive boundary), S > Z above it
    below, above = level - 1e-6 * abs(c), level + 1e-6 * abs(c)
    assert zero_in(below, c, l1, l2) < 0.5 < zero_out(below, c, l1, l2)
    assert zero_in(above, c, l1, l2) > 0.5 > zero_out(above, c, l1, l2)


def test_equal_level_of_the_paper() -> None:
    assert equal_level(-0.72) == pytest.approx(-0.36, rel=1e-15)
    assert equal_level(-1.5, 0.1, 0.3) == pytest.approx(-1.125, rel=1e-15)
    assert zero_in(-0.36, -0.72) == pytest.approx(0.5, abs=1e-15)


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_monotone(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    phi = np.sort(data.draw(phi_arrays(c)))
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    assert np.all(np.diff(s) >= 0.0)
    assert np.all(np.diff(z) <= 0.0)


@pytest.mark.parametrize(("c", "l1", "l2"), [(-0.72, 0.1, 0.1), (-0.2, 0.1, 0.1), (-1.5, 0.05, 0.4)])
def test_monotone_on_a_dense_grid(c: float, l1: float, l2: float) -> None:
    phi = np.linspace(1.2 * c, -0.2 * c, 200_001)
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    assert np.all(np.diff(s) >= 0.0) and np.all(np.diff(z) <= 0.0)
    # strictly increasing where it is not flat numerically
    moving = (s[:-1] > 1e-12) & (s[1:] < 1 - 1e-12)
    assert moving.sum() > 1000 and np.all(np.diff(s)[moving] > 0.0)


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_finite_everywhere(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    phi = data.draw(phi_arrays(c))
    for values in (zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2), zero_in_derivative(phi, c, l1, l2)):
        assert values.shape == phi.shape
        assert np.all(np.isfinite(values))


@given(phi=any_phi, c=st.floats(-1e300, -1e-300), l1=st.floats(1e-300, 1e300), l2=st.floats(1e-300, 1e300))
def test_weights_finite_for_extreme_parameters(phi: float, c: float, l1: float, l2: float) -> None:
    # tiny |c| or huge rates make both terms of l₁/(c − φ) − l₂/φ overflow; S and Z stay in [0, 1]
    s, z = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2)
    assert 0.0 <= s <= 1.0 and 0.0 <= z <= 1.0 and s + z == 1.0


@pytest.mark.parametrize(
    ("c", "l1", "l2"), [(-1e-310, 0.1, 0.1), (-1e-10, 1e300, 1e300), (-2e-323, 0.1, 0.1)]
)
def test_weights_when_both_terms_overflow(c: float, l1: float, l2: float) -> None:
    phi = np.array([np.nextafter(c, 0.0), c / 2, np.nextafter(0.0, -1.0), -TINY])
    s = zero_in(phi, c, l1, l2)
    assert np.all(np.isfinite(s)) and np.all(np.diff(s) >= 0.0)
    assert zero_in(equal_level(c, l1, l2), c, l1, l2) in (0.0, 0.5, 1.0)  # the level may not be in (c, 0)


def test_shapes_and_nan() -> None:
    phi = np.full((3, 4), -0.3)
    for function in (zero_in, zero_out, zero_in_derivative):
        assert function(phi, -0.72).shape == (3, 4)
        assert function(-0.3, -0.72).shape == ()
        assert np.isnan(function(np.nan, -0.72))  # an undefined φ is not silently a weight


# -- the derivative ----------------------------------------------------------------------------------

moderate_levels = st.floats(-3.0, -0.05)
moderate_rates = st.floats(0.02, 1.0)


@given(c=moderate_levels, l1=moderate_rates, l2=moderate_rates, t=st.floats(0.02, 0.98))
def test_derivative_matches_finite_differences(c: float, l1: float, l2: float, t: float) -> None:
    phi = c * (1.0 - t)  # inside (c, 0)
    h = 1e-7 * abs(c)
    fd = (zero_in(phi + h, c, l1, l2) - zero_in(phi - h, c, l1, l2)) / (2 * h)
    fd_z = (zero_out(phi + h, c, l1, l2) - zero_out(phi - h, c, l1, l2)) / (2 * h)
    scale = 1.0 / abs(c)  # S goes from 0 to 1 over |c|
    exact = zero_in_derivative(phi, c, l1, l2)
    assert exact >= 0.0
    assert exact == pytest.approx(fd, rel=1e-5, abs=1e-7 * scale)
    assert -exact == pytest.approx(fd_z, rel=1e-5, abs=1e-7 * scale)  # dZ/dφ = −dS/dφ


@given(c=moderate_levels, l1=moderate_rates, l2=moderate_rates)
def test_derivative_is_the_paper_formula(c: float, l1: float, l2: float) -> None:
    # d/dφ f₁/(f₁ + f₂) = S Z (l₁/(c − φ)² + l₂/φ²)
    phi = np.linspace(c, 0.0, 101)[1:-1]
    s, z, _, _ = paper_weights(phi, c, l1, l2)
    expected = s * z * (l1 / (c - phi) ** 2 + l2 / phi**2)
    ok = np.isfinite(expected) & (s * z > 1e-290)
    assert_allclose(zero_in_derivative(phi, c, l1, l2)[ok], expected[ok], rtol=1e-11)


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_derivative_zero_outside_mixed_area(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    phi = data.draw(phi_arrays(c))
    ds = zero_in_derivative(phi, c, l1, l2)
    assert np.all(ds[(phi <= c) | (phi >= 0.0)] == 0.0)
    assert np.all(ds >= 0.0)


def test_derivative_vanishes_smoothly_at_the_boundaries() -> None:
    c = -0.72
    near = np.array([c * (1 - 1e-3), c * (1 - 1e-9), c * 1e-3, c * 1e-9])
    assert np.all(zero_in_derivative(near, c) < 1e-30)
    assert zero_in_derivative(equal_level(c), c) == pytest.approx(0.25 * (0.1 / 0.36**2 + 0.1 / 0.36**2))


# -- Blending ----------------------------------------------------------------------------------------


def test_blending_defaults_are_the_papers() -> None:
    blending = Blending()
    assert (blending.l1, blending.l2) == (0.1, 0.1)
    assert blending.equal_level(-0.72) == equal_level(-0.72, 0.1, 0.1)
    assert Blending(1, 2).l1 == 1.0 and isinstance(Blending(1, 2).l2, float)
    with pytest.raises(AttributeError):
        blending.l1 = 0.2  # type: ignore[misc]


@pytest.mark.parametrize("name", ["l1", "l2"])
@pytest.mark.parametrize(
    ("value", "rule"),
    [
        (0.0, "positive"),
        (-0.1, "positive"),
        (-1e-300, "positive"),
        (math.nan, "finite"),
        (math.inf, "finite"),
    ],
)
def test_blending_validation(name: str, value: float, rule: str) -> None:
    with pytest.raises(ParameterError, match=rule) as error:
        Blending(**{name: value})
    assert error.value.name == name
    assert str(error.value).startswith(f"{name}: must be")


@pytest.mark.parametrize("value", ["fast", None, True])
def test_blending_rejects_non_numbers(value: object) -> None:
    with pytest.raises(ParameterError, match="l1: must be"):
        Blending(l1=value)  # type: ignore[arg-type]


# -- the numba kernel ---------------------------------------------------------------------------------


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-15 * max(1.0, abs(b))


@given(c=levels, l1=rates, l2=rates, data=st.data())
def test_kernel_bump_matches_numpy(c: float, l1: float, l2: float, data: st.DataObject) -> None:
    phi = data.draw(phi_arrays(c))
    s, z, ds = zero_in(phi, c, l1, l2), zero_out(phi, c, l1, l2), zero_in_derivative(phi, c, l1, l2)
    for i, f in enumerate(phi):
        ks, kz, kds = bump(float(f), c, l1, l2)
        assert close(ks, s[i]) and close(kz, z[i]) and close(kds, ds[i]), (f, (ks, kz, kds))
        assert ks + kz == 1.0
        if f <= c or f >= 0.0:  # exactly flat
            assert (ks, kz, kds) == (s[i], z[i], 0.0)


@given(c=levels, l1=rates, l2=rates)
def test_kernel_bump_equal_level(c: float, l1: float, l2: float) -> None:
    s, z, ds = bump(equal_level(c, l1, l2), c, l1, l2)
    assert s == z == 0.5
    assert close(ds, float(zero_in_derivative(equal_level(c, l1, l2), c, l1, l2)))


@pytest.mark.parametrize(("c", "l1", "l2"), [(-1e-310, 0.1, 0.1), (-1e-10, 1e300, 1e300)])
def test_kernel_bump_when_both_terms_overflow(c: float, l1: float, l2: float) -> None:
    for f in (np.nextafter(c, 0.0), c / 2, np.nextafter(0.0, -1.0)):
        ks, kz, _ = bump(float(f), c, l1, l2)
        assert (ks, kz) == (float(zero_in(f, c, l1, l2)), float(zero_out(f, c, l1, l2)))
        assert ks + kz == 1.0


def test_kernel_bump_nan() -> None:
    assert all(math.isnan(v) for v in bump(math.nan, -0.72, 0.1, 0.1))

"""The generated numba kernels against the NumPy reference, and the kernel cache.

The compiled kernel and ``backend="numpy"`` agree to 1e-12 on Simulation I — on random points of every
region and on points within 1e-9 of every boundary — for the field and its Jacobian, normalized or not,
through the serial and the parallel loops. Numbers are kernel parameters: a scenario that differs only
in its numbers reuses the compiled module and compiles nothing.
"""

from __future__ import annotations

import math
import re
import sys
from functools import cache
from pathlib import Path

import numba
import numpy as np
import pytest
from helpers import newton_to_level, sim
from hypothesis import given
from hypothesis import strategies as st

from gvfield import CompositeField, Obstacle, Region
from gvfield.kernels import cache as kernel_cache
from gvfield.kernels.chunks import MIN_CHUNK
from gvfield.kernels.compiler import (
    FLAG_NONFINITE,
    FLAG_SINGULAR,
    kernel_source,
    shared_modules,
)
from gvfield.kernels.layout import obstacle_slots
from gvfield.kernels.parts import structure_hash
from gvfield.model.primitives import cassini, circle, ellipse
from gvfield.paper import simulation1

CENTRES = np.array([(0.0, -2.0), (2.0, 0.0), (-2.6, 0.0), (-1.4, 0.0), (0.0, 2.0)])
MINIMA = (-1.0, -1.0, -1.0, -1.0, -0.9)
SINGULAR = np.array([(0.0, 0.0), *CENTRES, (0.9, 2.0), (-0.9, 2.0)])
DISPATCHERS = ("field_loop", "jacobian_loop", "point_field", "point_jacobian")
#: Enough points for the loops to run on several threads (two chunks or more).
THREADED = 2 * MIN_CHUNK


@cache
def sample_points() -> np.ndarray:
    """Random points of Simulation I in [-4.5, 4.5]² and points within 1e-9 of every boundary."""
    rng = np.random.default_rng(2024)
    field = sim()
    chosen = [rng.uniform(-4.5, 4.5, size=(800, 2))]
    for i, obstacle in enumerate(field.obstacles):
        c, phi = obstacle.c, obstacle.reactive
        levels = [c * (1 + 1e-9), c * (1 - 1e-9), -1e-9, 1e-9, c * (1 + 1e-3), c * (1 - 1e-3), -1e-4, 1e-4]
        levels += [(c + MINIMA[i]) / 2, 0.75 * c, 0.5 * c, 0.25 * c, 0.3]
        for target in levels:
            theta = rng.uniform(0, 2 * np.pi, size=12)
            starts = CENTRES[i] + 0.8 * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
            points = newton_to_level(phi, starts, target)
            value = phi.value(points)
            # on the intended side of the boundary, to a small fraction of the 1e-9 offset
            assert np.all(np.abs(value - target) <= 1e-15), (i, target)
            chosen.append(points)
    points = np.concatenate(chosen)
    keep = np.min(np.linalg.norm(points[:, None] - SINGULAR[None], axis=-1), axis=-1) > 1e-3
    return points[keep]


def assert_jacobians_agree(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> None:
    """|a − b| ≤ tol · max(1, max |b|) per point: the entries of a Jacobian mix its largest ones, so an
    entry far smaller than the others carries their round-off (near a critical point J grows like 1/r)."""
    assert a.shape == b.shape
    scale = np.maximum(1.0, np.max(np.abs(b), axis=(-2, -1), initial=0.0))[..., None, None]
    assert np.all(np.abs(a - b) <= tol * scale), np.max(np.abs(a - b) / scale)


def assert_agree(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> None:
    """|a − b| ≤ tol · max(1, |b|), elementwise."""
    assert a.shape == b.shape
    if a.size == 0:
        return
    error = np.abs(a - b) / np.maximum(1.0, np.abs(b))
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert np.all(error <= tol), (worst, a[worst], b[worst])


def test_points_cover_every_region_and_boundary() -> None:
    field = sim()
    points = sample_points()
    regions = field.regions(points)
    for i, obstacle in enumerate(field.obstacles):
        assert np.any(regions.mask(Region.REPULSIVE, i)) and np.any(regions.mask(Region.MIXED, i))
        value = obstacle.reactive.value(points)
        c = obstacle.c
        assert np.any((value <= c) & (value > c * (1 + 2e-9)))  # just inside the repulsive boundary
        assert np.any((value > c) & (value < c * (1 - 2e-9)))  # just outside it
        assert np.any((value < 0) & (value > -2e-9)) and np.any((value >= 0) & (value < 2e-9))
    assert np.any(regions.kind == Region.OUTSIDE)
    assert len(points) < THREADED


@pytest.mark.parametrize("normalized", [True, False])
@pytest.mark.parametrize("threads", ["one", "several"])
def test_compiled_agrees_with_numpy(normalized: bool, threads: str) -> None:
    field = sim(normalized)
    points = sample_points()
    if threads == "several":
        points = np.concatenate([points] * math.ceil(THREADED / len(points) + 1))
        assert len(points) >= THREADED
    module = field.compiled.module
    assert_agree(field(points), field(points, backend="numpy"))
    assert_agree(field.jacobian(points), field.jacobian(points, backend="numpy"))
    values, jac = field.value_and_jacobian(points)
    reference_values, reference_jac = field.value_and_jacobian(points, backend="numpy")
    assert_agree(values, reference_values)
    assert_agree(jac, reference_jac)
    assert module.field_loop.signatures and module.jacobian_loop.signatures


@pytest.mark.parametrize("normalized", [True, False])
@given(xs=st.lists(st.tuples(st.floats(-4.5, 4.5), st.floats(-4.5, 4.5)), min_size=1, max_size=50))
def test_compiled_agrees_with_numpy_on_random_points(normalized: bool, xs: list) -> None:
    field = sim(normalized)
    points = np.array(xs)
    singular = field.singular(points)
    assert normalized or not singular.any()
    values = field(points, on_singular="nan")
    reference = field(points, backend="numpy", on_singular="nan")
    assert np.array_equal(np.isnan(values), np.isnan(reference))
    assert np.array_equal(np.isnan(values).any(axis=-1), singular)
    assert_agree(values[~singular], reference[~singular])
    # the Jacobian of χ̂ grows like 1/distance near a critical point: stay 1e-6 away from them
    near = np.min(np.linalg.norm(points[:, None] - SINGULAR[None], axis=-1), axis=-1) < 1e-6
    ok = ~singular & ~near
    assert_jacobians_agree(field.jacobian(points[ok]), field.jacobian(points[ok], backend="numpy"))


def test_the_results_do_not_depend_on_the_number_of_threads() -> None:
    # the loops run by chunks on several threads: bit for bit what one call of the loop on all points gives
    compiled = sim().compiled
    points = np.concatenate([sample_points()] * math.ceil(4 * THREADED / len(sample_points())))
    params = compiled.params
    by_chunks = compiled.field(points, 0.0), compiled.jacobian(points, 0.0)
    whole = [np.empty_like(points), np.empty(len(points), dtype=np.uint8)]
    compiled.module.field_loop(points, 0.0, params, *whole)
    jac = [np.empty_like(points), np.empty((len(points), 2, 2)), np.empty(len(points), dtype=np.uint8)]
    compiled.module.jacobian_loop(points, 0.0, params, *jac)
    for got, expected in zip([*by_chunks[0], *by_chunks[1]], [*whole, *jac], strict=True):
        np.testing.assert_array_equal(got, expected)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        np.testing.assert_array_equal(compiled.field(points, 0.0)[0], whole[0])
    finally:
        numba.set_num_threads(before)


def test_flags() -> None:
    compiled = sim().compiled
    points = np.ascontiguousarray([[1.0, 1.0], [0.0, 0.0], [0.9, 2.0]])
    _, flags = compiled.field(points, 0.0)
    assert flags.tolist() == [0, FLAG_SINGULAR, FLAG_SINGULAR]
    _, _, flags = compiled.jacobian(points, 0.0)
    assert flags.tolist() == [0, FLAG_SINGULAR, FLAG_SINGULAR]
    nan_path = CompositeField("sqrt(x) + y", [])
    _, flags = nan_path.compiled.field(np.ascontiguousarray([[-1.0, 0.0], [1.0, 0.0]]), 0.0)
    assert flags.tolist() == [FLAG_NONFINITE, 0]


@pytest.mark.parametrize("normalized", [True, False])
def test_moving_obstacle_agrees_with_numpy(normalized: bool) -> None:
    # φ₁(ξ − v t): the kernels read the time argument
    moving = Obstacle(ellipse((0.0, -2.0), (1.0, 0.5)).moving((0.4, 0.3)), c=-0.72)
    field = CompositeField(circle((0.0, 0.0), 2.0), [moving], normalized=normalized)
    points = np.random.default_rng(8).uniform(-3.0, 3.0, size=(400, 2))
    for t in (0.0, 0.7, 2.5):
        mask = field.singular(points, t)
        p = points[~mask]
        assert_agree(field(p, t), field(p, t, backend="numpy"))
        assert_agree(field.jacobian(p, t), field.jacobian(p, t, backend="numpy"))
        assert_agree(field.time_derivative(p, t), field.time_derivative(p, t, backend="numpy"))
    # the obstacle's centre moves: at t = 2.5 it is at (1, −1.25), in the repulsive area
    assert field.regions([1.0, -1.25], t=2.5).kind == Region.REPULSIVE
    assert field.regions([1.0, -1.25], t=0.0).kind == Region.OUTSIDE
    # the centre is a critical point of φ₁: the term ϖ of a moving obstacle divides by ‖∇φ₁‖² there, so
    # it is singular whether the field is normalized or not (a static obstacle's would be so only when
    # normalized)
    assert field.singular([1.0, -1.25], t=2.5)
    assert not field.singular([1.0, -1.25], t=0.0) and not field.singular([1.0, -1.0], t=2.5)


@pytest.mark.parametrize("normalized", [True, False])
def test_shapes_are_preserved(normalized: bool) -> None:
    field = sim(normalized)
    rng = np.random.default_rng(5)
    for shape in [(7,), (3, 4), (2, 3, 5), (1,), (0,)]:
        points = rng.uniform(0.5, 1.5, size=(*shape, 2))
        assert field(points).shape == (*shape, 2)
        assert field.jacobian(points).shape == (*shape, 2, 2)
        values, jac = field.value_and_jacobian(points)
        assert values.shape == (*shape, 2) and jac.shape == (*shape, 2, 2)
        assert field.singular(points).shape == shape
        if points.size:
            flat = field(points.reshape(-1, 2))
            assert np.array_equal(field(points).reshape(-1, 2), flat)
    big = rng.uniform(0.5, 1.5, size=(50, 50, 2))  # ≥ 2048 points: the parallel loop
    assert np.array_equal(field(big), field(big.reshape(-1, 2)).reshape(50, 50, 2))
    assert field([1.0, 1.0]).shape == (2,) and field.jacobian((1.0, 1.0)).shape == (2, 2)
    # non-contiguous and integer input
    assert np.array_equal(field(big[::2, ::3]), field(np.ascontiguousarray(big[::2, ::3])))
    assert np.array_equal(field([[1, 1]]), field([[1.0, 1.0]]))


# -- numbers are kernel parameters ----------------------------------------------------------------------


def shifted_simulation1() -> CompositeField:
    """Simulation I with other centres, axes, angles, levels, gains, directions and rates."""
    boundaries = [
        (ellipse((0.3, -2.2), (1.2, 0.4), angle=0.1), -0.5),
        (ellipse((2.5, 0.5), (0.9, 0.6), angle=-math.pi / 3), -0.6),
        (ellipse((-2.8, 0.3), (0.4, 1.1)), -0.3),
        (ellipse((-1.2, -0.2), (0.6, 0.8), angle=0.5), -0.25),
        (cassini((1.0, 2.2), (-0.7, 2.1), 1.1), -0.4),
    ]
    obstacles = [
        Obstacle(phi, c=c, k=0.5 + 0.3 * j, direction=(-1) ** j) for j, (phi, c) in enumerate(boundaries)
    ]
    return CompositeField(circle((0.2, -0.1), 2.3), obstacles, k=1.7, direction=-1, l1=0.07, l2=0.2)


def exercise(field: CompositeField) -> tuple[np.ndarray, np.ndarray]:
    """Every compiled entry point: the loops (on one thread and on several), field and Jacobian, and the
    one-point function."""
    small = np.random.default_rng(11).uniform(-4.0, 4.0, size=(200, 2))
    large = np.random.default_rng(12).uniform(-4.0, 4.0, size=(THREADED + 100, 2))
    values = field(small, on_singular="zero")
    field(large, on_singular="zero")
    jac = field.jacobian(small, on_singular="zero")
    field.jacobian(large, on_singular="zero")
    field.value_and_jacobian(small, on_singular="zero")
    field.at((1.0, -1.0))
    return values, jac


def test_numbers_are_kernel_parameters() -> None:
    first = sim()
    exercise(first)  # everything compiled (or loaded from the disk cache) for this structure
    module = first.compiled.module
    signatures = {name: len(getattr(module, name).signatures) for name in DISPATCHERS}
    info = kernel_cache.cache_info()

    second = shifted_simulation1()
    values, jac = exercise(second)

    assert second.compiled.module is module
    after = kernel_cache.cache_info()
    assert after["written"] == info["written"] and after["imported"] == info["imported"]
    assert after["reused"] > info["reused"]
    assert {name: len(getattr(module, name).signatures) for name in DISPATCHERS} == signatures
    # the same module computes the second scenario with its own numbers
    assert not np.array_equal(second.compiled.params, first.compiled.params)
    small = np.random.default_rng(11).uniform(-4.0, 4.0, size=(200, 2))
    assert_agree(values, second(small, backend="numpy", on_singular="zero"))
    assert_agree(jac, second.jacobian(small, backend="numpy", on_singular="zero"))
    assert not np.allclose(values, first(small, on_singular="zero"))


def test_kernel_source_has_no_numbers_of_the_scenario() -> None:
    source, layout = kernel_source(sim())
    assert kernel_source(shifted_simulation1())[0] == source
    assert layout.params[:4].tolist() == [0.1, 0.1, 1.0, 1.0]  # l1, l2, k_p, γ_p
    for number in ("0.72", "0.23", "2.6", "1.4", "0.9"):
        assert not re.search(rf"(?<![\d.]){re.escape(number)}(?!\d)", source), number
    offsets = layout.obstacle_offsets
    assert [layout.params[o] for o in offsets] == [o.c for o in sim().obstacles]


def test_a_different_structure_gives_a_different_module() -> None:
    base = sim()
    extra = Obstacle(ellipse((3.5, 3.5), (0.5, 0.3)), c=-0.5)
    more = CompositeField(base.path, (*base.obstacles, extra), k=base.k, l1=base.l1, l2=base.l2)
    assert more.compiled.module is not base.compiled.module
    assert sim(False).compiled.module is not base.compiled.module  # normalized is structure too
    other_kind = CompositeField(base.path, (*base.obstacles[:4], Obstacle(circle((0.0, 2.0), 1.0), c=-0.5)))
    assert other_kind.compiled.module is not base.compiled.module
    # the same structure in a new object reuses the module
    assert simulation1().compiled.module is base.compiled.module


# -- the cache on disk ----------------------------------------------------------------------------------


def test_kernel_files_are_in_the_cache_directory() -> None:
    field = sim()
    exercise(field)
    module = field.compiled.module
    path = Path(module.__file__)
    assert path.parent == kernel_cache.cache_dir() / "kernels"
    assert re.fullmatch(r"gvk_[0-9a-f]{16}\.py", path.name)
    assert path.read_text() == kernel_source(field)[0]
    # numba's machine-code cache sits beside it (unless NUMBA_CACHE_DIR moves it), one index per function
    machine_code = Path(module.field_loop._cache._cache_path)
    if not numba.config.CACHE_DIR:
        assert machine_code == path.parent / "__pycache__"
    cached = {p.name for p in machine_code.glob(f"{path.stem}.*.nbi")}
    for function in (
        "field_loop",
        "jacobian_loop",
        "point_field",
    ):
        assert any(f".{function}-" in name for name in cached), function
    assert any(machine_code.glob(f"{path.stem}.*.nbc"))
    # what the loops call is imported from shared modules, compiled (and cached) beside their own files
    library = sys.modules[module.bump.py_func.__module__]
    assert library is not module and Path(library.__file__).parent == path.parent
    assert any(machine_code.glob(f"{Path(library.__file__).stem}.bump-*.nbi"))


def test_cache_directory_setting(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("GVFIELD_CACHE_DIR", str(tmp_path / "mine"))
    assert kernel_cache.cache_dir() == tmp_path / "mine"
    monkeypatch.delenv("GVFIELD_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernel_cache.cache_dir() == tmp_path / "xdg" / "gvfield"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert kernel_cache.cache_dir() == Path.home() / ".cache" / "gvfield"


def test_a_new_cache_directory_gets_the_kernel_file(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    # kernel_cache._MODULES remembers the modules of this process: start with an empty memo and without the
    # generated modules in sys.modules (all restored after, so that other tests keep one copy of each)
    monkeypatch.setenv("GVFIELD_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(kernel_cache, "_MODULES", {})
    for generated in [key for key in sys.modules if key.startswith("gvfield_kernels.")]:
        monkeypatch.delitem(sys.modules, generated)
    source, _ = kernel_source(sim())
    name = f"gvfield_kernels.gvk_{structure_hash(source)}"
    monkeypatch.delitem(sys.modules, name, raising=False)
    before = kernel_cache.cache_info()

    # rendering the source wrote and imported the shared modules it imports from (nothing else)
    shared = {Path(m.__file__) for m in shared_modules(2, *obstacle_slots(sim())[:2])}
    assert set((tmp_path / "kernels").glob("gvk_*.py")) == shared

    field = simulation1()
    module = field.compiled.module
    files = set((tmp_path / "kernels").glob("gvk_*.py"))
    assert files == shared | {Path(module.__file__)}
    assert Path(module.__file__).read_text() == source
    after = kernel_cache.cache_info()
    assert (after["written"], after["imported"]) == (before["written"] + 1, before["imported"] + 1)

    # a second scenario of the same structure: no file written, nothing imported
    assert shifted_simulation1().compiled.module is module
    again = kernel_cache.cache_info()
    assert (again["written"], again["imported"]) == (after["written"], after["imported"])
    assert again["reused"] > after["reused"]
    assert set((tmp_path / "kernels").glob("gvk_*.py")) == files

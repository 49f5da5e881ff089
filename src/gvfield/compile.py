"""Fused numba kernels generated from the model, cached on disk.

For a composite field the generator writes one Python module: the kernel library
(:mod:`gvfield._kernel_lib`), the scalar functions of each distinct implicit-function structure
(:class:`~gvfield.codegen.KernelPart`), and per-point functions for the field and for the field with
its Jacobian, unrolled over the obstacles. Each obstacle first evaluates φᵢ alone and only computes its
gradient, Hessian and reactive field where φᵢ < 0, so the cost of a point reflects the obstacles whose
reactive area contains it (Remark "localobs"). Loops over points run in parallel (``numba.prange``).

All numbers (gains, c, l₁, l₂, centres, axes, ...) are read from one parameter vector at run time: the
module's source depends on the structure only. Its file name is the hash of its source, in
``$GVFIELD_CACHE_DIR`` (default ``~/.cache/gvfield``), and numba caches the machine code beside it, so
a second run — or a second scenario of the same structure — compiles nothing.

Layout of the parameter vector: ``[l1, l2, k_p, γ_p, path numbers..., then per obstacle
c_i, k_i, γ_i, its numbers...]``. Flags per point: bit 1 — a normalized field needed there vanishes
(singular point); bit 2 — a non-finite result; bit 4 — a non-finite input point.

Calls to straight-line functions are inlined into the point functions at the source level
(:mod:`gvfield._inline`), which gives LLVM one flat function to optimize.
"""

from __future__ import annotations

import importlib.util
import inspect
import os
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from . import _kernel_lib
from ._inline import inline_calls
from .codegen import KernelPart, structure_hash

__all__ = ["FLAG_BAD_INPUT", "FLAG_NONFINITE", "FLAG_SINGULAR", "CompiledField", "cache_dir", "cache_info"]

FLAG_SINGULAR = 1
FLAG_NONFINITE = 2
FLAG_BAD_INPUT = 4
#: Below this many points the serial loop is used (thread start-up would dominate).
PARALLEL_THRESHOLD = 2048

_MODULES: dict[str, ModuleType] = {}
_STATS = {"written": 0, "imported": 0, "reused": 0}
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Where generated kernel modules (and numba's cache of them) live."""
    root = os.environ.get("GVFIELD_CACHE_DIR")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "gvfield"


def cache_info() -> dict[str, int]:
    """Counts since start-up: kernel files ``written``, modules ``imported``, in-process ``reused``."""
    return dict(_STATS)


def _library_source() -> str:
    text = inspect.getsource(_kernel_lib)
    return text[text.index("# --- kernel library ---") :]


def _load(source: str) -> ModuleType:
    """Import the module with this source (writing it to the cache the first time)."""
    key = structure_hash(source)
    with _LOCK:
        if key in _MODULES:
            _STATS["reused"] += 1
            return _MODULES[key]
        directory = cache_dir() / "kernels"
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"gvk_{key}.py"
        if not path.exists() or path.read_text() != source:
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(source)
            tmp.replace(path)
            _STATS["written"] += 1
        name = f"gvfield_kernels.gvk_{key}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        _STATS["imported"] += 1
        _MODULES[key] = module
        return module


@dataclass(frozen=True)
class _Layout:
    """Where each implicit function's numbers and each gain sit in the parameter vector."""

    params: np.ndarray
    path_offset: int
    obstacle_offsets: tuple[int, ...]  # offset of c_i; k_i, γ_i follow, then the numbers


def _layout(field: Any, parts: list[KernelPart]) -> _Layout:
    values = [field.l1, field.l2, field.k, float(field.direction)]
    path_offset = len(values)
    values.extend(parts[0].params)
    offsets = []
    for obstacle, part in zip(field.obstacles, parts[1:], strict=True):
        offsets.append(len(values))
        values.extend([obstacle.c, obstacle.k, float(obstacle.direction)])
        values.extend(part.params)
    return _Layout(np.array(values, dtype=float), path_offset, tuple(offsets))


def _obstacle_block(part: KernelPart, offset: int, normalized: bool, jacobian: bool) -> list[str]:
    """Lines (indented by 4) adding obstacle i's contribution where φᵢ < 0."""
    n, c, k, g, o = part.name, f"p[{offset}]", f"p[{offset + 1}]", f"p[{offset + 2}]", offset + 3
    # `not f >= 0.0` also lets a NaN φᵢ (a formula outside its domain) through, to be flagged non-finite
    lines = [f"f = {n}_v(x0, x1, t, p, {o})", "if not f >= 0.0:", f"    s, z, ds = bump(f, {c}, l1, l2)"]
    if jacobian:
        lines.append(f"    f, g0, g1, h00, h01, h11 = {n}_h(x0, x1, t, p, {o})")
        lines.append(f"    v0, v1, j00, j01, j10, j11 = guiding_jac2(f, g0, g1, h00, h01, h11, {k}, {g})")
        if normalized:
            lines.append("    v0, v1, j00, j01, j10, j11, nrm = normalize_jac2(v0, v1, j00, j01, j10, j11)")
        lines += [
            "    a00 += z * j00 - v0 * ds * g0",
            "    a01 += z * j01 - v0 * ds * g1",
            "    a10 += z * j10 - v1 * ds * g0",
            "    a11 += z * j11 - v1 * ds * g1",
            "    gp0 = gp0 * s + ps * ds * g0",
            "    gp1 = gp1 * s + ps * ds * g1",
        ]
    else:
        lines.append(f"    f, g0, g1 = {n}_g(x0, x1, t, p, {o})")
        lines.append(f"    v0, v1 = guiding2(f, g0, g1, {k}, {g})")
        if normalized:
            lines.append("    v0, v1, nrm = normalize2(v0, v1)")
    if normalized:
        lines += ["    if nrm == 0.0:", f"        flag |= {FLAG_SINGULAR}"]
    lines += ["    r0 += z * v0", "    r1 += z * v1", "    ps *= s"]
    return lines


def _path_block(part: KernelPart, offset: int, normalized: bool, jacobian: bool) -> list[str]:
    """Lines adding the path-following term where ∏Sᵢ > 0."""
    n, o = part.name, offset
    lines = ["if ps > 0.0:"]
    if jacobian:
        lines.append(f"    f, g0, g1, h00, h01, h11 = {n}_h(x0, x1, t, p, {o})")
        lines.append("    v0, v1, j00, j01, j10, j11 = guiding_jac2(f, g0, g1, h00, h01, h11, kp, gam)")
        if normalized:
            lines.append("    v0, v1, j00, j01, j10, j11, nrm = normalize_jac2(v0, v1, j00, j01, j10, j11)")
        lines += [
            "    a00 += ps * j00 + v0 * gp0",
            "    a01 += ps * j01 + v0 * gp1",
            "    a10 += ps * j10 + v1 * gp0",
            "    a11 += ps * j11 + v1 * gp1",
        ]
    else:
        lines.append(f"    f, g0, g1 = {n}_g(x0, x1, t, p, {o})")
        lines.append("    v0, v1 = guiding2(f, g0, g1, kp, gam)")
        if normalized:
            lines.append("    v0, v1, nrm = normalize2(v0, v1)")
    if normalized:
        lines += ["    if nrm == 0.0:", f"        flag |= {FLAG_SINGULAR}"]
    lines += ["    r0 += ps * v0", "    r1 += ps * v1"]
    return lines


_OUTPUTS = {False: ("r0", "r1"), True: ("r0", "r1", "a00", "a01", "a10", "a11")}


def _point_body(parts: list[KernelPart], layout: _Layout, normalized: bool, jacobian: bool) -> list[str]:
    """Lines computing the outputs (χ_c, and J_c row-major) and ``flag`` from ``x0, x1, t, p``."""
    outputs = _OUTPUTS[jacobian]
    head = ["l1 = p[0]", "l2 = p[1]", "kp = p[2]", "gam = p[3]", "ps = 1.0", "flag = 0"]
    head += [f"{v} = 0.0" for v in outputs] + (["gp0 = 0.0", "gp1 = 0.0"] if jacobian else [])
    body = list(head)
    for part, offset in zip(parts[1:], layout.obstacle_offsets, strict=True):
        body += _obstacle_block(part, offset, normalized, jacobian)
    body += _path_block(parts[0], layout.path_offset, normalized, jacobian)
    body += [f"if {_not_finite(outputs)}:", f"    flag |= {FLAG_NONFINITE}"]
    guard = f"if {_not_finite(('x0', 'x1'))}:"
    bad = [f"    {v} = 0.0" for v in outputs] + [f"    flag = {FLAG_BAD_INPUT}"]
    return [guard, *bad, "else:", *(f"    {line}" for line in body)]


def _not_finite(names: tuple[str, ...]) -> str:
    """A test true iff one of ``names`` is NaN or ±∞: Σ (v − v) is 0 for finite v, NaN otherwise.

    One comparison instead of one ``isfinite`` per value (no fast-math, so v − v is not folded).
    """
    return "(" + " + ".join(f"({v} - {v})" for v in names) + ") != 0.0"


def _indent(lines: list[str], depth: int) -> str:
    return "".join(" " * (4 * depth) + line + "\n" for line in lines)


def _point_function(name: str, body: list[str], jacobian: bool) -> str:
    """``name(x0, x1, t, p) -> (outputs..., flag)``: one point (for controllers)."""
    result = ", ".join(_OUTPUTS[jacobian])
    return f"@_jit\ndef {name}(x0, x1, t, p):\n" + _indent([*body, f"return {result}, flag"], 1)


def _loop_function(name: str, body: list[str], jacobian: bool) -> str:
    """``name(P, t, p, out[, jac], flags)``: the point body inlined in a (p)range loop over points."""
    stores = ["out[i, 0] = r0", "out[i, 1] = r1", "flags[i] = flag"]
    if jacobian:
        stores += [f"jac[i, {a}, {b}] = a{a}{b}" for a in range(2) for b in range(2)]
    args = "P, t, p, out, jac, flags" if jacobian else "P, t, p, out, flags"
    loop = ["for i in numba.prange(P.shape[0]):", "    x0 = P[i, 0]", "    x1 = P[i, 1]"]
    loop += [f"    {line}" for line in [*body, *stores]]
    return f"def {name}({args}):\n" + _indent(loop, 1)


# The serial and the parallel loops are distinct functions: numba's cache keys a function by its name,
# signature and bytecode but not by its options, so one function jitted twice (parallel and not) would
# load one machine code for both.
_JIT_LOOPS = """
_options = dict(cache=True, error_model="numpy", nogil=True)
field_parallel = numba.njit(parallel=True, **_options)(_field_loop_parallel)
field_serial = numba.njit(**_options)(_field_loop_serial)
jacobian_parallel = numba.njit(parallel=True, **_options)(_jacobian_loop_parallel)
jacobian_serial = numba.njit(**_options)(_jacobian_loop_serial)
"""


def _evaluation_functions(parts: list[KernelPart], layout: _Layout, normalized: bool) -> list[str]:
    """The point functions and the loops.

    The field loops carry the point body inline (a call per point costs ~15% of the throughput); the
    Jacobian loops call ``point_jacobian``, which keeps their compile time low.
    """
    pieces = []
    for jacobian, name in ((False, "field"), (True, "jacobian")):
        body = _point_body(parts, layout, normalized, jacobian)
        pieces.append(_point_function(f"point_{name}", body, jacobian))
        if jacobian:
            body = [f"{', '.join(_OUTPUTS[True])}, flag = point_jacobian(x0, x1, t, p)"]
        pieces += [_loop_function(f"_{name}_loop_{kind}", body, jacobian) for kind in ("serial", "parallel")]
    return [*pieces, _JIT_LOOPS]


def kernel_source(field: Any) -> tuple[str, _Layout]:
    """The kernel module's source for a composite field (structure only) and its parameter layout."""
    if field.path.dim != 2:
        raise NotImplementedError("compiled kernels are generated for 2D fields")
    parts = [field.path.kernel_part()] + [o.reactive.kernel_part() for o in field.obstacles]
    layout = _layout(field, parts)
    distinct = {part.name: part.source for part in parts}
    pieces = [
        "# Generated by gvfield.compile: do not edit. The file name is the hash of this text.",
        _library_source(),
        *distinct.values(),
        *_evaluation_functions(parts, layout, field.normalized),
    ]
    inline_into = {
        f"{prefix}{kind}" for prefix in ("_field_loop_", "_jacobian_loop_") for kind in ("serial", "parallel")
    }
    inline_into |= {"point_field", "point_jacobian"}
    return inline_calls("\n\n".join(pieces), inline_into), layout


class CompiledField:
    """The compiled evaluation of one composite field: a kernel module and a parameter vector.

    Parameters
    ----------
    field
        A :class:`~gvfield.composite.CompositeField` (its structure selects the module, its numbers
        fill the parameter vector).
    """

    def __init__(self, field: Any) -> None:
        source, layout = kernel_source(field)
        self.module = _load(source)
        self.params = layout.params
        self.point_field = self.module.point_field
        self.point_jacobian = self.module.point_jacobian

    def field(self, points: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """χ_c at points ``(N, 2)`` (C-contiguous float64): returns ``(values (N, 2), flags (N,))``."""
        out = np.empty_like(points)
        flags = np.empty(points.shape[0], dtype=np.uint8)
        loop = self.module.field_parallel if len(points) >= PARALLEL_THRESHOLD else self.module.field_serial
        loop(points, float(t), self.params, out, flags)
        return out, flags

    def jacobian(self, points: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """χ_c and ∂χ_c/∂ξ at points ``(N, 2)``: returns ``(values, jacobians (N, 2, 2), flags)``."""
        n = points.shape[0]
        out, jac = np.empty_like(points), np.empty((n, 2, 2))
        flags = np.empty(n, dtype=np.uint8)
        big = n >= PARALLEL_THRESHOLD
        loop = self.module.jacobian_parallel if big else self.module.jacobian_serial
        loop(points, float(t), self.params, out, jac, flags)
        return out, jac, flags

"""Fused numba kernels generated from the model, cached on disk.

For a composite field the generator writes one Python module: the kernel library
(:mod:`gvfield._kernel_lib`), the scalar functions of each distinct implicit-function structure
(:class:`~gvfield.codegen.KernelPart`), and per-point functions for the field, for the field with its
Jacobian, and for the field with its Jacobian and its time derivative ∂χ_c/∂t, unrolled over the
obstacles. A moving obstacle (φᵢ depends on t) is a different structure from a static one: its block
adds ϖᵢ = (−∂φᵢ/∂t + ρᵢ − lᵢφᵢ)∇φᵢ/‖∇φᵢ‖² (Remark "Moving obstacles") and flags ∇φᵢ = 0 as singular;
an error term ρᵢ brings its own kernel part. Each obstacle first evaluates φᵢ alone and only computes its
gradient, Hessian and reactive field where φᵢ < 0, so the cost of a point reflects the obstacles whose
reactive area contains it (Remark "localobs"). Loops over points run in parallel (``numba.prange``).

All numbers (gains, c, l₁, l₂, centres, axes, ...) are read from one parameter vector at run time: the
module's source depends on the structure only. Its file name is the hash of its source, in
``$GVFIELD_CACHE_DIR`` (default ``~/.cache/gvfield``), and numba caches the machine code beside it, so
a second run — or a second scenario of the same structure — compiles nothing.

Layout of the parameter vector: ``[l1, l2, k_p, γ_p, path numbers..., then per obstacle
c_i, k_i, γ_i, (l_i if it moves), its numbers..., (the numbers of ρ_i)]``. Flags per point: bit 1 — a
singular point (a normalized field needed there vanishes, or ∇φᵢ = 0 in the reactive area of a moving
obstacle, where ϖᵢ is undefined); bit 2 — a non-finite result; bit 4 — a non-finite input point.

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
from .errors import ParameterError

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
    obstacle_offsets: tuple[int, ...]  # offset of c_i; k_i, γ_i (and l_i if moving) follow, then the numbers
    error_offsets: tuple[int | None, ...] = ()  # offset of the numbers of ρ_i (None: no error term)


@dataclass(frozen=True)
class _Slot:
    """One obstacle in the generated code: its parts, whether it moves, where its numbers are."""

    part: KernelPart
    offset: int
    moving: bool
    error: KernelPart | None
    error_offset: int | None


def _layout(field: Any, parts: list[KernelPart], errors: list[KernelPart | None]) -> _Layout:
    values = [field.l1, field.l2, field.k, float(field.direction)]
    path_offset = len(values)
    values.extend(parts[0].params)
    offsets, error_offsets = [], []
    for obstacle, part, error in zip(field.obstacles, parts[1:], errors, strict=True):
        offsets.append(len(values))
        values.extend([obstacle.c, obstacle.k, float(obstacle.direction)])
        if obstacle.moving:
            values.append(obstacle.l)
        values.extend(part.params)
        error_offsets.append(None if error is None else len(values))
        if error is not None:
            values.extend(error.params)
    return _Layout(np.array(values, dtype=float), path_offset, tuple(offsets), tuple(error_offsets))


_MODES = ("field", "jacobian", "derivatives")


def _moving_lines(slot: _Slot, mode: str) -> list[str]:
    """Lines adding ϖ (and its derivatives) to the raw reactive field v (j, e) of a moving obstacle."""
    n, o, lr = slot.part.name, slot.offset + 4, f"p[{slot.offset + 3}]"
    k, g = f"p[{slot.offset + 1}]", f"p[{slot.offset + 2}]"
    jac, dt = mode != "field", mode == "derivatives"
    lines = [f"ft, fb0, fb1 = {n}_t(x0, x1, t, p, {o})", f"w = -ft - {lr} * f"]
    rho = None if slot.error is None else (slot.error.name, slot.error_offset)
    if rho is not None:
        name, offset = rho
        lines.append(
            f"e, eg0, eg1 = {name}_g(x0, x1, t, p, {offset})"
            if jac
            else f"e = {name}_v(x0, x1, t, p, {offset})"
        )
        lines.append("w = w + e")
    if jac:
        lines += [f"wg0 = -fb0 - {lr} * g0", f"wg1 = -fb1 - {lr} * g1"]
        if rho is not None:
            lines += ["wg0 = wg0 + eg0", "wg1 = wg1 + eg1"]
        lines.append("w0, w1, m00, m01, m10, m11, q = varpi_jac2(g0, g1, h00, h01, h11, w, wg0, wg1)")
        lines += [f"j{a}{b} = j{a}{b} + m{a}{b}" for a in range(2) for b in range(2)]
    else:
        lines.append("w0, w1, q = varpi2(g0, g1, w)")
    if dt:
        lines += [f"ftt = {n}_tt(x0, x1, t, p, {o})", f"wt = -ftt - {lr} * ft"]
        if rho is not None:
            lines += [f"et, etg0, etg1 = {name}_t(x0, x1, t, p, {offset})", "wt = wt + et"]
        lines.append(f"e0, e1 = guiding_dt2(f, g0, g1, ft, fb0, fb1, {k}, {g})")
        lines += ["y0, y1 = varpi_dt2(g0, g1, w, wt, fb0, fb1)", "e0 = e0 + y0", "e1 = e1 + y1"]
    lines += ["v0 = v0 + w0", "v1 = v1 + w1", "if q == 0.0:", f"    flag |= {FLAG_SINGULAR}"]
    return lines


def _obstacle_block(slot: _Slot, normalized: bool, mode: str) -> list[str]:
    """Lines (indented by 4) adding obstacle i's contribution where φᵢ < 0."""
    offset = slot.offset
    n, c, k, g = slot.part.name, f"p[{offset}]", f"p[{offset + 1}]", f"p[{offset + 2}]"
    o = offset + (4 if slot.moving else 3)
    jac, dt = mode != "field", mode == "derivatives"
    # `not f >= 0.0` also lets a NaN φᵢ (a formula outside its domain) through, to be flagged non-finite
    lines = [f"f = {n}_v(x0, x1, t, p, {o})", "if not f >= 0.0:", f"    s, z, ds = bump(f, {c}, l1, l2)"]
    body = []
    if jac:
        body.append(f"f, g0, g1, h00, h01, h11 = {n}_h(x0, x1, t, p, {o})")
        body.append(f"v0, v1, j00, j01, j10, j11 = guiding_jac2(f, g0, g1, h00, h01, h11, {k}, {g})")
    else:
        body.append(f"f, g0, g1 = {n}_g(x0, x1, t, p, {o})")
        body.append(f"v0, v1 = guiding2(f, g0, g1, {k}, {g})")
    if slot.moving:
        body += _moving_lines(slot, mode)
    if normalized:
        if jac:
            body.append("v0, v1, j00, j01, j10, j11, nrm = normalize_jac2(v0, v1, j00, j01, j10, j11)")
        else:
            body.append("v0, v1, nrm = normalize2(v0, v1)")
        if dt and slot.moving:
            body.append("e0, e1 = normalize_dt2(v0, v1, nrm, e0, e1)")
        body += ["if nrm == 0.0:", f"    flag |= {FLAG_SINGULAR}"]
    body += ["r0 += z * v0", "r1 += z * v1"]
    if jac:
        body += [
            "a00 += z * j00 - v0 * ds * g0",
            "a01 += z * j01 - v0 * ds * g1",
            "a10 += z * j10 - v1 * ds * g0",
            "a11 += z * j11 - v1 * ds * g1",
        ]
    if dt and slot.moving:
        # ∂Zᵢ/∂t = −Sᵢ′ ∂φᵢ/∂t; ∂∏S/∂t by the product rule, as ∇∏S
        body += ["d0 += z * e0 - v0 * ds * ft", "d1 += z * e1 - v1 * ds * ft", "pt = pt * s + ps * ds * ft"]
    elif dt:
        body.append("pt = pt * s")
    if jac:
        body += ["gp0 = gp0 * s + ps * ds * g0", "gp1 = gp1 * s + ps * ds * g1"]
    body.append("ps *= s")
    return lines + [f"    {line}" for line in body]


def _path_block(part: KernelPart, offset: int, normalized: bool, mode: str) -> list[str]:
    """Lines adding the path-following term where ∏Sᵢ > 0."""
    n, o = part.name, offset
    lines = ["if ps > 0.0:"]
    if mode != "field":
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
        if mode == "derivatives":  # the path is static: only ∂∏S/∂t contributes
            lines += ["    d0 += v0 * pt", "    d1 += v1 * pt"]
    else:
        lines.append(f"    f, g0, g1 = {n}_g(x0, x1, t, p, {o})")
        lines.append("    v0, v1 = guiding2(f, g0, g1, kp, gam)")
        if normalized:
            lines.append("    v0, v1, nrm = normalize2(v0, v1)")
    if normalized:
        lines += ["    if nrm == 0.0:", f"        flag |= {FLAG_SINGULAR}"]
    lines += ["    r0 += ps * v0", "    r1 += ps * v1"]
    return lines


_JACOBIAN = ("a00", "a01", "a10", "a11")
_OUTPUTS = {
    "field": ("r0", "r1"),
    "jacobian": ("r0", "r1", *_JACOBIAN),
    "derivatives": ("r0", "r1", *_JACOBIAN, "d0", "d1"),
}


def _point_body(
    path: KernelPart, slots: list[_Slot], layout: _Layout, normalized: bool, mode: str
) -> list[str]:
    """Lines computing the outputs (χ_c, J_c row-major, ∂χ_c/∂t) and ``flag`` from ``x0, x1, t, p``."""
    outputs = _OUTPUTS[mode]
    head = ["l1 = p[0]", "l2 = p[1]", "kp = p[2]", "gam = p[3]", "ps = 1.0", "flag = 0"]
    head += [f"{v} = 0.0" for v in outputs] + (["gp0 = 0.0", "gp1 = 0.0"] if mode != "field" else [])
    head += ["pt = 0.0"] if mode == "derivatives" else []
    body = list(head)
    for slot in slots:
        body += _obstacle_block(slot, normalized, mode)
    body += _path_block(path, layout.path_offset, normalized, mode)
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


def _point_function(name: str, body: list[str], mode: str) -> str:
    """``name(x0, x1, t, p) -> (outputs..., flag)``: one point (for controllers)."""
    result = ", ".join(_OUTPUTS[mode])
    return f"@_jit\ndef {name}(x0, x1, t, p):\n" + _indent([*body, f"return {result}, flag"], 1)


_ARRAYS = {"field": "out, flags", "jacobian": "out, jac, flags", "derivatives": "out, jac, dt, flags"}


def _loop_function(name: str, body: list[str], mode: str) -> str:
    """``name(P, t, p, out[, jac[, dt]], flags)``: the point body in a (p)range loop over points."""
    stores = ["out[i, 0] = r0", "out[i, 1] = r1", "flags[i] = flag"]
    if mode != "field":
        stores += [f"jac[i, {a}, {b}] = a{a}{b}" for a in range(2) for b in range(2)]
    if mode == "derivatives":
        stores += ["dt[i, 0] = d0", "dt[i, 1] = d1"]
    loop = ["for i in numba.prange(P.shape[0]):", "    x0 = P[i, 0]", "    x1 = P[i, 1]"]
    loop += [f"    {line}" for line in [*body, *stores]]
    return f"def {name}(P, t, p, {_ARRAYS[mode]}):\n" + _indent(loop, 1)


# The serial and the parallel loops are distinct functions: numba's cache keys a function by its name,
# signature and bytecode but not by its options, so one function jitted twice (parallel and not) would
# load one machine code for both.
_JIT_LOOPS = """
_options = dict(cache=True, error_model="numpy", nogil=True)
field_parallel = numba.njit(parallel=True, **_options)(_field_loop_parallel)
field_serial = numba.njit(**_options)(_field_loop_serial)
jacobian_parallel = numba.njit(parallel=True, **_options)(_jacobian_loop_parallel)
jacobian_serial = numba.njit(**_options)(_jacobian_loop_serial)
derivatives_parallel = numba.njit(parallel=True, **_options)(_derivatives_loop_parallel)
derivatives_serial = numba.njit(**_options)(_derivatives_loop_serial)
"""


def _evaluation_functions(
    path: KernelPart, slots: list[_Slot], layout: _Layout, normalized: bool
) -> list[str]:
    """The point functions and the loops.

    The field loops carry the point body inline (a call per point costs ~15% of the throughput); the
    Jacobian and derivative loops call ``point_jacobian`` and ``point_derivatives``, which keeps their
    compile time low.
    """
    pieces = []
    for mode in _MODES:
        body = _point_body(path, slots, layout, normalized, mode)
        pieces.append(_point_function(f"point_{mode}", body, mode))
        if mode != "field":
            body = [f"{', '.join(_OUTPUTS[mode])}, flag = point_{mode}(x0, x1, t, p)"]
        pieces += [_loop_function(f"_{mode}_loop_{kind}", body, mode) for kind in ("serial", "parallel")]
    return [*pieces, _JIT_LOOPS]


def _slots(field: Any) -> tuple[KernelPart, list[_Slot], _Layout]:
    path = field.path.kernel_part()
    parts = [o.reactive.kernel_part() for o in field.obstacles]
    errors = [None if o.dt_error is None else o.dt_error.kernel_part() for o in field.obstacles]
    for i, (obstacle, part) in enumerate(zip(field.obstacles, parts, strict=True)):
        if obstacle.moving and f"def {part.name}_tt(" not in part.source:
            raise ParameterError(
                f"obstacles[{i}].reactive",
                f"a function whose kernel part defines {part.name}_tt (∂²φ/∂t², needed for a time-varying φ)",
                part.name,
            )
    layout = _layout(field, [path, *parts], errors)
    slots = [
        _Slot(part, offset, obstacle.moving, error, error_offset)
        for obstacle, part, error, offset, error_offset in zip(
            field.obstacles, parts, errors, layout.obstacle_offsets, layout.error_offsets, strict=True
        )
    ]
    return path, slots, layout


def kernel_source(field: Any) -> tuple[str, _Layout]:
    """The kernel module's source for a composite field (structure only) and its parameter layout."""
    if field.path.dim != 2:
        raise NotImplementedError("compiled kernels are generated for 2D fields")
    path, slots, layout = _slots(field)
    distinct = {path.name: path.source}
    for slot in slots:
        distinct[slot.part.name] = slot.part.source
        if slot.error is not None:
            distinct[slot.error.name] = slot.error.source
    pieces = [
        "# Generated by gvfield.compile: do not edit. The file name is the hash of this text.",
        _library_source(),
        *distinct.values(),
        *_evaluation_functions(path, slots, layout, field.normalized),
    ]
    inline_into = {f"_{mode}_loop_{kind}" for mode in _MODES for kind in ("serial", "parallel")}
    inline_into |= {f"point_{mode}" for mode in _MODES}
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
        self.point_derivatives = self.module.point_derivatives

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

    def derivatives(self, points: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
        """χ_c, ∂χ_c/∂ξ and ∂χ_c/∂t at points ``(N, 2)``: ``(values, jacobians, time derivatives, flags)``."""
        n = points.shape[0]
        out, jac, dt = np.empty_like(points), np.empty((n, 2, 2)), np.empty_like(points)
        flags = np.empty(n, dtype=np.uint8)
        big = n >= PARALLEL_THRESHOLD
        loop = self.module.derivatives_parallel if big else self.module.derivatives_serial
        loop(points, float(t), self.params, out, jac, dt, flags)
        return out, jac, dt, flags

"""The structure's scalar functions of the batch loops: a small generated module per composite field.

The batch loops (:mod:`gvfield.batch.loops`) are compiled once for every structure of a dimension and take
the structure's functions as first-class function arguments (:mod:`gvfield.batch.functions`). Besides the
field's ``point_field`` / ``point_derivatives`` (its kernel module's, or a baseline's), they need, per
structure, the functions this module generates: ``path_residual`` (the path error), ``obstacle_values``
(every φᵢ) and ``path_tangent`` (the first-order distance to the path and its unit tangent τ̂), which call
the shared kernel parts of the structure (:mod:`gvfield.kernels.shared`) with the offsets of their numbers
in one parameter vector ``q``. A switching field's module adds ``perturbed`` and ``perturbed_derivatives``
(:mod:`gvfield.batch.switching`). The module depends on the structure only, so every scenario of a
structure, and a baseline wrapping it, share it.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np

from ..kernels.cache import load_module
from ..kernels.compiler import shared_modules
from ..kernels.layout import obstacle_slots
from ..kernels.shared import module_source
from ..kernels.source import joined, numbered
from ..model.composite import CompositeField

__all__ = ["norm_source", "structure_modules", "value_functions", "values_module", "values_module_source"]


def norm_source(names: list[str]) -> str:
    """``math.sqrt(a * a + b * b + …)``."""
    return "math.sqrt(" + " + ".join(f"{v} * {v}" for v in names) + ")"


def value_functions(field: CompositeField) -> tuple[str, np.ndarray]:
    """Generated ``path_residual(x0, …, t, q)`` → ‖(φ₁, …, φₙ₋₁)‖ (|φ| in ℝ²),
    ``obstacle_values(x0, …, t, q, out)`` → φᵢ, ``path_tangent`` and ``step_values`` (the three in one
    call), and their parameter vector q."""
    surfaces = [s.kernel_part() for s in field.path_field.surfaces]
    parts = surfaces + [o.reactive.kernel_part() for o in field.obstacles]
    offsets = np.cumsum([0] + [len(part.params) for part in parts])
    x, m = joined(numbered("x", field.dim)), len(surfaces)
    calls = [f"{part.name}_v({x}, t, q, {offsets[k]})" for k, part in enumerate(parts)]
    lines = ["@_jit", f"def path_residual({x}, t, q):"]
    if m == 1:
        lines.append(f"    return abs({calls[0]})")
    else:
        lines += [f"    e{k} = {call}" for k, call in enumerate(calls[:m])]
        lines.append(f"    return {norm_source(numbered('e', m))}")
    lines += ["", "", "@_jit", f"def obstacle_values({x}, t, q, out):"]
    lines += [f"    out[{j}] = {call}" for j, call in enumerate(calls[m:])]
    lines += [
        "    return 0",
        "",
        "",
        *_tangent_lines(field, surfaces, offsets),
        "",
        "",
        *_step_lines(field.dim),
    ]
    q = np.concatenate([part.params for part in parts]) if parts else np.zeros(0)
    return "\n".join(lines) + "\n", q.astype(float)


def _step_lines(n: int) -> list[str]:
    """``step_values(x0, …, t, q, gam, out)`` → (the path error, the first-order distance, τ̂), φᵢ into
    ``out``: what the loops need after a step, in one call; the tangent only outside every obstacle (else
    ∞ and zeros, which the loops do not use there)."""
    x, u = joined(numbered("x", n)), joined(numbered("u", n))
    return [
        "@_jit",
        f"def step_values({x}, t, q, gam, out):",
        f"    obstacle_values({x}, t, q, out)",
        f"    error = path_residual({x}, t, q)",
        "    for j in range(out.shape[0]):",
        "        if out[j] < 0.0:",
        f"            return error, np.inf, {joined(['0.0'] * n)}",
        f"    dist, {u} = path_tangent({x}, t, q, gam)",
        f"    return error, dist, {u}",
    ]


def _tangent_lines(field: CompositeField, surfaces: list, offsets: np.ndarray) -> list[str]:
    """``path_tangent(x0, …, t, q, gam)`` → (the first-order distance to the path, τ̂): τ = γ⊗(∇φ₁, …)
    through the kernel module's ``gvf_{n}_{m}`` with zero gains; the distance |φ|/‖∇φ‖ for one surface,
    ‖(φᵢ/‖∇φᵢ‖)ᵢ‖ for several (exact where the gradients are orthogonal), ∞ where a gradient vanishes."""
    n, m = field.dim, len(surfaces)
    x, u = joined(numbered("x", n)), numbered("u", n)
    lines = ["@_jit", f"def path_tangent({x}, t, q, gam):", "    far = 0.0"]
    for k, part in enumerate(surfaces):
        g = numbered(f"g{k}_", n)
        lines.append(f"    f{k}, {joined(g)} = {part.name}_g({x}, t, q, {offsets[k]})")
        lines.append(f"    n{k} = {norm_source(g)}")
        lines.append(f"    far += (f{k} / n{k}) ** 2 if n{k} > 0.0 else np.inf")
    values = [f"f{k}" for k in range(m)]
    grads = [v for k in range(m) for v in numbered(f"g{k}_", n)]
    zeros = ", ".join(["0.0"] * m)
    lines.append(f"    {joined(numbered('v', n))} = gvf_{n}_{m}({joined(values + grads)}, {zeros}, gam)")
    lines.append(f"    {joined(u)}, _nrm = normalize_{n}({joined(numbered('v', n))})")
    lines.append(f"    return math.sqrt(far), {joined(u)}")
    return lines


def structure_modules(field: CompositeField) -> list[ModuleType]:
    """The shared generated modules a structure module of ``field`` imports from (its kernel parts, the
    guiding fields and normalizations of its dimension)."""
    surfaces, slots, _ = obstacle_slots(field)
    return shared_modules(field.dim, surfaces, slots)


def values_module_source(
    field: CompositeField, pieces: tuple[str, ...] = (), what: str = ""
) -> tuple[str, Any]:
    """The source of the structure module of ``field`` — :func:`value_functions`, then ``pieces`` — and
    its ``q`` (the text only: the shared modules it imports from are loaded, nothing is compiled)."""
    values, q = value_functions(field)
    header = f"# Generated by gvfield.batch{what}: the functions of one structure; do not edit."
    return module_source([values, *pieces], structure_modules(field), header), q


def values_module(field: CompositeField) -> tuple[ModuleType, np.ndarray]:
    """The module of :func:`values_module_source` (imported, its functions compiled on first use) and
    its ``q``."""
    source, q = values_module_source(field)
    return load_module(source), q

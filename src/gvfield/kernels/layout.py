"""Where a composite field's numbers sit in a kernel's flat parameter vector, and the obstacles as the
generated code sees them.

Layout of the parameter vector ``p``: ``[l1, l2, k_1..k_m, γ_p, the path surfaces' numbers..., then per
obstacle c_i, k_i, γ_i, (l_i if it moves), its bypass vectors v_i (n − 2 of them, row by row), its
function's numbers..., (the numbers of ρ_i)]``. The generated source reads every number from ``p`` at
run time, so it depends on the structure only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from .parts import KernelPart

__all__ = ["Layout", "Slot", "obstacle_slots", "parameter_layout"]


@dataclass(frozen=True)
class Layout:
    """Where each implicit function's numbers and each gain sit in the parameter vector."""

    params: np.ndarray
    path_offset: int  # offset of the first surface's numbers (the gains k_1..k_m and γ_p precede)
    obstacle_offsets: tuple[int, ...]  # offset of c_i; k_i, γ_i (l_i if moving), v_i, then the numbers
    error_offsets: tuple[int | None, ...] = ()  # offset of the numbers of ρ_i (None: no error term)
    surface_offsets: tuple[int, ...] = ()  # offset of the numbers of each path surface


@dataclass(frozen=True)
class Slot:
    """One obstacle in the generated code: its parts, whether it moves, where its numbers are."""

    part: KernelPart
    offset: int
    moving: bool
    error: KernelPart | None
    error_offset: int | None
    constants: int = 0  # how many bypass vectors v (n − 2)
    dim: int = 2

    @property
    def numbers(self) -> int:
        """Offset of the function's numbers: after c, k, γ, (l) and the vectors v."""
        return self.offset + 3 + int(self.moving) + self.constants * self.dim

    def constant_args(self) -> str:
        """``, p[..], ...``: the bypass vectors v of the obstacle (``constants`` × ``dim`` numbers, row by
        row), read from the parameter vector, as trailing arguments of ``gvf_{n}_1``."""
        start = self.offset + 3 + int(self.moving)
        return "".join(f", p[{start + j}]" for j in range(self.constants * self.dim))


def parameter_layout(field: Any, parts: list[KernelPart], errors: list[KernelPart | None]) -> Layout:
    """The parameter vector of a composite ``field`` and the offsets in it (see the module docstring).

    Parameters
    ----------
    field
        A :class:`~gvfield.model.composite.CompositeField` (duck-typed: ``l1``, ``l2``, ``path_field``,
        ``obstacles``).
    parts
        The kernel parts of the path's surfaces, then of the obstacles' reactive functions.
    errors
        Per obstacle the kernel part of its error term ρᵢ, or None.
    """
    path = field.path_field
    values = [field.l1, field.l2, *path.k, float(path.direction)]
    path_offset = len(values)
    surface_offsets = []
    for part in parts[: len(path.surfaces)]:
        surface_offsets.append(len(values))
        values.extend(part.params)
    offsets, error_offsets = [], []
    for obstacle, part, error in zip(field.obstacles, parts[len(path.surfaces) :], errors, strict=True):
        offsets.append(len(values))
        values.extend([obstacle.c, obstacle.k, float(obstacle.direction)])
        if obstacle.moving:
            values.append(obstacle.l)
        values.extend(c for row in obstacle.v for c in row)
        values.extend(part.params)
        error_offsets.append(None if error is None else len(values))
        if error is not None:
            values.extend(error.params)
    return Layout(
        np.array(values, dtype=float),
        path_offset,
        tuple(offsets),
        tuple(error_offsets),
        tuple(surface_offsets),
    )


def obstacle_slots(field: Any) -> tuple[list[KernelPart], list[Slot], Layout]:
    """The path surfaces' kernel parts, the obstacles' :class:`Slot` and the :class:`Layout` of a composite
    ``field``; :class:`~gvfield.errors.ParameterError` if a moving obstacle's function has no ``_tt``."""
    surfaces = [s.kernel_part() for s in field.path_field.surfaces]
    parts = [o.reactive.kernel_part() for o in field.obstacles]
    errors = [None if o.dt_error is None else o.dt_error.kernel_part() for o in field.obstacles]
    for i, (obstacle, part) in enumerate(zip(field.obstacles, parts, strict=True)):
        if obstacle.moving and f"def {part.name}_tt(" not in part.source:
            raise ParameterError(
                f"obstacles[{i}].reactive",
                f"a function whose kernel part defines {part.name}_tt (∂²φ/∂t², needed for a time-varying φ)",
                part.name,
            )
    layout = parameter_layout(field, [*surfaces, *parts], errors)
    n = field.dim
    slots = [
        Slot(part, offset, obstacle.moving, error, error_offset, n - 2, n)
        for obstacle, part, error, offset, error_offset in zip(
            field.obstacles, parts, errors, layout.obstacle_offsets, layout.error_offsets, strict=True
        )
    ]
    return surfaces, slots, layout

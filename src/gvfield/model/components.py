"""The composite field behind a system, and the terms of the composite field (paper eq. eqcompvf).

    χ_c = (∏ᵢ Sᵢ) χ̂_P + Σᵢ Zᵢ χ̂_Rᵢ

:func:`composite_of` finds the :class:`~gvfield.model.composite.CompositeField` of a system — the field
itself, or the ``composite`` of a field built on one (a :class:`~gvfield.switching.field.SwitchingField`,
a :mod:`gvfield.baselines` method) — and :func:`field_component` evaluates one term of χ_c by name
(:data:`COMPONENTS`: the paper's Fig. "Construction of the composite vector field", panels (a)–(e)).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ParameterError
from .blending import zero_in, zero_out
from .composite import CompositeField
from .guiding import normalize

__all__ = ["COMPONENTS", "composite_of", "field_component"]

#: The terms of eq. eqcompvf that :func:`field_component` evaluates, by name (the paper's panels (a)–(e)).
COMPONENTS = {
    "path": "χ̂_P",
    "reactive": "χ̂_R",
    "S_path": "(∏ᵢSᵢ) χ̂_P",
    "Z_reactive": "Σᵢ Zᵢ χ̂_Rᵢ",
    "composite": "χ_c",
}


def composite_of(system: Any, planar: bool = True) -> CompositeField:
    """The composite field of a system: a :class:`CompositeField` itself, or the ``composite`` attribute of
    a field built on one (a switching field, a baseline method), planar if asked.

    Raises :class:`~gvfield.errors.ParameterError` (naming ``field``) for anything else, or for a
    composite field in ℝⁿ, n > 2, with ``planar=True``.
    """
    composite = system if isinstance(system, CompositeField) else getattr(system, "composite", system)
    if not isinstance(composite, CompositeField) or (planar and composite.dim != 2):
        kind = "a planar " if planar else "a "
        raise ParameterError("field", kind + "CompositeField or SwitchingField", system)
    return composite


def _unit(composite: CompositeField, guiding: Any, p: np.ndarray, t: float) -> np.ndarray:
    """χ̂ of a guiding field (χ if the composite field is unnormalized); 0 where undefined."""
    vector, _, _, bad = guiding.evaluate(p, t)
    vector = np.where(bad[..., None], 0.0, vector)
    return normalize(vector)[0] if composite.normalized else vector


def field_component(
    field: Any, points: Any, component: str = "composite", t: float = 0.0, obstacle: int = 0
) -> np.ndarray:
    """One term of the composite field (paper eq. eqcompvf) at points ``(..., 2)``; returns ``(..., 2)``.

    ``component`` is one of :data:`COMPONENTS`:

    - ``"path"``: χ̂_P = χ_P/‖χ_P‖, χ_P = γ₀E∇φ − k_pφ∇φ (panel (a));
    - ``"reactive"``: χ̂_R of obstacle ``obstacle`` (panel (b); χ′_R = χ_R + ϖ if it moves);
    - ``"S_path"``: (∏ᵢ Sᵢ) χ̂_P, the path term, zero in the closed repulsive areas (panel (c));
    - ``"Z_reactive"``: Σᵢ Zᵢ χ̂_Rᵢ, the reactive terms, zero outside the reactive areas (panel (d));
    - ``"composite"``: χ_c = (∏ᵢ Sᵢ) χ̂_P + Σᵢ Zᵢ χ̂_Rᵢ (panel (e)), the sum of the previous two.

    For an unnormalized field (``normalized=False``) the raw fields replace the unit ones. At a singular
    point (a unit field undefined) the vector is 0. ``field`` may be a switching field (its χ_c) or a
    baseline of :mod:`gvfield.baselines` (a callable field with a ``composite``: ``"composite"`` is then
    the baseline's own field, the other components those of the composite field it wraps).
    """
    composite = composite_of(field)
    if component not in COMPONENTS:
        raise ParameterError("component", f"one of {sorted(COMPONENTS)}", component)
    p = np.asarray(points, dtype=float)
    if component == "composite":
        own = field if callable(field) else composite  # a baseline draws its own field
        return own(p, t, on_singular="zero")
    if component == "reactive":
        if not 0 <= obstacle < len(composite.obstacles):
            raise ParameterError(
                "obstacle", f"an obstacle index in [0, {len(composite.obstacles)})", obstacle
            )
        return _unit(composite, composite.obstacles[obstacle].field, p, t)
    if component in ("path", "S_path"):
        return _path_term(composite, p, t, weighted=component == "S_path")
    return _reactive_terms(composite, p, t)


def _path_term(composite: CompositeField, p: np.ndarray, t: float, weighted: bool) -> np.ndarray:
    """χ̂_P, or (∏ᵢ Sᵢ) χ̂_P if ``weighted``, at points ``(..., 2)``."""
    weight = np.ones(p.shape[:-1])
    if weighted:
        for o in composite.obstacles:
            weight = weight * zero_in(o.reactive.value(p, t), o.c, composite.l1, composite.l2)
    return weight[..., None] * _unit(composite, composite.path_field, p, t)


def _reactive_terms(composite: CompositeField, p: np.ndarray, t: float) -> np.ndarray:
    """Σᵢ Zᵢ χ̂_Rᵢ at points ``(..., 2)``."""
    total = np.zeros(p.shape)
    for o in composite.obstacles:
        weight = zero_out(o.reactive.value(p, t), o.c, composite.l1, composite.l2)
        total += weight[..., None] * _unit(composite, o.field, p, t)
    return total

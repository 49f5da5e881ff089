"""The field whose equilibria and indices stand for a system's, for every system :func:`gvfield.simulate`
takes.

:func:`gvfield.simulate` integrates a :class:`~gvfield.model.composite.CompositeField` or a hybrid field
built on one (the :class:`~gvfield.model.hybrid.HybridField` protocol with a ``composite`` attribute): the
:class:`~gvfield.switching.field.SwitchingField` of the paper's Section V, or a baseline
(:mod:`gvfield.baselines`, a one-mode hybrid field). The equilibrium search, the Poincaré index and the
checks of :mod:`gvfield.verify` take the same systems; :func:`analysed_field` says which field they
analyse:

- a CompositeField: itself;
- a switching field: its mode-1 field χ₁ = χ_c (eq. eqswitch). By Section V, σ = 1 outside the bands
  E^ε, and a trajectory is in mode 2 only between entering a band and reaching an exit ball, following
  χ_Rδ, whose singular points are the critical points of φᵢ (found among the singular points of χ_Rᵢ, and
  checked by Theorem 2's C.2); the equilibria the switching is built to escape are χ_c's stable ones on
  𝓔ᵢ. So the equilibria (and indices) of a switching field are those of χ_c;
- a baseline: refused with the reason. Its field is its own formula, not χ_c, and the search by the
  paper's structure (S = Z on 𝓔ᵢ) does not apply; ``baseline.composite`` gives the composite field it
  wraps. (The assumptions, which concern the path and the obstacles only, are checked for a baseline's
  composite field: :func:`gvfield.model.components.composite_of`.)

A baseline is told from a switching field by what it is: a field of points of its own
(:func:`is_field_of_points`: ``system(points, t)`` and ``system.value_and_jacobian(points, t)``, as a
composite field has), where a switching field is a family of fields indexed by the mode.
"""

from __future__ import annotations

from typing import Any

from ..errors import ParameterError
from ..model.components import composite_of
from ..model.composite import CompositeField

__all__ = ["analysed_field", "is_field_of_points"]


def is_field_of_points(system: Any) -> bool:
    """Whether ``system`` evaluates at points itself, ``system(points, t)`` and
    ``system.value_and_jacobian(points, t)`` (a composite field, a baseline), rather than per mode."""
    return callable(system) and callable(getattr(system, "value_and_jacobian", None))


def analysed_field(system: Any, what: str) -> CompositeField:
    """The composite field whose ``what`` (e.g. ``"equilibria"``) stand for the system's (any dimension).

    Raises
    ------
    ParameterError
        For a baseline (its field is not χ_c) and for anything :func:`gvfield.simulate` does not take.
    """
    composite = composite_of(system, planar=False)
    if composite is not system and is_field_of_points(system):
        rule = (
            f"a CompositeField or a SwitchingField: a {type(system).__name__} is a field of its own, not "
            f"the composite field χ_c whose {what} the paper's analysis gives; pass its .composite for the "
            f"{what} of the composite field it wraps"
        )
        raise ParameterError("system", rule, type(system).__name__)
    return composite

"""Equilibria in the plane, one marker per type (filled when stable), as in the paper's Simulation II."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..model.implicit import nonfinite_allowed
from .style import EQUILIBRIUM_MARKERS, new_axes

__all__ = ["plot_equilibria"]


@nonfinite_allowed()
def plot_equilibria(
    equilibria: Sequence[Any], ax: Any = None, *, color: str = "red", ms: float = 8, legend: bool = True
) -> dict[str, Any]:
    """The equilibria (:class:`~gvfield.geometry.equilibria.Equilibrium`), one marker per type.

    Markers (:data:`EQUILIBRIUM_MARKERS`): saddle ×, node ○, focus ◇, center ★, degenerate □; filled when
    stable, hollow when unstable — so the paper's Simulation II shows two red crosses and a red disc.
    Singular points (``singular=True``: zeros of a raw field χ_P or χ_Rᵢ, where χ_c is undefined) are
    drawn grey and labelled "… (singular point)". ``legend`` adds (or renews) the axes' legend.

    Returns
    -------
    dict
        One ``Line2D`` (markers only) per label, e.g. ``{"saddle": …, "stable node": …}``; its data are
        the points of that type.
    """
    ax = new_axes(ax)
    groups: dict[str, list] = {}
    for e in equilibria:
        if e.kind not in EQUILIBRIUM_MARKERS:
            raise ParameterError("equilibria", f"equilibria of the types {list(EQUILIBRIUM_MARKERS)}", e.kind)
        groups.setdefault(e.kind + (" (singular point)" if e.singular else ""), []).append(e)
    artists = {}
    for label, members in groups.items():
        marker, filled = EQUILIBRIUM_MARKERS[members[0].kind]
        c = "gray" if members[0].singular else color
        points = np.array([e.point[:2] for e in members])
        artists[label] = ax.plot(
            points[:, 0], points[:, 1], ls="", marker=marker, ms=ms, color=c, mec=c,
            mfc=c if filled else "white", mew=2 if marker == "x" else 1.5, label=label, zorder=5,
        )[0]  # fmt: skip
    if legend and artists:
        ax.legend(fontsize=8)
    return artists

"""The comparison figures: ``direct_vs_indirect_<law>`` (a direct and the indirect path
overlaid, and their difference) and ``multiplier_<law>`` (``λ(x)`` of the indirect method
against the direct costate estimate ``λ = -p_v / v``, docs/model.md, and their difference)."""

from __future__ import annotations

import numpy as np

from brach_ocp.plotting.data import StudyData
from brach_ocp.plotting.style import (
    MAX_MARKERS,
    Figures,
    above,
    colours,
    curve_label,
    exaggeration_note,
    fitting_unit,
    law_title,
    subset,
    two_panels,
)
from brach_ocp.studies.compare import Track, common_grid


def _overlay(plt: Figures, data: StudyData, law: str, quantity: str, labels: tuple[str, ...]):
    """Direct and indirect ``quantity`` overlaid (top) and their difference (bottom).

    ``labels`` are the title, the quantity's name, its symbol and its unit. Returns the figure
    and the top axes.
    """
    figure, (top, bottom) = two_panels(plt)
    pairs = subset(data.pairs(law, "indirect"))
    title, name, symbol, unit = labels
    shown = _draw_overlay(plt, (top, bottom), pairs, quantity, unit)
    for row, colour, z in zip(*_curve_styles(plt, pairs), strict=True):
        top.plot([], [], color=colour, label=curve_label(law, row["c"], "indirect"), zorder=z)
    top.plot([], [], "k-", label="indirect (system (24))")
    top.plot([], [], "ko", markersize=2.2, label=f"{data.direct} (direct)")
    top.set(ylabel=f"{name} {symbol} ({shown[0]})", title=f"{title}, {law_title(law)}")
    top.legend(loc="best", frameon=False, ncol=2)
    bottom.set(xlabel="horizontal distance x (m)", ylabel=f"Δ{symbol} ({shown[1]})")
    note = f"{data.direct} − indirect"
    bottom.text(0.01, 0.97, note, transform=bottom.transAxes, va="top", fontsize=7.5)
    return figure, top


def _curve_styles(plt: Figures, pairs: list) -> tuple[list, list, list]:
    """Rows, colours and z-orders of the curves: smaller coefficients above larger ones,
    whose differences are the largest and would hide them."""
    rows = [row for row, _, _ in pairs]
    return rows, colours(plt, len(pairs)), [above(len(pairs), k) for k in range(len(pairs))]


def _draw_overlay(plt: Figures, panels, pairs: list, quantity: str, unit: str) -> tuple[str, str]:
    """Draw the curves of ``_overlay``; returns the units of the two panels."""
    top, bottom = panels
    differences = [_difference(direct, indirect, quantity) for _, direct, indirect in pairs]
    scale, shown = fitting_unit(
        np.concatenate([getattr(track, quantity) for _, track, _ in pairs] or [np.zeros(1)]), unit
    )
    found = [d for _, d in differences if d is not None]
    factor, difference_unit = fitting_unit(np.concatenate(found or [np.zeros(1)]), unit)
    for (_, direct, indirect), colour, z, (grid, difference) in zip(
        pairs, *_curve_styles(plt, pairs)[1:], differences, strict=True
    ):
        top.plot(indirect.x, getattr(indirect, quantity) * scale, color=colour, zorder=z)
        every = max(1, len(direct.x) // MAX_MARKERS)
        marks = {"color": colour, "markersize": 2.2, "markevery": every, "zorder": z}
        top.plot(direct.x, getattr(direct, quantity) * scale, "o", **marks)
        if difference is not None:
            bottom.plot(grid, difference * factor, color=colour, zorder=z)
    return shown, difference_unit


def _difference(direct: Track, indirect: Track, quantity: str):
    """``(grid, direct − indirect)`` of ``quantity`` on the common grid, or ``(None, None)``."""
    shared = common_grid(direct, indirect)
    if shared is None or quantity not in shared[1]:
        return None, None
    grid, values = shared
    return grid, values[quantity][0] - values[quantity][1]


def direct_vs_indirect_figure(plt: Figures, data: StudyData, law: str):
    """The path of the first direct method over the indirect one's, and their difference."""
    labels = (f"Path: {data.direct} against indirect", "height", "y", "m")
    figure, top = _overlay(plt, data, law, "y", labels)
    label = top.get_ylabel()
    plt.after_layout(lambda: exaggeration_note(top, label))
    return figure


def multiplier_figure(plt: Figures, data: StudyData, law: str):
    """The indirect method's ``λ(x)`` against the direct estimate, and their difference."""
    labels = (f"Multiplier λ: indirect and {data.direct} −p_v/v", "multiplier", "λ", "s³/m²")
    return _overlay(plt, data, law, "lam", labels)[0]

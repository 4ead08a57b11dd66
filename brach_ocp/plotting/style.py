"""What every figure of :mod:`brach_ocp.plotting` shares: the style, the line and marker
styles, the labels and titles, the units differences are plotted in, and the figure maker.

matplotlib is imported only inside functions, and pyplot not at all (:class:`Figures`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from brach_ocp.studies.tables import coefficient

#: The law's formula for titles.
FORMULAS = {"none": "r = 0", "constant": "r = c", "linear": "r = c v", "quadratic": "r = c v²"}
#: At most this many coefficients get a path in one figure (evenly chosen).
MAX_CURVES = 8
#: At most about this many markers on a direct solution's curve.
MAX_MARKERS = 40
#: A trend with fewer points than this is drawn as markers only (no lines between them).
DENSE = 25
#: Resolution of the PNG files.
DPI = 300
STYLE = {
    "font.size": 9,
    "axes.labelsize": 9,
    "axes.titlesize": 9.5,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.3,
    "pdf.fonttype": 42,
    "ps.fonttype": 42,
}
#: The frictionless reference: the cycloid, the no-drag value of a trend.
REFERENCE = {"color": "0.25", "linestyle": ":", "linewidth": 1.1}
#: The end points P0 and P1.
ENDS = {"marker": "s", "color": "k", "markersize": 4, "linestyle": "none"}
#: The lowest point of a path.
TROUGH = {"marker": "o", "markersize": 3, "linestyle": "none"}
#: Marker styles of the methods in ``trends`` and ``paths_none``: open and shrinking, so that
#: coinciding values stay visible one inside the other.
METHOD_MARKERS = (
    {"marker": "o", "markersize": 6.5, "markerfacecolor": "none"},
    {"marker": "s", "markersize": 4.5, "markerfacecolor": "none"},
    {"marker": "+", "markersize": 4.5},
    {"marker": "x", "markersize": 3.5},
)
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_PREFIXES = ((1.0, "m"), (1e3, "mm"), (1e6, "µm"), (1e9, "nm"))


class Figures:
    """The two pyplot calls the builders need, without pyplot's global state or backend.

    Figures are plain :class:`matplotlib.figure.Figure` objects, saved through the Agg
    canvas, so drawing never changes the caller's backend (a Jupyter kernel's, say). Steps
    that need the final layout (the vertical exaggeration of height axes) wait in
    :meth:`after_layout`.
    """

    def __init__(self) -> None:
        self._pending: list[Callable[[], None]] = []

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, figsize=None, **options):
        from matplotlib.figure import Figure

        figure = Figure(figsize=figsize)
        return figure, figure.subplots(nrows, ncols, **options)

    @staticmethod
    def get_cmap(name: str):
        import matplotlib

        return matplotlib.colormaps[name]

    def after_layout(self, step: Callable[[], None]) -> None:
        """Run ``step`` once the figure is laid out."""
        self._pending.append(step)

    @property
    def has_pending(self) -> bool:
        """Whether steps wait for the layout."""
        return bool(self._pending)

    def finish(self) -> None:
        """Run the steps waiting for the layout (again after each new layout)."""
        for step in self._pending:
            step()


def curve_label(law: str, c: float, method: str) -> str:
    """The legend label of a curve: its coefficient, or the method's name without drag."""
    if law == "none":
        return method
    return f"c = {coefficient(law, c)}"


def law_title(law: str) -> str:
    """A drag law in words with its formula: ``linear drag (r = c v)``, ``without drag``."""
    return "without drag" if law == "none" else f"{law} drag ({FORMULAS.get(law, law)})"


def subset(rows: list, limit: int = MAX_CURVES) -> list:
    """At most ``limit`` of ``rows``, evenly chosen, the first and the last included."""
    if len(rows) <= limit:
        return rows
    return [rows[k] for k in np.unique(np.linspace(0, len(rows) - 1, limit).round().astype(int))]


def colours(plt: Figures, count: int) -> list:
    """``count`` colours of the viridis map, from dark to light green."""
    return list(plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(count, 1))))


def above(count: int, index: int) -> int:
    """z-order that puts curve ``index`` of ``count`` above every later one (larger ``c``)."""
    return 2 + count - index


def two_panels(plt: Figures):
    """A figure with a tall top panel and a lower one below, sharing their x axis."""
    return plt.subplots(
        2, 1, figsize=(6.0, 5.0), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
    )


def _power(exponent: int) -> str:
    return f"10{str(exponent).translate(_SUPERSCRIPT)}"


def fitting_unit(values: np.ndarray, unit: str) -> tuple[float, str]:
    """The factor and unit label that bring the largest of ``values`` to [1, 1000).

    Parameters
    ----------
    values : numpy.ndarray
        The values to plot (non-finite ones are ignored).
    unit : str
        Their unit. Lengths in ``m`` take an SI prefix (mm, µm, nm); other units a power of
        ten that is a multiple of 3 (``10⁻¹⁵ s³/m²``).

    Returns
    -------
    tuple of (float, str)
        ``(factor, label)``: plot ``values * factor`` against the unit ``label``. All-zero
        values give ``(1.0, unit)``.
    """
    finite = np.abs(np.asarray(values, dtype=float))
    finite = finite[np.isfinite(finite)]
    largest = float(finite.max()) if finite.size else 0.0
    if largest == 0.0:
        return 1.0, unit
    if unit == "m":
        return next(((f, u) for f, u in _PREFIXES if largest * f >= 1.0), _PREFIXES[-1])
    exponent = 3 * math.floor(math.log10(largest) / 3)
    if exponent == 0:
        return 1.0, unit
    return 10.0**-exponent, f"{_power(exponent)} {unit}"


def exaggeration_note(axes, label: str = "height y (m)") -> None:
    """Add to the y label of ``axes`` how many times its vertical scale exceeds the horizontal."""
    (x0, x1), (y0, y1) = axes.get_xlim(), axes.get_ylim()
    box = axes.get_position()
    width, height = box.width * axes.figure.get_figwidth(), box.height * axes.figure.get_figheight()
    stretch = (abs(x1 - x0) / width) / (abs(y1 - y0) / height)
    note = f"\nvertical exaggeration ×{stretch:.0f}" if stretch > 1.5 else ""
    axes.set_ylabel(label + note)

"""Publication figures of a study, drawn from its results folder alone (no solving).

* ``paths_<law>``: the optimal paths ``y(x)`` for each coefficient (the paper's Figs 2-4),
  with the frictionless cycloid for reference; ``paths_all``: those panels side by side;
  ``paths_none`` (a frictionless sweep): every method's path over the cycloid, and its error;
* ``direct_vs_indirect_<law>``: a direct and the indirect path overlaid, and their difference;
* ``trends``: minimum time, trough depth ``y0 - min y`` and final speed against ``c``, a
  column per drag law, with the coefficients that were infeasible or failed marked;
* ``multiplier_<law>``: ``λ(x)`` of the indirect method against the direct costate estimate
  ``λ = -p_v / v`` (``docs/model.md``), and their difference.

Differences are plotted in the unit that fits their size (µm for heights near 1e-6 m, a power
of ten in the label otherwise), never with an offset text. Height axes say how much the
vertical scale is stretched. Each figure is saved as 300 dpi PNG and as PDF (TrueType fonts
embedded) under ``figures/``. matplotlib is imported only here, and pyplot not at all: figures
never touch the caller's backend.
"""

from __future__ import annotations

import hashlib
import json
import math
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.api import solve
from brach_ocp.methods.base import get_method
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.problem import Problem
from brach_ocp.studies.compare import Track, common_grid
from brach_ocp.studies.report import C_UNITS, coefficient
from brach_ocp.studies.results import ResultsFolder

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
_REFERENCE = {"color": "0.25", "linestyle": ":", "linewidth": 1.1}
_ENDS = {"marker": "s", "color": "k", "markersize": 4, "linestyle": "none"}
_TROUGH = {"marker": "o", "markersize": 3, "linestyle": "none"}
#: Marker styles of the methods in ``trends`` and ``paths_none``: open and shrinking, so that
#: coinciding values stay visible one inside the other.
_METHOD_MARKERS = (
    {"marker": "o", "markersize": 6.5, "markerfacecolor": "none"},
    {"marker": "s", "markersize": 4.5, "markerfacecolor": "none"},
    {"marker": "+", "markersize": 4.5},
    {"marker": "x", "markersize": 3.5},
)
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_PREFIXES = ((1.0, "m"), (1e3, "mm"), (1e6, "µm"), (1e9, "nm"))
_INFEASIBLE = ("infeasible_energy", "infeasible_drag")


#: The fields of a summary row that a figure's digest covers (:func:`figure_digest`): what
#: the figures read, and the wall time, which changes whenever a case is solved again.
DIGEST_FIELDS = (
    "case",
    "drag",
    "c",
    "method",
    "status",
    "success",
    "final_time",
    "lowest_x",
    "lowest_y",
    "final_speed",
    "wall_time",
)


class StudyData:
    """A results folder as the figures see it: rows, config, and trajectories on demand.

    ``rows`` are the summary rows to draw (``summary.csv`` if not given): the rows of the
    finished cases, as stored in ``cases/``, serve as well, since the figures read none of
    the agreement columns the summary adds.
    """

    def __init__(self, folder: ResultsFolder, rows: list[dict[str, Any]] | None = None) -> None:
        self.folder = folder
        self.rows = folder.read_summary() if rows is None else rows
        config = folder.resolved_config()
        self.problem = config["problem"]
        self.methods = list(config["methods"])
        self.laws = list(dict.fromkeys(sweep["drag"] for sweep in config["sweeps"]))
        direct = [m for m in self.methods if get_method(m).capabilities.kind == "direct"]
        self.direct = direct[0] if direct else None
        self.primary = self.direct or self.methods[0]

    def rows_of(self, law: str, method: str, success: bool = True) -> list[dict[str, Any]]:
        """Rows of ``law`` and ``method`` that succeeded (or failed), by increasing ``c``."""
        rows = [
            r
            for r in self.rows
            if r["drag"] == law and r["method"] == method and bool(r["success"]) == success
        ]
        return sorted(rows, key=lambda r: r["c"])

    def track(self, row: dict[str, Any]) -> Track | None:
        """The stored trajectory of a row."""
        columns = self.folder.trajectory(row["case"])
        if columns is None:
            return None
        return Track(
            True, row["final_time"], columns["x"], columns["y"], columns["v"], columns.get("lam")
        )

    def pairs(self, law: str, other: str) -> list[tuple[dict, Track, Track]]:
        """``(row, direct track, other track)`` for each ``c`` both solved."""
        if self.direct is None:
            return []
        others = {r["c"]: r for r in self.rows_of(law, other)}
        found = []
        for row in self.rows_of(law, self.direct):
            if row["c"] in others:
                a, b = self.track(row), self.track(others[row["c"]])
                if a is not None and b is not None:
                    found.append((row, a, b))
        return found

    def frictionless(self) -> Problem:
        """The problem without drag (the cycloid reference)."""
        return Problem(**self.problem)


def figure_jobs(
    folder: ResultsFolder, figures: Sequence[str], rows: list[dict[str, Any]] | None = None
) -> list[tuple[str, str | None]]:
    """The ``(figure, law)`` drawings a results folder supports, for the figures asked.

    ``rows`` are the rows to draw, as for :class:`StudyData`.
    """
    data = StudyData(folder, rows)
    jobs: list[tuple[str, str | None]] = []
    for kind in figures:
        if kind == "trends":
            jobs.append(("trends", None))
        elif kind == "paths":
            laws = [law for law in data.laws if data.rows_of(law, data.primary)]
            jobs += [("paths", law) for law in laws]
            if len([law for law in laws if law != "none"]) > 1:
                jobs.append(("paths_all", None))
        else:
            jobs += [(kind, law) for law in data.laws if data.pairs(law, "indirect")]
    return jobs


def build_figure(
    folder: str | Path, job: tuple[str, str | None], rows: list[dict[str, Any]] | None = None
):
    """One job of :func:`figure_jobs` as a laid-out figure, not saved.

    Call it inside ``matplotlib.rc_context(STYLE)`` for the saved look.

    Parameters
    ----------
    folder : str or Path
        A finished results folder.
    job : tuple of (str, str or None)
        The figure kind and drag law, as :func:`figure_jobs` gives them.
    rows : list of dict, optional
        The rows to draw, as for :class:`StudyData` (default: ``summary.csv``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, laid out (texts placed as they will be saved).
    """
    from matplotlib.layout_engine import TightLayoutEngine

    plt = _Figures()
    kind, law = job
    figure = _BUILDERS[kind](plt, StudyData(ResultsFolder(folder), rows), law)
    # what Figure.tight_layout computes, without leaving a placeholder layout engine on the
    # figure: with one, every savefig draws the figure an extra time before saving it
    layout = TightLayoutEngine(pad=0.4)
    layout.execute(figure)
    if plt.has_pending:  # the steps after layout change labels, and so the layout
        plt.finish()
        layout.execute(figure)
        plt.finish()
    return figure


def figure_name(job: tuple[str, str | None]) -> str:
    """The file stem of a job of :func:`figure_jobs`: ``trends``, ``paths_linear``, ..."""
    kind, law = job
    return kind if law is None else f"{kind}_{law}"


def figure_paths(folder: ResultsFolder, job: tuple[str, str | None]) -> list[Path]:
    """The PNG and PDF files of a job of :func:`figure_jobs`."""
    name = figure_name(job)
    return [folder.figures / f"{name}.png", folder.figures / f"{name}.pdf"]


def figure_digest(
    folder: ResultsFolder, job: tuple[str, str | None], rows: list[dict[str, Any]]
) -> str:
    """SHA-256 of what a figure is drawn from: equal digests, equal figures.

    Parameters
    ----------
    folder : ResultsFolder
        The results folder; its ``config.resolved.yaml`` is covered.
    job : tuple of (str, str or None)
        The figure, as :func:`figure_jobs` gives it.
    rows : list of dict
        The rows drawn (from ``summary.csv`` or ``cases/``: the same digest either way). Of a
        figure of one law, only that law's rows are covered, and of each row the
        :data:`DIGEST_FIELDS`; the trajectories are not read: a trajectory is written only
        with its row, whose wall time is new at every solve.

    Returns
    -------
    str
        The hex digest, which also covers this module's source and matplotlib's version.
    """
    import matplotlib

    kind, law = job
    shown = [row for row in rows if law is None or row["drag"] == law]
    cells = sorted([_digest_cell(row.get(key)) for key in DIGEST_FIELDS] for row in shown)
    digest = hashlib.sha256(json.dumps([kind, law, cells, matplotlib.__version__]).encode())
    digest.update(folder.config_yaml.read_bytes())
    digest.update(Path(__file__).read_bytes())
    return digest.hexdigest()


def _digest_cell(value: Any) -> str:
    """A row's value as the same text whether it was read from JSON or from CSV."""
    if isinstance(value, (bool, str)):
        return str(value)
    if value is None:
        return repr(math.nan)
    return repr(float(value))


def draw_figure(
    folder: str | Path, job: tuple[str, str | None], rows: list[dict[str, Any]] | None = None
) -> list[Path]:
    """Draw one job of :func:`figure_jobs` from ``rows`` (as for :class:`StudyData`).

    Returns
    -------
    list of Path
        The PNG and PDF files written.
    """
    import matplotlib

    results = ResultsFolder(folder)
    with matplotlib.rc_context(STYLE):
        figure = build_figure(folder, job, rows)
        paths = figure_paths(results, job)
        results.figures.mkdir(parents=True, exist_ok=True)
        for path in paths:
            temporary = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:16]}.tmp{path.suffix}")
            figure.savefig(temporary, dpi=DPI)
            temporary.replace(path)
    return paths


def caption(name: str) -> str:
    """A caption for a figure of this module.

    Parameters
    ----------
    name : str
        The figure's file stem: ``paths_linear``, ``paths_all``, ``trends``, ...

    Returns
    -------
    str
        One or two sentences saying what is drawn; ``name`` itself for an unknown figure.
    """
    if name in _CAPTIONS:
        return _CAPTIONS[name]
    kind = next((k for k in _CAPTIONS if name.startswith(f"{k}_")), None)
    if kind is None:
        return name
    return _CAPTIONS[kind].format(law=_law_title(name.removeprefix(f"{kind}_")))


_CAPTIONS = {
    "paths": "Minimum-time paths y(x) for each coefficient, {law}, with the frictionless "
    "cycloid dotted; squares mark P0 and P1, dots the lowest point of each path.",
    "paths_all": "The paths of each drag law side by side (the paper's Figs 2-4), on a shared "
    "height axis, with the frictionless cycloid dotted.",
    "paths_none": "Without drag: each method's path over the closed-form cycloid (top) and its "
    "height error against the cycloid (bottom).",
    "direct_vs_indirect": "Direct path (markers) over the indirect solution of system (24) "
    "(lines), {law} (top), and their height difference on a common grid (bottom).",
    "multiplier": "The multiplier λ(x) of system (24) (lines) against the direct estimate "
    "λ = −p_v/v from the defect multipliers (markers), {law}, and their difference.",
    "trends": "Minimum time, trough depth and final speed against the drag coefficient, a "
    "column per law; the dotted line is the frictionless value, vertical dashed lines mark "
    "coefficients that are infeasible or failed.",
}


class _Figures:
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


def _label(law: str, c: float, method: str) -> str:
    if law == "none":
        return method
    return f"c = {coefficient(law, c)}"


def _law_title(law: str) -> str:
    return "without drag" if law == "none" else f"{law} drag ({FORMULAS.get(law, law)})"


def _subset(rows: list, limit: int = MAX_CURVES) -> list:
    if len(rows) <= limit:
        return rows
    return [rows[k] for k in np.unique(np.linspace(0, len(rows) - 1, limit).round().astype(int))]


def _colours(plt, count: int) -> list:
    return list(plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(count, 1))))


def _above(count: int, index: int) -> int:
    """z-order that puts curve ``index`` of ``count`` above every later one (larger ``c``)."""
    return 2 + count - index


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


def _exaggeration_note(axes, label: str = "height y (m)") -> None:
    """Add to the y label of ``axes`` how many times its vertical scale exceeds the horizontal."""
    (x0, x1), (y0, y1) = axes.get_xlim(), axes.get_ylim()
    box = axes.get_position()
    width, height = box.width * axes.figure.get_figwidth(), box.height * axes.figure.get_figheight()
    stretch = (abs(x1 - x0) / width) / (abs(y1 - y0) / height)
    note = f"\nvertical exaggeration ×{stretch:.0f}" if stretch > 1.5 else ""
    axes.set_ylabel(label + note)


def _paths(plt, data: StudyData, law: str):
    """Paper Figs 2-4: the optimal paths of one law, one per coefficient."""
    if law == "none":
        return _frictionless(plt, data)
    figure, axes = plt.subplots(figsize=(6.0, 3.6))
    _draw_paths(plt, axes, data, law, markers=True)
    plt.after_layout(lambda: _exaggeration_note(axes))
    axes.set_title(f"Minimum-time paths, {_law_title(law)}, {data.primary}")
    return figure


def _all_paths(plt, data: StudyData, law: None = None):
    """Figs 2-4 side by side: a panel per drag law, on shared height axes."""
    laws = [law for law in data.laws if law != "none" and data.rows_of(law, data.primary)]
    figure, axes = plt.subplots(
        1, len(laws), figsize=(3.2 * len(laws), 3.6), sharey=True, squeeze=False
    )
    for index, (panel, law) in enumerate(zip(axes[0], laws, strict=True)):
        _draw_paths(plt, panel, data, law, markers=index == 0)
        panel.set_title(_law_title(law))
    for panel in axes[0][1:]:
        panel.set_ylabel("")
    plt.after_layout(lambda: _exaggeration_note(axes[0][0]))
    return figure


def _draw_paths(plt, axes, data: StudyData, law: str, markers: bool) -> None:
    """The paths of ``law`` for each coefficient, their troughs and the cycloid, on ``axes``.

    ``markers`` adds the end points, troughs and cycloid to the legend. Smaller coefficients
    are drawn above larger ones.
    """
    rows = _subset(data.rows_of(law, data.primary))
    for k, (row, colour) in enumerate(zip(rows, _colours(plt, len(rows)), strict=True)):
        track = data.track(row)
        if track is not None:
            style = {"color": colour, "zorder": _above(len(rows), k)}
            axes.plot(track.x, track.y, **style, label=_label(law, row["c"], data.primary))
            axes.plot(row["lowest_x"], row["lowest_y"], **style, **_TROUGH)
    legend = "no drag (cycloid)" if markers else None
    _reference_paths(axes, data.frictionless(), legend, troughs=markers)
    axes.legend(loc="upper center", frameon=False)


def _reference_paths(axes, problem: Problem, legend: str | None, troughs: bool) -> None:
    """The cycloid and the end points; ``legend`` labels the cycloid and puts the end points
    (and with ``troughs`` the lowest-point marker) in the legend (None leaves them out)."""
    x = np.linspace(problem.x0, problem.x1, 400)
    axes.plot(x, solve_cycloid(problem).sample(x)["y"], **_REFERENCE, label=legend)
    ends = "P0, P1" if legend else None
    axes.plot([problem.x0, problem.x1], [problem.y0, problem.y1], **_ENDS, label=ends)
    if legend and troughs:
        axes.plot([], [], color="0.4", **_TROUGH, label="lowest point")
    axes.set(xlabel="horizontal distance x (m)", ylabel="height y (m)")


def _frictionless(plt, data: StudyData):
    """Without drag: each method's path over the cycloid, and its height error against it."""
    figure, (top, bottom) = _two_panels(plt)
    problem = data.frictionless()
    cycloid = solve_cycloid(problem)
    solvers = [m for m in data.methods if get_method(m).capabilities.kind != "closed_form"]
    rows = [row for m in solvers for row in data.rows_of("none", m)]
    tracks = [(row, data.track(row)) for row in rows]
    tracks = [(row, track) for row, track in tracks if track is not None]
    errors = [track.y - cycloid.sample(track.x)["y"] for _, track in tracks]
    factor, unit = fitting_unit(np.concatenate(errors) if errors else np.zeros(1), "m")
    for k, ((row, track), error) in enumerate(zip(tracks, errors, strict=True)):
        style = {**_METHOD_MARKERS[k % len(_METHOD_MARKERS)], "color": f"C{k}"}
        every = max(1, len(track.x) // MAX_MARKERS)
        label = f"{row['method']}, T = {row['final_time']:.10f} s"
        top.plot(track.x, track.y, linestyle="none", markevery=every, label=label, **style)
        bottom.plot(track.x, error * factor, color=f"C{k}", label=row["method"])
    legend = f"cycloid (closed form), T = {cycloid.final_time:.10f} s"
    _reference_paths(top, problem, legend, troughs=False)
    top.set(xlabel="", title="Paths without drag: each method against the cycloid")
    top.legend(loc="upper center", frameon=False)
    bottom.set(xlabel="horizontal distance x (m)", ylabel=f"y − y_cycloid ({unit})")
    bottom.legend(loc="best", frameon=False)
    plt.after_layout(lambda: _exaggeration_note(top))
    return figure


def _two_panels(plt):
    return plt.subplots(
        2, 1, figsize=(6.0, 5.0), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
    )


def _overlay(plt, data: StudyData, law: str, quantity: str, labels: tuple[str, ...]):
    """Direct and indirect ``quantity`` overlaid (top) and their difference (bottom).

    ``labels`` are the title, the quantity's name, its symbol and its unit. Returns the figure
    and the top axes.
    """
    figure, (top, bottom) = _two_panels(plt)
    pairs = _subset(data.pairs(law, "indirect"))
    title, name, symbol, unit = labels
    shown = _draw_overlay(plt, (top, bottom), pairs, quantity, unit)
    for row, colour, z in zip(*_curve_styles(plt, pairs), strict=True):
        top.plot([], [], color=colour, label=_label(law, row["c"], "indirect"), zorder=z)
    top.plot([], [], "k-", label="indirect (system (24))")
    top.plot([], [], "ko", markersize=2.2, label=f"{data.direct} (direct)")
    top.set(ylabel=f"{name} {symbol} ({shown[0]})", title=f"{title}, {_law_title(law)}")
    top.legend(loc="best", frameon=False, ncol=2)
    bottom.set(xlabel="horizontal distance x (m)", ylabel=f"Δ{symbol} ({shown[1]})")
    note = f"{data.direct} − indirect"
    bottom.text(0.01, 0.97, note, transform=bottom.transAxes, va="top", fontsize=7.5)
    return figure, top


def _curve_styles(plt, pairs: list) -> tuple[list, list, list]:
    """Rows, colours and z-orders of the curves: smaller coefficients above larger ones,
    whose differences are the largest and would hide them."""
    rows = [row for row, _, _ in pairs]
    return rows, _colours(plt, len(pairs)), [_above(len(pairs), k) for k in range(len(pairs))]


def _draw_overlay(plt, panels, pairs: list, quantity: str, unit: str) -> tuple[str, str]:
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


def _direct_vs_indirect(plt, data: StudyData, law: str):
    labels = (f"Path: {data.direct} against indirect", "height", "y", "m")
    figure, top = _overlay(plt, data, law, "y", labels)
    label = top.get_ylabel()
    plt.after_layout(lambda: _exaggeration_note(top, label))
    return figure


def _multiplier(plt, data: StudyData, law: str):
    labels = (f"Multiplier λ: indirect and {data.direct} −p_v/v", "multiplier", "λ", "s³/m²")
    return _overlay(plt, data, law, "lam", labels)[0]


_QUANTITIES = (
    ("final_time", "minimum time (s)"),
    ("depth", "trough depth\ny0 − min y (m)"),
    ("final_speed", "final speed (m/s)"),
)


def _trends(plt, data: StudyData, law: None = None):
    """Minimum time, trough depth and final speed against ``c``, one column per law."""
    laws = [law for law in data.laws if law != "none"] or data.laws
    figure, axes = plt.subplots(
        3, len(laws), figsize=(min(2.6 * len(laws) + 0.8, 9.0), 6.4), squeeze=False, sharex="col"
    )
    problem = data.frictionless()
    exact = solve(problem, "analytic")
    reference = {
        "final_time": exact.final_time,
        "depth": problem.y0 - exact.lowest_point[1],
        "final_speed": exact.final_speed,
    }
    for column, name in enumerate(laws):
        every = [r["c"] for r in data.rows if r["drag"] == name]
        factor, unit = fitting_unit(np.array(every or [0.0]), C_UNITS.get(name, ""))
        _trend_column(axes[:, column], data, name, (problem.y0, factor))
        for panel, (key, label) in zip(axes[:, column], _QUANTITIES, strict=True):
            panel.axhline(reference[key], **_REFERENCE, label="no drag")
            if column == 0:
                panel.set_ylabel(label)
        axes[-1, column].set_xlabel(f"c ({unit})" if unit.strip() else "c")
        axes[0, column].set_title(_law_title(name))
    handles = {}
    for panel in axes[0]:
        for handle, label in zip(*panel.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    axes[0, 0].legend(handles.values(), handles.keys(), loc="best", frameon=False)
    return figure


def _trend_column(panels, data: StudyData, law: str, scales: tuple[float, float]) -> None:
    """The three trends of one law, each method's points, and the unsolved coefficients.

    ``scales`` are the start height ``y0`` and the factor ``c`` is plotted with.
    """
    y0, factor = scales
    for index, method in enumerate(data.methods):
        rows = data.rows_of(law, method)
        if not rows:
            continue
        c = np.array([r["c"] for r in rows]) * factor
        values = {
            "final_time": [r["final_time"] for r in rows],
            "depth": [y0 - r["lowest_y"] for r in rows],
            "final_speed": [r["final_speed"] for r in rows],
        }
        dense = len(c) >= DENSE
        style = {
            **_METHOD_MARKERS[index % len(_METHOD_MARKERS)],
            "color": f"C{index}",
            "linestyle": "-" if dense and index == 0 else "none",
            "label": method,
        }
        if dense:
            style["markersize"] = 0
        for panel, (key, _) in zip(panels, _QUANTITIES, strict=True):
            panel.plot(c, values[key], **style)
    _mark_unsolved(panels, data, law, factor)


def _mark_unsolved(panels, data: StudyData, law: str, factor: float) -> None:
    """Dashed verticals at the coefficients the primary method did not solve, and x limits
    that take in every coefficient of the sweep."""
    failed = data.rows_of(law, data.primary, success=False)
    kinds = {
        "infeasible (energy bound)": [r["c"] for r in failed if r["status"] in _INFEASIBLE],
        "not solved": [r["c"] for r in failed if r["status"] not in _INFEASIBLE],
    }
    for (label, c), colour in zip(kinds.items(), ("C3", "C1"), strict=True):
        for k, value in enumerate(c):
            for panel in panels:
                line = {"color": colour, "linestyle": "--", "linewidth": 0.9}
                panel.axvline(value * factor, **line, label=label if k == 0 else None)
    every = [r["c"] * factor for r in data.rows if r["drag"] == law]
    if every:
        low, high = min(every), max(every)
        margin = 0.05 * (high - low) or 0.05 * abs(high) or 1.0
        panels[-1].set_xlim(low - margin, high + margin)


_BUILDERS = {
    "paths": _paths,
    "paths_all": _all_paths,
    "direct_vs_indirect": _direct_vs_indirect,
    "trends": _trends,
    "multiplier": _multiplier,
}

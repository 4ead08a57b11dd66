"""Publication figures of a study, drawn from its results folder alone (no solving).

* ``paths_<law>``: the optimal paths ``y(x)`` for each coefficient (the paper's Figs 2-4),
  with the frictionless cycloid for reference; ``paths_all``: those panels side by side;
* ``direct_vs_indirect_<law>``: a direct and the indirect path overlaid, and their difference;
* ``trends``: minimum time, trough depth ``y0 - min y`` and final speed against ``c``, a
  column per drag law;
* ``multiplier_<law>``: ``λ(x)`` of the indirect method against the direct costate estimate
  ``λ = -p_v / v`` (model.md), and their difference.

Each is saved as 300 dpi PNG and as PDF (TrueType fonts embedded) under ``figures/``.
matplotlib is imported only here, and pyplot not at all: figures never touch the caller's backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.api import solve
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.problem import Problem
from brach_ocp.studies.compare import Track, common_grid
from brach_ocp.studies.config import DIRECT_METHODS
from brach_ocp.studies.results import ResultsFolder

#: Units of ``c`` per drag law (32)-(34).
UNITS = {"none": "", "constant": "m/s²", "linear": "1/s", "quadratic": "1/m"}
#: The law's formula for titles.
FORMULAS = {"none": "r = 0", "constant": "r = c", "linear": "r = c v", "quadratic": "r = c v²"}
#: At most this many coefficients get a path in one figure (evenly chosen).
MAX_CURVES = 8
#: At most about this many markers on a direct solution's curve.
MAX_MARKERS = 40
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


class StudyData:
    """A results folder as the figures see it: rows, config, and trajectories on demand."""

    def __init__(self, folder: ResultsFolder) -> None:
        self.folder = folder
        self.rows = folder.read_summary()
        config = folder.resolved_config()
        self.problem = config["problem"]
        self.methods = list(config["methods"])
        self.laws = list(dict.fromkeys(sweep["drag"] for sweep in config["sweeps"]))
        direct = [m for m in self.methods if m in DIRECT_METHODS]
        self.direct = direct[0] if direct else None
        self.primary = self.direct or self.methods[0]

    def rows_of(self, law: str, method: str) -> list[dict[str, Any]]:
        """Successful rows of ``law`` and ``method``, by increasing ``c``."""
        rows = [r for r in self.rows if r["drag"] == law and r["method"] == method and r["success"]]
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


def figure_jobs(folder: ResultsFolder, figures: Sequence[str]) -> list[tuple[str, str | None]]:
    """The ``(figure, law)`` drawings a results folder supports, for the figures asked."""
    data = StudyData(folder)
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


def draw_figure(folder: str | Path, job: tuple[str, str | None]) -> list[Path]:
    """Draw one job of :func:`figure_jobs`; returns the PNG and PDF paths."""
    import matplotlib

    results = ResultsFolder(folder)
    data = StudyData(results)
    kind, law = job
    with matplotlib.rc_context(STYLE):
        figure = _BUILDERS[kind](_Figures(), data, law)
        figure.tight_layout(pad=0.4)
        name = kind if law is None else f"{kind}_{law}"
        paths = [results.figures / f"{name}.png", results.figures / f"{name}.pdf"]
        results.figures.mkdir(parents=True, exist_ok=True)
        for path in paths:
            temporary = path.with_name(f".{path.stem}.tmp{path.suffix}")
            figure.savefig(temporary, dpi=DPI)
            temporary.replace(path)
    return paths


class _Figures:
    """The two pyplot calls the builders need, without pyplot's global state or backend.

    Figures are plain :class:`matplotlib.figure.Figure` objects, saved through the Agg
    canvas, so drawing never changes the caller's backend (a Jupyter kernel's, say).
    """

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, figsize=None, **options):
        from matplotlib.figure import Figure

        figure = Figure(figsize=figsize)
        return figure, figure.subplots(nrows, ncols, **options)

    @staticmethod
    def get_cmap(name: str):
        import matplotlib

        return matplotlib.colormaps[name]


def _label(law: str, c: float, method: str) -> str:
    if law == "none":
        return method
    return f"c = {c:g} {UNITS.get(law, '')}".rstrip()


def _law_title(law: str) -> str:
    return "without drag" if law == "none" else f"{law} drag ({FORMULAS.get(law, law)})"


def _subset(rows: list, limit: int = MAX_CURVES) -> list:
    if len(rows) <= limit:
        return rows
    return [rows[k] for k in np.unique(np.linspace(0, len(rows) - 1, limit).round().astype(int))]


def _colours(plt, count: int) -> list:
    return list(plt.get_cmap("viridis")(np.linspace(0.0, 0.85, max(count, 1))))


def _paths(plt, data: StudyData, law: str):
    """Paper Figs 2-4: the optimal paths of one law, one per coefficient."""
    figure, axes = plt.subplots(figsize=(6.0, 3.6))
    _draw_paths(plt, axes, data, law)
    axes.set_title(f"Minimum-time paths, {_law_title(law)}, {data.primary}")
    return figure


def _all_paths(plt, data: StudyData, law: None = None):
    """Figs 2-4 side by side: a panel per drag law, on shared height axes."""
    laws = [law for law in data.laws if law != "none" and data.rows_of(law, data.primary)]
    figure, axes = plt.subplots(
        1, len(laws), figsize=(3.2 * len(laws), 3.4), sharey=True, squeeze=False
    )
    for panel, law in zip(axes[0], laws, strict=True):
        _draw_paths(plt, panel, data, law)
        panel.set_title(_law_title(law))
    for panel in axes[0][1:]:
        panel.set_ylabel("")
    return figure


def _draw_paths(plt, axes, data: StudyData, law: str) -> None:
    """The paths of ``law`` for each coefficient, their troughs and the cycloid, on ``axes``."""
    rows = _subset(data.rows_of(law, data.primary))
    for row, colour in zip(rows, _colours(plt, len(rows)), strict=True):
        track = data.track(row)
        if track is not None:
            axes.plot(track.x, track.y, color=colour, label=_label(law, row["c"], data.primary))
            axes.plot(row["lowest_x"], row["lowest_y"], "o", color=colour, markersize=3)
    problem = data.frictionless()
    x = np.linspace(problem.x0, problem.x1, 400)
    axes.plot(x, solve_cycloid(problem).sample(x)["y"], **_REFERENCE, label="no drag (cycloid)")
    axes.plot([problem.x0, problem.x1], [problem.y0, problem.y1], "ks", markersize=4)
    axes.set(xlabel="horizontal distance x (m)", ylabel="height y (m)")
    axes.legend(loc="best", frameon=False)


def _overlay(
    plt, data: StudyData, law: str, quantity: str, labels: tuple[str, str, str], scale: float
):
    """Direct and indirect ``quantity`` overlaid (top) and their difference (bottom)."""
    figure, (top, bottom) = plt.subplots(
        2, 1, figsize=(6.0, 5.0), sharex=True, gridspec_kw={"height_ratios": [3, 2]}
    )
    pairs = _subset(data.pairs(law, "indirect"))
    for (row, direct, indirect), colour in zip(pairs, _colours(plt, len(pairs)), strict=True):
        shared = common_grid(direct, indirect)
        top.plot(
            indirect.x,
            getattr(indirect, quantity),
            color=colour,
            label=_label(law, row["c"], "indirect"),
        )
        top.plot(
            direct.x,
            getattr(direct, quantity),
            "o",
            color=colour,
            markersize=2.2,
            markevery=max(1, len(direct.x) // MAX_MARKERS),
        )
        if shared is not None and quantity in shared[1]:
            grid, values = shared
            difference = (values[quantity][0] - values[quantity][1]) * scale
            bottom.plot(grid, difference, color=colour)
    top.plot([], [], "k-", label="indirect (system (24))")
    top.plot([], [], "ko", markersize=2.2, label=f"{data.direct} (direct)")
    title, ylabel, unit = labels
    top.set(ylabel=ylabel, title=f"{title}, {_law_title(law)}")
    top.legend(loc="best", frameon=False, ncol=2)
    bottom.set(xlabel="horizontal distance x (m)", ylabel=f"{data.direct} − indirect ({unit})")
    for axes in (top, bottom):
        axes.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
    return figure


def _direct_vs_indirect(plt, data: StudyData, law: str):
    labels = (f"Path: {data.direct} against indirect", "height y (m)", "mm")
    return _overlay(plt, data, law, "y", labels, 1e3)


def _multiplier(plt, data: StudyData, law: str):
    labels = (
        f"Multiplier λ: indirect against the {data.direct} estimate −p_v/v",
        "multiplier λ (s³/m²)",
        "s³/m²",
    )
    return _overlay(plt, data, law, "lam", labels, 1.0)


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
    quantities = [
        ("final_time", "minimum time (s)"),
        ("depth", "trough depth\ny0 − min y (m)"),
        ("final_speed", "final speed (m/s)"),
    ]
    markers = "osd^v<>"
    for column, name in enumerate(laws):
        for index, method in enumerate(data.methods):
            rows = data.rows_of(name, method)
            if not rows:
                continue
            c = np.array([r["c"] for r in rows])
            values = {
                "final_time": [r["final_time"] for r in rows],
                "depth": [problem.y0 - r["lowest_y"] for r in rows],
                "final_speed": [r["final_speed"] for r in rows],
            }
            style = {
                "marker": markers[index % len(markers)],
                "markersize": 3.5 if len(c) <= 25 else 0,
                "linestyle": "-" if index == 0 else "none",
                "label": method,
            }
            for row, (key, _) in enumerate(quantities):
                axes[row, column].plot(c, values[key], **style)
        for row, (key, label) in enumerate(quantities):
            axes[row, column].axhline(reference[key], **_REFERENCE, label="no drag")
            if column == 0:
                axes[row, column].set_ylabel(label)
        unit = UNITS.get(name, "")
        axes[-1, column].set_xlabel(f"c ({unit})" if unit else "c")
        axes[-1, column].ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
        axes[0, column].set_title(_law_title(name))
    axes[0, 0].legend(loc="best", frameon=False)
    return figure


_BUILDERS = {
    "paths": _paths,
    "paths_all": _all_paths,
    "direct_vs_indirect": _direct_vs_indirect,
    "trends": _trends,
    "multiplier": _multiplier,
}

"""Tables for the terminal and ``report.md``, with trends stated from the computed numbers.

Every column of a table has one fixed precision, chosen for what the numbers can say: final
times to 1e-10 s (the methods agree to about 1e-10 relative), heights and speeds to 1 mm and
1 mm/s, the abscissa of the lowest point to 0.1 m (the path is flat there: on the paper's data the
methods place it up to 6 cm apart).
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.api import solve
from brach_ocp.model.problem import Problem
from brach_ocp.studies.results import ResultsFolder, atomic_write

#: What the paper states about the trough depth (section 5, Figs 2-4), to set beside ours.
PAPER_TROUGH = {"constant": "deepens", "linear": "deepens", "quadratic": "rises"}
#: Changes below this (relative to the quantity) count as "no change" when stating a trend.
TREND_TOLERANCE = 1e-9

#: Units of ``c`` per drag law (32)-(34).
C_UNITS = {"none": "", "constant": "m/s²", "linear": "1/s", "quadratic": "1/m"}
#: Units of the columns of ``summary.csv`` (agreement columns ``<metric>_vs_<method>`` by
#: metric) and of ``trajectories/*.csv``; "1" is a dimensionless ratio, "—" not a quantity.
COLUMN_UNITS = {
    "case": "—",
    "drag": "—",
    "c": "m/s², 1/s or 1/m (constant, linear, quadratic)",
    "method": "—",
    "status": "—",
    "success": "—",
    "final_time": "s",
    "lowest_x": "m",
    "lowest_y": "m",
    "final_speed": "m/s",
    "iterations": "—",
    "wall_time": "s",
    "message": "—",
    "warm_start": "—",
    "first_integral_drift": "1",
    "trajectory": "—",
    "dt_rel": "1",
    "max_dy": "m",
    "max_dv": "m/s",
    "max_dlam": "s³/m²",
    "max_dlam_rel": "1",
    "x": "m",
    "y": "m",
    "slope": "1",
    "v": "m/s",
    "t": "s",
    "lam": "s³/m²",
}
#: Columns of ``trajectories/*.csv`` (``lam`` only for the methods that estimate ``λ``).
TRAJECTORY_COLUMNS = ("x", "y", "slope", "v", "t", "lam")
#: The method column's name for the closed-form reference row of :func:`cycloid_row`.
CYCLOID = "cycloid (closed form)"
_METHOD_HEADERS = (
    "method",
    "status",
    "final time (s)",
    "lowest x (m)",
    "lowest y (m)",
    "final speed (m/s)",
    "iterations",
    "wall time (ms)",
)
_DRIFT_HEADER = "first-integral drift"
_PAIR_HEADERS = (
    "pair",
    "|Δt|/t",
    "max |Δy| (m)",
    "max |Δv| (m/s)",
    "max |Δλ| (s³/m²)",
    "max |Δλ| / max |λ|",
)


def _fixed(value: Any, decimals: int) -> str:
    """``value`` with ``decimals`` decimals; "—" for NaN or a missing value."""
    if not isinstance(value, (int, float)) or math.isnan(value):
        return "—"
    return f"{value:.{decimals}f}"


def _small(value: Any) -> str:
    if not isinstance(value, (int, float)) or math.isnan(value):
        return "—"
    return f"{value:.2e}"


def coefficient(law: str, c: float) -> str:
    """A drag coefficient as written in tables and legends.

    Parameters
    ----------
    law : str
        The drag law, which gives the unit (:data:`C_UNITS`).
    c : float
        The coefficient.

    Returns
    -------
    str
        ``1 m/s²``, ``0.01 1/s``, ``2.5e-5 1/m`` (an exponent below 1e-3); ``0`` without drag.
    """
    return f"{_plain_number(c)} {C_UNITS.get(law, '')}".rstrip()


def _plain_number(c: float) -> str:
    """``c`` in its shortest form, with an exponent (``2.5e-5``) below 1e-3."""
    if c != 0 and abs(c) < 1e-3:
        mantissa, exponent = f"{c:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    return f"{c:g}"


def format_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """An aligned plain-text table: text columns left, numeric columns right."""
    widths = [
        max(len(str(h)), *(len(r[k]) for r in rows)) if rows else len(h)
        for k, h in enumerate(headers)
    ]
    numeric = [k > 0 and all(_looks_numeric(r[k]) for r in rows) for k in range(len(headers))]

    def line(cells: Sequence[str]) -> str:
        parts = [
            c.rjust(w) if num else c.ljust(w)
            for c, w, num in zip(cells, widths, numeric, strict=True)
        ]
        return "  ".join(parts).rstrip()

    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def markdown_table(
    headers: Sequence[str], rows: Sequence[Sequence[str]], align: bool = True
) -> str:
    """A GitHub-flavoured Markdown table.

    Parameters
    ----------
    headers : sequence of str
        The header cells.
    rows : sequence of sequence of str
        The body cells.
    align : bool
        Right-align the columns (after the first) whose cells are all numbers.

    Returns
    -------
    str
        The table, one line per row, with ``|`` in cells escaped.
    """
    numeric = [
        align and k > 0 and all(_looks_numeric(r[k]) for r in rows) for k in range(len(headers))
    ]
    rule = ["---:" if num else "---" for num in numeric]
    body = [headers, rule, *rows]
    return "\n".join("| " + " | ".join(cell.replace("|", "\\|") for cell in r) + " |" for r in body)


def _looks_numeric(text: str) -> bool:
    try:
        float(text.replace("—", "nan"))
    except ValueError:
        return False
    return True


def method_table_rows(
    rows: Sequence[dict[str, Any]], with_case: bool = False
) -> tuple[list[str], list[list[str]]]:
    """Headers and cells of the per-method table (``with_case`` adds drag and c).

    A column of the first-integral drift (relative, of ``C`` and ``H``) is added when a row
    has one.
    """
    drift = any(math.isfinite(r.get("first_integral_drift", math.nan)) for r in rows)
    headers = (["drag", "c"] if with_case else []) + list(_METHOD_HEADERS)
    headers += [_DRIFT_HEADER] if drift else []
    cells = []
    for r in rows:
        lead = [r["drag"], coefficient(r["drag"], r["c"])] if with_case else []
        cells.append(
            [
                *lead,
                r["method"],
                r["status"],
                _fixed(r["final_time"], 10),
                _fixed(r["lowest_x"], 1),
                _fixed(r["lowest_y"], 3),
                _fixed(r["final_speed"], 3),
                str(r["iterations"]),
                _fixed(r["wall_time"] * 1000.0, 1),
                *([_small(r.get("first_integral_drift", math.nan))] if drift else []),
            ]
        )
    return headers, cells


def cycloid_row(problem: Problem) -> dict[str, Any]:
    """The frictionless reference as a row of the per-method table.

    Parameters
    ----------
    problem : Problem
        The study's problem; its drag is ignored.

    Returns
    -------
    dict
        The fields :func:`method_table_rows` reads, for the closed-form cycloid between the
        same points (method :data:`CYCLOID`).
    """
    exact = solve(problem.with_(drag="none", c=0.0), "analytic")
    low_x, low_y = exact.lowest_point
    return {
        "drag": "none",
        "c": 0.0,
        "method": CYCLOID,
        "status": str(exact.status),
        "final_time": exact.final_time,
        "lowest_x": low_x,
        "lowest_y": low_y,
        "final_speed": exact.final_speed,
        "iterations": "—",
        "wall_time": math.nan,
    }


def pair_table_rows(
    pairs: Sequence[dict[str, Any]], with_case: bool = False
) -> tuple[list[str], list[list[str]]]:
    """Headers and cells of the agreement table (``with_case`` adds drag and c)."""
    headers = (["drag", "c"] if with_case else []) + list(_PAIR_HEADERS)
    cells = []
    for p in pairs:
        lead = [p["drag"], coefficient(p["drag"], p["c"])] if with_case else []
        metrics = [_small(p[m]) for m in ("dt_rel", "max_dy", "max_dv", "max_dlam", "max_dlam_rel")]
        cells.append([*lead, f"{p['a']} vs {p['b']}", *metrics])
    return headers, cells


def pairs_of_rows(
    rows: Sequence[dict[str, Any]], compare: Sequence[Sequence[str]]
) -> list[dict[str, Any]]:
    """The agreement metrics of summary rows, one entry per case and compared pair."""
    pairs = []
    for row in rows:
        for a, b in compare:
            if row["method"] == a and f"dt_rel_vs_{b}" in row:
                metrics = {
                    m: row.get(f"{m}_vs_{b}", math.nan)
                    for m in ("dt_rel", "max_dy", "max_dv", "max_dlam", "max_dlam_rel")
                }
                pairs.append({"drag": row["drag"], "c": row["c"], "a": a, "b": b, **metrics})
    return pairs


def trend(values: Sequence[float]) -> str:
    """``"increases"``, ``"decreases"``, ``"is constant"`` or ``"is not monotonic"``."""
    steps = [b - a for a, b in itertools.pairwise(values)]
    scale = max(abs(v) for v in values) or 1.0
    up = [s > TREND_TOLERANCE * scale for s in steps]
    down = [s < -TREND_TOLERANCE * scale for s in steps]
    if all(up):
        return "increases"
    if all(down):
        return "decreases"
    if not any(up) and not any(down):
        return "is constant"
    return "is not monotonic"


_TROUGH_WORDS = {"decreases": "deepens", "increases": "rises", "is constant": "stays level"}


def _turn(values: Sequence[float]) -> int | None:
    """Index of the single extremum between two monotonic runs, if ``values`` has one."""
    k = int(np.argmin(values)) if values[1] < values[0] else int(np.argmax(values))
    if 0 < k < len(values) - 1 and all(
        trend(part) in ("increases", "decreases") for part in (values[: k + 1], values[k:])
    ):
        return k
    return None


def trough_statement(law: str, rows: Sequence[dict[str, Any]], method: str) -> str:
    """How the lowest point moves with ``c`` for one law, from the successful rows given.

    States a monotonic trend, or one turn (deepens up to some ``c``, then rises), or that the
    lowest point is not monotonic in ``c``; then sets the paper's statement beside it.
    """
    points = sorted((r["c"], r["lowest_y"]) for r in rows if r["success"])
    if len(points) < 2:
        return f"{law}: fewer than two solved coefficients ({method}); no trend to state."
    c, lows = [_plain_number(p[0]) for p in points], [p[1] for p in points]
    span = f"lowest y {lows[0]:.1f} → {lows[-1]:.1f} m for c = {c[0]} → {c[-1]}, {method}"
    direction = _TROUGH_WORDS.get(trend(lows))
    turn = _turn(lows) if direction is None and len(lows) > 2 else None
    if direction is not None:
        text = f"{law}: the trough {direction} as c increases ({span})"
    elif turn is not None:
        first = _TROUGH_WORDS[trend(lows[: turn + 1])]
        second = _TROUGH_WORDS[trend(lows[turn:])]
        text = (
            f"{law}: the trough {first} as c increases up to c = {c[turn]} (lowest y "
            f"{lows[turn]:.1f} m), then {second} ({span})"
        )
        direction = first
    else:
        text = (
            f"{law}: the trough moves non-monotonically as c increases ({span}; between "
            f"{min(lows):.1f} and {max(lows):.1f} m)"
        )
    claim = PAPER_TROUGH.get(law)
    if claim is not None:
        if claim != direction:
            text += f". The paper states that it {claim}: our numbers differ"
        elif turn is not None:
            text += f". The paper states that it {claim}, which holds up to c = {c[turn]}"
        else:
            text += ". The paper states the same"
    return text + "."


def quantity_statement(
    law: str, rows: Sequence[dict[str, Any]], key: str, label: str, unit: str
) -> str | None:
    """How ``key`` changes with ``c`` for one law, or None with fewer than two points."""
    points = sorted((r["c"], r[key]) for r in rows if r["success"])
    if len(points) < 2:
        return None
    values = [v for _, v in points]
    return f"{label} {trend(values)} with c ({values[0]:.3f} → {values[-1]:.3f} {unit})"


def write_report(
    folder: ResultsFolder, rows: list[dict[str, Any]], figures: Sequence[Path]
) -> Path:
    """Write ``report.md``: problem, results, agreement, trends stated from the data, figures
    with captions, and the units of the data files."""
    config = folder.resolved_config()
    sections = [
        _heading(folder, config, rows),
        _results(config, rows),
        _agreement(config, rows),
        _trends(config, rows),
        _failures(rows),
        _figures(figures),
        _data_files(folder, rows),
    ]
    text = "\n".join(line for section in sections for line in section)
    atomic_write(folder.report_md, text)
    return folder.report_md


def _heading(folder: ResultsFolder, config: dict, rows: list[dict[str, Any]]) -> list[str]:
    versions = json.loads(folder.versions_json.read_text())
    run = json.loads(folder.run_json.read_text())
    p = config["problem"]
    energy = Problem(**p).energy_height
    return [
        f"# {config['title']}",
        "",
        f"Config `{run['config_file']}` (resolved: `config.resolved.yaml`, hash "
        f"`{run['config_hash'][:12]}`); brach-ocp {versions['brach_ocp']}, casadi "
        f"{versions['casadi']}, Ipopt {versions['ipopt']}, Python {versions['python']}.",
        "",
        f"Problem: from P0 = ({p['x0']:g}, {p['y0']:g}) m at v0 = {p['v0']:g} m/s to "
        f"P1 = ({p['x1']:g}, {p['y1']:g}) m, g = {p['g']:g} m/s², energy height "
        f"e = {energy:.3f} m. Methods: {', '.join(config['methods'])}. "
        f"{len(rows)} cases, {sum(not r['success'] for r in rows)} failed.",
        "",
    ]


def _results(config: dict, rows: list[dict[str, Any]]) -> list[str]:
    """The per-method table, led by the closed-form cycloid unless the study solved it."""
    solved = any(r["method"] == "analytic" for r in rows)
    reference = [] if solved else [cycloid_row(Problem(**config["problem"]))]
    lines = ["## Results", "", markdown_table(*method_table_rows(reference + rows, True)), ""]
    if reference:
        lines += [
            f"The `{CYCLOID}` row is the frictionless reference, the cycloid of the paper's "
            "section 2 between the same points (not a case of the study).",
        ]
    lines += [
        "The lowest point is where the slope of the sampled path changes sign. Its abscissa "
        "is given to 0.1 m only: the path is flat there, so that heights that agree to a "
        "micrometre still place it a few centimetres apart from one method to another.",
    ]
    if any(math.isfinite(r.get("first_integral_drift", math.nan)) for r in rows):
        lines += [
            f"The {_DRIFT_HEADER} is the largest change of the first integrals `C` and `H` "
            "along the path, relative to their size (`docs/model.md`); only the indirect "
            "method has it.",
        ]
    return [*lines, ""]


def _agreement(config: dict, rows: list[dict[str, Any]]) -> list[str]:
    pairs = pairs_of_rows(rows, config.get("compare", []))
    if not pairs:
        return []
    return [
        "## Agreement between methods",
        "",
        "Differences over x on a common grid (see `brach_ocp.studies.compare`).",
        "",
        markdown_table(*pair_table_rows(pairs, with_case=True)),
        "",
    ]


def _trends(config: dict, rows: list[dict[str, Any]]) -> list[str]:
    methods = list(config["methods"])
    primary = next((m for m in methods if m != "analytic"), methods[0])
    laws = [law for law in dict.fromkeys(s["drag"] for s in config["sweeps"]) if law != "none"]
    if not laws:
        return []
    lines = ["## Trends with the drag coefficient", ""]
    for law in laws:
        law_rows = [r for r in rows if r["drag"] == law and r["method"] == primary]
        lines.append(f"- {trough_statement(law, law_rows, primary)}")
        others = [
            quantity_statement(law, law_rows, "final_time", "The minimum time", "s"),
            quantity_statement(law, law_rows, "final_speed", "the final speed", "m/s"),
        ]
        if all(others):
            lines.append(f"  {others[0]}; {others[1]}.")
    units = ", ".join(f"{C_UNITS[law]} ({law})" for law in laws if C_UNITS.get(law))
    return [*lines, "", f"c in {units}." if units else "", ""]


def _failures(rows: list[dict[str, Any]]) -> list[str]:
    failed = [r for r in rows if not r["success"]]
    if not failed:
        return []
    lines = ["## Failed cases", ""]
    lines += [f"- `{r['case']}` ({r['status']}): {r['message']}" for r in failed]
    return [*lines, ""]


def _figures(figures: Sequence[Path]) -> list[str]:
    """Each PNG with a numbered caption and a link to its PDF."""
    from brach_ocp.plotting import caption

    pngs = [f for f in figures if f.suffix == ".png"]
    if not pngs:
        return []
    lines = ["## Figures", ""]
    for number, png in enumerate(pngs, start=1):
        lines += [
            f"![{png.stem}](figures/{png.name})",
            "",
            f"**Figure {number}** (`{png.stem}`, [PDF](figures/{png.stem}.pdf)). "
            f"{caption(png.stem)}",
            "",
        ]
    return lines


def _data_files(folder: ResultsFolder, rows: list[dict[str, Any]]) -> list[str]:
    """The units of every column of ``summary.csv`` and ``trajectories/*.csv``."""
    header = folder.summary_csv.read_text(encoding="utf-8").split("\n", 1)[0].split(",")
    plain = [c for c in header if "_vs_" not in c]
    metrics = list(dict.fromkeys(c.split("_vs_")[0] for c in header if "_vs_" in c))
    lines = [
        "## Data files and their units",
        "",
        "`summary.csv`, a row per case and method (its headers, then the unit of each):",
        "",
        markdown_table(plain, [[COLUMN_UNITS.get(c, "—") for c in plain]], align=False),
        "",
    ]
    if metrics:
        lines += [
            "Its agreement columns `<metric>_vs_<other>` compare the row's method with "
            "`<other>` (headers without the suffix, then units):",
            "",
            markdown_table(metrics, [[COLUMN_UNITS.get(c, "—") for c in metrics]], align=False),
            "",
        ]
    lines += [
        "`trajectories/<case>.csv`, the path sampled along x (`lam` is the multiplier λ, "
        "present for every method but the spline method, which has no multipliers):",
        "",
        markdown_table(
            TRAJECTORY_COLUMNS, [[COLUMN_UNITS[c] for c in TRAJECTORY_COLUMNS]], align=False
        ),
        "",
    ]
    return lines

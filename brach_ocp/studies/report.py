"""Tables for the terminal and ``report.md``, with trends stated from the computed numbers."""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.model.problem import Problem
from brach_ocp.studies.results import ResultsFolder, atomic_write

#: What the paper states about the trough depth (section 5, Figs 2-4), to set beside ours.
PAPER_TROUGH = {"constant": "deepens", "linear": "deepens", "quadratic": "rises"}
#: Changes below this (relative to the quantity) count as "no change" when stating a trend.
TREND_TOLERANCE = 1e-9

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
_PAIR_HEADERS = (
    "pair",
    "|Δt|/t",
    "max |Δy| (m)",
    "max |Δv| (m/s)",
    "max |Δλ| (s³/m²)",
    "max |Δλ| / max |λ|",
)


def _number(value: Any, digits: int = 6) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "—"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def _small(value: float) -> str:
    return "—" if math.isnan(value) else f"{value:.2e}"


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


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A GitHub-flavoured Markdown table."""
    numeric = [k > 0 and all(_looks_numeric(r[k]) for r in rows) for k in range(len(headers))]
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
    """Headers and cells of the per-method table (``with_case`` adds drag and c)."""
    headers = (["drag", "c"] if with_case else []) + list(_METHOD_HEADERS)
    cells = []
    for r in rows:
        lead = [r["drag"], _number(r["c"])] if with_case else []
        cells.append(
            [
                *lead,
                r["method"],
                r["status"],
                _number(r["final_time"], 12),
                _number(r["lowest_x"], 7),
                _number(r["lowest_y"], 9),
                _number(r["final_speed"], 8),
                str(r["iterations"]),
                _number(r["wall_time"] * 1000.0, 3),
            ]
        )
    return headers, cells


def pair_table_rows(
    pairs: Sequence[dict[str, Any]], with_case: bool = False
) -> tuple[list[str], list[list[str]]]:
    """Headers and cells of the agreement table (``with_case`` adds drag and c)."""
    headers = (["drag", "c"] if with_case else []) + list(_PAIR_HEADERS)
    cells = []
    for p in pairs:
        lead = [p["drag"], _number(p["c"])] if with_case else []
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
    c, lows = [p[0] for p in points], [p[1] for p in points]
    span = f"lowest y {lows[0]:.1f} → {lows[-1]:.1f} m for c = {c[0]:g} → {c[-1]:g}, {method}"
    direction = _TROUGH_WORDS.get(trend(lows))
    turn = _turn(lows) if direction is None and len(lows) > 2 else None
    if direction is not None:
        text = f"{law}: the trough {direction} as c increases ({span})"
    elif turn is not None:
        first = _TROUGH_WORDS[trend(lows[: turn + 1])]
        second = _TROUGH_WORDS[trend(lows[turn:])]
        text = (
            f"{law}: the trough {first} as c increases up to c = {c[turn]:g} (lowest y "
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
            text += f". The paper states that it {claim}, which holds up to c = {c[turn]:g}"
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
    return f"{label} {trend(values)} with c ({values[0]:.6g} → {values[-1]:.6g} {unit})"


def write_report(
    folder: ResultsFolder, rows: list[dict[str, Any]], figures: Sequence[Path]
) -> Path:
    """Write ``report.md``: problem, results, agreement, trends stated from the data, figures."""
    config = folder.resolved_config()
    versions = json.loads(folder.versions_json.read_text())
    run = json.loads(folder.run_json.read_text())
    methods = list(config["methods"])
    laws = list(dict.fromkeys(s["drag"] for s in config["sweeps"]))
    p = config["problem"]
    energy = Problem(**p).energy_height
    lines = [
        f"# {config['title']}",
        "",
        f"Config `{run['config_file']}` (resolved: `config.resolved.yaml`, hash "
        f"`{run['config_hash'][:12]}`); brach-ocp {versions['brach_ocp']}, casadi "
        f"{versions['casadi']}, Ipopt {versions['ipopt']}, Python {versions['python']}.",
        "",
        f"Problem: from P0 = ({p['x0']:g}, {p['y0']:g}) m at v0 = {p['v0']:g} m/s to "
        f"P1 = ({p['x1']:g}, {p['y1']:g}) m, g = {p['g']:g} m/s², energy height "
        f"e = {energy:.6g} m. Methods: {', '.join(methods)}. "
        f"{len(rows)} cases, {sum(not r['success'] for r in rows)} failed.",
        "",
        "## Results",
        "",
        markdown_table(*method_table_rows(rows, with_case=True)),
        "",
    ]
    pairs = pairs_of_rows(rows, config.get("compare", []))
    if pairs:
        lines += [
            "## Agreement between methods",
            "",
            "Differences over x on a common grid (see `brach_ocp.studies.compare`).",
            "",
            markdown_table(*pair_table_rows(pairs, with_case=True)),
            "",
        ]
    lines += ["## Trends with the drag coefficient", ""]
    primary = next((m for m in methods if m != "analytic"), methods[0])
    for law in laws:
        law_rows = [r for r in rows if r["drag"] == law and r["method"] == primary]
        lines.append(f"- {trough_statement(law, law_rows, primary)}")
        others = [
            quantity_statement(law, law_rows, "final_time", "The minimum time", "s"),
            quantity_statement(law, law_rows, "final_speed", "the final speed", "m/s"),
        ]
        if all(others):
            lines.append(f"  {others[0]}; {others[1]}.")
    lines.append("")
    failed = [r for r in rows if not r["success"]]
    if failed:
        lines += ["## Failed cases", ""]
        lines += [f"- `{r['case']}` ({r['status']}): {r['message']}" for r in failed]
        lines.append("")
    pngs = [f for f in figures if f.suffix == ".png"]
    if pngs:
        lines += ["## Figures", ""]
        for png in pngs:
            lines += [
                f"![{png.stem}](figures/{png.name})",
                "",
                f"[{png.stem}.pdf](figures/{png.stem}.pdf)",
                "",
            ]
    text = "\n".join(lines)
    atomic_write(folder.report_md, text)
    return folder.report_md

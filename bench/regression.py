"""Regression of brach_ocp's numbers between two versions of the code.

Usage: ``python bench/regression.py [OLD_COMMIT [NEW_COMMIT]]`` (defaults ``79f64ee``, the code
before the model redesign, and ``HEAD``). Both commits are checked out as detached git worktrees
in a temporary directory; both are solved at once, each in its own subprocess with ``PYTHONPATH``
set to its worktree, so that each imports its own ``brach_ocp``. The table printed at the end
gives, per method and kind of run, the largest relative difference of each quantity over the
cases and marks those above 1e-10 with ``>``. The worktrees are removed afterwards, also on an
error or an interrupt. ``--report FILE`` also writes the per-run comparison there.

The sub-commands do the steps by hand (``run`` imports whichever ``brach_ocp`` is on the path)::

    PYTHONPATH=/path/to/old python bench/regression.py run old.json
    PYTHONPATH=/path/to/new python bench/regression.py run new.json
    python bench/regression.py compare old.json new.json [report.txt]
    python bench/regression.py chain old.json mid.json new.json    (attribution by commit)

Cases: the paper's nine (``configs/paper.yaml``: drag constant 1, 2, 5; linear .005, .01, .025;
quadratic 2.5e-5, 5e-5, 1.25e-4 from (0, 3000) to (2000, 3000) at 200 m/s, g = 9.81), the
frictionless cycloid (paper data without drag) and the benchmark (``Problem.benchmark()``: from
rest at (0, 10) to (10, 5), g = 9.80665, ``configs/benchmark.yaml``).

Compared: the final time, the lowest point (x and y), the final speed, the costate λ at both
ends and the speed's costate at the start, along the path λ and y where both versions sample
the same grid, and the first integrals C and H of the indirect method.

Kinds of run, and what to expect of each:

``fixed``
    Collocation and multiple shooting with ``accuracy=0`` on 20, 30, 40 and 80 intervals in the
    graph and the time form (one NLP, no refinement), the indirect method with its variant and
    start pinned, and the spline method with ``n`` fixed. Both versions solve the same NLP or
    the same shooting system, so their numbers should agree to round-off: about 1e-13 for the
    direct methods and 1e-12 for the indirect one.
``default`` and ``config``
    Every method with the library's defaults, and collocation with the options of the configs
    (``paper.yaml``: 20 intervals of degree 3; ``benchmark.yaml``: the time form). When the rules
    of mesh refinement change, the accepted mesh changes and the answers move, but only within
    their error estimates (docs/model.md §13): relative differences of 1e-10 to 1e-9 in the
    final time are expected for collocation and multiple shooting at the default accuracy 1e-8.

The lowest point's x is ill-conditioned: in the flat trough of a path, moving the argmin by dx
changes the height only by ½ y'' dx². The last part of the report therefore lists, for each
run whose lowest x moved, the height of each path at the other's argmin and ½ y'' dx²; when
these are as small as the differences of the lowest y, the move is the trough's flatness and
not a different path.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from itertools import pairwise
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from paper_cases import paper_cases  # next to this script

Record = dict[str, Any]
Run = tuple[str, str, dict[str, Any]]
Group = dict[str, tuple[float, str]]

DEFAULT_OLD = "79f64ee"
FLAG = 1e-10
SCRIPT = Path(__file__).resolve()
SUB_COMMANDS = ("run", "compare", "chain")

PAPER = paper_cases()
QUANTS = [
    "final_time",
    "lowest_x",
    "lowest_y",
    "final_speed",
    "lam0",
    "lam1/lam_scale",
    "pv0",
    "lam_path",
    "y_path",
    "C",
    "H",
]
SCALARS = ("final_time", "lowest_x", "lowest_y", "final_speed", "lam0", "pv0")
CHAIN_QUANTS = ("final_time", "lowest_x", "lowest_y", "lam0", "pv0", "C")
GRID_STATS = ("form", "intervals", "n", "variant", "segments", "start")


# ------------------------------------------------------------------ cases and runs


def cases(bo: ModuleType) -> list[tuple[str, Any]]:
    """The (label, problem) pairs solved by every version.

    Parameters
    ----------
    bo : module
        The ``brach_ocp`` package of the version being run.

    Returns
    -------
    list of (str, Problem)
        The paper's nine cases, the frictionless cycloid and the benchmark.
    """
    out = [(f"{d}:{c:g}", bo.Problem.paper(drag=d, c=c)) for d, c in PAPER]
    out.append(("none:0 (cycloid)", bo.Problem.paper(drag="none", c=0.0)))
    out.append(("benchmark", bo.Problem.benchmark()))
    return out


def default_runs(case: str) -> list[Run]:
    """Every applicable method with the library's defaults, and the configs' collocation.

    Parameters
    ----------
    case : str
        Label of the case (see :func:`cases`).

    Returns
    -------
    list of (str, str, dict)
        Run label, method name and options.
    """
    bench = case == "benchmark"
    methods = ["collocation", "multiple_shooting"]
    if not bench:
        methods += ["indirect", "spline"]
    if bench or case.startswith("none"):
        methods = ["analytic", *methods]
    runs: list[Run] = [(f"default/{m}", m, {}) for m in methods]
    if bench:
        label = "default/collocation[benchmark.yaml form=time]"
        runs.append((label, "collocation", {"form": "time"}))
    else:
        config = {"intervals": 20, "degree": 3}
        runs.append(("default/collocation[paper.yaml N=20 d=3]", "collocation", config))
    return runs


def fixed_direct_runs(case: str) -> list[Run]:
    """Collocation and multiple shooting on fixed meshes (``accuracy=0``: one NLP).

    Parameters
    ----------
    case : str
        Label of the case; the benchmark (from rest) is solved in the time form only.

    Returns
    -------
    list of (str, str, dict)
        Run label, method name and options.
    """
    forms = ["time"] if case == "benchmark" else ["graph", "time"]
    return [
        (f"fixed/{m}[{form},N={n}]", m, {"accuracy": 0.0, "intervals": n, "form": form})
        for m in ("collocation", "multiple_shooting")
        for form in forms
        for n in (20, 30, 40, 80)
    ]


def fixed_other_runs(spline_has_accuracy: bool) -> list[Run]:
    """The indirect method with its variant and start pinned, the spline method with n fixed.

    Parameters
    ----------
    spline_has_accuracy : bool
        Whether this version's spline method has an ``accuracy`` option (then set to 0).

    Returns
    -------
    list of (str, str, dict)
        Run label, method name and options.
    """
    runs: list[Run] = [
        (
            "fixed/indirect[single,continuation]",
            "indirect",
            {"variant": "single", "start": "continuation"},
        ),
        (
            "fixed/indirect[multiple,8,continuation]",
            "indirect",
            {"variant": "multiple", "segments": 8, "start": "continuation"},
        ),
    ]
    for n in (10, 20):
        opts: dict[str, Any] = {"n": n}
        if spline_has_accuracy:
            opts["accuracy"] = 0.0
        runs.append((f"fixed/spline[n={n}]", "spline", opts))
    return runs


def runs_for(case: str, spline_has_accuracy: bool) -> list[Run]:
    """All runs of one case, in the order they are solved.

    Parameters
    ----------
    case : str
        Label of the case (see :func:`cases`).
    spline_has_accuracy : bool
        Whether this version's spline method has an ``accuracy`` option.

    Returns
    -------
    list of (str, str, dict)
        Run label, method name and options.
    """
    runs = default_runs(case) + fixed_direct_runs(case)
    if case != "benchmark":
        runs += fixed_other_runs(spline_has_accuracy)
    return runs


# ------------------------------------------------------------------ recording one version


def finite(v: Any) -> float | None:
    """``float(v)``, or None where it is not finite (JSON has no nan)."""
    v = float(v)
    return v if math.isfinite(v) else None


def finite_list(a: Any) -> list[float | None] | None:
    """An array as a list of :func:`finite` values (None stays None)."""
    return None if a is None else [finite(v) for v in np.asarray(a, float)]


def costate_record(s: Any) -> Record:
    """λ at both ends, its largest magnitude and the speed's costate at the start."""
    lam = s.lam
    if lam is None or not lam.size:
        return {"lam0": None, "lam1": None, "lam_scale": None, "pv0": None}
    return {
        "lam0": finite(lam[0]),
        "lam1": finite(lam[-1]),
        "lam_scale": finite(np.nanmax(np.abs(lam))) if np.any(np.isfinite(lam)) else None,
        "pv0": finite(s.costate_v[0]),
    }


def scalar_stats(stats: dict[str, Any]) -> Record:
    """The JSON-representable scalar entries of a solution's stats."""
    scalars = (str, bool, int, float, np.floating, np.integer)
    return {
        k: (finite(v) if isinstance(v, (float, np.floating)) else v)
        for k, v in stats.items()
        if isinstance(v, scalars)
    }


def record(s: Any) -> Record:
    """What is kept of one solution.

    Parameters
    ----------
    s : Solution
        A solution of this version's ``brach_ocp``.

    Returns
    -------
    dict
        Status, scalars, costates, stats, the sampled path and the warm start's mesh.
    """
    low_x, low_y = s.lowest_point
    rec: Record = {
        "status": str(s.status),
        "message": s.message[:160],
        "final_time": finite(s.final_time),
        "lowest_x": finite(low_x),
        "lowest_y": finite(low_y),
        "final_speed": finite(s.final_speed),
        **costate_record(s),
        "stats": scalar_stats(s.stats),
        "x": finite_list(s.x),
        "y": finite_list(s.y),
        "slope": finite_list(s.slope),
        "lam": finite_list(s.lam),
    }
    fi = s.extras.get("first_integrals")
    if isinstance(fi, dict):
        rec["first_integrals"] = {k: finite(v) for k, v in fi.items() if np.isscalar(v)}
    mesh = getattr(getattr(s, "warm_start", None), "mesh", None)
    rec["mesh"] = finite_list(mesh)
    for k in ("error_estimate", "resimulation_estimate"):
        if k in s.stats:
            rec[k] = finite(s.stats[k])
    return rec


def solve_run(bo: ModuleType, problem: Any, method: str, opts: dict[str, Any]) -> Record:
    """Solve one run and record it; an exception is recorded as its status."""
    start = time.perf_counter()
    try:
        rec = record(bo.solve(problem, method, **opts))
    except Exception as error:
        rec = {"status": "exception", "message": repr(error)[:200]}
    rec["options"] = opts
    rec["seconds"] = time.perf_counter() - start
    return rec


def run(out_path: str) -> None:
    """Solve every run with the ``brach_ocp`` on the path and write the records as JSON.

    Parameters
    ----------
    out_path : str
        The JSON file written: ``{"brach_ocp": <package file>, "runs": {key: record}}``.
    """
    import brach_ocp as bo
    from brach_ocp.methods.base import get_method

    spline_fields = {fl.name for fl in dataclasses.fields(get_method("spline").Options)}
    result: Record = {"brach_ocp": bo.__file__, "runs": {}}
    for case, problem in cases(bo):
        for label, method, opts in runs_for(case, "accuracy" in spline_fields):
            key = f"{case} | {label}"
            rec = solve_run(bo, problem, method, opts)
            result["runs"][key] = rec
            print(f"{key:70s} {rec['status']:18s} T={rec.get('final_time')!r}", flush=True)
    with open(out_path, "w") as fh:
        json.dump(result, fh)


# ------------------------------------------------------------------ comparison


def load_runs(path: str | Path) -> dict[str, Record]:
    """The run records of a JSON file written by :func:`run`."""
    with open(path) as fh:
        return json.load(fh)["runs"]


def rel(a: float | None, b: float | None) -> float | None:
    """``|a - b| / max(|a|, |b|)``; 0 where both are missing, None where one is."""
    if a is None or b is None:
        return None if (a is None) != (b is None) else 0.0
    if a == b:
        return 0.0
    return abs(a - b) / max(abs(a), abs(b))


def bracket(x: np.ndarray, xq: float) -> int:
    """Index j of the sample interval [x[j], x[j+1]] holding xq (clipped to the ends)."""
    return int(np.clip(np.searchsorted(x, xq) - 1, 0, len(x) - 2))


def hermite_eval(
    x: Sequence[float], y: Sequence[float], s: Sequence[float] | None, xq: float
) -> float:
    """Cubic Hermite interpolant of the sampled path at xq (linear without slopes).

    Parameters
    ----------
    x, y : sequence of float
        Samples of the path.
    s : sequence of float or None
        Slopes y' at the samples.
    xq : float
        Where the path is evaluated.

    Returns
    -------
    float
        The interpolated height.
    """
    x, y = np.asarray(x), np.asarray(y)
    j = bracket(x, xq)
    h = x[j + 1] - x[j]
    t = (xq - x[j]) / h
    if s is None or len(s) != len(x):
        return y[j] + t * (y[j + 1] - y[j])
    s = np.asarray(s)
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * y[j] + h10 * h * s[j] + h01 * y[j + 1] + h11 * h * s[j + 1]


def curvature_at(x: Sequence[float], s: Sequence[float], xq: float) -> float:
    """y'' at xq: divided difference of the slope samples bracketing it."""
    x, s = np.asarray(x), np.asarray(s)
    j = bracket(x, xq)
    return (s[j + 1] - s[j]) / (x[j + 1] - x[j])


def trough(a: Record, b: Record) -> dict[str, float] | None:
    """Conditioning of the lowest point: each path's height at the other's argmin.

    Parameters
    ----------
    a, b : dict
        Old and new record of one run.

    Returns
    -------
    dict or None
        ``dx`` = x_new - x_old; ``dy_new``, ``dy_old``: the new (old) path's height at the old
        (new) argmin above its own minimum; ``curvature``: the new path's y'' at its argmin;
        ``half_k_dx2`` = ½ y'' dx² and ``k_dx`` = y'' dx. None without slopes or lowest points.
    """
    if not a.get("slope") or not b.get("slope") or None in (a["lowest_x"], b["lowest_x"]):
        return None
    xa, xb = a["lowest_x"], b["lowest_x"]
    dy_b = hermite_eval(b["x"], b["y"], b["slope"], xa) - b["lowest_y"]
    dy_a = hermite_eval(a["x"], a["y"], a["slope"], xb) - a["lowest_y"]
    k = curvature_at(b["x"], b["slope"], xb)
    dx = xb - xa
    return {
        "dx": dx,
        "dy_new": float(dy_b),
        "dy_old": float(dy_a),
        "curvature": float(k),
        "half_k_dx2": float(0.5 * k * dx * dx),
        "k_dx": float(k * dx),
    }


def same_grid(a: Record, b: Record) -> bool:
    """Whether both records sample the path at the same x."""
    xa, xb = a.get("x"), b.get("x")
    return bool(xa and xb and len(xa) == len(xb) and np.allclose(xa, xb, rtol=1e-9, atol=1e-9))


def path_differences(a: Record, b: Record) -> dict[str, float]:
    """Max abs difference over max abs of y and of λ along a common grid."""
    ya, yb = np.array(a["y"], float), np.array(b["y"], float)
    out = {"y_path": float(np.nanmax(np.abs(ya - yb)) / np.nanmax(np.abs(ya)))}
    if a.get("lam") and b.get("lam"):
        la, lb = np.array(a["lam"], float), np.array(b["lam"], float)
        ok = np.isfinite(la) & np.isfinite(lb)
        if ok.any():
            out["lam_path"] = float(np.max(np.abs(la[ok] - lb[ok])) / np.max(np.abs(la[ok])))
    return out


def compare_pair(a: Record, b: Record) -> dict[str, Any]:
    """Relative differences of every quantity of :data:`QUANTS` between two records.

    Parameters
    ----------
    a, b : dict
        Old and new record of one run, both solved.

    Returns
    -------
    dict
        Quantity → relative difference (missing where not comparable), and ``same_grid``.
    """
    out: dict[str, Any] = {q: rel(a.get(q), b.get(q)) for q in SCALARS}
    if a.get("lam1") is not None and b.get("lam1") is not None and a.get("lam_scale"):
        # λ(x1) = 0 (free final speed): relative to the scale of λ, not to itself
        out["lam1/lam_scale"] = abs(a["lam1"] - b["lam1"]) / a["lam_scale"]
    out["same_grid"] = same_grid(a, b)
    if out["same_grid"]:
        out.update(path_differences(a, b))
    fa, fb = a.get("first_integrals") or {}, b.get("first_integrals") or {}
    for k in ("C", "H"):
        if k in fa and k in fb:
            out[k] = rel(fa[k], fb[k])
    return out


def split_key(key: str) -> tuple[str, str, str]:
    """(case, method, kind) of a run key; the configs' collocation runs are kind ``config``."""
    case, label = key.split(" | ")
    kind, rest = label.split("/", 1)
    if label.startswith("default/collocation["):
        kind = "config"
    return case, rest.split("[")[0], kind


def update_max(group: Group, diffs: dict[str, Any], case: str, quants: Sequence[str]) -> None:
    """Keep in group the largest difference of each quantity and the case attaining it."""
    for q in quants:
        v = diffs.get(q)
        if v is not None and (q not in group or v > group[q][0]):
            group[q] = (v, case)


def fmt(v: float | None) -> str:
    """A difference in 8 characters."""
    return "   -    " if v is None else f"{v:8.1e}"


def grid_note(a: Record, b: Record) -> str:
    """The grid settings of both versions (``old->new`` where they differ)."""
    note = ""
    sa, sb = a["stats"], b["stats"]
    for g in GRID_STATS:
        if g in sa or g in sb:
            va, vb = sa.get(g), sb.get(g)
            note += f" {g}={va}" + ("" if va == vb else f"->{vb}")
    mesh = b.get("mesh")
    if mesh and len(set(np.round(np.array(mesh) / mesh[0], 12))) > 1:
        note += " new-mesh-nonuniform"
    return note


@dataclasses.dataclass
class Comparison:
    """Per-run lines, per-group maxima and lowest-point conditioning of two versions."""

    lines: list[str] = dataclasses.field(default_factory=list)
    groups: dict[tuple[str, str], Group] = dataclasses.field(default_factory=dict)
    troughs: list[tuple[str, float, dict[str, float]]] = dataclasses.field(default_factory=list)

    def add(self, key: str, a: Record, b: Record | None) -> None:
        """Compare one run and file it."""
        if b is None:
            self.lines.append(f"{key:78s} missing in new")
            return
        status = a["status"] if a["status"] == b["status"] else f"{a['status']} -> {b['status']}"
        if a["status"] != "solved" or b["status"] != "solved":
            self.lines.append(f"{key:78s} {'(not both solved)':>40s}  {status}")
            return
        c = compare_pair(a, b)
        cells = " ".join(fmt(c.get(q)) for q in QUANTS)
        self.lines.append(f"{key:78s} {cells}  {status}{grid_note(a, b)}")
        case, method, kind = split_key(key)
        update_max(self.groups.setdefault((method, kind), {}), c, case, QUANTS)
        if (c.get("lowest_x") or 0) > FLAG:
            t = trough(a, b)
            if t:
                self.troughs.append((key, c["lowest_x"], t))


def compare_runs(old: dict[str, Record], new: dict[str, Record]) -> Comparison:
    """Compare every run of old with the same run of new."""
    comparison = Comparison()
    for key, a in old.items():
        comparison.add(key, a, new.get(key))
    return comparison


def summary_lines(groups: dict[tuple[str, str], Group]) -> list[str]:
    """The table of maxima per method and kind, in two blocks of quantities."""
    lines = [
        "MAX relative difference per method and run kind (case attaining it); '>' marks > 1e-10"
    ]
    for i, quants in enumerate((QUANTS[:6], QUANTS[6:])):
        lead = f"{'method':18s} {'kind':7s}" if i == 0 else f"{'':26s}"
        lines.append(lead + " " + " ".join(f"{q[:14]:>24s}" for q in quants))
        for (m, kind), g in sorted(groups.items()):
            cells = [summary_cell(g.get(q)) for q in quants]
            lines.append(f"{m:18s} {kind:7s} " + " ".join(cells))
    return lines


def summary_cell(entry: tuple[float, str] | None) -> str:
    """One cell of the summary: the flag, the maximum and the case attaining it."""
    if entry is None:
        return f"{'-':>24s}"
    v, case = entry
    return f"{('>' if v > FLAG else ' ')}{v:7.1e} {case[:14]:>14s}"


def trough_lines(troughs: list[tuple[str, float, dict[str, float]]]) -> list[str]:
    """The lowest-point conditioning of the runs whose lowest x moved."""
    lines = [
        "Lowest-point conditioning where lowest_x moved by > 1e-10 rel: dx = x_new - x_old (m); "
        "height of each path at the other's argmin above its own minimum (m); path curvature y'' "
        "(1/m); 0.5 y'' dx^2 (m); k*dx = the slope change at the trough that moves the argmin by dx"
    ]
    for key, r, t in troughs:
        lines.append(
            f"{key:70s} rel={r:7.1e} dx={t['dx']:+.2e} yN(xO)-minN={t['dy_new']:+.1e} "
            f"yO(xN)-minO={t['dy_old']:+.1e} y''={t['curvature']:.2e} "
            f"0.5y''dx²={t['half_k_dx2']:.1e} y''dx={t['k_dx']:+.1e}"
        )
    return lines


def report_lines(old_path: str | Path, new_path: str | Path, comparison: Comparison) -> list[str]:
    """The full report: per-run differences, the summary and the lowest-point conditioning."""
    head = f"{'case | run':78s} " + " ".join(f"{q[:8]:>8s}" for q in QUANTS) + "  status / grid"
    return [
        f"old: {old_path}   new: {new_path}",
        "rel = |a-b|/max(|a|,|b|); lam1 (λ at x1, = 0) as |Δλ1|/max|λ|; *_path: max abs diff / "
        "max abs, only where both sample the same x grid",
        head,
        *comparison.lines,
        "",
        *summary_lines(comparison.groups),
        "",
        *trough_lines(comparison.troughs),
    ]


def write_text(path: str | Path, lines: list[str]) -> None:
    """Write lines to a text file."""
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def compare(old_path: str, new_path: str, report: str | None = None) -> None:
    """Print (and optionally write) the full comparison of two JSON files of :func:`run`.

    Parameters
    ----------
    old_path, new_path : str
        JSON files of the old and the new version.
    report : str, optional
        Text file the report is also written to.
    """
    lines = report_lines(old_path, new_path, compare_runs(load_runs(old_path), load_runs(new_path)))
    print("\n".join(lines))
    if report:
        write_text(report, lines)


def chain_groups(a: dict[str, Record], b: dict[str, Record]) -> dict[tuple[str, str], Any]:
    """Per (method, kind): the largest differences and the number of status changes."""
    groups: dict[tuple[str, str], Any] = {}
    for key, ra in a.items():
        rb = b.get(key)
        if rb is None:
            continue
        case, method, kind = split_key(key)
        g = groups.setdefault((method, kind), {"status_changes": 0})
        g["status_changes"] += ra["status"] != rb["status"]
        if ra["status"] == "solved" and rb["status"] == "solved":
            update_max(g, compare_pair(ra, rb), case, CHAIN_QUANTS)
    return groups


def chain(paths: Sequence[str]) -> None:
    """Max relative difference per (method, kind) between consecutive versions.

    Parameters
    ----------
    paths : sequence of str
        JSON files of :func:`run`, in the order of the commits (attribution by commit).
    """
    data = [(p, load_runs(p)) for p in paths]
    for (pa, a), (pb, b) in pairwise(data):
        print(f"\n== {pa} -> {pb}")
        head = " ".join(f"{q:>9s}" for q in CHAIN_QUANTS)
        print(f"{'method':18s} {'kind':7s} {head}  status-changes")
        for (m, kind), g in sorted(chain_groups(a, b).items()):
            cells = " ".join(fmt(g[q][0]) + " " if q in g else "    -     " for q in CHAIN_QUANTS)
            print(f"{m:18s} {kind:7s} {cells}  {g['status_changes']}")


# ------------------------------------------------------------------ two commits end to end


class UsageError(Exception):
    """A bad argument (reported in one line, exit code 2)."""


def git(repo: Path, *args: str) -> str:
    """Run a git command in repo and return its stdout (CalledProcessError on failure)."""
    done = subprocess.run(
        ["git", "-C", str(repo), *args], capture_output=True, text=True, check=True
    )
    return done.stdout.strip()


def repo_root() -> Path:
    """The top of the git repository holding this script."""
    return Path(git(SCRIPT.parent, "rev-parse", "--show-toplevel"))


def resolve(repo: Path, commit: str) -> str:
    """The full hash of commit; UsageError if it names no commit."""
    try:
        return git(repo, "rev-parse", "--verify", "--quiet", f"{commit}^{{commit}}")
    except subprocess.CalledProcessError:
        raise UsageError(f"not a commit: {commit!r}") from None


@contextmanager
def worktree(repo: Path, path: Path, commit: str) -> Iterator[Path]:
    """A detached worktree of commit at path, removed (forcibly) on exit."""
    git(repo, "worktree", "add", "--detach", str(path), commit)
    try:
        yield path
    finally:
        git(repo, "worktree", "remove", "--force", str(path))


def start_run(tree: Path, out: Path, log: Path) -> subprocess.Popen:
    """Start this script's ``run`` in a subprocess that imports tree's ``brach_ocp``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    with open(log, "w") as fh:
        return subprocess.Popen(
            [sys.executable, str(SCRIPT), "run", str(out)],
            cwd=tree,
            env=env,
            stdout=fh,
            stderr=subprocess.STDOUT,
        )


def run_versions(trees: Sequence[Path], outs: Sequence[Path], logs: Sequence[Path]) -> None:
    """Run every version at once; RuntimeError (with the log's tail) if one fails.

    Parameters
    ----------
    trees : sequence of Path
        Worktrees, one per version.
    outs, logs : sequence of Path
        The JSON file and the log of each version's run.
    """
    procs: list[subprocess.Popen] = []
    try:
        for tree, out, log in zip(trees, outs, logs, strict=True):
            procs.append(start_run(tree, out, log))
        for proc, log in zip(procs, logs, strict=True):
            if proc.wait() != 0:
                with open(log) as fh:
                    tail = "".join(fh.readlines()[-20:])
                raise RuntimeError(f"run failed (exit {proc.returncode}), log:\n{tail}")
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def check_imported(out: Path, tree: Path) -> None:
    """RuntimeError unless the run of out imported the brach_ocp of tree."""
    with open(out) as fh:
        imported = Path(json.load(fh)["brach_ocp"]).resolve()
    if not imported.is_relative_to(tree.resolve()):
        raise RuntimeError(f"{out.name}: imported {imported}, not the worktree's brach_ocp")


def regress(old: str, new: str, report: str | None) -> None:
    """Solve both commits in worktrees, print the summary table and remove the worktrees.

    Parameters
    ----------
    old, new : str
        Commits (anything ``git rev-parse`` accepts).
    report : str, optional
        Text file the full per-run report is written to.
    """
    repo = repo_root()
    commits = [resolve(repo, old), resolve(repo, new)]
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="brach-regression-") as tmp:
        names = ("old", "new")
        outs = [Path(tmp, f"{n}.json") for n in names]
        logs = [Path(tmp, f"{n}.log") for n in names]
        with (
            worktree(repo, Path(tmp, "old"), commits[0]) as t_old,
            worktree(repo, Path(tmp, "new"), commits[1]) as t_new,
        ):
            print(f"old {old} = {commits[0][:10]}, new {new} = {commits[1][:10]}; solving both")
            run_versions([t_old, t_new], outs, logs)
            for out, tree in zip(outs, (t_old, t_new), strict=True):
                check_imported(out, tree)
        comparison = compare_runs(load_runs(outs[0]), load_runs(outs[1]))
    print("\n".join(summary_lines(comparison.groups)))
    if report:
        names = [f"{c} ({h[:10]})" for c, h in zip((old, new), commits, strict=True)]
        write_text(report, report_lines(*names, comparison))
    print(f"runtime {time.perf_counter() - start:.0f} s")


# ------------------------------------------------------------------ command line


def parser() -> argparse.ArgumentParser:
    """The parser of the two-commit regression (the sub-commands are listed in its epilog)."""
    p = argparse.ArgumentParser(
        prog="regression.py",
        description="Compare brach_ocp's numbers (final time, lowest point, costates) between "
        "two commits, each solved in its own git worktree.",
        epilog="sub-commands for manual use: 'run OUT.json' (with the brach_ocp on PYTHONPATH), "
        "'compare OLD.json NEW.json [REPORT]', 'chain A.json B.json [...]'",
    )
    p.add_argument(
        "old",
        nargs="?",
        default=DEFAULT_OLD,
        metavar="OLD_COMMIT",
        help=f"old commit (default {DEFAULT_OLD}, before the model redesign)",
    )
    p.add_argument(
        "new", nargs="?", default="HEAD", metavar="NEW_COMMIT", help="new commit (default HEAD)"
    )
    p.add_argument("--report", metavar="FILE", help="also write the per-run report to FILE")
    return p


def sub_command(argv: Sequence[str]) -> None:
    """Run one of :data:`SUB_COMMANDS` (argv[0]) with its arguments."""
    p = argparse.ArgumentParser(prog=f"regression.py {argv[0]}")
    if argv[0] == "run":
        p.add_argument("out", metavar="OUT.json")
        run(p.parse_args(argv[1:]).out)
    elif argv[0] == "compare":
        p.add_argument("old", metavar="OLD.json")
        p.add_argument("new", metavar="NEW.json")
        p.add_argument("report", nargs="?", metavar="REPORT")
        args = p.parse_args(argv[1:])
        compare(args.old, args.new, args.report)
    else:
        p.add_argument("paths", nargs="+", metavar="JSON")
        chain(p.parse_args(argv[1:]).paths)


def main(argv: Sequence[str]) -> int:
    """Entry point; returns the exit code."""
    if argv and argv[0] in SUB_COMMANDS:
        sub_command(argv)
        return 0
    args = parser().parse_args(argv)
    try:
        regress(args.old, args.new, args.report)
    except UsageError as error:
        print(f"regression.py: error: {error}", file=sys.stderr)
        return 2
    except RuntimeError as error:
        print(f"regression.py: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("regression.py: interrupted (worktrees removed)", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

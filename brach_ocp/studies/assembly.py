"""After the solving: the summary rows with their agreement metrics, and the figures."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.studies.compare import METRICS, Track, agreement
from brach_ocp.studies.config import StudyConfig
from brach_ocp.studies.plan import Case
from brach_ocp.studies.pool import WorkerPool
from brach_ocp.studies.results import ResultsFolder


def assemble(config: StudyConfig, folder: ResultsFolder, cases: list[Case]) -> list[dict[str, Any]]:
    """Summary rows ordered by law, ``c``, method, with the agreement metrics of each pair."""
    methods = list(config.methods)
    laws = list(config.laws)
    rows = folder.case_rows(case.id for case in cases)
    rows.sort(key=lambda r: (laws.index(r["drag"]), r["c"], methods.index(r["method"])))
    by_key = {(r["drag"], r["c"], r["method"]): r for r in rows}
    for law in laws:
        for c in config.coefficients(law):
            for a, b in config.compare:
                row_a, row_b = by_key.get((law, c, a)), by_key.get((law, c, b))
                if row_a is None or row_b is None:
                    continue
                metrics = agreement(_track(config, folder, row_a), _track(config, folder, row_b))
                for metric in METRICS:
                    row_a[f"{metric}_vs_{b}"] = metrics[metric]
                    row_b[f"{metric}_vs_{a}"] = metrics[metric]
    return rows


def _track(config: StudyConfig, folder: ResultsFolder, row: dict[str, Any]) -> Track:
    """The stored track of a row; for ``analytic``, with the exact cycloid to evaluate."""
    columns = folder.trajectory(row["case"]) or {}
    empty = np.empty(0)
    exact = None
    if row["method"] == "analytic" and row["success"]:
        exact = solve_cycloid(config.make_problem(row["drag"], row["c"])).sample
    return Track(
        bool(row["success"]),
        float(row["final_time"]),
        columns.get("x", empty),
        columns.get("y", empty),
        columns.get("v", empty),
        columns.get("lam"),
        exact,
    )


def _draw_job(folder: Path, job: tuple[str, str | None], send: Callable[[Any], bool]) -> None:
    """Worker side of :func:`draw`: draw one figure job and send it with its paths."""
    from brach_ocp.plotting import draw_figure

    send((job, draw_figure(folder, job)))


def draw(folder: ResultsFolder, figures: Sequence[str], workers: int) -> list[Path]:
    """Draw the figures of a results folder, in parallel on ``workers`` processes."""
    if not figures:
        return []
    from brach_ocp.plotting import draw_figure, figure_jobs

    jobs = figure_jobs(folder, figures)
    if workers > 1 and len(jobs) > 1:
        work = [(_draw_job, (folder.path, job)) for job in jobs]
        with WorkerPool(min(workers, len(jobs)), work) as pool:
            drawn = dict(pool.items())
        done = [drawn[job] for job in jobs]
    else:
        done = [draw_figure(folder.path, job) for job in jobs]
    return [path for paths in done for path in paths]

"""The glide's kind of study (:class:`~brach_ocp.studies.kinds.StudyKind`): the paper's
problem swept over drag laws and coefficients (:mod:`brach_ocp.studies.config`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from brach_ocp.model.problem import Problem
from brach_ocp.results.files import SUMMARY_COLUMNS
from brach_ocp.results.folder import ResultsFolder
from brach_ocp.solution import Solution
from brach_ocp.studies.assembly import assemble
from brach_ocp.studies.glide_figures import draw_figure, figure_jobs
from brach_ocp.studies.kinds import Case
from brach_ocp.studies.report import TRAJECTORY_COLUMNS, write_report


class GlideKind:
    """The glide: a :class:`Problem` per case, a chain per drag law and method; its summary
    rows by :func:`~brach_ocp.studies.assembly.assemble`, its figures by
    :mod:`brach_ocp.plotting` (told the methods' kinds, :mod:`~brach_ocp.studies.glide_figures`),
    its report by :func:`~brach_ocp.studies.report.write_report`."""

    name = "glide"
    methods_together = False
    summary_columns = SUMMARY_COLUMNS

    @property
    def figures(self) -> tuple[str, ...]:
        """The figures of :mod:`brach_ocp.plotting` (:data:`~brach_ocp.studies.config.FIGURES`)."""
        from brach_ocp.studies.config import FIGURES

        return FIGURES

    def build(self, case: Case) -> Problem:
        """``Problem(**problem, drag=..., c=...)``."""
        return Problem(**case.problem, **case.values)

    def recipe(self, case: Case) -> None:
        """None: a glide problem is stored by its own fields."""
        return None

    def passes_on(self, case: Case, solution: Solution) -> bool:
        """Every success passes on."""
        return solution.success

    def row(self, case: Case, solution: Solution) -> dict[str, Any]:
        """:meth:`Solution.summary`, the message, the case's law and ``c``, and the largest
        first-integral drift where the method measures it."""
        row = {**solution.summary(), "message": solution.message}
        row["drag"], row["c"] = case.values["drag"], case.values["c"]
        drift = solution.extras.get("first_integral_drift")
        if isinstance(drift, dict) and drift:
            row["first_integral_drift"] = float(max(drift.values()))
        return row

    def trajectory(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """:data:`TRAJECTORY_COLUMNS` of the sampled path (none without one)."""
        n = solution.x.size
        if n == 0:
            return {}
        columns = {name: getattr(solution, name) for name in TRAJECTORY_COLUMNS}
        return {k: v for k, v in columns.items() if v is not None and np.size(v) == n}

    def simulated(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """None: the glide's figures draw no re-simulated path."""
        return {}

    assemble = staticmethod(assemble)
    figure_jobs = staticmethod(figure_jobs)
    draw_figure = staticmethod(draw_figure)
    write_report = staticmethod(write_report)

    def show(self, folder: ResultsFolder) -> str:
        """The results table, the agreement table and a count of the rows."""
        from brach_ocp.studies.tables import (
            format_table,
            method_table_rows,
            pair_table_rows,
            pairs_of_rows,
        )

        rows, note = _rows_of(folder)
        lines = [format_table(*method_table_rows(rows, with_case=True))]
        pairs = pairs_of_rows(rows, folder.resolved_config().get("compare", []))
        if pairs:
            lines += ["", format_table(*pair_table_rows(pairs, with_case=True))]
        failed = sum(not row["success"] for row in rows)
        lines += ["", f"{len(rows)} rows, {failed} failed, in {folder.path}{note}"]
        return "\n".join(lines) + "\n"


def _rows_of(folder: ResultsFolder) -> tuple[list[dict[str, Any]], str]:
    """The summary's rows, or those of the finished cases of an unfinished run (and a note)."""
    from brach_ocp.results.errors import StudyError

    if folder.summary_csv.exists():
        return folder.read_summary(), ""
    finished = sorted(folder.finished())
    if not finished:
        raise StudyError(
            f"{folder.path}: no summary.csv and no finished cases; is it a results folder?"
        )
    return folder.case_rows(finished), " (an unfinished run: continue it with run --resume)"


#: The glide's kind.
GLIDE = GlideKind()

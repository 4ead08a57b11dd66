"""Running a study: plan the cases, solve them, write the results folder, draw, report.

The work is split along its concerns: :mod:`~brach_ocp.studies.plan` (the cases and their
warm-started blocks), :mod:`~brach_ocp.studies.solving` (one case, one block),
:mod:`~brach_ocp.studies.executors` (serial, process pool or Dask),
:mod:`~brach_ocp.studies.assembly` (summary rows and figures) and
:mod:`~brach_ocp.studies.progress`. This module runs them in order and holds the results
folder's lock meanwhile.

Only this process writes to the results folder, one case at a time, as each one finishes
(the workers of a pool write only figures). On a pool, each figure is drawn as soon as its
cases are finished, while the others are solved; a figure drawn from the same data before
is not drawn again (:class:`~brach_ocp.studies.assembly.Figures`). A run stopped by SIGINT
or SIGTERM (:mod:`~brach_ocp.studies.signals`) keeps every case written so far and raises
:class:`~brach_ocp.studies.signals.Interrupted`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from brach_ocp.results.folder import ResultsFolder
from brach_ocp.studies.assembly import Figures, draw
from brach_ocp.studies.executors import Executor, worker_count
from brach_ocp.studies.kinds import Case, StudyConfigLike
from brach_ocp.studies.loading import study_kind
from brach_ocp.studies.plan import Task, pending_tasks, plan, stores_warm
from brach_ocp.studies.pool import WorkerError
from brach_ocp.studies.progress import Progress, note
from brach_ocp.studies.signals import handled
from brach_ocp.studies.solving import Outcome

__all__ = ["RunReport", "WorkerError", "run_study"]


@dataclass
class RunReport:
    """What a run did: counts, failures, timings, and where the results are.

    ``solve_time`` is the seconds spent solving (and writing the cases) up to the last case,
    ``draw_time`` the seconds after it: assembling the summary, drawing the figures not drawn
    meanwhile and writing the report. ``figures`` are the files of every figure of the study,
    ``drawn`` those of them drawn by this run (the others were kept: their data did not
    change). ``solved_at`` is the :func:`time.perf_counter` reading
    when the last case was written (when the solving ended, if none was).
    """

    folder: Path
    source: str
    total: int
    solved_now: int
    skipped: int
    failed: list[tuple[str, str]]
    complete: bool
    solve_time: float
    mode: str
    draw_time: float = 0.0
    solved_at: float = 0.0
    figures: list[Path] = field(default_factory=list)
    drawn: list[Path] = field(default_factory=list)

    def paragraph(self) -> str:
        """A one-paragraph account for the terminal."""
        text = (
            f"{self.source}: {self.solved_now} case{'s' * (self.solved_now != 1)} solved in "
            f"{self.solve_time:.1f} s ({self.mode})"
        )
        if self.skipped:
            text += f", {self.skipped} already finished and skipped"
        text += f"; {self.total} in the study."
        if self.failed:
            shown = ", ".join(f"{case} ({status})" for case, status in self.failed[:3])
            more = f" and {len(self.failed) - 3} more" if len(self.failed) > 3 else ""
            text += (
                f" {len(self.failed)} failed: {shown}{more} (status and message in summary.csv)."
            )
        else:
            text += " None failed."
        if self.complete:
            text += (
                f" {self._written()} in {self.draw_time:.1f} s. Results in {self.folder}/: "
                "summary.csv, report.md, trajectories/, figures/."
            )
        else:
            left = self.total - self.solved_now - self.skipped
            text += (
                f" Stopped with {left} case{'s' * (left != 1)} left; the finished ones are in "
                f"{self.folder}/cases/: continue with --resume."
            )
        return text

    def _written(self) -> str:
        """What the end of the run wrote: the summary, the report and the figures drawn."""
        drawn, kept = len(self.drawn), len(self.figures) - len(self.drawn)
        if not self.figures:
            return "Summary and report written"
        if not drawn:
            return (
                f"Summary and report written, no figure drawn (the {kept} figure "
                f"file{'s' * (kept != 1)} kept: their data did not change)"
            )
        text = f"Summary, report and {drawn} figure file{'s' * (drawn != 1)} written"
        return text + (f" ({kept} kept: their data did not change)" if kept else "")


def run_study(
    config: StudyConfigLike,
    out: str | Path | None = None,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: str = "none",
    max_cases: int | None = None,
) -> RunReport:
    """Run a study: solve every case, write the results folder, draw figures, write the report.

    Parameters
    ----------
    config : StudyConfigLike
        A validated config of any kind (:func:`~brach_ocp.studies.loading.load_study`).
    out : path, optional
        Results folder; default ``config.output``.
    workers : int, optional
        Worker processes; 1 runs serially here; default one per core. At most one per
        block of cases and per core start (:func:`~brach_ocp.studies.executors.worker_count`).
    dask : str, optional
        ``"local"`` for a new LocalCluster, or a scheduler address ``tcp://host:8786``.
    resume : bool
        Keep the finished cases of an earlier run of the same config and solve the rest;
        every stored case must match its case definition here.
    force : bool
        Run even into a folder that holds another config's results (they are replaced).
    progress : str
        ``"bar"``, ``"lines"`` (a line every few seconds) or ``"none"`` on stderr.
    max_cases : int, optional
        Record at most this many newly solved cases (resume later); cases that were in
        flight on other workers when the limit was reached are dropped.

    Raises
    ------
    StudyError
        For a folder conflict (another config's results, a folder in use by another run,
        stored cases of another definition, no permission), a missing Dask install or an
        unreachable scheduler, before anything is written.
    WorkerError
        If a worker process dies; the cases finished before are kept for ``resume``.
    Interrupted
        On SIGINT or SIGTERM; the cases finished before are kept for ``resume``.

    Notes
    -----
    Worker processes start by ``forkserver`` (or ``spawn``): a script that calls this with
    ``workers > 1`` must do so under ``if __name__ == "__main__":``.
    """
    if out is not None:
        config = config.with_output(str(out))
    folder = ResultsFolder(config.output)
    folder.check(config.digest, resume, force)
    blocks = plan(config, study_kind(config))
    with handled():
        executor = Executor(workers, dask, len(blocks), progress)
        try:
            with folder.locked():
                folder.check(config.digest, resume, force, locked=True)  # again, under the lock
                report, figures = _solve(
                    config, folder, blocks, executor, resume, progress, max_cases
                )
                if report.complete:
                    _finish(
                        config, folder, blocks, report, worker_count(workers), progress, figures
                    )
        finally:
            executor.close()
    return report


def _solve(
    config: StudyConfigLike,
    folder: ResultsFolder,
    blocks: list[list[Case]],
    executor: Executor,
    resume: bool,
    progress: str,
    max_cases: int | None,
) -> tuple[RunReport, Figures]:
    """Prepare the folder and solve the cases not finished yet; the figures to draw.

    On a process pool, the figures whose cases are all finished are drawn meanwhile.
    """
    clock = time.perf_counter()
    if resume and folder.stored_digest() == config.digest:
        folder.verify_cases({case.id: case.digest for block in blocks for case in block})
    kind = study_kind(config)
    folder.start(config.resolved(), config.digest, config.source, resume, kind.name)
    finished = folder.finished() if resume else set()
    tasks = pending_tasks(blocks, finished, folder)
    cases = [case for block in blocks for case in block]
    figures = Figures(folder, kind, config.figures, cases, finished)
    report = _execute(config, folder, blocks, tasks, executor, progress, max_cases, figures)
    report.solve_time = report.solved_at - clock
    return report, figures


def _finish(
    config: StudyConfigLike,
    folder: ResultsFolder,
    blocks: list[list[Case]],
    report: RunReport,
    workers: int,
    progress: str,
    figures: Figures,
) -> None:
    """Write the summary, draw the figures not drawn yet and write the report of a complete run."""
    kind = study_kind(config)
    if config.figures:
        names = ", ".join(config.figures)
        note(progress, f"solving done; writing the summary and drawing what changed of ({names})")
    rows = kind.assemble(config, folder, [case for block in blocks for case in block])
    folder.write_summary(rows, kind.summary_columns)
    folder.drop_warm_starts()
    report.figures = draw(folder, kind, config.figures, workers, figures)
    report.drawn = [path for path in report.figures if path.stem in figures.drawn_now]
    kind.write_report(folder, rows, report.figures)
    report.draw_time = time.perf_counter() - report.solved_at


def _execute(
    config: StudyConfigLike,
    folder: ResultsFolder,
    blocks: list[list[Case]],
    tasks: list[Task],
    executor: Executor,
    progress: str,
    max_cases: int | None,
    figures: Figures,
) -> RunReport:
    """Solve ``tasks``, writing each case as it finishes; the report of what was done.

    On a process pool its workers draw ``figures`` as their cases finish.
    """
    all_cases = [case for block in blocks for case in block]
    redo = {case.id for task in tasks for case in task.cases[task.known :]}
    skipped = sum(case.id not in redo for case in all_cases)
    bar = Progress(len(all_cases), skipped, progress)
    solved, solved_at = 0, 0.0

    stored = {
        case.id for block in blocks for k, case in enumerate(block) if stores_warm(k, len(block))
    }

    def emit(outcome: Outcome) -> bool:
        nonlocal solved, solved_at
        if max_cases is not None and solved >= max_cases:
            return False  # in flight when the limit was reached: not recorded, solved on resume
        folder.write_case(
            outcome.case, outcome.row, outcome.trajectory, outcome.digest, outcome.simulated
        )
        if outcome.warm is not None and outcome.case in stored:
            folder.write_warm(outcome.case, outcome.warm)
        solved, solved_at = solved + 1, time.perf_counter()
        bar.update()
        return max_cases is None or solved < max_cases

    try:
        executor.run(tasks, emit, figures if config.figures else None)
    except BaseException:
        bar.close(last_line=False)
        raise
    bar.close()
    solved_at = solved_at or time.perf_counter()
    rows = folder.case_rows(case.id for case in all_cases)
    failed = [(row["case"], row["status"]) for row in rows if not row["success"]]
    complete = len(rows) == len(all_cases)
    return RunReport(
        folder.path,
        config.source,
        len(all_cases),
        solved,
        skipped,
        failed,
        complete,
        0.0,
        executor.mode,
        solved_at=solved_at,
    )

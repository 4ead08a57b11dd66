"""Running a study: cases, warm-started chains, and serial, process-pool or Dask execution.

A case is one (drag law, coefficient, method). The cases of one law and method, ordered by
``c``, form a chain solved by continuation: each case starts from the last successful solution
before it in the chain (``initial_guess``), the first one cold. Chains are cut into blocks of
``block_size`` consecutive cases (a config value, never the worker count), and each block
starts cold. Every execution mode solves exactly these blocks with exactly these warm starts,
so a run's results are identical case by case whether it ran serially, in a process pool or on
Dask, and whether or not it was interrupted and resumed.

Execution:

* serial: in this process;
* process pool (``workers > 1``): whole blocks go to worker processes, which keep their built
  solvers (cached per process) from block to block and stream each finished case back;
* Dask (``dask="local"`` or a scheduler address): one task per case, chained on the previous
  case of its block, so the warm start travels with the task graph.

Only this process writes to the results folder, one case at a time, as each one finishes.
"""

from __future__ import annotations

import copy
import math
import multiprocessing
import os
import pickle
import queue
import shutil
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from brach_ocp.api import solve
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, failure
from brach_ocp.studies.compare import METRICS, Track, agreement
from brach_ocp.studies.config import StudyConfig
from brach_ocp.studies.results import ResultsFolder, StudyError, trajectory_csv

#: Seconds to wait for a Dask scheduler.
DASK_TIMEOUT = 10.0
#: Trajectory columns, in file order (``lam`` only where the method provides it).
TRAJECTORY_COLUMNS = ("x", "y", "slope", "v", "t", "lam")

# Solves in one process are serialised: built solvers are shared, per process, by all threads.
_SOLVE_LOCK = threading.Lock()


@dataclass(frozen=True, eq=False)
class Case:
    """One solve of a study: a drag law, a coefficient and a method with its options."""

    id: str
    drag: str
    c: float
    method: str
    problem: dict[str, float] = field(repr=False)
    options: dict[str, Any] = field(repr=False)

    def make_problem(self) -> Problem:
        """The :class:`Problem` of this case."""
        return Problem(**self.problem, drag=self.drag, c=self.c)


@dataclass
class Outcome:
    """A finished case as it travels back: its row, its trajectory and the next warm start.

    ``warm`` is what the next case of the block starts from: this case's solution if it
    succeeded, otherwise the warm start this case itself received.
    """

    case: str
    row: dict[str, Any]
    trajectory: str
    warm: bytes | None


Task = tuple[list[Case], bytes | None]
Emit = Callable[[Outcome], bool]


def case_id(law: str, index: int, method: str, count: int) -> str:
    """``<law>-<index>-<method>``, the index zero-padded to sort in ``c`` order."""
    return f"{law}-{index:0{max(4, len(str(count - 1)))}d}-{method}"


def plan(config: StudyConfig) -> list[list[Case]]:
    """The blocks of a study, in a fixed order: law, then method, then ``c``."""
    blocks = []
    for law in config.laws:
        coefficients = config.coefficients(law)
        for method, options in config.methods.items():
            chain = [
                Case(
                    case_id(law, k, method, len(coefficients)),
                    law,
                    c,
                    method,
                    config.problem,
                    options,
                )
                for k, c in enumerate(coefficients)
            ]
            size = config.block_size
            blocks += [chain[start : start + size] for start in range(0, len(chain), size)]
    return blocks


# -- one case ------------------------------------------------------------------------------
def pack_warm(solution: Solution) -> bytes:
    """A solution as bytes for a warm start elsewhere; the problem travels as its fields.

    Extras that cannot be pickled are left out (in every execution mode alike).
    """
    problem = solution.problem
    fields = {
        **{k: getattr(problem, k) for k in ("x0", "y0", "x1", "y1", "v0", "g", "c")},
        "drag": problem.drag_name,
    }
    state = copy.copy(solution)
    state.problem = None
    try:
        return pickle.dumps((fields, state), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:
        state.extras = {k: v for k, v in state.extras.items() if _picklable(v)}
        return pickle.dumps((fields, state), protocol=pickle.HIGHEST_PROTOCOL)


def unpack_warm(data: bytes) -> Solution:
    """The solution packed by :func:`pack_warm`."""
    fields, state = pickle.loads(data)
    state.problem = Problem(**fields)
    return state


def _picklable(value: Any) -> bool:
    try:
        pickle.dumps(value)
    except Exception:
        return False
    return True


def solve_case(case: Case, previous: bytes | Outcome | None = None) -> Outcome:
    """Solve one case from the warm start ``previous`` (bytes, or the previous Outcome).

    A method that raises is recorded as a failed case, never propagated: a sweep goes on.
    """
    warm = previous.warm if isinstance(previous, Outcome) else previous
    problem = case.make_problem()
    guess = unpack_warm(warm) if warm is not None else None
    with _SOLVE_LOCK:
        try:
            solution = solve(problem, method=case.method, initial_guess=guess, **case.options)
        except Exception as error:
            solution = failure(
                problem,
                case.method,
                Status.SOLVER_FAILED,
                f"the method raised {type(error).__name__}: {error}",
            )
    columns = _trajectory_columns(solution)
    row = case_row(case, solution, guess is not None, bool(columns))
    trajectory = trajectory_csv(columns) if columns else ""
    return Outcome(case.id, row, trajectory, pack_warm(solution) if solution.success else warm)


def _trajectory_columns(solution: Solution) -> dict[str, np.ndarray]:
    n = solution.x.size
    if n == 0:
        return {}
    columns = {name: getattr(solution, name) for name in TRAJECTORY_COLUMNS}
    return {k: v for k, v in columns.items() if v is not None and np.size(v) == n}


def case_row(
    case: Case, solution: Solution, warm_start: bool, has_trajectory: bool
) -> dict[str, Any]:
    """The summary row of a solved case (plain JSON types)."""
    row: dict[str, Any] = {"case": case.id}
    for key, value in {**solution.summary(), "message": solution.message}.items():
        row[key] = _plain(value)
    row["drag"], row["c"] = case.drag, case.c
    row["warm_start"] = warm_start
    drift = solution.extras.get("first_integral_drift")
    if isinstance(drift, dict) and drift:
        row["first_integral_drift"] = float(max(drift.values()))
    row["trajectory"] = f"trajectories/{case.id}.csv" if has_trajectory else ""
    return row


def _plain(value: Any) -> Any:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value if value is None or isinstance(value, str) else str(value)


def run_block(cases: Sequence[Case], warm: bytes | None, emit: Emit) -> None:
    """Solve a block serially, each case from the previous outcome's warm start."""
    for case in cases:
        outcome = solve_case(case, warm)
        warm = outcome.warm
        if not emit(outcome):
            return


# -- executors -----------------------------------------------------------------------------
def run_serial(tasks: Sequence[Task], emit: Emit) -> None:
    """Run every block here, one after the other."""
    stopped = []

    def forward(outcome: Outcome) -> bool:
        if not emit(outcome):
            stopped.append(True)
            return False
        return True

    for cases, warm in tasks:
        run_block(cases, warm, forward)
        if stopped:
            return


_worker_queue: Any = None
_worker_stop: Any = None


def _init_worker(results: Any, stop: Any) -> None:
    global _worker_queue, _worker_stop
    _worker_queue, _worker_stop = results, stop


def _pool_block(index: int, cases: list[Case], warm: bytes | None) -> None:
    """Worker side: solve a block, sending each outcome, then the block's end mark."""
    try:
        run_block(cases, warm, _send)
    finally:
        _worker_queue.put(("done", index))


def _send(outcome: Outcome) -> bool:
    _worker_queue.put(("case", outcome))
    return not _worker_stop.is_set()


def pool_context() -> multiprocessing.context.BaseContext:
    """``forkserver`` (started once, with the package preloaded) where available, else spawn."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(["brach_ocp.studies.sweep"])
        return context
    return multiprocessing.get_context("spawn")


def run_pool(tasks: Sequence[Task], emit: Emit, workers: int) -> None:
    """Run the blocks on ``workers`` processes; outcomes are emitted here as they arrive."""
    context = pool_context()
    results, stop = context.Queue(), context.Event()
    with ProcessPoolExecutor(
        workers, mp_context=context, initializer=_init_worker, initargs=(results, stop)
    ) as pool:
        futures = [
            pool.submit(_pool_block, k, cases, warm) for k, (cases, warm) in enumerate(tasks)
        ]
        open_blocks = set(range(len(futures)))
        try:
            while open_blocks:
                try:
                    kind, item = results.get(timeout=0.2)
                except queue.Empty:
                    _raise_broken(futures)
                    continue
                if kind == "done":
                    open_blocks.discard(item)
                elif not emit(item):
                    stop.set()
        except BaseException:
            stop.set()
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        for future in futures:
            future.result()


class WorkerError(RuntimeError):
    """A worker process died; the cases finished before are kept for ``--resume``."""


def _raise_broken(futures: list) -> None:
    for future in futures:
        if future.done() and future.exception() is not None:
            raise WorkerError(
                f"a worker process failed ({future.exception()!r}); the finished cases are "
                "kept: continue with --resume"
            )


def dask_client(address: str, workers: int) -> tuple[Any, Any]:
    """A Dask client: on a new LocalCluster (``"local"``) or connected to ``address``.

    Raises
    ------
    StudyError
        If dask.distributed is not installed or the scheduler cannot be reached.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise StudyError(
            "--dask needs dask.distributed: install brach-ocp[dask] (pip install 'brach-ocp[dask]')"
        ) from None
    if address == "local":
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        return Client(cluster), cluster
    try:
        return Client(address, timeout=DASK_TIMEOUT), None
    except (OSError, TimeoutError, ValueError) as error:
        raise StudyError(f"--dask {address}: cannot reach the Dask scheduler: {error}") from None


def run_dask(client: Any, tasks: Sequence[Task], emit: Emit) -> None:
    """One Dask task per case, each depending on the previous case of its block."""
    from distributed import as_completed

    futures = []
    for cases, warm in tasks:
        previous: Any = warm
        for case in cases:
            previous = client.submit(solve_case, case, previous, pure=False)
            futures.append(previous)
    for future in as_completed(futures):
        if not emit(future.result()):
            client.cancel(futures)
            return


class Executor:
    """Where the blocks run: here, on a local process pool, or on Dask.

    Dask connects when the executor is made, so that an unreachable scheduler is reported
    before anything is written.
    """

    def __init__(self, workers: int, dask: str | None = None) -> None:
        self.workers, self.dask = workers, dask
        self.client = self.cluster = None
        if dask is not None:
            self.client, self.cluster = dask_client(dask, workers)
        self.mode = f"Dask {dask}" if dask else "serial"

    def run(self, tasks: Sequence[Task], emit: Emit) -> None:
        """Run ``tasks``, emitting each finished case here."""
        if self.client is not None:
            run_dask(self.client, tasks, emit)
        elif self.workers > 1 and len(tasks) > 1:
            self.mode = f"{self.workers} worker processes"
            run_pool(tasks, emit, self.workers)
        else:
            run_serial(tasks, emit)

    def close(self) -> None:
        """Disconnect from Dask (and stop a LocalCluster)."""
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# -- progress ------------------------------------------------------------------------------
class Progress:
    """A progress bar on stderr (tqdm if installed, else a counter); silent when disabled."""

    def __init__(self, total: int, done: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, done, enabled
        self.start = self.last = time.perf_counter()
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                return
            size = shutil.get_terminal_size()  # explicit: some terminals report 0 x 0
            self.bar = tqdm(
                total=total,
                initial=done,
                unit="case",
                file=sys.stderr,
                ncols=size.columns or 80,
                nrows=size.lines or 24,
            )

    def update(self) -> None:
        """One more case finished."""
        self.done += 1
        if self.bar is not None:
            self.bar.update()
        elif self.enabled and (time.perf_counter() - self.last > 0.1 or self.done == self.total):
            self.last = time.perf_counter()
            rate = self.done / max(self.last - self.start, 1e-9)
            left = (self.total - self.done) / rate if rate else math.inf
            sys.stderr.write(f"\r{self.done}/{self.total} cases, {rate:.0f}/s, {left:.0f} s left ")
            sys.stderr.flush()

    def close(self) -> None:
        """End the bar."""
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            sys.stderr.write("\n")


# -- a whole run ---------------------------------------------------------------------------
@dataclass
class RunReport:
    """What a run did: counts, failures, and where the results are."""

    folder: Path
    source: str
    total: int
    solved_now: int
    skipped: int
    failed: list[tuple[str, str]]
    complete: bool
    elapsed: float
    mode: str
    figures: list[Path] = field(default_factory=list)

    def paragraph(self) -> str:
        """A one-paragraph account for the terminal."""
        text = (
            f"{self.source}: {self.solved_now} case{'s' * (self.solved_now != 1)} solved in "
            f"{self.elapsed:.1f} s ({self.mode})"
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
                f" Results in {self.folder}/: summary.csv, report.md, trajectories/, "
                f"{len(self.figures)} figure file{'s' * (len(self.figures) != 1)} in figures/."
            )
        else:
            left = self.total - self.solved_now - self.skipped
            text += (
                f" Stopped with {left} case{'s' * (left != 1)} left; the finished ones are in "
                f"{self.folder}/cases/: continue with --resume."
            )
        return text


def pending_tasks(
    blocks: list[list[Case]], finished: set[str], folder: ResultsFolder
) -> list[Task]:
    """The blocks still to run, each from its first unfinished case.

    A block resumes from the warm start stored with the case before; if that is missing the
    whole block is redone from its cold start, so the warm-start history stays the same.
    """
    tasks = []
    for block in blocks:
        first = next((k for k, case in enumerate(block) if case.id not in finished), None)
        if first is None:
            continue
        warm = folder.warm(block[first - 1].id) if first > 0 else None
        if first > 0 and warm is None:
            first = 0
        tasks.append((block[first:], warm))
    return tasks


def run_study(
    config: StudyConfig,
    out: str | Path | None = None,
    workers: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    max_cases: int | None = None,
) -> RunReport:
    """Run a study: solve every case, write the results folder, draw figures, write the report.

    Parameters
    ----------
    config : StudyConfig
        A validated config (:func:`~brach_ocp.studies.config.load_config`).
    out : path, optional
        Results folder; default ``config.output``.
    workers : int, optional
        Worker processes; 1 runs serially here; default ``os.cpu_count()``.
    dask : str, optional
        ``"local"`` for a new LocalCluster, or a scheduler address ``tcp://host:8786``.
    resume : bool
        Keep the finished cases of an earlier run of the same config and solve the rest.
    force : bool
        Run even into a folder that holds another config's results (they are replaced).
    progress : bool
        Show a progress bar on stderr.
    max_cases : int, optional
        Stop after this many newly solved cases (resume later); cases in flight are kept.

    Raises
    ------
    StudyError
        For a folder conflict, a missing Dask install or an unreachable scheduler, before
        anything is written.
    WorkerError
        If a worker process dies; the cases finished before are kept for ``resume``.

    Notes
    -----
    Worker processes start by ``forkserver`` (or ``spawn``): a script that calls this with
    ``workers > 1`` must do so under ``if __name__ == "__main__":``.
    """
    clock = time.perf_counter()
    if out is not None:
        config = config.with_output(str(out))
    workers = workers or os.cpu_count() or 1
    folder = ResultsFolder(config.output)
    folder.check(config.digest, resume, force)
    executor = Executor(workers, dask)
    try:
        folder.start(config.resolved(), config.digest, config.source, resume)
        blocks = plan(config)
        tasks = pending_tasks(blocks, folder.finished() if resume else set(), folder)
        report = _execute(config, folder, blocks, tasks, executor, progress, max_cases)
    finally:
        executor.close()
    if report.complete:
        rows = assemble(config, folder, [case for block in blocks for case in block])
        folder.write_summary(rows)
        folder.drop_warm_starts()
        report.figures = draw(folder, config.figures, workers)
        from brach_ocp.studies.report import write_report

        write_report(folder, rows, report.figures)
    report.elapsed = time.perf_counter() - clock
    return report


def _execute(
    config: StudyConfig,
    folder: ResultsFolder,
    blocks: list[list[Case]],
    tasks: list[Task],
    executor: Executor,
    progress: bool,
    max_cases: int | None,
) -> RunReport:
    """Solve ``tasks``, writing each case as it finishes; the report of what was done."""
    all_cases = [case for block in blocks for case in block]
    redo = {case.id for cases, _ in tasks for case in cases}
    skipped = sum(case.id not in redo for case in all_cases)
    bar = Progress(len(all_cases), skipped, progress)
    solved = 0

    def emit(outcome: Outcome) -> bool:
        nonlocal solved
        folder.write_case(outcome.case, outcome.row, outcome.trajectory, outcome.warm)
        solved += 1
        bar.update()
        return max_cases is None or solved < max_cases

    try:
        executor.run(tasks, emit)
    finally:
        bar.close()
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
    )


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


def draw(folder: ResultsFolder, figures: Sequence[str], workers: int) -> list[Path]:
    """Draw the figures of a results folder, in parallel on ``workers`` processes."""
    if not figures:
        return []
    from brach_ocp.plotting import draw_figure, figure_jobs

    jobs = figure_jobs(folder, figures)
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=pool_context()) as pool:
            done = list(pool.map(draw_figure, [folder.path] * len(jobs), jobs))
    else:
        done = [draw_figure(folder.path, job) for job in jobs]
    return [path for paths in done for path in paths]

"""Solving one case or one block: the warm start it travels with, and the row it yields."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from brach_ocp.api import solve
from brach_ocp.results.files import trajectory_csv
from brach_ocp.solution import Solution, Status, failure
from brach_ocp.studies.kinds import Case
from brach_ocp.studies.plan import Task, stores_warm
from brach_ocp.studies.signals import raise_if_interrupted
from brach_ocp.studies.warm_starts import pack_warm, unpack_warm

__all__ = ["Outcome", "pack_warm", "run_block", "solve_case", "unpack_warm"]

# Solves in one process are serialised: built solvers are shared, per process, by all threads.
_SOLVE_LOCK = threading.Lock()


@dataclass
class Outcome:
    """A finished case as it travels back: its row, its trajectory, its re-simulated path
    (``simulated``, CSV text; empty: none) and the next warm start.

    ``warm`` is what the next case of the block starts from, packed: this case's solution if
    it passes on (:meth:`~brach_ocp.studies.kinds.StudyKind.passes_on`), otherwise the warm
    start this case itself received. It is packed only
    where it is stored or travels on (:func:`~brach_ocp.studies.plan.stores_warm`, Dask),
    None elsewhere. ``digest`` is the case's definition hash (:attr:`Case.digest`), stored
    with its row.
    """

    case: str
    row: dict[str, Any]
    trajectory: str
    warm: bytes | None
    digest: str = ""
    simulated: str = ""


#: Takes each finished case; returns False to stop the run.
Emit = Callable[[Outcome], bool]


def solve_case(case: Case, previous: bytes | Outcome | None = None) -> Outcome:
    """Solve one case from the warm start ``previous`` (bytes, or the previous Outcome).

    The outcome carries the packed warm start it passes on (for Dask, where each case is a
    task of its own).

    Raises
    ------
    Interrupted
        If SIGINT or SIGTERM arrived during the solve: the case must not be recorded.
    """
    warm = previous.warm if isinstance(previous, Outcome) else previous
    outcome, solution = _solve(case, unpack_warm(warm) if warm is not None else None)
    if case.kind.passes_on(case, solution):
        outcome.warm = pack_warm(solution, case.kind.recipe(case))
    else:
        outcome.warm = warm
    return outcome


def _solve(case: Case, guess: Solution | None) -> tuple[Outcome, Solution]:
    """Solve one case from ``guess``: its outcome (no warm start packed) and its solution.

    A method that raises is recorded as a failed case, never propagated: a sweep goes on.

    Raises
    ------
    Interrupted
        If SIGINT or SIGTERM arrived during the solve (Ipopt may have ended it early): the
        case must not be recorded.
    """
    problem = case.make_problem()
    with _SOLVE_LOCK:
        try:
            solution = solve(problem, case.method, initial_guess=guess, **case.options)
        except Exception as error:
            solution = failure(
                problem,
                case.method,
                Status.SOLVER_FAILED,
                f"the method raised {type(error).__name__}: {error}",
            )
    raise_if_interrupted()
    columns = case.kind.trajectory(case, solution)
    row = case_row(case, solution, guess is not None, bool(columns))
    trajectory = trajectory_csv(columns) if columns else ""
    path = case.kind.simulated(case, solution)
    simulated = trajectory_csv(path) if path else ""
    return Outcome(case.id, row, trajectory, None, case.digest, simulated), solution


def case_row(
    case: Case, solution: Solution, warm_start: bool, has_trajectory: bool
) -> dict[str, Any]:
    """The summary row of a solved case (plain JSON types): its id, the kind's fields
    (:meth:`~brach_ocp.studies.kinds.StudyKind.row`), the warm start and the trajectory file."""
    row: dict[str, Any] = {"case": case.id}
    for key, value in case.kind.row(case, solution).items():
        row[key] = _plain(value)
    row["warm_start"] = warm_start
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


def run_block(task: Task, emit: Emit) -> None:
    """Solve a block serially, each case from the last solution before it in the block.

    The warm start passes from case to case as the solution itself (each solution that
    passes on, :meth:`~brach_ocp.studies.kinds.StudyKind.passes_on`): its packed copy holds
    the same (:mod:`~brach_ocp.studies.warm_starts` is exact), and is made only where it is
    stored (:func:`~brach_ocp.studies.plan.stores_warm`). The task's known cases only pass their
    warm start on: they are not emitted.
    """
    guess = unpack_warm(task.warm) if task.warm is not None else None
    source = None  # the case whose solution guess is (None: the task's own warm start)
    size = task.position + len(task.cases)
    for k, case in enumerate(task.cases):
        outcome, solution = _solve(case, guess)
        if case.kind.passes_on(case, solution):
            guess, source = solution, case
        if k < task.known:
            continue
        if guess is not None and stores_warm(task.position + k, size):
            outcome.warm = (
                task.warm if source is None else pack_warm(guess, case.kind.recipe(source))
            )
        if not emit(outcome):
            return

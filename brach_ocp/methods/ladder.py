"""The refinement ladder of every direct transcription: levels of doubling intervals until two
agree to the accuracy, single-level acceptance on the re-simulation estimate, both with the
NLP's termination error added (docs/model.md §13), and the meshes that equidistribute the
local error."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from brach_ocp.methods.ipopt import ABORTED, time_budget, time_left
from brach_ocp.model.forms import preferred_forms
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Attempt, Solution, Status

#: Largest relative change of the final time by re-simulation that the grid asked for
#: (``accuracy = 0``) may show and still be its answer: the grid resolves the path to two
#: digits. The coarsest grids of ``convergence.ipynb`` are within it (Legendre degree 1 on one
#: interval with quadratic drag: 2e-3); a graph-form path that needs a vertical tangent is not
#: (the near-singular glide of ``tests/test_collocation.py`` on 40 intervals: 3.1).
SINGLE_GRID_TOL = 1e-2
#: Successive failed levels after which the ladder gives up on a form.
FAILURES_TO_DROP_A_FORM = 2
#: Successive levels whose change of the final time is above the accuracy and not below the
#: least change before them, after which the ladder stops refining a form: refinement there
#: does not converge. Two such levels occur before the asymptotic range: the paper's path
#: under a lift limit (``aircraft.limit``, quadratic drag, ``cl_max = 0.25``) changes by
#: 2.7e-8, 1.2e-7 and 1.4e-7 on 40, 80 and 160 intervals, then by 3.6e-9 on 320.
DIVERGING_LEVELS = 3

#: A single collocation level is accepted when ``SINGLE_LEVEL_SAFETY`` times its re-simulation
#: estimate plus ``SINGLE_LEVEL_FLOOR`` plus its :func:`termination_error` meets the accuracy;
#: that sum is its error estimate.
#: Calibrated on 404 random problems (``bench/bench.py robust`` re-checks it): the true
#: relative error of the 10-interval level never exceeded 20 times an estimate of at most 1e-10
#: and stayed below 3e-11 where the estimate was at round-off (docs/model.md §13).
SINGLE_LEVEL_SAFETY = 100.0
SINGLE_LEVEL_FLOOR = 1e-10

SolveLevel = Callable[[str, int, "Solution | None"], "Solution"]


def single_level_estimate(solution: Solution) -> float:
    """The error bound of a level without a coarser one: its re-simulation estimate, scaled
    as calibrated, plus its :func:`termination_error`."""
    calibrated = SINGLE_LEVEL_SAFETY * solution.stats["resimulation_estimate"] + SINGLE_LEVEL_FLOOR
    return calibrated + termination_error(solution)


def termination_error(solution: Solution) -> float:
    """The relative cost error that Ipopt's stopping point leaves in the level's NLP
    (``stats["termination_error"]``, :func:`~brach_ocp.methods.ipopt.complementarity_gap`;
    0 without one): neither a re-simulation nor a finer level sees it, and refining does not
    reduce it (docs/model.md §13)."""
    return float(solution.stats.get("termination_error", 0.0))


def refinement_ladder(
    problem: Problem,
    options: Any,
    attempt: SolveLevel,
    single_level: bool = False,
    forms: tuple[str, ...] | None = None,
    first: int | None = None,
    check: Callable[[Solution], Solution] | None = None,
) -> Solution:
    """Refine until two successive levels agree to ``options.accuracy``: the ladder of every
    direct transcription.

    ``attempt(form, intervals, coarse)`` solves one level (``coarse``: the previous level of
    that form, or None). Each level doubles the intervals. Its error estimate is the larger of
    its re-simulation estimate (``stats["error_estimate"]`` of the attempt, a relative
    final-time error; a transcription whose re-simulation is a pass-or-fail check leaves it out)
    and the change of the final time from the previous level, plus its
    :func:`termination_error`. ``forms`` (by default the glide's
    ``preferred_forms``) are tried in order; within a level, the first whose re-simulation meets
    ``accuracy`` ends the level; a form that fails on two successive levels is dropped (a coarse
    grid may fail where a finer one succeeds), and so is a form whose finer levels disagree
    more, not less (:data:`DIVERGING_LEVELS` changes, above ``accuracy``, no smaller than an
    earlier one: refining does not converge there); a solve that an exception ended
    (:data:`ABORTED`, an interrupt) ends the ladder. Every attempt is recorded in
    ``attempts``. If no level meets ``accuracy``, the most accurate solution comes back
    ``NOT_CONVERGED``. ``accuracy = 0`` solves the first level only (the grid asked for, each
    form) and accepts its first success. With ``single_level`` (a transcription whose
    re-simulation sees its discretization error), the first level is accepted alone when
    :func:`single_level_estimate` meets ``accuracy``. ``check`` passes or fails the accepted
    level (a transcription whose re-simulation is a pass-or-fail check); a level it fails is
    refined further, as one whose estimate is too large, so that a looser accuracy never fails
    where a tighter one solves. The solutions ``attempt`` returns are never changed: the
    ladder's answer is a new solution (:func:`dataclasses.replace`). The whole ladder keeps
    to ``options.time_limit`` seconds (:func:`~brach_ocp.methods.ipopt.time_budget`): when
    they run out the answer is ``TIME_LIMIT``, with the best level so far.

    Parameters
    ----------
    problem : Problem or OcpProblem
        The problem solved.
    options : DirectOptions
        Supplies ``intervals``, ``max_intervals``, ``accuracy`` and ``time_limit`` (and
        ``form`` when ``forms`` is not given).
    attempt : callable
        ``attempt(form, intervals, coarse) -> Solution`` for one level.
    single_level : bool
        Whether a level may be accepted on its re-simulation estimate alone.
    forms : tuple of str, optional
        The forms to try, in order of preference.
    first : int, optional
        The intervals of the first level (default ``options.intervals``).
    check : callable, optional
        ``check(solution) -> solution`` on the accepted level: it may mark it failed.

    Returns
    -------
    Solution
        The accepted level, or the most telling failure with every attempt in its message;
        either with every level in ``attempts``.
    """
    forms = preferred_forms(problem, options.form) if forms is None else forms
    ladder = _Ladder(options, forms, single_level, check)
    intervals = options.intervals if first is None else first
    finest = max(options.max_intervals, 2 * intervals) if options.accuracy else intervals
    with time_budget(options.time_limit):
        while ladder.coarser and intervals <= finest:
            for form in list(ladder.coarser):
                if time_left() <= 0 and ladder.attempts:
                    return ladder.out_of_time(None)
                solution = _level(attempt, form, intervals, ladder.coarser[form], ladder.fixed)
                ended = ladder.record(form, intervals, solution)
                if ended is not None:
                    return ended
                if solution.success and solution.stats["resimulation_estimate"] <= options.accuracy:
                    break
            intervals *= 2
    return ladder.unaccepted()


class _Ladder:
    """The state of one :func:`refinement_ladder`: the last level of each form still tried,
    every attempt, the failures, the best level not accepted and the reasons forms were
    dropped."""

    def __init__(self, options: Any, forms: tuple[str, ...], single_level: bool, check) -> None:
        self.accuracy, self.time_limit = options.accuracy, options.time_limit
        self.fixed = not options.accuracy  # the grid asked for, one level
        self.single_level, self.check = single_level, check
        self.coarser: dict[str, Solution | None] = dict.fromkeys(forms)
        self.failures = dict.fromkeys(forms, 0)
        self.changes: dict[str, list[float]] = {}
        self.growing: dict[str, int] = {}
        self.attempts: list[Attempt] = []
        self.failed: list[Solution] = []
        self.best: Solution | None = None
        self.best_rank: tuple[bool, float] | None = None
        self.unverified: Solution | None = None
        self.diverged: list[str] = []

    def record(self, form: str, intervals: int, solution: Solution) -> Solution | None:
        """Take one level's ``solution``; the answer if the ladder ends with it, else None."""
        self.attempts.append(_attempt_record(form, intervals, solution))
        if solution.stats.get("return_status") == ABORTED:
            return self.answer(solution)
        if solution.status is Status.TIME_LIMIT:
            return self.out_of_time(solution)
        if not solution.success:
            self.failed.append(solution)
            self.failures[form] += 1
            if self.failures[form] >= FAILURES_TO_DROP_A_FORM:
                del self.coarser[form]
            return None
        self.failures[form] = 0
        self.coarser[form] = solution
        accepted = self._accepted(solution)
        if accepted is not None:
            checked = accepted if self.check is None else self.check(accepted)
            if checked.success or self.fixed:
                return self.answer(checked)
            self.attempts[-1] = replace(self.attempts[-1], status=checked.status)
            self.coarser[form] = self.unverified = checked
            self._drop_if_diverging(form, solution)
            return None
        rank = _rank(solution)
        if self.best is None or rank < self.best_rank:
            self.best, self.best_rank = solution, rank
        self._drop_if_diverging(form, solution)
        return None

    def answer(self, solution: Solution) -> Solution:
        """``solution`` as the ladder's answer: with every attempt."""
        return replace(solution, attempts=tuple(self.attempts))

    def _accepted(self, solution: Solution) -> Solution | None:
        """The level if it meets the accuracy (any first success at ``accuracy = 0``), else
        None; a single level accepted on its re-simulation gets :func:`single_level_estimate`
        as its error estimate."""
        if self.fixed:
            return solution
        if "coarser" in solution.extras:
            return solution if _estimate(solution) <= self.accuracy else None
        if not self.single_level:
            return None
        bound = single_level_estimate(solution)
        if bound > self.accuracy:
            return None
        return replace(solution, stats=solution.stats | {"error_estimate": bound})

    def _drop_if_diverging(self, form: str, solution: Solution) -> None:
        """Stop refining ``form`` when :data:`DIVERGING_LEVELS` successive finer levels each
        changed the final time by more than the accuracy and by no less than the least change
        before them: the levels disagree more, not less."""
        change = solution.stats.get("level_change")
        if change is None:
            return
        changes = self.changes.setdefault(form, [])
        growing = bool(changes) and change >= min(changes) and change > self.accuracy
        changes.append(change)
        self.growing[form] = self.growing.get(form, 0) + 1 if growing else 0
        if self.growing[form] >= DIVERGING_LEVELS:
            del self.coarser[form]
            least = min(changes[:-DIVERGING_LEVELS])
            shown = ", ".join(f"{c:.1e}" for c in changes[-DIVERGING_LEVELS:])
            self.diverged.append(
                f"{form} form: finer levels disagree more, not less (the final time changed by "
                f"{least:.1e}, then by {shown} up to {solution.stats['intervals']} intervals), "
                "so refining stopped"
            )

    def unaccepted(self) -> Solution:
        """The answer when no level was accepted: a level that met the accuracy but failed
        its check, else the best level ``NOT_CONVERGED``, else the most telling failure."""
        if self.unverified is not None:
            return self.answer(self.unverified)
        if self.best is None:
            return self.answer(_most_telling(self.failed, self.attempts))
        tried = max(attempt.intervals for attempt in self.attempts)
        best = _not_converged(self.best, self.accuracy, tried)
        if self.diverged:
            best = replace(best, message=f"{best.message}; {'; '.join(self.diverged)}")
        return self.answer(best)

    def out_of_time(self, timed_out: Solution | None) -> Solution:
        """``TIME_LIMIT``: the best level so far, else the level the budget stopped (or the
        last failed one, when the budget ran out between levels), and why."""
        tried = max(attempt.intervals for attempt in self.attempts)
        answer = self.best or self.unverified or timed_out or self.failed[-1]
        reason = (
            f"the time limit of {self.time_limit:g} s ran out at {tried} intervals before "
            f"accuracy {self.accuracy:.1e} was met"
        )
        if answer.success:
            reason += (
                f"; the best level so far has {answer.stats['intervals']} intervals and error "
                f"estimate {answer.stats['error_estimate']:.2e}"
            )
        return self.answer(replace(answer, status=Status.TIME_LIMIT, message=reason))


def _rank(solution: Solution) -> tuple[bool, float]:
    """Order of the levels for the best one: a level compared with a coarser one first (its
    estimate includes that change), then the smaller estimate."""
    return ("coarser" not in solution.extras, _estimate(solution))


def _estimate(solution: Solution) -> float:
    """The level's error estimate; ``inf`` when it has none (a level without a coarser one
    whose re-simulation is a check, not an estimate)."""
    estimate = solution.stats["error_estimate"]
    return math.inf if math.isnan(estimate) else estimate


def _not_converged(best: Solution, accuracy: float, tried: int) -> Solution:
    """``best`` marked ``NOT_CONVERGED``, saying why (``tried``: the finest mesh tried)."""
    if "coarser" in best.extras or "level_change" in best.stats:
        message = (
            f"final-time error estimate {best.stats['error_estimate']:.2e} exceeds accuracy "
            f"{accuracy:.1e}: the best level has {best.stats['intervals']} intervals, the "
            f"finest tried {tried}"
        )
    else:
        message = (
            f"no second mesh level solved to estimate the error against accuracy "
            f"{accuracy:.1e} (finest mesh tried: {tried} intervals)"
        )
    return replace(best, status=Status.NOT_CONVERGED, message=message)


def _level(
    solve: SolveLevel, form: str, intervals: int, coarse: Solution | None, single: bool
) -> Solution:
    """Solve one level; its estimate includes the change from the ``coarse`` level.

    A ``single`` level (``accuracy = 0``: the grid asked for, no second level to compare with)
    is the answer of that grid: its re-simulation estimate, where the transcription gives one,
    is its error estimate and its message says so (on a coarse grid it is the discretization
    error, not a failure); an estimate above :data:`SINGLE_GRID_TOL` (or none) fails it.
    ``stats["resimulation_estimate"]`` is the re-simulation estimate (nan without one). The
    solution ``solve`` returns is left as it is: the level is a new one.
    """
    solved = solve(form, intervals, coarse)
    estimate = solved.stats.get("error_estimate", math.nan)
    stats = solved.stats | {"error_estimate": estimate, "resimulation_estimate": estimate}
    solution = replace(solved, stats=stats)
    if solution.success and single and "error_estimate" in solved.stats:
        solution = _single_level_verdict(solution, estimate)
    if solution.success and coarse is not None:
        solution = _compared(solution, coarse)
    return solution


def _compared(solution: Solution, coarse: Solution) -> Solution:
    """``solution`` compared with the ``coarse`` level: ``stats["level_change"]``, the
    relative change of the final time, plus its :func:`termination_error` is its error estimate,
    and ``extras["coarser"]``
    holds ``coarse`` (without its own coarser level: the ladder keeps one level of the chain)."""
    change = abs(solution.final_time - coarse.final_time) / solution.final_time
    previous = solution.stats["error_estimate"]
    discretization = change if math.isnan(previous) else max(previous, change)
    estimate = discretization + termination_error(solution)
    stats = solution.stats | {"level_change": change, "error_estimate": estimate}
    alone = {key: value for key, value in coarse.extras.items() if key != "coarser"}
    extras = solution.extras | {"coarser": replace(coarse, extras=alone)}
    return replace(solution, stats=stats, extras=extras)


def _single_level_verdict(solution: Solution, estimate: float) -> Solution:
    """The grid asked for (``accuracy = 0``) with its re-simulation ``estimate`` in its
    message, or ``VERIFICATION_FAILED`` when it exceeds :data:`SINGLE_GRID_TOL`."""
    grid = f"the grid of {solution.stats.get('intervals')} intervals asked for (accuracy=0)"
    if estimate <= SINGLE_GRID_TOL:
        message = (
            f"{solution.message}; {grid}: re-simulation estimate of the relative final-time "
            f"error {estimate:.1e}"
        )
        return replace(solution, message=message)
    message = (
        f"re-simulating the solved control changes the final time by {estimate:.1e} "
        f"(relative), more than {SINGLE_GRID_TOL:g}: {grid} does not resolve the path (use "
        "more intervals, or accuracy > 0 to refine)"
    )
    return replace(solution, status=Status.VERIFICATION_FAILED, message=message)


#: Failure statuses from the most to the least telling about the case itself.
_DIAGNOSIS_ORDER = (
    Status.SPEED_LIMIT,
    Status.VERTICAL_TANGENT,
    Status.UNSUPPORTED,
    Status.VERIFICATION_FAILED,
    Status.NOT_CONVERGED,
    Status.SOLVER_FAILED,
)


def _most_telling(failed: list[Solution], attempts: list[Attempt]) -> Solution:
    """The failure that says most about the case, its message listing every attempt."""
    rank = {status: k for k, status in enumerate(_DIAGNOSIS_ORDER)}
    chosen = min(failed, key=lambda solution: rank.get(solution.status, len(rank)))
    tried = ", ".join(f"{a.form}/{a.intervals}: {a.status}" for a in attempts)
    return replace(chosen, message=f"{chosen.message} (every attempt failed: {tried})")


def _attempt_record(form: str, intervals: int, solution: Solution) -> Attempt:
    """One attempt of the ladder: its form, intervals, status, estimate, time and iterations."""
    return Attempt(
        status=solution.status,
        final_time=solution.final_time,
        iterations=int(solution.stats.get("iterations", 0)),
        message=solution.message,
        form=form,
        intervals=intervals,
        error_estimate=float(solution.stats.get("error_estimate", math.nan)),
    )


def level_mesh(
    transcription: Any,
    warm: Solution | None,
    coarse: Solution | None,
    coarser: Callable[[int], Any],
    order: int,
) -> np.ndarray | None:
    """The interval widths of one level of :func:`refinement_ladder`.

    Those of a matching warm start (a sweep keeps its neighbour's mesh: a true warm start);
    else the ``coarse`` level's, refined where its per-interval re-simulation found the local
    error (``coarser(n)``: the transcription of ``n`` intervals that solved it; ``order``: of
    that local error in ``h``); else None (uniform).
    """
    start = transcription.matching_start(warm)
    if start is not None:
        return start.mesh
    if coarse is None:
        return None
    widths = coarse.warm_start.mesh
    indicator = coarser(len(widths)).error_indicator(coarse)
    return refined_mesh(widths, indicator, transcription.grid.intervals, order)


#: Share of the new intervals spread uniformly whatever the error indicator says.
UNIFORM_SHARE = 0.2


def refined_mesh(mesh: np.ndarray, indicator: np.ndarray, intervals: int, order: int) -> np.ndarray:
    """A mesh of ``intervals`` widths that equidistributes the local error.

    With a local error ``e_k ≈ C_k h_k^order`` on old interval ``k``, the interval density
    ``C^(1/order)`` integrates to ``e_k^(1/order)`` over it; the new nodes split that integral
    (plus a uniform share) evenly.
    """
    weight = np.maximum(indicator, 0.0) ** (1.0 / order)
    total = weight.sum()
    weight = (1 - UNIFORM_SHARE) * weight / total + UNIFORM_SHARE * mesh if total > 0 else mesh
    nodes = np.concatenate([[0.0], np.cumsum(mesh)])
    cumulative = np.concatenate([[0.0], np.cumsum(weight)])
    new_nodes = np.interp(np.linspace(0, cumulative[-1], intervals + 1), cumulative, nodes)
    new_nodes[0], new_nodes[-1] = 0.0, 1.0
    return np.diff(new_nodes)

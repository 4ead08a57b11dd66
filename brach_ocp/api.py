"""The public entry point :func:`solve`."""

from __future__ import annotations

import contextlib
import dataclasses
import time
from typing import Any

from brach_ocp.methods.base import get_method
from brach_ocp.methods.options import parse_options
from brach_ocp.methods.pontryagin.system import quiet_casadi
from brach_ocp.model.feasibility import energy_precheck
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, failure


def solve(
    problem: Problem,
    method: str = "collocation",
    initial_guess: Solution | None = None,
    verbose: bool = False,
    **options: Any,
) -> Solution:
    """Solve ``problem`` by ``method``.

    Parameters
    ----------
    problem : Problem
        The problem data.
    method : str
        A registered method: ``"collocation"``, ``"multiple_shooting"``, ``"analytic"``,
        ``"indirect"``, ``"spline"``.
    initial_guess : Solution, optional
        A previous solution to warm-start from (primal and dual values when it came from the
        same built solver).
    verbose : bool
        Let CasADi's own messages through (the inputs it prints when an evaluation fails
        inside a solver); by default they are discarded, the failure still comes back as a
        status and message.
    **options
        Method options; unknown names or wrong types raise before any solve.

    Returns
    -------
    Solution
        ``success`` is True only for a solved case; otherwise ``status`` and ``message`` say why.

    Raises
    ------
    TypeError, ValueError
        For bad input: the message names the field, the value and what is allowed.
    """
    if not isinstance(problem, Problem):
        raise TypeError(f"problem: expected a brach_ocp.Problem, got {problem!r}")
    solver = get_method(method)
    checked = parse_options(solver.Options, method, options)
    if initial_guess is not None and not isinstance(initial_guess, Solution):
        raise TypeError(f"initial_guess: expected a Solution or None, got {initial_guess!r}")
    infeasible = energy_precheck(problem)
    if infeasible is not None:
        return failure(problem, method, *infeasible, iterations=0, wall_time=0.0)
    start = time.perf_counter()
    with contextlib.nullcontext() if verbose else quiet_casadi():
        solution = solver.solve(problem, checked, initial_guess)
        if solution.status is Status.SPEED_LIMIT and method == "collocation":
            solution = _time_form_on_finer_meshes(problem, solver, checked, solution)
    solution.stats.setdefault("wall_time", time.perf_counter() - start)
    solution.stats["total_time"] = time.perf_counter() - start
    return solution


#: Factors on ``intervals`` of the first level of the finer time-form meshes tried after the
#: speed floor was hit.
SPEED_LIMIT_REFINEMENT = (4, 16)


def _time_form_on_finer_meshes(
    problem: Problem, solver: Any, options: Any, failed: Solution
) -> Solution:
    """Collocation in the time form from finer first meshes after ``SPEED_LIMIT``.

    Where the fastest path climbs steeply first and crawls over the top (strong linear drag,
    for instance), the path needs a near-vertical tangent that the graph form y(x) cannot
    represent (docs/model.md §3), and on coarse meshes of the time form (§2) the solver is
    drawn to paths whose speed collapses to the floor, although a path that keeps ``v > 0``
    exists. The time form is then solved with the first level at 4 and 16 times
    ``intervals`` (within ``max_intervals``). If every mesh still hits the floor, the answer
    stays ``SPEED_LIMIT`` with a message that says the problem may still be feasible.
    """
    if options.form == "graph":
        return failed
    tried = []
    for factor in SPEED_LIMIT_REFINEMENT:
        intervals = factor * options.intervals
        if 2 * intervals > options.max_intervals:
            break
        retry = solver.solve(
            problem, dataclasses.replace(options, form="time", intervals=intervals), None
        )
        tried.append(intervals)
        retry.stats["speed_limit_retries"] = list(tried)
        retry.stats["attempts"] = failed.stats.get("attempts", []) + retry.stats.get(
            "attempts", []
        )
        if retry.status is not Status.SPEED_LIMIT:
            return retry
    meshes = ", ".join(str(n) for n in [options.intervals, *tried])
    failed.message = (
        "the speed reaches its floor v -> 0 on every mesh tried (first levels of "
        f"{meshes} intervals, graph and time form): either no path keeps v > 0 (drag too "
        "strong or target too high) or one exists and needs a finer mesh; try form='time' "
        "with more intervals"
    )
    return failed

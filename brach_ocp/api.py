"""The public entry point :func:`solve`."""

from __future__ import annotations

import contextlib
import time
from typing import Any

from brach_ocp.methods.base import get_method
from brach_ocp.methods.options import parse_options
from brach_ocp.methods.pontryagin.system import quiet_casadi
from brach_ocp.model.feasibility import energy_precheck
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, failure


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
    solution.stats.setdefault("wall_time", time.perf_counter() - start)
    solution.stats["total_time"] = time.perf_counter() - start
    return solution

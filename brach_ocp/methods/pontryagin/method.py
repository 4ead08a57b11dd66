"""The indirect method for any :class:`~brach_ocp.model.ocp_problem.OcpProblem`: the
``general`` solver of ``method="indirect"`` (:mod:`brach_ocp.methods.base`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

from brach_ocp.methods.ocp_collocation import OcpCollocationMethod
from brach_ocp.methods.options import bounded
from brach_ocp.methods.pontryagin.continuation import continued, with_parameter
from brach_ocp.methods.pontryagin.shooting import (
    INTEGRATOR_TOL,
    active_constraints,
    solve_pontryagin,
)
from brach_ocp.methods.pontryagin.starts import costates_from_glide_solution, model_columns
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Attempt, Solution, Status, failure


@dataclass(frozen=True)
class OcpIndirectOptions:
    """Options of ``bo.solve(ocp_problem, "indirect")`` (:func:`~brach_ocp.methods.pontryagin.
    solve_pontryagin`).

    Attributes
    ----------
    segments : int
        Multiple-shooting segments of the first try of the boundary-value problem.
    max_segments : int
        Largest segment count: a try that does not converge (``NOT_CONVERGED``) is repeated
        on twice its segments, from the same start, up to this count (:func:`refined`).
    tol : float
        Newton tolerance on the scaled residuals.
    max_iter : int
        Newton iteration limit.
    accuracy : float
        Largest relative final-time error estimate of an accepted solution
        (:func:`~brach_ocp.methods.pontryagin.shooting.final_time_estimate`,
        ``stats["error_estimate"]``); above it the answer is ``NOT_CONVERGED``.
    continuation : str
        A parameter of the model to continue in (empty: none): the start is solved at
        ``continuation_from`` and moved to the problem's value
        (:func:`~brach_ocp.methods.pontryagin.continuation.continued`).
    continuation_from : float
        The parameter's value where the start is solved (the glide's ``c = 0``: the cycloid).
    guess : mapping or None
        A start at ``s = 0`` in place of any solution: ``{"lambda_<state>": λ(0)`` for every
        state, ``<control>: u(0)`` for every control, and ``"duration"`` for a free span``}``
        (:mod:`~brach_ocp.methods.pontryagin.starts`), ``stats["start"] == "guess"``.
    """

    segments: int = bounded(16, 1, 2000)
    max_segments: int = bounded(128, 1, 2000)
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(50, 1, 10000)
    accuracy: float = bounded(1e-8, 1e-14, 1.0)
    continuation: str = ""
    continuation_from: float = 0.0
    guess: Mapping[str, float] | None = None


#: The integrator tolerances a refinement on the final-time estimate tries in turn
#: (:func:`refined`): the default, then ten and a hundred times tighter, the last ten times
#: the reference integration's floor
#: (:data:`~brach_ocp.methods.pontryagin.system.REFERENCE_FLOOR`), which the estimate needs.
INTEGRATOR_TOLS = (INTEGRATOR_TOL, INTEGRATOR_TOL / 10, INTEGRATOR_TOL / 100)


class OcpIndirectMethod:
    """``"indirect"``: the Pontryagin boundary-value problem (docs/model.md §5), started from
    the costates of ``initial_guess`` or, without one, of a collocation solve; with the
    ``continuation`` option, of the problem at ``continuation_from`` and then continued to the
    problem (:mod:`brach_ocp.methods.pontryagin.continuation`)."""

    name = "indirect"
    Options = OcpIndirectOptions

    def solve(
        self, problem: OcpProblem, options: OcpIndirectOptions, guess: Solution | None
    ) -> Solution:
        """Start from the direct costates (NLP multipliers), then shoot, over a free span
        (closed by ``H(s_f) = 0``) or a fixed one (docs/model.md §5); a problem with free
        initial states is ``UNSUPPORTED`` (the shooting starts from fixed ones), and so is one
        whose direct start holds a state or control bound or a path constraint active
        (:func:`~brach_ocp.methods.pontryagin.shooting.active_constraints`: the conditions
        leave them out, docs/model.md §5), its message naming them.

        Raises
        ------
        ValueError
            If ``continuation`` names no parameter of the model.
        """
        name = options.continuation
        first = problem
        if name:
            first = with_parameter(problem, name, options.continuation_from)
        solution = self._solve_from_start(first, options, guess)
        if name and solution.success:
            solution = _continued(problem, solution, options)
        elif name:
            solution.message = (
                f"continuation in {name}: no extremal at {name} = "
                f"{options.continuation_from:g} to start from ({solution.message})"
            )
        solution.method = self.name
        return solution

    def _solve_from_start(
        self, problem: OcpProblem, options: OcpIndirectOptions, guess: Solution | None
    ) -> Solution:
        """The start's costates, its checks, then :func:`refined` shooting."""
        if problem.free_initial:
            free = ", ".join(problem.free_initial)
            message = (
                f"method 'indirect' shoots from fixed initial states; free at the start here: "
                f"{free} (use collocation or multiple_shooting)"
            )
            return failure(problem, self.name, Status.UNSUPPORTED, message, iterations=0)
        if options.guess is not None:
            solution = refined(problem, options.guess, options, "guess")
            solution.stats["start"] = "guess"
            return solution
        guess, origin = _start(problem, guess)
        if not (guess.success if origin == "direct" else guess.samples):
            return failure(problem, self.name, guess.status, f"no {origin} start: {guess.message}")
        active = active_constraints(problem, guess)
        if active:
            message = (
                "method 'indirect' solves Pontryagin's conditions without state or control "
                "bounds and path constraints (docs/model.md §5), but the direct solution holds "
                f"active {'; '.join(active)}: an arc on a bound needs junction conditions that "
                "are not built (use collocation or multiple_shooting)"
            )
            return failure(problem, self.name, Status.UNSUPPORTED, message, iterations=0)
        solution = refined(problem, guess, options, origin)
        solution.stats["start"] = origin
        return solution


def _continued(problem: OcpProblem, first: Solution, options: OcpIndirectOptions) -> Solution:
    """:func:`~brach_ocp.methods.pontryagin.continuation.continued` from ``first`` to
    ``problem``; an answer refused only on its final-time estimate is refined
    (:func:`refined`) from itself."""
    name = options.continuation
    solution = continued(problem, name, first, _shooter(options), options.max_segments)
    record = solution.stats.get("continuation")
    if solution.stats.get("refused") == "accuracy":
        solution = refined(problem, solution, options, "continuation")
    solution.stats |= {"start": "continuation", "continuation": record}
    return solution


def _start(problem: OcpProblem, guess: Solution | None) -> tuple[Solution, str]:
    """The start with costate columns and where it came from: ``guess`` itself if it carries
    them (``"solution"``); a glide-family solution with ``λ`` converted to the columns of the
    problem's model (``"solution"``,
    :func:`~brach_ocp.methods.pontryagin.starts.costates_from_glide_solution`,
    :func:`~brach_ocp.methods.pontryagin.starts.model_columns`); else a collocation solve
    (``"direct"``)."""
    if guess is not None and any(k.startswith("lambda_") for k in guess.samples):
        return guess, "solution"
    if guess is not None and guess.lam is not None:
        try:
            columns = model_columns(costates_from_glide_solution(guess), problem.model)
        except ValueError as error:
            return failure(problem, guess.method, Status.NOT_CONVERGED, str(error)), "solution"
        return replace(guess, problem=problem, samples=columns), "solution"
    direct = OcpCollocationMethod()
    return direct.solve(problem, direct.Options(), None), "direct"


def _shooter(options: OcpIndirectOptions):
    """One shooting solve ``(problem, start, segments[, integrator_tol]) -> Solution`` at
    ``options``."""

    def shoot(
        problem: OcpProblem, start, segments: int, integrator_tol: float = INTEGRATOR_TOL
    ) -> Solution:
        return solve_pontryagin(
            problem,
            start,
            segments,
            options.tol,
            options.max_iter,
            options.accuracy,
            integrator_tol,
        )

    return shoot


def segment_ladder(first: int, largest: int) -> list[int]:
    """``first`` segments, then twice as many each time, up to ``largest``."""
    counts = [first]
    while 2 * counts[-1] <= largest:
        counts.append(2 * counts[-1])
    return counts


def refined(
    problem: OcpProblem, start: Solution | Mapping, options: OcpIndirectOptions, origin: str
) -> Solution:
    """Shoot from ``start`` (from ``origin``: ``"direct"``, ``"solution"``, ``"guess"`` or
    ``"continuation"``) until a try is not ``NOT_CONVERGED``, refining what failed.

    A try that does not converge is repeated on twice its segments (:func:`segment_ladder`):
    shorter segments keep each integration of the extremal away from the growth that defeats
    Newton on a long, sensitive flight (the glide's strong linear drag, docs/model.md §5), as
    the glide's own indirect method refines to 64 segments. A try refused only on its
    final-time estimate (``stats["refused"] == "accuracy"``) is repeated on its segments at a
    ten times tighter integrator tolerance (:data:`INTEGRATOR_TOLS`): the estimate
    measures the integration's error (near the glide's constant-drag limit, 7.4e-9 at
    CVODES 1e-12 and 7.0e-10 at 1e-13, graph form). Each try is recorded in ``attempts``; a
    solve that still fails names every try's cause, once each, in its message. A start that
    cannot be used (``stats["refused"] == "start"``: a missing guess entry, or its propagation
    failing over the whole span) is not retried.
    """
    ladder = segment_ladder(options.segments, max(options.segments, options.max_segments))
    tries, level, tight = [], 0, 0
    while True:
        solution = _shooter(options)(problem, start, ladder[level], INTEGRATOR_TOLS[tight])
        tries.append(solution)
        if solution.status is not Status.NOT_CONVERGED or solution.stats.get("refused") == "start":
            break
        if solution.stats.get("refused") == "accuracy" and tight + 1 < len(INTEGRATOR_TOLS):
            tight += 1
        elif solution.stats.get("refused") != "accuracy" and level + 1 < len(ladder):
            level += 1
        else:
            break
    solution.attempts = tuple(_attempt(t, origin) for t in tries)
    solution.stats["wall_time"] = sum(t.stats["wall_time"] for t in tries)
    if len(tries) > 1 and solution.status is Status.NOT_CONVERGED:
        solution.message = _failed_tries(tries)
    return solution


def _attempt(solution: Solution, origin: str) -> Attempt:
    """The record of one shooting try from ``origin``."""
    return Attempt(
        status=solution.status,
        final_time=solution.final_time,
        iterations=int(solution.stats.get("iterations", 0)),
        message=solution.message,
        variant="single" if solution.stats["segments"] == 1 else "multiple",
        start=origin,
        segments=int(solution.stats["segments"]),
        error_estimate=float(solution.stats.get("error_estimate", math.nan)),
    )


def _try_name(solution: Solution) -> str:
    """A try by its segments, and its integrator tolerance where not the default."""
    segments, tol = solution.stats["segments"], solution.stats.get("integrator_tol")
    return f"{segments}" if tol in (None, INTEGRATOR_TOL) else f"{segments} (CVODES {tol:.0e})"


def _failed_tries(tries: list[Solution]) -> str:
    """``did not converge on 16, 32 and 64 segments: <cause> (16, 32); <cause> (64)``: each
    distinct cause once, with the tries it stopped (:func:`_try_name`)."""
    causes: dict[str, list[str]] = {}
    for t in tries:
        cause = t.message.split(": ", 1)[-1]
        causes.setdefault(cause, []).append(_try_name(t))
    counts = [_try_name(t) for t in tries]
    listed = f"{', '.join(counts[:-1])} and {counts[-1]}"
    said = "; ".join(f"{cause} ({', '.join(where)})" for cause, where in causes.items())
    return f"shooting did not converge on {listed} segments: {said}"

"""The indirect method for any :class:`~brach_ocp.model.ocp_problem.OcpProblem`: the
``general`` solver of ``method="indirect"`` (:mod:`brach_ocp.methods.base`)."""

from __future__ import annotations

from dataclasses import dataclass

from brach_ocp.methods.ocp_collocation import OcpCollocationMethod
from brach_ocp.methods.options import bounded
from brach_ocp.methods.pontryagin.shooting import active_constraints, solve_pontryagin
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Solution, Status, failure


@dataclass(frozen=True)
class OcpIndirectOptions:
    """Options of ``bo.solve(ocp_problem, "indirect")`` (:func:`~brach_ocp.methods.pontryagin.
    solve_pontryagin`).

    Attributes
    ----------
    segments : int
        Multiple-shooting segments of the boundary-value problem.
    tol : float
        Newton tolerance on the scaled residuals.
    max_iter : int
        Newton iteration limit.
    accuracy : float
        Largest relative final-time error estimate of an accepted solution
        (:func:`~brach_ocp.methods.pontryagin.shooting.final_time_estimate`,
        ``stats["error_estimate"]``); above it the answer is ``NOT_CONVERGED``.
    """

    segments: int = bounded(16, 1, 2000)
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(50, 1, 10000)
    accuracy: float = bounded(1e-8, 1e-14, 1.0)


class OcpIndirectMethod:
    """``"indirect"``: the Pontryagin boundary-value problem (docs/model.md §5), started from
    the costates of ``initial_guess`` or, without one, of a collocation solve."""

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
        leave them out, docs/model.md §5), its message naming them."""
        if problem.free_initial:
            free = ", ".join(problem.free_initial)
            message = (
                f"method 'indirect' shoots from fixed initial states; free at the start here: "
                f"{free} (use collocation or multiple_shooting)"
            )
            return failure(problem, self.name, Status.UNSUPPORTED, message, iterations=0)
        if guess is None or not any(k.startswith("lambda_") for k in guess.samples):
            direct = OcpCollocationMethod()
            guess = direct.solve(problem, direct.Options(), None)
            if not guess.success:
                return failure(
                    problem, self.name, guess.status, f"no direct start: {guess.message}"
                )
        active = active_constraints(problem, guess)
        if active:
            message = (
                "method 'indirect' solves Pontryagin's conditions without state or control "
                "bounds and path constraints (docs/model.md §5), but the direct solution holds "
                f"active {'; '.join(active)}: an arc on a bound needs junction conditions that "
                "are not built (use collocation or multiple_shooting)"
            )
            return failure(problem, self.name, Status.UNSUPPORTED, message, iterations=0)
        solution = solve_pontryagin(
            problem, guess, options.segments, options.tol, options.max_iter, options.accuracy
        )
        solution.method = self.name
        return solution

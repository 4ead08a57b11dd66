"""``solve_ocp``: the direct methods for any :class:`~brach_ocp.model.ocp_problem.OcpProblem`.

The glide's method registry (:data:`brach_ocp.methods.base.METHODS`) takes a glide ``Problem``;
these methods take any model's problem and have their own small registry, :data:`OCP_METHODS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from brach_ocp.methods.ocp_collocation import OcpCollocationMethod
from brach_ocp.methods.ocp_multiple_shooting import OcpMultipleShootingMethod
from brach_ocp.methods.options import bounded, parse_options
from brach_ocp.methods.pontryagin import solve_pontryagin
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Solution, failure


@dataclass(frozen=True)
class OcpIndirectOptions:
    """Options of the indirect method on any model (:func:`~brach_ocp.methods.pontryagin.
    solve_pontryagin`).

    Attributes
    ----------
    segments : int
        Multiple-shooting segments of the boundary-value problem.
    tol : float
        Newton tolerance on the scaled residuals.
    max_iter : int
        Newton iteration limit.
    """

    segments: int = bounded(16, 1, 2000)
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(50, 1, 10000)


class OcpIndirectMethod:
    """``"indirect"``: the Pontryagin boundary-value problem (docs/model.md §5), started from
    the costates of ``initial_guess`` or, without one, of a collocation solve."""

    name = "indirect"
    Options = OcpIndirectOptions

    def solve(self, problem: OcpProblem, options: OcpIndirectOptions, guess) -> Solution:
        """Start from the direct costates (NLP multipliers), then shoot."""
        if guess is None or not any(k.startswith("lambda_") for k in guess.samples):
            guess = OCP_METHODS["collocation"].solve(
                problem, OcpCollocationMethod.Options(), None
            )
            if not guess.success:
                return failure(
                    problem, self.name, guess.status, f"no direct start: {guess.message}"
                )
        solution = solve_pontryagin(
            problem, guess, options.segments, options.tol, options.max_iter
        )
        solution.method = self.name
        return solution


#: Method name -> method object (``name``, ``Options``, ``solve(problem, options, guess)``).
OCP_METHODS = {
    method.name: method
    for method in (OcpCollocationMethod(), OcpMultipleShootingMethod(), OcpIndirectMethod())
}


def ocp_options(method: str, options: dict[str, Any]) -> Any:
    """Checked options of ``method``.

    Raises
    ------
    ValueError
        For an unknown method or option, or a value of the wrong type or out of range; the
        message names the option, the value and what is allowed.
    """
    if not isinstance(method, str) or method not in OCP_METHODS:
        raise ValueError(f"method: expected one of {sorted(OCP_METHODS)}, got {method!r}")
    try:
        return parse_options(OCP_METHODS[method].Options, method, options)
    except TypeError as error:
        raise ValueError(str(error)) from None


def solve_ocp(
    problem: OcpProblem,
    method: str = "collocation",
    initial_guess: Solution | None = None,
    **options: Any,
) -> Solution:
    """Solve ``problem`` by a direct method (docs/model.md §2, §9).

    Parameters
    ----------
    problem : OcpProblem
        The problem (a :class:`~brach_ocp.methods.ocp_common.FreeStartProblem` for free
        initial states).
    method : {"collocation", "multiple_shooting", "indirect"}
        A transcription, or the indirect method started from a direct solution's costates.
    initial_guess : Solution, optional
        A previous solution: a primal-dual warm start when it came from the same
        transcription (model, path constraints, grid), else an interpolated first guess.
    **options
        Options of the method (:class:`~brach_ocp.methods.ocp_collocation.
        OcpCollocationOptions`, :class:`~brach_ocp.methods.ocp_multiple_shooting.
        OcpMultipleShootingOptions`).

    Returns
    -------
    Solution
        ``samples`` with ``t``, the states, the controls and ``lambda_<state>``; ``stats``
        with ``iterations``, ``wall_time``, ``return_status``, ``intervals``,
        ``error_estimate`` and ``attempts`` (one record per level tried).
    """
    if not isinstance(problem, OcpProblem):
        raise ValueError(f"problem: expected an OcpProblem, got {type(problem).__name__}")
    checked = ocp_options(method, options)
    return OCP_METHODS[method].solve(problem, checked, initial_guess)

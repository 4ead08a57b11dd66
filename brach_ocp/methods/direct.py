"""What the direct transcriptions share: the Ipopt solvers, warm starts and status checks."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from brach_ocp.model.forms import MAX_SLOPE, MIN_SCALED_SPEED, Form
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Status

#: Relative margin within which a bound counts as active.
_ACTIVE_MARGIN = 1e-3


def ipopt_options(tol: float, max_iter: int, warm: bool) -> dict[str, Any]:
    """Quiet Ipopt options; the warm variant starts from given primal and dual values."""
    options: dict[str, Any] = {
        "ipopt.tol": tol,
        "ipopt.max_iter": max_iter,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.mu_strategy": "adaptive",
    }
    if warm:
        options |= {
            "ipopt.warm_start_init_point": "yes",
            "ipopt.warm_start_bound_push": 1e-9,
            "ipopt.warm_start_bound_frac": 1e-9,
            "ipopt.warm_start_slack_bound_push": 1e-9,
            "ipopt.warm_start_mult_bound_push": 1e-9,
            "ipopt.mu_init": 1e-9,
        }
    return options


@dataclass
class NlpResult:
    """Raw primal-dual output of one Ipopt call."""

    w: np.ndarray
    lam_w: np.ndarray
    lam_g: np.ndarray
    cost: float
    stats: dict[str, Any]


class DirectTranscription:
    """An NLP built once per (drag law, form, grid), solved for many problems.

    Subclasses fill ``self.variables`` and ``self.constraints`` (:class:`Layout`) and the cost,
    then call :meth:`_finish`.
    """

    form: Form

    def _finish(self, cost: ca.SX, parameters: ca.SX, tol: float, max_iter: int) -> None:
        nlp = {"x": self.variables.vector, "p": parameters, "f": cost, "g": self.constraints.vector}
        self._nlp = nlp
        self._solvers = {
            warm: ca.nlpsol(
                f"{self.form.name}_{warm}", "ipopt", nlp, ipopt_options(tol, max_iter, warm)
            )
            for warm in (False, True)
        }

    def run(self, problem: Problem, lower, upper, guess, duals=None, parameters=None) -> NlpResult:
        """Solve the NLP for ``problem`` from ``guess`` (and ``duals = (lam_w, lam_g)``).

        ``parameters`` defaults to ``problem.parameters``; transcriptions with more NLP
        parameters (a mesh, say) pass the whole vector.
        """
        arguments = {
            "x0": guess,
            "p": problem.parameters if parameters is None else parameters,
            "lbx": lower,
            "ubx": upper,
            "lbg": 0,
            "ubg": 0,
        }
        if duals is not None:
            arguments |= {"lam_x0": duals[0], "lam_g0": duals[1]}
        solver = self._solvers[duals is not None]
        start = time.perf_counter()
        result = solver(**arguments)
        wall = time.perf_counter() - start
        stats = dict(solver.stats())
        return NlpResult(
            w=np.array(result["x"]).ravel(),
            lam_w=np.array(result["lam_x"]).ravel(),
            lam_g=np.array(result["lam_g"]).ravel(),
            cost=float(result["f"]),
            stats={
                "iterations": int(stats.get("iter_count", 0)),
                "wall_time": wall,
                "return_status": stats.get("return_status", ""),
                "solver_success": bool(stats.get("success", False)),
                "warm_start": duals is not None,
            },
        )


def check_direct_result(
    form: Form, result: NlpResult, speeds: np.ndarray, controls
) -> tuple[Status, str]:
    """Status of a direct solve: Ipopt's verdict, then the speed and slope bounds.

    A solve that leans on the speed floor (``v -> 0``) or, in the graph form, on the slope
    limit (a vertical tangent) is not a solution of the original problem.
    """
    if not result.stats["solver_success"]:
        return Status.SOLVER_FAILED, f"Ipopt failed: {result.stats['return_status']}"
    if np.min(speeds) <= MIN_SCALED_SPEED * (1 + _ACTIVE_MARGIN):
        return Status.SPEED_LIMIT, (
            "the speed reaches its floor v -> 0 on the path: the drag is too strong or the "
            "target too high for this start"
        )
    if form.name == "graph" and np.max(np.abs(controls)) >= MAX_SLOPE * (1 - _ACTIVE_MARGIN):
        return Status.VERTICAL_TANGENT, (
            "the path needs a vertical tangent, which the graph form y(x) cannot represent; "
            "use form='time'"
        )
    return Status.SOLVED, f"Ipopt: {result.stats['return_status']}"


def lagrange_matrix(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``M[i, j] = ℓ_j(points[i])`` for the Lagrange basis on ``nodes``."""
    matrix = np.ones((len(points), len(nodes)))
    for j, node in enumerate(nodes):
        for m, other in enumerate(nodes):
            if m != j:
                matrix[:, j] *= (points - other) / (node - other)
    return matrix

"""What the glide's direct transcriptions share: options, the NLP built once per grid and solved
for many problems, bounds with the fixed ends (25), status checks and re-simulation errors."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from brach_ocp.methods.ipopt import COLD, WARM, NlpResult, Solvers, matching_start
from brach_ocp.methods.layout import Layout
from brach_ocp.methods.options import BudgetOptions, bounded
from brach_ocp.model.forms import MAX_SLOPE, MIN_SCALED_SPEED, Form
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, WarmStart, failure

#: Relative margin within which a bound counts as active.
ACTIVE_MARGIN = 1e-3
#: Ipopt's oracle of the adaptive barrier parameter for the glide's transcriptions: the probing
#: oracle (one extra linear solve per iteration). The default quality-function oracle searches
#: with many, and on the ill-conditioned KKT system of a near-singular glide
#: (``tests/test_collocation.py``, Radau on 320 intervals) spent 30 s of a 37 s Ipopt call
#: there, seconds per iteration; with probing that ladder to 1e-10 ends in 6-15 s, and the
#: paper's cases solve to the same times in no more iterations.
GLIDE_MU_ORACLE = "probing"
GLIDE_IPOPT = {"ipopt.mu_oracle": GLIDE_MU_ORACLE}


@dataclass(frozen=True)
class DirectOptions(BudgetOptions):
    """Options every direct method shares: ``time_limit`` (:class:`BudgetOptions`) and

    Attributes
    ----------
    form : {"auto", "graph", "time"}
        The paper's graph form ``y(x)``, the time-domain form, or ``"auto"``: the graph form
        first where ``v0 > 0`` and the chord is not steep, the other form if it fails.
    tol : float
        Ipopt tolerance.
    max_iter : int
        Ipopt iteration limit.
    accuracy : float
        Relative tolerance on the final time, met by
        :func:`~brach_ocp.methods.ladder.refinement_ladder`: the estimate is the larger of the
        re-simulation mismatch and the change from the coarser level, plus the NLP's
        termination error (docs/model.md §13; ``0``: the first grid alone, as asked; its
        re-simulation mismatch is its error estimate).
    max_intervals : int
        Finest grid the refinement may use (at least twice ``intervals``).
    """

    form: Literal["auto", "graph", "time"] = "auto"
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(640, 1, 20000)


class DirectTranscription:
    """An NLP built once per (drag law, form, grid), solved for many problems.

    Subclasses fill ``self.variables`` and ``self.constraints`` (:class:`Layout`) and the cost,
    then call :meth:`_finish`.
    """

    form: Form

    def _finish(
        self, cost: ca.SX, parameters: ca.SX, tol: float, max_iter: int, options: dict | None = None
    ) -> None:
        """Keep the NLP in its :class:`~brach_ocp.methods.ipopt.Solvers`, which add
        :data:`GLIDE_IPOPT` and the given nlpsol ``options`` (say, the NLP's own derivative
        functions)."""
        nlp = {"x": self.variables.vector, "p": parameters, "f": cost, "g": self.constraints.vector}
        options = GLIDE_IPOPT | (options or {})
        self._solvers = Solvers(self.form.name, nlp, tol, max_iter, options, owner=self)

    def solve(
        self,
        problem: Problem,
        method: str,
        warm: Solution | None,
        mesh: np.ndarray | None = None,
        coarse: Solution | None = None,
    ) -> Solution:
        """Solve ``problem`` on ``mesh`` (interval widths; uniform by default).

        ``warm`` gives a primal-dual warm start when it (or its coarser level) came from this
        transcription; otherwise the start is :meth:`guess_source` interpolated onto the mesh,
        or the cycloid. The subclass provides ``bounds``, ``initial_guess`` and ``_solution``.
        """
        unsupported = self.form.unsupported(problem)
        if unsupported:
            return failure(problem, method, Status.UNSUPPORTED, unsupported)
        n = self.grid.intervals
        mesh = np.full(n, 1.0 / n) if mesh is None else np.asarray(mesh, dtype=float)
        parameters = np.concatenate([problem.parameters, mesh])
        lower, upper = self.bounds(problem)
        start = self.matching_start(warm)
        if start is not None:
            duals = (start.lam_w, start.lam_g)
            result = self.run(problem, lower, upper, start.w, duals, parameters)
        else:
            guess = self.initial_guess(problem, mesh, self.guess_source(coarse, warm))
            result = self.run(problem, lower, upper, guess, parameters=parameters)
        return self._solution(problem, method, result, mesh)

    def guess_source(self, coarse: Solution | None, warm: Solution | None) -> Solution | None:
        """The solution to interpolate a start from: the coarser level of this grid."""
        return coarse

    def matching_start(self, warm: Solution | None) -> WarmStart | None:
        """Primal-dual values of ``warm`` (or of its coarser level) from this transcription
        (:func:`matching_start`).

        A collocation mesh may differ: it is a parameter, like ``c``; the point stays a good start.
        """
        return matching_start(self.key, warm)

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
        return self._solvers.run(arguments, COLD if duals is None else WARM)


def check_direct_result(
    form: Form, result: NlpResult, speeds: np.ndarray, controls, resimulated_lowest: float
) -> tuple[Status, str]:
    """Status of a direct solve that Ipopt solved (a failed one is
    :func:`~brach_ocp.methods.ipopt.failed_nlp`): the speed and slope bounds, then the least
    speed of the re-simulation.

    A solve that leans on the speed floor (``v -> 0``) or, in the graph form, on the slope
    limit (a vertical tangent) is not a solution of the original problem; nor is one whose
    control, re-simulated, brings the speed to zero (``resimulated_lowest``, scaled).
    """
    if np.min(speeds) <= MIN_SCALED_SPEED * (1 + ACTIVE_MARGIN):
        return Status.SPEED_LIMIT, (
            "the speed reaches its floor v -> 0 on the path: the drag is too strong or the "
            "target too high for this start"
        )
    if form.name == "graph" and np.max(np.abs(controls)) >= MAX_SLOPE * (1 - ACTIVE_MARGIN):
        return Status.VERTICAL_TANGENT, (
            "the path needs a vertical tangent, which the graph form y(x) cannot represent; "
            "use form='time'"
        )
    if not resimulated_lowest > 0:
        return Status.VERIFICATION_FAILED, (
            "re-simulating the solved control, the speed reaches zero on the path"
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


def fixed_node_bounds(form: Form, problem: Problem, intervals: int) -> dict[str, np.ndarray]:
    """Bounds of the node states with the boundary conditions (25) fixed, and of the rest.

    Returns the ``nodes`` lower and upper bounds and the bounds of controls and duration.
    """
    b = form.bounds(problem)
    low = np.tile(b["state_lower"][:, None], (1, intervals + 1))
    high = np.tile(b["state_upper"][:, None], (1, intervals + 1))
    low[:, 0] = high[:, 0] = b["initial"]
    fixed = ~np.isnan(b["final"])
    low[fixed, -1] = high[fixed, -1] = b["final"][fixed]
    return {
        "nodes": (low, high),
        "states": (b["state_lower"][:, None], b["state_upper"][:, None]),
        "controls": tuple(b["control"]),
        "duration": tuple(b["duration"]),
    }


def packed_box(layout: Layout, box: dict[str, tuple]) -> tuple[np.ndarray, np.ndarray]:
    """The lower and upper bound vectors of ``layout`` from each block's ``(lower, upper)``."""
    return tuple(layout.pack({name: pair[side] for name, pair in box.items()}) for side in (0, 1))


def resimulation_error(form: Form, problem: Problem, cost: float, end, resimulated_cost) -> float:
    """Relative final-time error from re-simulating a direct solution's control.

    The cost mismatch plus the miss of the fixed end values, turned into time at the final
    speed (``Δτ = ΔX / W`` in scaled units), relative to the cost.

    Parameters
    ----------
    form : Form
        The form of the transcription (its fixed end values).
    problem : Problem
        The problem solved.
    cost : float
        The NLP's scaled cost ``J``.
    end : ndarray
        The re-simulated scaled end state.
    resimulated_cost : float
        The re-simulated scaled cost.

    Returns
    -------
    float
        The estimate; ``inf`` when the cost or the end state is not finite (a failed solve).
    """
    if not (np.isfinite(cost) and cost > 0 and np.all(np.isfinite(end))):
        return float("inf")
    target = form.bounds(problem)["final"]
    fixed = ~np.isnan(target)
    miss = float(np.max(np.abs(end[fixed] - target[fixed])))
    speed_end = max(float(end[-1]), MIN_SCALED_SPEED)
    return (abs(resimulated_cost - cost) + miss / speed_end) / abs(cost)


def multiplier_from_costate(form: Form, problem: Problem, costate, speeds) -> np.ndarray:
    """``λ = -p_v / v`` (docs/model.md §5) from the scaled speed costate ``∂J/∂W``."""
    scale = form.time_scale(problem) / problem.speed_scale
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speeds > 0, -(costate * scale) / speeds, np.nan)

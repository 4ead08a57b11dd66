"""What the direct transcriptions share: the Ipopt solvers, warm starts and status checks."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np

from brach_ocp.cache import charged
from brach_ocp.methods.options import bounded
from brach_ocp.model.forms import MAX_SLOPE, MIN_SCALED_SPEED, Form, preferred_forms
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, WarmStart, failure

#: Relative margin within which a bound counts as active.
ACTIVE_MARGIN = 1e-3


@dataclass(frozen=True)
class DirectOptions:
    """Options every direct method shares.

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
        Relative tolerance on the final time, met by :func:`refinement_ladder`: the estimate
        is the larger of the re-simulation mismatch and the change from the coarser level
        (``0`` accepts the first grid).
    max_intervals : int
        Finest grid the refinement may use (at least twice ``intervals``).
    """

    form: Literal["auto", "graph", "time"] = "auto"
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(640, 1, 20000)


def ipopt_options(tol: float, max_iter: int, warm: bool) -> dict[str, Any]:
    """Quiet Ipopt options; the warm variant starts from given primal and dual values."""
    options: dict[str, Any] = {
        "ipopt.tol": tol,
        "ipopt.max_iter": max_iter,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "show_eval_warnings": False,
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

    def _finish(
        self, cost: ca.SX, parameters: ca.SX, tol: float, max_iter: int, options: dict | None = None
    ) -> None:
        """Keep the NLP; its solvers get :func:`ipopt_options` and the given nlpsol
        ``options`` (say, the NLP's own derivative functions)."""
        self._options = options or {}
        self._nlp = {
            "x": self.variables.vector,
            "p": parameters,
            "f": cost,
            "g": self.constraints.vector,
        }
        self._settings = (tol, max_iter)
        self._solvers: dict[bool, ca.Function] = {}
        self._solved: set[bool] = set()

    def solver(self, warm: bool) -> ca.Function:
        """The Ipopt solver with cold or warm-start options, built on first use."""
        if warm not in self._solvers:
            name = f"{self.form.name}_{'warm' if warm else 'cold'}"
            with charged(self):  # built on first use: its memory belongs to this entry
                self._solvers[warm] = ca.nlpsol(
                    name, "ipopt", self._nlp, ipopt_options(*self._settings, warm) | self._options
                )
        return self._solvers[warm]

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
        (``self.key``).

        A collocation mesh may differ: it is a parameter, like ``c``; the point stays a good start.
        """
        candidates = [] if warm is None else [warm, warm.extras.get("coarser")]
        for candidate in candidates:
            start = candidate.warm_start if candidate is not None else None
            if start is not None and start.key == self.key:
                return start
        return None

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
        warm = duals is not None
        solver = self.solver(warm)
        if warm in self._solved:
            return call_ipopt(solver, arguments, warm)
        self._solved.add(warm)
        with charged(self):  # Ipopt and its linear solver allocate their memory on the first call
            return call_ipopt(solver, arguments, warm)


def call_ipopt(solver: ca.Function, arguments: dict[str, Any], warm: bool) -> NlpResult:
    """One Ipopt call and its record (iterations, wall time, Ipopt's verdict, warm or cold).

    An evaluation error (an integrator inside the NLP, CVODES, gave up) becomes a failed
    result with its reason, the start point as ``w`` and zero multipliers.
    """
    start = time.perf_counter()
    try:
        result = solver(**arguments)
    except RuntimeError as error:
        reason = str(error).strip().splitlines()[-1][:200]
        return NlpResult(
            w=np.asarray(arguments["x0"], dtype=float),
            lam_w=np.zeros(solver.size1_out("lam_x")),
            lam_g=np.zeros(solver.size1_out("lam_g")),
            cost=float("nan"),
            stats={
                "iterations": 0,
                "wall_time": time.perf_counter() - start,
                "return_status": f"evaluation error: {reason}",
                "solver_success": False,
                "warm_start": warm,
            },
        )
    wall = time.perf_counter() - start
    stats = solver.stats()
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
            "warm_start": warm,
        },
    )


def check_direct_result(
    form: Form, result: NlpResult, speeds: np.ndarray, controls
) -> tuple[Status, str]:
    """Status of a direct solve: Ipopt's verdict (:func:`ipopt_verdict`), then the speed and
    slope bounds.

    A solve that leans on the speed floor (``v -> 0``) or, in the graph form, on the slope
    limit (a vertical tangent) is not a solution of the original problem.
    """
    if not result.stats["solver_success"]:
        return ipopt_verdict(result.stats["return_status"])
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
    return Status.SOLVED, f"Ipopt: {result.stats['return_status']}"


def ipopt_verdict(return_status: str) -> tuple[Status, str]:
    """The status of an unsuccessful Ipopt return: the iteration or time limit is
    ``NOT_CONVERGED``, every other verdict ``SOLVER_FAILED`` (:data:`STATUS_MEANINGS`)."""
    limited = return_status.startswith("Maximum_")  # iterations, CPU or wall time
    status = Status.NOT_CONVERGED if limited else Status.SOLVER_FAILED
    return status, f"Ipopt failed: {return_status}"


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


#: Largest relative change of the final time by re-simulation that a single level
#: (``accuracy = 0``) may show and still count as solved.
VERIFICATION_TOL = 1e-6
#: Successive failed levels after which the ladder gives up on a form.
FAILURES_TO_DROP_A_FORM = 2

#: A single collocation level is accepted when ``SINGLE_LEVEL_SAFETY`` times its re-simulation
#: estimate plus ``SINGLE_LEVEL_FLOOR`` meets the accuracy; that sum is its error estimate.
#: Calibrated on 404 random problems (``bench/bench.py robust`` re-checks it): the true
#: relative error of the 10-interval level never exceeded 20 times an estimate of at most 1e-10
#: and stayed below 3e-11 where the estimate was at round-off (docs/model.md §13).
SINGLE_LEVEL_SAFETY = 100.0
SINGLE_LEVEL_FLOOR = 1e-10

Attempt = Callable[[str, int, "Solution | None"], "Solution"]


def single_level_estimate(solution: Solution) -> float:
    """The error bound of a level without a coarser one, from its re-simulation estimate."""
    return SINGLE_LEVEL_SAFETY * solution.stats["resimulation_estimate"] + SINGLE_LEVEL_FLOOR


def refinement_ladder(
    problem: Problem, options: Any, attempt: Attempt, single_level: bool = False
) -> Solution:
    """Refine until two successive levels agree to ``options.accuracy``.

    ``attempt(form, intervals, coarse)`` solves one level (``coarse``: the previous level of
    that form, or None). Each level doubles the intervals. Its error estimate is the larger of
    its re-simulation mismatch and the change of the final time from the previous level.
    Forms (``preferred_forms``) are tried in order; within a level, the first whose
    re-simulation meets ``accuracy`` ends the level; a form that fails on two successive levels
    is dropped (a coarse grid may fail where a finer one succeeds). Every attempt
    is recorded in ``stats["attempts"]``. If no level meets ``accuracy``, the most accurate
    solution comes back ``NOT_CONVERGED``; ``accuracy = 0`` accepts the first success. With
    ``single_level`` (a transcription whose re-simulation sees its discretization error), the
    first level is accepted alone when :func:`single_level_estimate` meets ``accuracy``.

    Parameters
    ----------
    problem : Problem
        The problem solved.
    options : DirectOptions
        Supplies ``form``, ``intervals``, ``max_intervals`` and ``accuracy``.
    attempt : callable
        ``attempt(form, intervals, coarse) -> Solution`` for one level.
    single_level : bool
        Whether a level may be accepted on its re-simulation estimate alone.

    Returns
    -------
    Solution
        The accepted level, or the most telling failure with every attempt in its message.
    """
    attempts: list[dict] = []
    coarser: dict[str, Solution | None] = dict.fromkeys(preferred_forms(problem, options.form))
    best, solution, intervals = None, None, options.intervals
    finest = max(options.max_intervals, 2 * options.intervals)
    failures, failed = dict.fromkeys(coarser, 0), []
    while coarser and intervals <= finest:
        for form in list(coarser):
            solution = _level(attempt, form, intervals, coarser[form], not options.accuracy)
            attempts.append(_attempt_record(form, intervals, solution))
            if not solution.success:
                failed.append(solution)
                failures[form] += 1
                if failures[form] >= FAILURES_TO_DROP_A_FORM:
                    del coarser[form]
                continue
            failures[form] = 0
            coarser[form] = solution
            if single_level and "coarser" not in solution.extras:
                bound = single_level_estimate(solution)
                if options.accuracy and bound <= options.accuracy:
                    solution.stats["error_estimate"] = bound
                    return _with_attempts(solution, attempts)
            estimate = solution.stats["error_estimate"]
            if not options.accuracy or (
                "coarser" in solution.extras and estimate <= options.accuracy
            ):
                return _with_attempts(solution, attempts)
            if best is None or estimate < best.stats["error_estimate"]:
                best = solution
            if solution.stats["resimulation_estimate"] <= options.accuracy:
                break
        intervals *= 2
    if best is None:
        return _with_attempts(_most_telling(failed, attempts), attempts)
    best.status = Status.NOT_CONVERGED
    if "coarser" in best.extras:
        best.message = (
            f"final-time error estimate {best.stats['error_estimate']:.2e} exceeds accuracy "
            f"{options.accuracy:.1e} on the finest mesh tried ({best.stats['intervals']} "
            "intervals)"
        )
    else:
        best.message = (
            f"no second mesh level solved to estimate the error against accuracy "
            f"{options.accuracy:.1e} (finest mesh allowed: {finest} intervals)"
        )
    return _with_attempts(best, attempts)


def _level(
    attempt: Attempt, form: str, intervals: int, coarse: Solution | None, single: bool
) -> Solution:
    """Solve one level; its estimate includes the change from the ``coarse`` level.

    A ``single`` level (``accuracy = 0``: no second level to compare with) must at least pass
    the re-simulation check to :data:`VERIFICATION_TOL`.
    """
    solution = attempt(form, intervals, coarse)
    solution.stats["resimulation_estimate"] = solution.stats.get("error_estimate", np.nan)
    if (
        solution.success
        and single
        and not solution.stats["resimulation_estimate"] <= VERIFICATION_TOL
    ):
        solution.status = Status.VERIFICATION_FAILED
        solution.message = (
            f"re-simulating the solved control changes the final time by "
            f"{solution.stats['resimulation_estimate']:.1e} (relative), more than "
            f"{VERIFICATION_TOL:.0e}: the grid does not resolve the path"
        )
    if solution.success and coarse is not None:
        change = abs(solution.final_time - coarse.final_time) / solution.final_time
        solution.stats["error_estimate"] = max(solution.stats["error_estimate"], change)
        coarse.extras.pop("coarser", None)
        solution.extras["coarser"] = coarse
    return solution


#: Failure statuses from the most to the least telling about the case itself.
_DIAGNOSIS_ORDER = (
    Status.SPEED_LIMIT,
    Status.VERTICAL_TANGENT,
    Status.UNSUPPORTED,
    Status.VERIFICATION_FAILED,
    Status.NOT_CONVERGED,
    Status.SOLVER_FAILED,
)


def _most_telling(failed: list[Solution], attempts: list[dict]) -> Solution:
    """The failure that says most about the case, its message listing every attempt."""
    rank = {status: k for k, status in enumerate(_DIAGNOSIS_ORDER)}
    chosen = min(failed, key=lambda solution: rank.get(solution.status, len(rank)))
    tried = ", ".join(f"{a['form']}/{a['intervals']}: {a['status']}" for a in attempts)
    chosen.message = f"{chosen.message} (every attempt failed: {tried})"
    return chosen


def _attempt_record(form: str, intervals: int, solution: Solution) -> dict:
    return {
        "form": form,
        "intervals": intervals,
        "status": str(solution.status),
        "error_estimate": solution.stats.get("error_estimate", float("nan")),
    }


def _with_attempts(solution: Solution, attempts: list[dict]) -> Solution:
    solution.stats["attempts"] = attempts
    return solution


def level_mesh(
    transcription: DirectTranscription,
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

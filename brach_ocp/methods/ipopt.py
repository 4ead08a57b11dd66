"""Ipopt for every direct transcription: its options, one call and its record, the cold and
warm solvers of one NLP built on first use, warm starts, and one verdict per Ipopt return."""

from __future__ import annotations

import math
import threading
import time
import weakref
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from brach_ocp.cache import charged
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, WarmStart, failure


def ipopt_options(tol: float, max_iter: int, warm: bool) -> dict[str, Any]:
    """Quiet Ipopt options; the warm variant starts from given primal and dual values.

    No multipliers of the NLP parameters (``calc_lam_p``): nothing uses them, and computing
    them after each solve was 2-3 % of a warm collocation solve.
    """
    options: dict[str, Any] = {
        "calc_lam_p": False,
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
    w, lam_w = np.array(result["x"]).ravel(), np.array(result["lam_x"]).ravel()
    g, lam_g = np.array(result["g"]).ravel(), np.array(result["lam_g"]).ravel()
    cost = float(result["f"])
    gap = complementarity_gap(w, lam_w, arguments.get("lbx"), arguments.get("ubx"))
    gap += complementarity_gap(g, lam_g, arguments.get("lbg"), arguments.get("ubg"))
    return NlpResult(
        w=w,
        lam_w=lam_w,
        lam_g=lam_g,
        cost=cost,
        stats={
            "iterations": int(stats.get("iter_count", 0)),
            "wall_time": wall,
            "return_status": stats.get("return_status", ""),
            "solver_success": bool(stats.get("success", False)),
            "warm_start": warm,
            "termination_error": gap / abs(cost) if cost else math.inf,
        },
    )


def complementarity_gap(
    values: np.ndarray, multipliers: np.ndarray, lower: Any, upper: Any
) -> float:
    """``Σ |λ_i| r_i`` over the constraints that hold at the optimum: each one's multiplier
    ``λ_i`` times the distance ``r_i`` of its value from the bound it acts on (docs/model.md
    §13).

    To first order, moving a point whose constraints are off by ``r_i`` onto them changes
    the cost by ``Σ λ_i r_i``, which Ipopt's stopping point leaves in two ways: an equality
    holds only to its tolerance, and a bound that the optimum holds (a lift limit along the
    whole path) only to ``r_i ≈ μ / |λ_i|`` at each point, ``μ > 0`` the last barrier
    parameter; the sum grows with the number of points and does not fall with the mesh
    width. An inequality counts where ``r_i < |λ_i|`` (scaled NLP units): an inactive one,
    whose multiplier vanishes at the optimum, moves the cost only at second order. CasADi
    signs the multiplier of an upper bound positive, of a lower bound negative; infinite
    bounds and bounds not given (None) add nothing.
    """
    if lower is None or upper is None or not values.size:
        return 0.0
    lower = np.broadcast_to(np.asarray(lower, dtype=float).ravel(), values.shape)
    upper = np.broadcast_to(np.asarray(upper, dtype=float).ravel(), values.shape)
    bound = np.where(multipliers > 0, upper, lower)
    with np.errstate(invalid="ignore"):
        residual = np.abs(values - bound)
    weight = np.abs(multipliers)
    holds = np.isfinite(bound) & ((lower == upper) | (residual < weight))
    return float(np.sum(weight[holds] * residual[holds]))


#: How an NLP solve starts: from a primal guess only, primal-dual from a solution of the same
#: transcription (a warm start), or primal-dual from a solution on another grid interpolated
#: (the coarser level of a refinement; the warm solver, not recorded as a warm start).
COLD, WARM, INTERPOLATED = "cold", "warm", "interpolated"

#: Ipopt's return status when the deadline callback (:func:`time_budget`) stopped it.
OUT_OF_TIME = "User_Requested_Stop"

_DEADLINE = threading.local()


@contextmanager
def time_budget(seconds: float) -> Iterator[None]:
    """Every Ipopt call inside stops once ``seconds`` have passed from now.

    The deadline is the thread's; a budget opened inside another keeps the earlier deadline,
    so that a method's retries share its one budget. Ipopt checks it at every iteration
    (:class:`DeadlineCallback`) and returns :data:`OUT_OF_TIME`.
    """
    previous = getattr(_DEADLINE, "at", math.inf)
    _DEADLINE.at = min(previous, time.perf_counter() + seconds)
    try:
        yield
    finally:
        _DEADLINE.at = previous


def time_left() -> float:
    """Seconds until the deadline of the enclosing :func:`time_budget` (``inf`` outside)."""
    return getattr(_DEADLINE, "at", math.inf) - time.perf_counter()


class DeadlineCallback(ca.Callback):
    """Ipopt's iteration callback: asks Ipopt to stop once :func:`time_left` is negative.

    It takes none of the iterate (empty inputs), so a call costs a clock reading.
    """

    def __init__(self, name: str) -> None:
        ca.Callback.__init__(self)
        self.construct(f"{name}_deadline", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity(0, 0)

    def eval(self, arg: list) -> list:
        return [1.0 if time_left() < 0 else 0.0]


#: Ipopt's return status when an exception ended the solve, such as the ``KeyboardInterrupt``
#: a signal handler raises inside it (which CasADi swallows): not a grid too coarse, so a
#: ladder stops there instead of retrying on a finer grid or cold.
ABORTED = "NonIpopt_Exception_Thrown"


class Solvers:
    """The Ipopt solvers of one NLP, cold and warm, each built on its first use: a cold
    ladder never builds the warm ones, which halves its build time (docs/aircraft.md §1).

    Every direct transcription holds one. Their memory, and that of Ipopt's first run (when
    Ipopt and its linear solver allocate), is charged to the cached ``owner``, which holds the
    solvers. They keep only a weak reference to it: a cycle would keep an evicted transcription
    and its solvers alive until the cyclic garbage collector ran, which CasADi's memory,
    invisible to it, does not prompt (200 random problems then peaked at 1.5 GB instead of
    0.65 GB, ``bench.py memory``).
    """

    def __init__(
        self,
        name: str,
        nlp: dict,
        tol: float,
        max_iter: int,
        options: dict | None = None,
        warm_options: dict | None = None,
        owner: object = None,
    ) -> None:
        self._name, self._nlp, self._tol, self._max_iter = name, nlp, tol, max_iter
        self._owner = (lambda: None) if owner is None else weakref.ref(owner)
        self._options, self._warm_options = options or {}, warm_options or {}
        self._built: dict[str, ca.Function] = {}
        self._run: set[str] = set()
        self._deadline = DeadlineCallback(name)

    def __getitem__(self, start: str) -> ca.Function:
        if start not in self._built:
            options = ipopt_options(self._tol, self._max_iter, start != COLD) | self._options
            options |= self._warm_options if start != COLD else {}
            options["iteration_callback"] = self._deadline
            with charged(self._owner()):
                self._built[start] = ca.nlpsol(f"{self._name}_{start}", "ipopt", self._nlp, options)
        return self._built[start]

    def run(self, arguments: dict[str, Any], start: str) -> NlpResult:
        """One Ipopt call from ``start`` (:data:`COLD`, :data:`WARM` or
        :data:`INTERPOLATED`, :func:`call_ipopt`); the record says which."""
        built = WARM if start == INTERPOLATED else start
        solver = self[built]
        if built in self._run:
            result = call_ipopt(solver, arguments, start == WARM)
        else:
            self._run.add(built)
            with charged(self._owner()):
                result = call_ipopt(solver, arguments, start == WARM)
        result.stats["start"] = start
        return result


def warm_or_cold(solvers: Solvers, arguments: dict[str, Any], start: str) -> NlpResult:
    """Solve from ``start``; if a primal-dual start fails (other than :data:`ABORTED` or
    :data:`OUT_OF_TIME`), solve again cold from the same primal point (a warm start with
    active bounds can fail Ipopt's restoration). The record adds up both calls."""
    result = solvers.run(arguments, start)
    ended = result.stats["return_status"] in (ABORTED, OUT_OF_TIME)
    failed = not result.stats["solver_success"] and not ended
    if start != COLD and failed:
        cold = {k: v for k, v in arguments.items() if k not in ("lam_x0", "lam_g0")}
        retry = solvers.run(cold, COLD)
        retry.stats["wall_time"] += result.stats["wall_time"]
        retry.stats["iterations"] += result.stats["iterations"]
        retry.stats["warm_start_failed"] = result.stats["return_status"]
        return retry
    return result


def matching_start(key: tuple, warm: Solution | None) -> WarmStart | None:
    """The warm start of ``warm`` or of its coarser level made by the transcription ``key``."""
    candidates = [] if warm is None else [warm, warm.extras.get("coarser")]
    for candidate in candidates:
        start = None if candidate is None else candidate.warm_start
        if start is not None and start.key == key:
            return start
    return None


def failed_nlp(problem: Problem | OcpProblem, method: str, result: NlpResult) -> Solution:
    """The solution of an unsuccessful Ipopt call: :func:`ipopt_verdict`'s status and reason,
    with the call's record as ``stats``. Every direct transcription returns this."""
    status, message = ipopt_verdict(result.stats["return_status"])
    return failure(problem, method, status, message, **result.stats)


def ipopt_verdict(return_status: str) -> tuple[Status, str]:
    """The status of an unsuccessful Ipopt return: the solve's time budget ran out
    (:data:`OUT_OF_TIME`) is ``TIME_LIMIT``, the iteration limit ``NOT_CONVERGED``, every other
    verdict ``SOLVER_FAILED`` (:data:`~brach_ocp.status.STATUS_MEANINGS`)."""
    if return_status in (OUT_OF_TIME, "Maximum_WallTime_Exceeded", "Maximum_CpuTime_Exceeded"):
        return Status.TIME_LIMIT, f"Ipopt stopped: the time budget ran out ({return_status})"
    limited = return_status.startswith("Maximum_")  # iterations
    status = Status.NOT_CONVERGED if limited else Status.SOLVER_FAILED
    return status, f"Ipopt failed: {return_status}"

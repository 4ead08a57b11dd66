"""Direct collocation (Legendre or Radau points) of either form, solved by Ipopt."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import casadi as ca
import numpy as np

from brach_ocp.methods.base import register
from brach_ocp.methods.direct import (
    DirectTranscription,
    check_direct_result,
    lagrange_matrix,
)
from brach_ocp.methods.layout import Layout
from brach_ocp.methods.options import bounded
from brach_ocp.methods.resimulation import interval_resimulator
from brach_ocp.model.drag import DragLaw
from brach_ocp.model.forms import FORMS, MIN_SCALED_SPEED, PARAMETER_NAMES, Form, GraphForm
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, failure


@dataclass(frozen=True)
class CollocationOptions:
    """Options of ``method="collocation"``.

    Attributes
    ----------
    intervals : int
        Number of mesh intervals ``N`` to start from (uniform in ``x``, or in scaled time).
    degree : int
        Collocation polynomial degree, 1 to 9.
    points : {"legendre", "radau"}
        Collocation points.
    form : {"auto", "graph", "time"}
        The paper's graph form ``y(x)``, the time-domain form, or ``"auto"``: the graph form
        where the path is a graph with moderate slopes and ``v0 > 0``, else the time form;
        the other form is tried if the first fails.
    tol : float
        Ipopt tolerance.
    max_iter : int
        Ipopt iteration limit.
    accuracy : float
        Relative tolerance on the final time. The error is estimated by re-simulating the
        control; the grid is doubled until the estimate meets it (``0`` accepts the first grid).
    max_intervals : int
        Finest grid the refinement may use.
    """

    intervals: int = bounded(20, 1, 5000)
    degree: int = bounded(3, 1, 9)
    points: Literal["legendre", "radau"] = "legendre"
    form: Literal["auto", "graph", "time"] = "auto"
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(640, 1, 20000)


@dataclass(frozen=True)
class Grid:
    """What a built collocation NLP depends on: form, mesh, points and Ipopt settings."""

    form: str
    intervals: int
    degree: int
    points: str
    tol: float
    max_iter: int


@dataclass(frozen=True)
class CollocationScheme:
    """Coefficients of the collocation polynomial on ``[0, 1]`` (``τ_0 = 0`` plus ``d`` roots)."""

    tau: np.ndarray  # d + 1 nodes, tau[0] = 0
    derivative: np.ndarray  # C[j, r] = ℓ_j'(τ_r)
    end: np.ndarray  # D[j] = ℓ_j(1)
    weights: np.ndarray  # B[j] = ∫ ℓ_j over the d roots (quadrature weights)
    integration: np.ndarray  # A[r, j] = ∫_0^{τ_r} of the basis on the roots

    @classmethod
    def make(cls, degree: int, points: str) -> CollocationScheme:
        """Build the scheme of ``degree`` on ``points`` ('legendre' or 'radau')."""
        roots = np.array(ca.collocation_points(degree, points))
        tau = np.concatenate([[0.0], roots])
        derivative = np.zeros((degree + 1, degree + 1))
        end = np.zeros(degree + 1)
        for j in range(degree + 1):
            basis = np.poly1d([1.0])
            for r in range(degree + 1):
                if r != j:
                    basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            end[j] = basis(1.0)
            derivative[j] = np.polyder(basis)(tau)
        integration = np.zeros((degree + 1, degree))
        for j in range(degree):
            basis = np.poly1d([1.0])
            for r in range(degree):
                if r != j:
                    basis *= np.poly1d([1.0, -roots[r]]) / (roots[j] - roots[r])
            antiderivative = np.polyint(basis)
            integration[:, j] = antiderivative(np.concatenate([tau, [1.0]])[1:]) - antiderivative(0)
        return cls(tau, derivative, end, integration[-1], integration[:-1])


class CollocationTranscription(DirectTranscription):
    """The collocation NLP of one form and grid; parameters ``p`` carry the problem data."""

    def __init__(self, form: Form, grid: Grid) -> None:
        self.form, self.grid = form, grid
        n, d = grid.intervals, grid.degree
        self.scheme = scheme = CollocationScheme.make(d, grid.points)
        self.h = 1.0 / n
        ns = form.n_states
        variables = self.variables = Layout()
        nodes = variables.add("nodes", ns, n + 1)
        inner = variables.add("inner", ns, n * d)
        controls = variables.add("controls", 1, n * d)
        duration = variables.add("duration", 1, 1)
        parameters = ca.SX.sym("p", len(PARAMETER_NAMES))
        dynamics = form.dynamics().map(n * d)
        rates, running = dynamics(inner, controls, duration, parameters)
        defects, continuity = [], []
        for k in range(n):
            block = ca.horzcat(nodes[:, k], inner[:, k * d : (k + 1) * d])
            slope_poly = ca.mtimes(block, scheme.derivative[:, 1:]) / self.h
            defects.append(rates[:, k * d : (k + 1) * d] - slope_poly)
            continuity.append(nodes[:, k + 1] - ca.mtimes(block, scheme.end))
        self.constraints = Layout()
        self.constraints.add_expression("collocation", ca.horzcat(*defects))
        self.constraints.add_expression("continuity", ca.horzcat(*continuity))
        weights = np.tile(scheme.weights, n) * self.h
        cost = ca.mtimes(running, weights) + (duration if form.free_time else 0)
        self._finish(cost, parameters, grid.tol, grid.max_iter)
        resimulate = interval_resimulator(form, scheme.tau[1:], self.h).mapaccum(n)
        end, pieces, lowest = resimulate(
            nodes[:, 0], ca.reshape(controls, d, n), duration, parameters
        )
        self._resimulate = ca.Function(
            "resimulate",
            [self.variables.vector, parameters],
            [end[:, -1], ca.sum2(pieces) + (duration if form.free_time else 0), ca.mmin(lowest)],
        )

    @property
    def tau_inner(self) -> np.ndarray:
        """Scaled positions of the inner collocation points, interval by interval."""
        starts = np.arange(self.grid.intervals) * self.h
        return (starts[:, None] + self.h * self.scheme.tau[None, 1:]).ravel()

    def bounds(self, problem: Problem) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds, with the boundary conditions as fixed node values."""
        b = self.form.bounds(problem)
        n = self.grid.intervals
        node_low = np.tile(b["state_lower"][:, None], (1, n + 1))
        node_high = np.tile(b["state_upper"][:, None], (1, n + 1))
        node_low[:, 0] = node_high[:, 0] = b["initial"]
        fixed = ~np.isnan(b["final"])
        node_low[fixed, -1] = node_high[fixed, -1] = b["final"][fixed]
        blocks_low = {
            "nodes": node_low,
            "inner": b["state_lower"][:, None],
            "controls": b["control"][0],
            "duration": b["duration"][0],
        }
        blocks_high = {
            "nodes": node_high,
            "inner": b["state_upper"][:, None],
            "controls": b["control"][1],
            "duration": b["duration"][1],
        }
        return self.variables.pack(blocks_low), self.variables.pack(blocks_high)

    def initial_guess(self, problem: Problem) -> np.ndarray:
        """The frictionless cycloid on the grid."""
        tau_nodes = np.linspace(0, 1, self.grid.intervals + 1)
        nodes, _, duration = self.form.guess(problem, tau_nodes)
        inner, controls, _ = self.form.guess(problem, self.tau_inner)
        blocks = {"nodes": nodes, "inner": inner, "controls": controls, "duration": duration}
        return self.variables.pack(blocks)

    def solve(self, problem: Problem, method: str, warm: Solution | None) -> Solution:
        """Solve for ``problem``, warm-started from ``warm`` when it came from this grid."""
        unsupported = self.form.unsupported(problem)
        if unsupported:
            return failure(problem, method, Status.UNSUPPORTED, unsupported)
        lower, upper = self.bounds(problem)
        nlp_start = warm.extras.get("nlp") if warm is not None else None
        if nlp_start is not None and nlp_start["key"] == self.key:
            result = self.run(
                problem, lower, upper, nlp_start["w"], (nlp_start["lam_w"], nlp_start["lam_g"])
            )
        else:
            result = self.run(problem, lower, upper, self.initial_guess(problem))
        return self._solution(problem, method, result)

    @property
    def key(self) -> tuple:
        """Identity of this transcription (form, law and grid)."""
        return ("collocation", self.form.name, self.form.law.name, self.grid)

    def error_estimate(self, problem: Problem, result) -> tuple[float, float]:
        """Relative final-time error estimate and lowest re-simulated scaled speed.

        The control is re-simulated (:mod:`resimulation`); the cost mismatch plus the miss of
        the fixed end values, turned into time at the final speed, estimate the error of
        ``final_time``.
        """
        end, cost, lowest = (
            np.array(v).ravel() for v in self._resimulate(result.w, problem.parameters)
        )
        target = self.form.bounds(problem)["final"]
        fixed = ~np.isnan(target)
        miss = float(np.max(np.abs(end[fixed] - target[fixed])))
        speed_end = max(float(end[-1]), MIN_SCALED_SPEED)
        estimate = (abs(float(cost[0]) - result.cost) + miss / speed_end) / abs(result.cost)
        return estimate, float(lowest[0])

    def _solution(self, problem: Problem, method: str, result) -> Solution:
        blocks = self.variables.unpack(result.w)
        free_speeds = np.concatenate([blocks["nodes"][-1, 1:], blocks["inner"][-1]])
        status, message = check_direct_result(self.form, result, free_speeds, blocks["controls"])
        estimate, lowest = self.error_estimate(problem, result)
        if status is Status.SOLVED and not lowest > 0:
            status, message = (
                Status.VERIFICATION_FAILED,
                ("re-simulating the solved control, the speed reaches zero on the path"),
            )
        result.stats["error_estimate"] = estimate
        samples = self._samples(problem, blocks)
        samples["lam"] = self._multiplier(problem, result, samples["v"])
        return Solution(
            problem=problem,
            method=method,
            status=status,
            message=message,
            final_time=result.cost * self.form.time_scale(problem),
            stats={
                **result.stats,
                "form": self.form.name,
                "intervals": self.grid.intervals,
                "degree": self.grid.degree,
                "points": self.grid.points,
            },
            extras={
                "nlp": {
                    "key": self.key,
                    "w": result.w,
                    "lam_w": result.lam_w,
                    "lam_g": result.lam_g,
                }
            },
            **samples,
        )

    def _grid_order(self) -> np.ndarray:
        """Indices that interleave nodes and inner points along ``τ`` (no duplicate ``τ = 1``)."""
        n, d = self.grid.intervals, self.grid.degree
        keep = self.scheme.tau[1:] < 1 - 1e-12
        order = []
        for k in range(n):
            order.append(k)
            order.extend(n + 1 + k * d + np.flatnonzero(keep))
        order.append(n)
        return np.array(order)

    def _samples(self, problem: Problem, blocks) -> dict[str, np.ndarray]:
        """Physical samples on nodes and inner points, sorted along ``τ``."""
        n, d, scheme = self.grid.intervals, self.grid.degree, self.scheme
        roots = scheme.tau[1:]
        controls = blocks["controls"].reshape(n, d)
        to_start = lagrange_matrix(roots, np.array([0.0]))
        to_end = lagrange_matrix(roots, np.array([1.0]))
        node_controls = np.concatenate([controls @ to_start.T, controls[-1:] @ to_end.T]).ravel()
        tau = np.concatenate([np.linspace(0, 1, n + 1), self.tau_inner])
        states = np.hstack([blocks["nodes"], blocks["inner"]])
        all_controls = np.concatenate([node_controls, blocks["controls"].ravel()])
        order = self._grid_order()
        duration = float(blocks["duration"][0, 0])
        physical = self.form.unscale(
            problem, tau[order], states[:, order], all_controls[None, order], duration
        )
        if "t" not in physical:
            physical["t"] = self._graph_time(problem, blocks)[order]
        physical.pop("theta", None)
        return physical

    def _graph_time(self, problem: Problem, blocks) -> np.ndarray:
        """``t`` at nodes and inner points: the quadrature of ``dt/dx`` through each interval."""
        n, d = self.grid.intervals, self.grid.degree
        rates = self.form.dynamics().map(n * d)(
            blocks["inner"], blocks["controls"], 1.0, problem.parameters
        )[1]
        running = np.array(rates).reshape(n, d) * self.h * self.form.time_scale(problem)
        node_times = np.concatenate([[0.0], np.cumsum(running @ self.scheme.weights)])
        inner_times = node_times[:-1, None] + running @ self.scheme.integration.T
        return np.concatenate([node_times, inner_times.ravel()])

    def _multiplier(self, problem: Problem, result, speeds: np.ndarray) -> np.ndarray:
        """``λ = -p_v / v`` from the defect multipliers (model.md), on the sample grid.

        The continuity multipliers give the costate at the nodes, the collocation multipliers
        divided by the quadrature weights at the inner points; ``p_v(x1) = 0``.
        """
        n, d = self.grid.intervals, self.grid.degree
        ns = self.form.n_states
        duals = self.constraints.unpack(result.lam_g)
        speed_row = ns - 1
        node_costate = np.concatenate([[np.nan], -duals["continuity"][speed_row]])
        node_costate[0] = -self.variables.unpack(result.lam_w)["nodes"][speed_row, 0]
        inner = duals["collocation"][speed_row].reshape(n, d) / (self.h * self.scheme.weights)
        costate = np.concatenate([node_costate, inner.ravel()])[self._grid_order()]
        scale = self.form.time_scale(problem) / problem.speed_scale
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(speeds > 0, -(costate * scale) / speeds, np.nan)


@lru_cache(maxsize=64)
def collocation_transcription(law: DragLaw, grid: Grid) -> CollocationTranscription:
    """The transcription for ``law`` and ``grid``, built once and reused."""
    return CollocationTranscription(FORMS[grid.form](law), grid)


#: Steepest chord ``|y1 - y0| / (x1 - x0)`` for which ``form="auto"`` tries the graph form first.
AUTO_GRAPH_MAX_CHORD_SLOPE = 2.0


def preferred_forms(problem: Problem, form: str) -> tuple[str, ...]:
    """Forms to try in order: the requested one, or for ``"auto"`` the better suited first.

    The graph form cannot start from rest; a steep chord hints at a near-vertical path, for
    which the time form goes first.
    """
    if form != "auto":
        return (form,)
    if GraphForm(problem.drag_law).unsupported(problem):
        return ("time",)
    steep = abs(problem.y1 - problem.y0) > AUTO_GRAPH_MAX_CHORD_SLOPE * problem.length
    return ("time", "graph") if steep else ("graph", "time")


@register
class Collocation:
    """``method="collocation"``: direct collocation solved by Ipopt, verified and refined."""

    name = "collocation"
    Options = CollocationOptions

    def solve(
        self, problem: Problem, options: CollocationOptions, initial_guess: Solution | None
    ) -> Solution:
        """Double the grid, trying each candidate form, until the estimate meets ``accuracy``.

        A form that fails is dropped; every attempt (form, intervals, status, estimate) is
        recorded in ``stats["attempts"]``. If no grid meets ``accuracy``, the most accurate
        solution comes back with ``Status.NOT_CONVERGED``.
        """
        attempts: list[dict] = []
        forms = list(preferred_forms(problem, options.form))
        best, intervals = None, options.intervals
        while forms and intervals <= options.max_intervals:
            for form in list(forms):
                grid = Grid(
                    form, intervals, options.degree, options.points, options.tol, options.max_iter
                )
                solution = collocation_transcription(problem.drag_law, grid).solve(
                    problem, self.name, initial_guess
                )
                estimate = solution.stats.get("error_estimate", float("nan"))
                attempts.append(
                    {
                        "form": form,
                        "intervals": intervals,
                        "status": str(solution.status),
                        "error_estimate": estimate,
                    }
                )
                if solution.success and (estimate <= options.accuracy or not options.accuracy):
                    return _with_attempts(solution, attempts)
                if not solution.success:
                    forms.remove(form)
                elif best is None or estimate < best.stats["error_estimate"]:
                    best = solution
            intervals *= 2
        if best is None:
            return _with_attempts(solution, attempts)
        best.status = Status.NOT_CONVERGED
        best.message = (
            f"final-time error estimate {best.stats['error_estimate']:.2e} exceeds accuracy "
            f"{options.accuracy:.1e} on the finest grid tried ({best.stats['intervals']} intervals)"
        )
        return _with_attempts(best, attempts)


def _with_attempts(solution: Solution, attempts: list[dict]) -> Solution:
    solution.stats["attempts"] = attempts
    return solution

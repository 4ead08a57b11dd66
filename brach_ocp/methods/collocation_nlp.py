"""The NLP of direct collocation (Legendre or Radau points) of either form of the glide.

The minimum of the flight time (1), with integrand (16) in the graph form, is transcribed on a
mesh of polynomial pieces: the states satisfy the dynamics (the speed from constraint (12)) at
the collocation points, are continuous at the nodes, and the cost is the matching Gauss or
Radau quadrature. The boundary conditions (10)/(25) fix the end nodes; the final speed is free.
The multipliers of the defect constraints estimate the costate ``p_v = -λ v`` of (20).

The NLP is the collocation of any model (:mod:`~brach_ocp.methods.ocp_collocation`) applied to
the form's model, as :func:`~brach_ocp.model.glide_ocp.form_ocp_problem` poses the glide
(docs/model.md §2, §3); this module reads its solution in the glide's terms.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.direct import (
    GLIDE_MU_ORACLE,
    GlideReading,
    check_direct_result,
    multiplier_from_costate,
    resimulation_error,
)
from brach_ocp.methods.ipopt import failed_nlp
from brach_ocp.methods.lagrange import lagrange_matrix
from brach_ocp.methods.ocp_collocation import CollocationGrid, ocp_collocation
from brach_ocp.methods.resimulation import interval_resimulator
from brach_ocp.model.forms import FORMS, Form
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, WarmStart


@dataclass(frozen=True)
class Grid:
    """What a built collocation NLP depends on: form, mesh, points and Ipopt settings."""

    form: str
    intervals: int
    degree: int
    points: str
    tol: float
    max_iter: int


class CollocationTranscription(GlideReading):
    """The collocation NLP of one form and number of intervals, read in the glide's terms.

    The NLP is the collocation of any model (:class:`~brach_ocp.methods.ocp_collocation.
    OcpCollocation`) of the form's model, posed by
    :func:`~brach_ocp.model.glide_ocp.form_ocp_problem` (the same scaled variables and
    constraints); its parameters are the problem data and the interval widths, so one built
    solver serves every problem and every distribution of its intervals. This class adds what
    the glide reads from a solved NLP: the re-simulation estimate, the speed and slope
    statuses, the samples on every collocation point and ``λ``. Any collocation solution of
    its form interpolates for a first guess (a warm start on another grid too).
    """

    guess_from_warm = True

    def __init__(self, form: Form, grid: Grid) -> None:
        self.form, self.grid = form, grid
        n, d = grid.intervals, grid.degree
        self.nlp = ocp_collocation(
            form.model,
            (),
            CollocationGrid(n, d, grid.tol, grid.max_iter, grid.points, GLIDE_MU_ORACLE),
        )
        self.scheme, self.variables, self.constraints = (
            self.nlp.scheme,
            self.nlp.variables,
            self.nlp.constraints,
        )
        self._mapped_dynamics = form.dynamics().map(n * d)
        resimulator = interval_resimulator(form, self.scheme.tau[1:])
        self._chained, self._local = resimulator.mapaccum(n), resimulator.map(n)


    def _resimulation(self, problem: Problem, w: np.ndarray, mesh) -> tuple:
        """Re-simulate the solved control from ``x0``: ``(end state, cost, lowest speed)``."""
        n, d = self.grid.intervals, self.grid.degree
        blocks = self.variables.unpack(w)
        coefficients = blocks["controls"].reshape(n, d).T
        end, pieces, lowest = (
            np.array(value)
            for value in self._chained(
                blocks["nodes"][:, 0], coefficients, blocks["duration"], problem.parameters, mesh
            )
        )
        return end[:, -1], pieces.sum(), lowest.min()

    def error_indicator(self, solution: Solution) -> np.ndarray:
        """Local error per interval of a solution of this transcription, to refine the mesh.

        Each interval is re-simulated from its own start node; the indicator is the largest
        miss of the end node and of the interval's cost share.
        """
        n, d = self.grid.intervals, self.grid.degree
        mesh, p = solution.warm_start.mesh, solution.problem.parameters
        blocks = self.variables.unpack(solution.warm_start.w)
        nodes, duration = blocks["nodes"], blocks["duration"]
        coefficients = blocks["controls"].reshape(n, d).T
        local_end, local_cost, _ = (
            np.array(value) for value in self._local(nodes[:, :n], coefficients, duration, p, mesh)
        )
        running = np.array(
            self._mapped_dynamics(blocks["inner"], blocks["controls"], duration, p)[1]
        )
        interval_costs = (self.scheme.weights @ running.reshape(n, d).T) * mesh
        misses = np.vstack([np.abs(local_end - nodes[:, 1:]), np.abs(local_cost - interval_costs)])
        return np.max(misses, axis=0)

    def tau_points(self, mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scaled positions of the nodes and of the inner points (interval by interval)."""
        return self.scheme.points(mesh)

    def verify(self, problem: Problem, result, mesh) -> dict:
        """Re-simulate the solved control: error estimate and lowest speed.

        The relative final-time error is estimated by the cost mismatch plus the miss of the
        fixed end values, turned into time at the final speed.
        """
        end, cost, lowest = self._resimulation(problem, result.w, mesh)
        estimate = resimulation_error(self.form, problem, result.cost, end, float(cost))
        return {"error_estimate": estimate, "lowest_speed": float(lowest)}

    def _solution(self, problem: Problem, method: str, result, mesh) -> Solution:
        if not result.stats["solver_success"]:
            return failed_nlp(problem, method, result)
        blocks = self.variables.unpack(result.w)
        free_speeds = np.concatenate([blocks["nodes"][-1, 1:], blocks["inner"][-1]])
        check = self.verify(problem, result, mesh)
        status, message = check_direct_result(
            self.form, result, free_speeds, blocks["controls"], check["lowest_speed"]
        )
        tau, states, controls = self._sorted_points(blocks, mesh)
        samples = self._samples(problem, blocks, mesh, tau, states, controls)
        samples["lam"] = self._multiplier(problem, result, samples["v"], mesh)
        return Solution(
            problem=problem,
            method=method,
            status=status,
            message=message,
            final_time=result.cost * self.form.time_scale(problem),
            stats={
                **result.stats,
                "error_estimate": check["error_estimate"],
                "form": self.form.name,
                "intervals": self.grid.intervals,
                "degree": self.grid.degree,
                "points": self.grid.points,
            },
            warm_start=WarmStart(
                self.key, result.w, result.lam_w, result.lam_g, self.form.name, mesh
            ),
            extras={
                "scaled": {
                    "tau": tau,
                    "states": states,
                    "controls": controls[None, :],
                    "duration": float(blocks["duration"][0, 0]),
                },
            },
            **samples,
        )

    @cached_property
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

    @cached_property
    def _control_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows that extrapolate an interval's control polynomial to its start and its end."""
        roots = self.scheme.tau[1:]
        return lagrange_matrix(roots, np.array([0.0])), lagrange_matrix(roots, np.array([1.0]))

    def _sorted_points(self, blocks, mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``τ``, scaled states and controls on nodes and inner points, in order along ``τ``.

        Node controls extrapolate each interval's control polynomial to its start (and the
        last one to ``τ = 1``).
        """
        n, d = self.grid.intervals, self.grid.degree
        controls = blocks["controls"].reshape(n, d)
        to_start, to_end = self._control_ends
        node_controls = np.concatenate([controls @ to_start.T, controls[-1:] @ to_end.T]).ravel()
        tau = np.concatenate(self.tau_points(mesh))
        states = np.hstack([blocks["nodes"], blocks["inner"]])
        all_controls = np.concatenate([node_controls, blocks["controls"].ravel()])
        order = self._grid_order
        return tau[order], states[:, order], all_controls[order]

    def _samples(self, problem: Problem, blocks, mesh, tau, states, controls) -> dict:
        """Physical samples on nodes and inner points, sorted along ``τ``."""
        duration = float(blocks["duration"][0, 0])
        physical = self.form.unscale(problem, tau, states, controls[None, :], duration)
        if "t" not in physical:
            physical["t"] = self._graph_time(problem, blocks, mesh)[self._grid_order]
        physical.pop("theta", None)
        return physical

    def _graph_time(self, problem: Problem, blocks, mesh) -> np.ndarray:
        """``t`` at nodes and inner points: the quadrature of ``dt/dx`` through each interval."""
        n, d = self.grid.intervals, self.grid.degree
        rates = self._mapped_dynamics(blocks["inner"], blocks["controls"], 1.0, problem.parameters)
        running = np.array(rates[1]).reshape(n, d) * mesh[:, None] * self.form.time_scale(problem)
        node_times = np.concatenate([[0.0], np.cumsum(running @ self.scheme.weights)])
        inner_times = node_times[:-1, None] + running @ self.scheme.integration.T
        return np.concatenate([node_times, inner_times.ravel()])

    def _multiplier(self, problem: Problem, result, speeds: np.ndarray, mesh) -> np.ndarray:
        """``λ = -p_v / v`` from the defect multipliers (docs/model.md §5), on the sample grid.

        The continuity multipliers give the costate at the nodes, the collocation multipliers
        divided by the quadrature weights at the inner points; ``p_v(x1) = 0``.
        """
        n, d = self.grid.intervals, self.grid.degree
        speed_row = self.form.n_states - 1
        duals = self.constraints.unpack(result.lam_g)
        node_costate = np.concatenate([[np.nan], -duals["continuity"][speed_row]])
        node_costate[0] = -self.variables.unpack(result.lam_w)["nodes"][speed_row, 0]
        # The NLP's defect ``h Θ f - Σ C ζ`` (ocp_collocation) is ``h`` times ``Θ f - Σ C ζ / h``,
        # whose multiplier over the quadrature weight ``h B_r`` is the costate: its own
        # multiplier over ``B_r`` is.
        inner = duals["collocation"][speed_row].reshape(n, d) / self.scheme.weights[None, :]
        costate = np.concatenate([node_costate, inner.ravel()])[self._grid_order]
        return multiplier_from_costate(self.form, problem, costate, speeds)


@bounded_cache
def collocation_transcription(model: OptimalControlModel, grid: Grid) -> CollocationTranscription:
    """The transcription of ``model`` on ``grid``, built once and reused."""
    return CollocationTranscription(FORMS[grid.form](model), grid)

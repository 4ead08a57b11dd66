"""Direct multiple shooting of either form: RK4 (or CVODES) on every interval, solved by Ipopt.

The scaled interval ``τ ∈ [0, 1]`` is cut into ``N`` intervals of widths ``h_k`` (an NLP
parameter, uniform on the first level). On interval ``k`` the states start from the node value
``X_k`` and are integrated over the interval-local time ``s = (τ - τ_k) / h_k ∈ [0, 1]``
(:func:`~brach_ocp.methods.integration.rk4`, or CasADi's CVODES), with the control either
constant or linear between its values at the nodes; the running cost (the flight-time
integrand (16), scaled) is integrated with them as a quadrature. Continuity
``X_{k+1} = Φ_k(X_k, U)`` closes the NLP; its multipliers estimate the costates
(docs/model.md §5: ``p_v = -λ v``). The NLP is the multiple shooting of any model
(:mod:`~brach_ocp.methods.ocp_multiple_shooting`) applied to the form's model, as
:func:`~brach_ocp.model.glide_ocp.form_ocp_problem` poses the glide; this module reads its
solution in the glide's terms.

The solved control is re-simulated from the initial state (:mod:`resimulation`) to verify the
path (``v > 0`` everywhere) and estimate the final-time error; the grid is doubled until the
estimate meets ``accuracy``, as for collocation, each finer level placing its intervals where the
coarser one's per-interval re-simulation found the local error.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.base import Capabilities, register
from brach_ocp.methods.direct import (
    GLIDE_MU_ORACLE,
    DirectOptions,
    GlideReading,
    check_direct_result,
    multiplier_from_costate,
    resimulation_error,
)
from brach_ocp.methods.ipopt import NlpResult, failed_nlp
from brach_ocp.methods.ladder import level_mesh, refinement_ladder
from brach_ocp.methods.ocp_multiple_shooting import (
    OcpMultipleShootingMethod,
    node_positions,
    ocp_multiple_shooting,
)
from brach_ocp.methods.ocp_multiple_shooting import ShootingGrid as OcpShootingGrid
from brach_ocp.methods.options import bounded
from brach_ocp.methods.resimulation import interval_resimulator
from brach_ocp.model.forms import FORMS, Form
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, WarmStart


@dataclass(frozen=True)
class MultipleShootingOptions(DirectOptions):
    """Options of ``method="multiple_shooting"``: those of :class:`DirectOptions` and

    Attributes
    ----------
    intervals : int
        Number of shooting intervals ``N`` of the first level (uniform in ``x``, or in
        scaled time).
    integrator : {"rk", "cvodes"}
        Fixed-step classical Runge-Kutta (order 4) or SUNDIALS CVODES (BDF, adaptive).
    steps : int
        Runge-Kutta steps per interval (``integrator="rk"`` only).
    control : {"linear", "constant"}
        Control parameterisation: continuous piecewise linear (values at the nodes) or
        piecewise constant (one value per interval); the latter converges as ``O(h²)``.
    abstol, reltol : float
        CVODES absolute and relative tolerances (``integrator="cvodes"`` only).
    """

    intervals: int = bounded(15, 1, 5000)
    integrator: Literal["rk", "cvodes"] = "rk"
    steps: int = bounded(2, 1, 1000)
    control: Literal["linear", "constant"] = "linear"
    abstol: float = bounded(1e-12, 1e-16, 1e-2)
    reltol: float = bounded(1e-12, 1e-16, 1e-2)
    max_intervals: int = bounded(480, 1, 20000)


@dataclass(frozen=True)
class ShootingGrid:
    """What a built multiple-shooting NLP depends on: form, grid, integrator, Ipopt settings."""

    form: str
    intervals: int
    integrator: str
    steps: int
    control: str
    abstol: float
    reltol: float
    tol: float
    max_iter: int

    @classmethod
    def of(cls, options: MultipleShootingOptions, form: str, intervals: int) -> ShootingGrid:
        """The grid of ``options`` for one form and number of intervals."""
        shared = ("integrator", "steps", "control", "abstol", "reltol", "tol", "max_iter")
        return cls(form, intervals, **{name: getattr(options, name) for name in shared})

    @property
    def roots(self) -> np.ndarray:
        """Interval-local positions of the control knots: both ends, or the midpoint."""
        return np.array([0.0, 1.0]) if self.control == "linear" else np.array([0.5])


    def shooting_grid(self) -> OcpShootingGrid:
        """The same grid for the multiple shooting of any model: the linear control is its
        continuous control through two values per interval, the constant one its single
        value at the midpoint; the glide's barrier oracle (:data:`GLIDE_MU_ORACLE`)."""
        control = ("continuous", 2) if self.control == "linear" else ("points", 1)
        return OcpShootingGrid(
            self.intervals,
            control[1],
            self.steps,
            False,
            self.tol,
            self.max_iter,
            control[0],
            self.integrator,
            self.abstol,
            self.reltol,
            GLIDE_MU_ORACLE,
        )


class MultipleShootingTranscription(GlideReading):
    """The multiple-shooting NLP of one form and grid, read in the glide's terms.

    The NLP is the multiple shooting of any model
    (:class:`~brach_ocp.methods.ocp_multiple_shooting.OcpMultipleShooting`) of the form's
    model, posed by :func:`~brach_ocp.model.glide_ocp.form_ocp_problem`: the states at the
    ``N + 1`` nodes, the control knots (``N + 1`` node values for linear control, ``N``
    interval values for constant control) and the scaled duration ``T``, continuity at the
    interval ends. This class adds the re-simulation estimate, the statuses, the samples and
    ``λ``.
    """

    def __init__(self, form: Form, grid: ShootingGrid) -> None:
        self.form, self.grid = form, grid
        n = grid.intervals
        self.nlp = ocp_multiple_shooting(form.model, (), grid.shooting_grid())
        self.variables, self.constraints = self.nlp.variables, self.nlp.constraints
        interval = interval_resimulator(form, grid.roots)
        self._resimulate, self._local = interval.mapaccum(n), interval.map(n)


    def error_estimate(self, problem: Problem, result: NlpResult, mesh) -> tuple[float, float]:
        """Relative final-time error estimate and lowest re-simulated scaled speed.

        As for collocation: the cost mismatch of the re-simulated control plus the miss of the
        fixed end values, turned into time at the final speed.
        """
        blocks = self.variables.unpack(result.w)
        end, pieces, lowest = (
            np.array(value)
            for value in self._resimulate(
                blocks["nodes"][:, 0],
                self.nlp.interval_controls(blocks["controls"]),
                blocks["duration"],
                problem.parameters,
                mesh,
            )
        )
        estimate = resimulation_error(self.form, problem, result.cost, end[:, -1], pieces.sum())
        return estimate, float(lowest.min())

    def error_indicator(self, solution: Solution) -> np.ndarray:
        """Local error per interval, to refine the mesh: each interval re-simulated from its own
        start node by the fine RK4, its largest miss of the end node."""
        n = self.grid.intervals
        blocks = self.variables.unpack(solution.warm_start.w)
        local_end, _, _ = self._local(
            blocks["nodes"][:, :n],
            self.nlp.interval_controls(blocks["controls"]),
            blocks["duration"],
            solution.problem.parameters,
            solution.warm_start.mesh,
        )
        return np.max(np.abs(np.array(local_end) - blocks["nodes"][:, 1:]), axis=0)

    def _solution(self, problem: Problem, method: str, result: NlpResult, mesh) -> Solution:
        if not result.stats["solver_success"]:
            return failed_nlp(problem, method, result)
        blocks = self.variables.unpack(result.w)
        free_speeds = blocks["nodes"][-1, 1:]  # the fixed initial speed may be v0 = 0
        estimate, lowest = self.error_estimate(problem, result, mesh)
        status, message = check_direct_result(
            self.form, result, free_speeds, blocks["controls"], lowest
        )
        samples = self._samples(problem, result, mesh)
        samples["lam"] = self._multiplier(problem, result, samples["v"])
        grid = self.grid
        return Solution(
            problem=problem,
            method=method,
            status=status,
            message=message,
            final_time=result.cost * self.form.time_scale(problem),
            stats={
                **result.stats,
                "error_estimate": estimate,
                "form": self.form.name,
                "intervals": grid.intervals,
                "integrator": grid.integrator,
                "steps": grid.steps if grid.integrator == "rk" else None,
                "control": grid.control,
            },
            warm_start=WarmStart(
                self.key, result.w, result.lam_w, result.lam_g, self.form.name, mesh
            ),
            extras={
                "scaled": {
                    "tau": node_positions(mesh),
                    "states": blocks["nodes"],
                    "controls": self.nlp.node_controls(blocks["controls"]),
                    "duration": float(blocks["duration"][0, 0]),
                },
            },
            **samples,
        )

    def _samples(self, problem: Problem, result: NlpResult, mesh) -> dict[str, np.ndarray]:
        """Physical samples at the nodes; ``t`` from the NLP's interval costs in the graph form.

        With constant control, the slope at a node is that of the interval starting there.
        """
        blocks = self.variables.unpack(result.w)
        physical = self.form.unscale(
            problem,
            node_positions(mesh),
            blocks["nodes"],
            self.nlp.node_controls(blocks["controls"]),
            float(blocks["duration"][0, 0]),
        )
        if "t" not in physical:
            parameters = np.concatenate([problem.parameters, mesh])
            shares = np.array(self.nlp.interval_costs(result.w, parameters)).ravel()
            times = shares * self.form.time_scale(problem)
            physical["t"] = np.concatenate([[0.0], np.cumsum(times)])
        physical.pop("theta", None)
        return physical

    def _multiplier(self, problem: Problem, result: NlpResult, speeds: np.ndarray) -> np.ndarray:
        """``λ = -p_v / v`` at the nodes from the continuity multipliers (docs/model.md §5).

        With continuity written ``X_{k+1} - Φ_k = 0``, the scaled costate at node ``k + 1`` is
        minus its multiplier, and at the fixed initial node minus the bound multiplier. The end
        speed is free, so ``p_v(x1) = 0`` (the natural condition (25), ``λ(x1) = 0``).
        """
        speed_row = self.form.n_states - 1
        initial = -self.variables.unpack(result.lam_w)["nodes"][speed_row, :1]
        following = -self.constraints.unpack(result.lam_g)["continuity"][speed_row]
        return multiplier_from_costate(
            self.form, problem, np.concatenate([initial, following]), speeds
        )


@bounded_cache
def multiple_shooting_transcription(
    model: OptimalControlModel, grid: ShootingGrid
) -> MultipleShootingTranscription:
    """The transcription of ``model`` on ``grid``, built once and reused."""
    return MultipleShootingTranscription(FORMS[grid.form](model), grid)


@register
class MultipleShooting:
    """``method="multiple_shooting"``: direct multiple shooting solved by Ipopt, verified."""

    name = "multiple_shooting"
    Options = MultipleShootingOptions
    capabilities = Capabilities("direct")
    general = OcpMultipleShootingMethod()

    def solve(
        self, problem: Problem, options: MultipleShootingOptions, initial_guess: Solution | None
    ) -> Solution:
        """Solve on grids doubled until the final time meets ``options.accuracy``.

        See :func:`~brach_ocp.methods.ladder.refinement_ladder`; each finer level places its
        intervals where the coarser level's per-interval re-simulation found the local error,
        and starts from that level.
        """

        def attempt(form: str, intervals: int, coarse: Solution | None) -> Solution:
            grid = ShootingGrid.of(options, form, intervals)
            transcription = multiple_shooting_transcription(problem.time_model, grid)

            def coarser(n: int) -> MultipleShootingTranscription:
                return multiple_shooting_transcription(
                    problem.time_model, replace(grid, intervals=n)
                )

            mesh = level_mesh(transcription, initial_guess, coarse, coarser, ERROR_ORDER)
            return transcription.solve(problem, self.name, initial_guess, mesh, coarse)

        return refinement_ladder(problem, options, attempt)


#: Order in ``h`` of the local error the mesh refinement equidistributes (RK4: ``h⁵``).
ERROR_ORDER = 5


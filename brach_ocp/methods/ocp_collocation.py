"""Direct collocation of any :class:`~brach_ocp.model.ocp_problem.OcpProblem`, solved by Ipopt.

On a mesh of ``N`` intervals in ``τ = t / t_f``, each state is a polynomial of degree ``d``
per interval through its node value and ``d`` collocation points (``points``: Legendre, or
Radau, whose last point is the interval's end node), where the scaled dynamics
``dζ/dτ = Θ t_ref f / scale`` hold (docs/model.md §2, §9); the states are continuous at the
nodes, the controls are free at the collocation points, path constraints hold there and the
cost is the Gauss (or Radau) quadrature of ``∫ L dt / t_ref``. The interval widths are NLP
parameters: the first level is uniform, each finer one places its intervals where the coarser
level's per-interval re-simulation misses most (:func:`~brach_ocp.methods.ladder.level_mesh`,
docs/aircraft.md §1), and one built solver per number of intervals serves every mesh.

**Costates.** With Ipopt's Lagrangian ``J + λ_gᵀ g``, the multiplier of the continuity
constraint ``ζ_{k+1} - Σ_j D_j ζ_{k,j} = 0`` is minus the sensitivity of the optimal scaled
cost to a jump of the state at node ``k + 1``, so the scaled costate there is
``∂J_s/∂ζ = -λ_cont``; at the first node it is minus the multiplier of the fixed initial
value (zero for a free one). The physical costate (docs/model.md §5) follows by the chain rule
with ``J = t_ref J_s`` (``t_ref`` the cost's reference, ``Scaling.cost_scale``) and
``z = offset + scale ζ``: ``λ_z = (t_ref / scale_z) ∂J_s/∂ζ``. With Radau points the
continuity row is ``ζ_{k+1} - ζ_{k,d} = 0`` (``D = (0, …, 0, 1)``), still a jump of the state
at node ``k + 1``, so the same reading holds.

**Radau points** (docs/aircraft.md §1). The last collocation point of each interval is its end
node: its state is a variable of its own tied to the next node by the continuity row, as in the
glide's collocation (:mod:`~brach_ocp.methods.collocation_nlp`), so both share one NLP layout;
its control is the interval's last control, and the dynamics and path constraints hold there.
The control at an inner node is that collocated value (:meth:`OcpCollocation._node_controls`),
at the first node the first interval's polynomial at ``τ = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.collocation_interval import CollocationScheme, interval_functions
from brach_ocp.methods.interval_derivatives import nlp_derivatives
from brach_ocp.methods.ipopt import (
    Solvers,
)
from brach_ocp.methods.ladder import level_mesh
from brach_ocp.methods.lagrange import lagrange_basis
from brach_ocp.methods.layout import Layout
from brach_ocp.methods.ocp_common import (
    EXACT_BOUNDS,
    Scaling,
    box_bounds,
    final_time,
    first_guess,
    refinement,
)
from brach_ocp.methods.options import BudgetOptions, bounded
from brach_ocp.methods.transcription import Transcription
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.ocp_problem import OcpProblem, PathConstraint
from brach_ocp.solution import Solution, Status, WarmStart

#: MUMPS's pivot order for the collocation KKT systems: QAMD, whose analysis is faster than
#: the default METIS's (on the climb at 320 intervals a cold solve took 14 % and a one-iteration
#: warm start 35 % less CPU time, docs/aircraft.md §2).
LINEAR_SOLVER = {"ipopt.mumps_pivot_order": 6}

#: MUMPS options of the warm solvers: no row and column scaling of the KKT matrix. From a
#: converged point of the climb on 320 intervals (``h >= 0`` nearly active along the take-off
#: run, barrier parameter 1e-9) MUMPS's default scaling declared the matrix singular at every
#: regularization up to 1e20 and the warm start failed Ipopt's restoration; unscaled, the
#: same start converges in one iteration (docs/aircraft.md §2).
WARM_LINEAR_SOLVER = {"ipopt.mumps_permuting_scaling": 0, "ipopt.mumps_scaling": 0}

#: Threads of the mapped interval functions and derivatives on meshes of at least
#: :data:`THREADED_INTERVALS` intervals (:func:`evaluation_threads`).
THREADS = 2
#: The fewest intervals whose interval functions are mapped on :data:`THREADS` threads. A
#: threaded map starts its threads at every call, which costs more than it saves on coarse
#: meshes: on the paper's glide at 20 intervals the NLP's functions took 5-10 times the CPU
#: time (30-100 times the wall time on a loaded machine) of the serial map, and the climb's
#: cold solve at 160 intervals 1.9 s CPU (2.8 s wall) serially against 2.3 s (7.3 s) on two
#: threads; at 320 both took 12.4 s CPU (39 s wall threaded, 44 s serial, on a loaded
#: machine), so the threads stay from there on (docs/aircraft.md §1).
THREADED_INTERVALS = 320


def evaluation_threads(intervals: int) -> int:
    """Threads of the mapped interval functions on a mesh of ``intervals``: :data:`THREADS`
    from :data:`THREADED_INTERVALS` on, one below."""
    return THREADS if intervals >= THREADED_INTERVALS else 1


@dataclass(frozen=True)
class OcpCollocationOptions(BudgetOptions):
    """Options of ``bo.solve(ocp_problem, "collocation")``: ``time_limit``
    (:class:`~brach_ocp.methods.options.BudgetOptions`) and

    Attributes
    ----------
    intervals : int
        Intervals of the first, coarsest level (uniform in ``τ``); each further level doubles
        them and places them where the coarser level's local error is.
    degree : int
        Degree of the state polynomials, 1 to 9.
    points : {"legendre", "radau"}
        Collocation points: Gauss–Legendre (final time of order ``h^(2d)``) or Gauss–Radau
        (``h^(2d-1)``; the last point of each interval is its end node, docs/aircraft.md §1).
    tol, max_iter : float, int
        Ipopt tolerance and iteration limit.
    accuracy : float
        Relative change of the final time between two levels that ends the refinement
        (``0``: accept the first level).
    max_intervals : int
        Finest level allowed (at least twice ``intervals``).
    verify_tol : float
        Largest miss of the scaled end state by the re-simulated control.
    mu_oracle : {"quality-function", "probing"}
        Ipopt's oracle of the adaptive barrier parameter (``mu_oracle``): the default suits
        the climb (41 iterations cold on 40 intervals, 110 with probing); the glide solves in
        fewer with probing, as its own collocation does (the paper's graph form with constant
        drag ``c = 5``: 5 iterations instead of 21 on 20 intervals, docs/aircraft.md §1).
    """

    intervals: int = bounded(10, 1, 5000)
    degree: int = bounded(3, 1, 9)
    tol: float = bounded(1e-8, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(640, 1, 20000)
    verify_tol: float = bounded(1e-6, 0.0, 1.0)
    points: Literal["legendre", "radau"] = "legendre"
    mu_oracle: Literal["quality-function", "probing"] = "quality-function"


@dataclass(frozen=True)
class CollocationGrid:
    """What a built NLP depends on besides the model and its path constraints (``points`` and
    ``mu_oracle`` last, with defaults, so that a grid of an earlier release, without them, is
    a Legendre one with the default oracle)."""

    intervals: int
    degree: int
    tol: float
    max_iter: int
    points: str = "legendre"
    mu_oracle: str = "quality-function"


class OcpCollocation(Transcription):
    """The collocation NLP of one model, set of path constraints and grid.

    The problem data (the model parameters) and the interval widths ``mesh`` (summing to one)
    are NLP parameters; the ends and bounds are variable bounds, so one built solver serves
    every problem of the model on every mesh of ``grid.intervals`` intervals.
    """

    method = "collocation"
    tag = "ocp_collocation"

    def __init__(
        self,
        model: OptimalControlModel,
        path_constraints: tuple[PathConstraint, ...],
        grid: CollocationGrid,
    ) -> None:
        self.model, self.path_constraints, self.grid = model, path_constraints, grid
        n, d = grid.intervals, grid.degree
        self.scheme = CollocationScheme.make(d, grid.points)
        nz, nu = len(model.states), len(model.controls)
        v = self.variables = Layout()
        nodes = v.add_expression("nodes", ca.MX.sym("nodes", nz, n + 1))
        inner = v.add_expression("inner", ca.MX.sym("inner", nz, n * d))
        controls = v.add_expression("controls", ca.MX.sym("controls", nu, n * d))
        duration = v.add_expression("duration", ca.MX.sym("duration"))
        p, mesh = ca.MX.sym("p", len(model.parameters)), ca.MX.sym("mesh", 1, n)
        functions = interval_functions(model, path_constraints, d, grid.points)
        arguments = (
            ca.reshape(inner, nz * d, n),
            ca.reshape(controls, nu * d, n),
            duration,
            p,
            ca.cumsum(mesh, 1) - mesh,
            mesh,
        )
        ends = (nodes[:, :n], nodes[:, 1:])
        threads = evaluation_threads(n)
        defects, continuity, path = functions.constraints((*ends, *arguments), n, threads)
        (costs,) = functions.cost(arguments, n, threads)
        g = self.constraints = Layout()
        g.add_expression("collocation", ca.reshape(defects, nz, n * d))
        g.add_expression("continuity", continuity)
        if path_constraints:
            g.add_expression("path", ca.reshape(path, len(path_constraints), n * d))
        nlp = {"x": v.vector, "p": ca.vertcat(p, mesh.T), "f": ca.sum2(costs), "g": g.vector}
        derivatives = nlp_derivatives(
            (nlp["x"], nlp["p"]), functions.derivatives, (*ends, *arguments), (v, g), threads
        )
        options = EXACT_BOUNDS | derivatives | LINEAR_SOLVER | {"ipopt.mu_oracle": grid.mu_oracle}
        self._solvers = Solvers(
            "ocp_collocation", nlp, grid.tol, grid.max_iter, options, WARM_LINEAR_SOLVER, self
        )

    def _bounds(self, problem: OcpProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Variable and constraint bounds of ``problem``."""
        b, n, d = box_bounds(problem), self.grid.intervals, self.grid.degree
        sides = []
        for side in (0, 1):
            nodes = np.tile(b["states"][side][:, None], (1, n + 1))
            nodes[:, 0], nodes[:, -1] = b["first"][side], b["last"][side]
            sides.append(
                self.variables.pack(
                    {
                        "nodes": nodes,
                        "inner": b["states"][side][:, None],
                        "controls": b["controls"][side][:, None],
                        "duration": b["duration"][side],
                    }
                )
            )
        rows = self.constraints.size - (len(self.path_constraints) * n * d)
        lower = np.concatenate(
            [np.zeros(rows), np.tile([c.lower for c in self.path_constraints], n * d)]
        )
        upper = np.concatenate(
            [np.zeros(rows), np.tile([c.upper for c in self.path_constraints], n * d)]
        )
        return sides[0], sides[1], lower, upper

    def guess(self, problem: OcpProblem, coarse: Solution | None, mesh: np.ndarray) -> np.ndarray:
        """The ``coarse`` level interpolated in ``τ`` onto ``mesh``, or the problem's first
        guess (:func:`~brach_ocp.methods.ocp_common.first_guess`), sampled once at the nodes
        and the inner points together (a guess hook can cost: the glide's cycloid in ``x``
        is a bisection per call)."""
        tau_nodes, tau_inner = self.scheme.points(mesh)
        if coarse is not None and "scaled" in coarse.extras:
            scaled = coarse.extras["scaled"]

            def sample(tau):
                states = np.vstack([np.interp(tau, scaled["tau"], row) for row in scaled["states"]])
                ctrl = np.vstack([np.interp(tau, scaled["tau"], row) for row in scaled["controls"]])
                return states, ctrl, scaled["duration"]
        else:

            def sample(tau):
                return first_guess(problem, tau)

        states, controls, duration = sample(np.concatenate([tau_nodes, tau_inner]))
        nodes = tau_nodes.size
        return self.variables.pack(
            {
                "nodes": states[:, :nodes],
                "inner": states[:, nodes:],
                "controls": controls[:, nodes:],
                "duration": duration,
            }
        )

    def _node_controls(self, controls: np.ndarray) -> np.ndarray:
        """Controls at the nodes, from the controls at the collocation points (a column each).

        Legendre: each interval's polynomial at its start, the last one's at its end. Radau:
        the first interval's polynomial at its start, then each interval's last control, the
        one collocated at its end node (module docstring).
        """
        n, d = self.grid.intervals, self.grid.degree
        roots = tuple(self.scheme.tau[1:])
        per_interval = controls.reshape(controls.shape[0], n, d)
        at_start = np.array(lagrange_basis(roots, 0.0), dtype=float)
        if self.scheme.ends_on_node:
            return np.hstack([per_interval[:, :1] @ at_start, per_interval[:, :, -1]])
        at_end = np.array(lagrange_basis(roots, 1.0), dtype=float)
        return np.hstack([per_interval @ at_start, per_interval[:, -1:] @ at_end])

    def _solution(self, problem: OcpProblem, result, mesh: np.ndarray) -> Solution:
        model, scaling = problem.model, Scaling.numeric(problem)
        blocks = self.variables.unpack(result.w)
        n, d = self.grid.intervals, self.grid.degree
        physical_u = (
            scaling.control_offset[:, None] + scaling.control_scale[:, None] * blocks["controls"]
        )
        duration = float(blocks["duration"][0, 0]) * scaling.time_scale
        per_interval = physical_u.reshape(-1, n, d).transpose(1, 0, 2)
        verification = {
            "roots": tuple(self.scheme.tau[1:]),
            "first": blocks["nodes"][:, 0],
            "last": blocks["nodes"][:, -1],
            "controls": per_interval,
            "duration": duration,
            "mesh": mesh,
        }
        tau, _ = self.scheme.points(mesh)
        cost = result.cost * scaling.cost_scale
        states = scaling.state_offset[:, None] + scaling.state_scale[:, None] * blocks["nodes"]
        samples = {"t": tau * duration}
        samples |= {name: states[k] for k, name in enumerate(model.states)}
        node_u = scaling.control_offset[:, None] + scaling.control_scale[:, None] * (
            self._node_controls(blocks["controls"])
        )
        samples |= {name: node_u[k] for k, name in enumerate(model.controls)}
        samples |= self._costates(problem, scaling, result, blocks)
        return Solution(
            problem=problem,
            method=self.method,
            status=Status.SOLVED,
            message=f"Ipopt: {result.stats['return_status']}",
            final_time=final_time(problem, duration, cost),
            stats={
                **result.stats,
                "intervals": n,
                "degree": d,
                "points": self.grid.points,
                "cost": cost,
            },
            samples=samples,
            warm_start=WarmStart(self.key, result.w, result.lam_w, result.lam_g, "time", mesh),
            extras={
                "verification": verification,
                "scaled": {
                    "tau": tau,
                    "states": blocks["nodes"],
                    "controls": self._node_controls(blocks["controls"]),
                    "duration": float(blocks["duration"][0, 0]),
                },
            },
        )

    def _costates(self, problem: OcpProblem, scaling: Scaling, result, blocks) -> dict:
        """``lambda_<state>`` at the nodes from the continuity multipliers (module docstring)."""
        duals = self.constraints.unpack(result.lam_g)["continuity"]
        first = self.variables.unpack(result.lam_w)["nodes"][:, :1]
        scaled = -np.hstack([first, duals])
        costate = scaled * (scaling.cost_scale / scaling.state_scale)[:, None]
        return {f"lambda_{name}": costate[k] for k, name in enumerate(problem.model.states)}


@bounded_cache
def ocp_collocation(
    model: OptimalControlModel, path_constraints: tuple, grid: CollocationGrid
) -> OcpCollocation:
    """The transcription of ``model`` with ``path_constraints`` on ``grid``, built once."""
    return OcpCollocation(model, path_constraints, grid)


class OcpCollocationMethod:
    """``bo.solve(ocp_problem, "collocation")``: refined where the error is until the final
    time settles."""

    name = "collocation"
    Options = OcpCollocationOptions

    def solve(
        self, problem: OcpProblem, options: OcpCollocationOptions, initial_guess: Solution | None
    ) -> Solution:
        """Solve on doubling meshes from ``options.intervals`` (or, warm, from the level of
        the ``initial_guess``'s coarser solution), until two levels agree to
        ``options.accuracy``; each finer level places its intervals where the coarser level's
        re-simulation found the local error (:func:`~brach_ocp.methods.ladder.level_mesh`)."""

        def grid(intervals: int, tol: float = options.tol) -> CollocationGrid:
            return CollocationGrid(
                intervals,
                options.degree,
                tol,
                options.max_iter,
                options.points,
                options.mu_oracle,
            )

        def transcription(intervals: int, tol: float = options.tol) -> OcpCollocation:
            return ocp_collocation(problem.model, problem.path_constraints, grid(intervals, tol))

        def attempt(intervals: int, coarse: Solution | None, tol: float) -> Solution:
            solved_at = options.tol if coarse is None else coarse.stats["ipopt_tol"]

            def coarser(n: int) -> FlooredIndicator:
                return FlooredIndicator(transcription(n, solved_at), options.accuracy / n)

            level = transcription(intervals, tol)
            mesh = level_mesh(level, initial_guess, coarse, coarser, options.degree + 1)
            return level.solve(problem, initial_guess, coarse, mesh)

        return refinement(problem, options, first_level(initial_guess, options, grid), attempt)


@dataclass(frozen=True)
class FlooredIndicator:
    """The error indicator of ``transcription`` with the misses below ``floor`` raised to it,
    for :func:`~brach_ocp.methods.ladder.level_mesh`; the floor is the accuracy over the
    intervals of the level.

    Local misses below it (scaled, docs/model.md §9) do not add up to the accuracy: where
    every miss is below, the level's error is not its dynamics' (the paper's glide under a
    lift limit, ``aircraft.limit``, misses by at most 2e-10 on 40 intervals while its final
    time is still 1e-7 off), and the finer level splits every interval alike instead of
    following round-off (docs/aircraft.md §1).
    """

    transcription: OcpCollocation
    floor: float

    def error_indicator(self, solution: Solution) -> np.ndarray:
        """The floored per-interval miss of ``solution``."""
        return np.maximum(self.transcription.error_indicator(solution), self.floor)


def first_level(initial_guess: Solution | None, options, grid) -> int:
    """``options.intervals``, or the coarser level of a warm start made on the same grids."""
    coarser = None if initial_guess is None else initial_guess.extras.get("coarser")
    start = None if coarser is None else coarser.warm_start
    intervals = coarser.stats.get("intervals") if coarser is not None else None
    if start is not None and intervals and start.key[-1] == grid(intervals):
        return intervals
    return options.intervals

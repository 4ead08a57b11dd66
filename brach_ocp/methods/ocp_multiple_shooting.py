"""Direct multiple shooting of any :class:`~brach_ocp.model.ocp_problem.OcpProblem`.

On a mesh of ``N`` intervals in ``τ = t / t_f``, the scaled state at each node is a decision;
each interval is integrated by classical RK4 (``substeps`` steps), or by CVODES
(``integrator="cvodes"``), under its own control, and the end must meet the next node
(docs/model.md §2, §9).

With ``lifted`` the RK4 stage states (every point where the dynamics are evaluated, except the
node itself) are decisions too, bound by the state bounds and tied to their RK4 formula by
equality constraints (docs/aircraft.md §1): the same discrete solution as plain RK4, but the
model is evaluated only inside its state bounds. The climb needs it: its take-off run lies on
``h = 0``, where the thrust table's height clamp makes ``∂f/∂h`` jump, and plain RK4 stages a
rounding error below the bound see the other derivative, so that Ipopt cycles from 80
intervals on.

The control of an interval is the Lagrange polynomial through its values at ``control_points``
Legendre points: one point is a piecewise-constant control (final-time error ``O(h²)``); more
points give a piecewise polynomial (discontinuous at the nodes) and a faster convergence. With
``control="continuous"`` the points are Chebyshev–Lobatto points, the first and last on the
nodes and shared with the neighbouring intervals: a continuous piecewise polynomial; with two
points, the continuous piecewise-linear control of the glide's own multiple shooting
(:mod:`~brach_ocp.methods.multiple_shooting`, ``control="linear"``). Path constraints hold at
the nodes.

The interval widths are NLP parameters (``mesh``, summing to one), as in
:mod:`~brach_ocp.methods.ocp_collocation`: by default (``mesh="refined"``) each finer level
places its intervals where the coarser level's per-interval re-simulation misses most
(:func:`~brach_ocp.methods.ladder.level_mesh`, docs/aircraft.md §1), as the collocation and
the glide's own multiple shooting do; ``mesh="uniform"`` keeps every level uniform. The climb
(lifted, 3 control points, 40 intervals to accuracy 1e-6, started from collocation) is
accepted on 160 refined intervals in 10 s where the uniform ladder needs 320 in 20 s.

The costates come from the continuity multipliers exactly as in
:mod:`~brach_ocp.methods.ocp_collocation`: ``λ_z = -(t_ref / scale_z) λ_cont``. With RK4,
Ipopt's derivatives are assembled from one interval's (:class:`ShootingInterval`,
:func:`~brach_ocp.methods.interval_derivatives.nlp_derivatives`, docs/aircraft.md §1); with
CVODES they are CasADi's, through the integrator's sensitivities.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.integration import rk4
from brach_ocp.methods.interval_derivatives import (
    IntervalDerivatives,
    interval_derivatives,
    nlp_derivatives,
)
from brach_ocp.methods.ipopt import (
    Solvers,
)
from brach_ocp.methods.ladder import level_mesh
from brach_ocp.methods.lagrange import lagrange_basis
from brach_ocp.methods.layout import Layout
from brach_ocp.methods.ocp_collocation import FlooredIndicator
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

#: Threads of the mapped interval functions and derivatives.
THREADS = 2
#: Order in ``h`` of the local error that ``mesh="refined"`` equidistributes: RK4's ``h⁵``, the
#: error that the per-interval re-simulation of the same control sees.
ERROR_ORDER = 5


@dataclass(frozen=True)
class OcpMultipleShootingOptions(BudgetOptions):
    """Options of ``bo.solve(ocp_problem, "multiple_shooting")``: ``time_limit``
    (:class:`~brach_ocp.methods.options.BudgetOptions`) and

    Attributes
    ----------
    intervals : int
        Shooting intervals of the first level; each further level doubles them.
    control_points : int
        Control values per interval (1: piecewise constant), 1 to 9. The default 2 (a line
        per interval) keeps the control's error below RK4's; one point, ``O(h²)`` in the final
        time, needs about 1280 intervals for the default accuracy. With 3 the refined level,
        started from the coarse one without multipliers, can leave for another branch of an
        unbounded periodic control (Zermelo's boat with a free heading).
    substeps : int
        RK4 steps per interval.
    lifted : bool
        RK4 stage states as bounded decisions (module docstring); about 16 times the NLP
        variables of plain shooting at 4 substeps.
    tol, max_iter, accuracy, max_intervals, verify_tol
        As for :class:`~brach_ocp.methods.ocp_collocation.OcpCollocationOptions`.
    control : {"points", "continuous"}
        The control of an interval through its ``control_points`` values: at Legendre points,
        discontinuous at the nodes; or at Chebyshev–Lobatto points whose ends are the nodes,
        shared with the neighbours (``control_points >= 2``; 2: continuous piecewise linear,
        the glide's own multiple shooting's ``control="linear"``).
    mesh : {"refined", "uniform"}
        Each finer level refined where the coarser level's per-interval re-simulation misses
        most, or every level uniform (module docstring).
    integrator : {"rk", "cvodes"}
        RK4 in ``substeps`` steps, or SUNDIALS CVODES (BDF, adaptive; not ``lifted``), whose
        NLP derivatives are CasADi's through its sensitivities.
    abstol, reltol : float
        CVODES absolute and relative tolerances (``integrator="cvodes"`` only).
    mu_oracle : {"quality-function", "probing"}
        Ipopt's oracle of the adaptive barrier parameter, as for
        :class:`~brach_ocp.methods.ocp_collocation.OcpCollocationOptions` (the glide solves in
        fewer iterations with probing).
    """

    intervals: int = bounded(20, 1, 5000)
    control_points: int = bounded(2, 1, 9)
    substeps: int = bounded(4, 1, 1000)
    lifted: bool = False
    tol: float = bounded(1e-8, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(1280, 1, 20000)
    verify_tol: float = bounded(1e-6, 0.0, 1.0)
    control: Literal["points", "continuous"] = "points"
    mesh: Literal["uniform", "refined"] = "refined"
    integrator: Literal["rk", "cvodes"] = "rk"
    abstol: float = bounded(1e-12, 1e-16, 1e-2)
    reltol: float = bounded(1e-12, 1e-16, 1e-2)
    mu_oracle: Literal["quality-function", "probing"] = "quality-function"

    def __post_init__(self) -> None:
        where = "of method 'multiple_shooting'"
        if self.control == "continuous" and self.control_points < 2:
            raise ValueError(
                f"option 'control' {where}: control='continuous' needs control_points >= 2 "
                f"(the values at both nodes), got {self.control_points}"
            )
        if self.integrator == "cvodes" and self.lifted:
            raise ValueError(
                f"option 'integrator' {where}: CVODES has no stages to lift, use lifted=False"
            )


@dataclass(frozen=True)
class ShootingGrid:
    """What a built shooting NLP depends on besides the model and its path constraints
    (``control`` and the integrator last, with their defaults, so that a grid of an earlier
    release is one of Legendre points and RK4)."""

    intervals: int
    control_points: int
    substeps: int
    lifted: bool
    tol: float
    max_iter: int
    control: str = "points"
    integrator: str = "rk"
    abstol: float = 1e-12
    reltol: float = 1e-12
    mu_oracle: str = "quality-function"


def control_roots(points: int, control: str = "points") -> tuple[float, ...]:
    """Local positions of the control values: the midpoint, or the Legendre points; for a
    ``continuous`` control the Chebyshev–Lobatto points ``(1 - cos(π j / (points - 1))) / 2``,
    from 0 to 1."""
    if control == "continuous":
        last = points - 1
        inner = [(1 - np.cos(np.pi * j / last)) / 2 for j in range(1, last)]
        return (0.0, *(float(r) for r in inner), 1.0)
    if points == 1:
        return (0.5,)
    return tuple(float(r) for r in ca.collocation_points(points, "legendre"))


class OcpMultipleShooting(Transcription):
    """The shooting NLP of one model, set of path constraints and grid.

    The problem data and the interval widths ``mesh`` are NLP parameters, so one built solver
    serves every problem of the model on every mesh of ``grid.intervals`` intervals. The
    controls block has a column per control value: ``n_u d`` rows and a column per interval
    (Legendre points), or ``n_u`` rows and ``N (d - 1) + 1`` columns in ``τ`` order, the nodes'
    shared (a continuous control).
    """

    method = "multiple_shooting"
    tag = "ocp_multiple_shooting"

    def __init__(
        self,
        model: OptimalControlModel,
        path_constraints: tuple[PathConstraint, ...],
        grid: ShootingGrid,
    ) -> None:
        self.model, self.path_constraints, self.grid = model, path_constraints, grid
        self.roots = control_roots(grid.control_points, grid.control)
        n, nz = grid.intervals, len(model.states)
        v = self.variables = Layout()
        nodes = v.add_expression("nodes", ca.MX.sym("nodes", nz, n + 1))
        stages = ca.MX(nz, 0)
        if grid.lifted:
            stages = v.add_expression("inner", ca.MX.sym("stages", nz, n * self.lifted_stages))
        controls = v.add_expression("controls", ca.MX.sym("controls", *self._controls_shape))
        duration = v.add_expression("duration", ca.MX.sym("duration"))
        p, mesh = ca.MX.sym("p", len(model.parameters)), ca.MX.sym("mesh", 1, n)
        arguments = (
            nodes[:, :n],
            nodes[:, 1:],
            ca.reshape(stages, nz * self.lifted_stages, n),
            self.interval_controls(controls),
            duration,
            p,
            ca.cumsum(mesh, 1) - mesh,
            mesh,
        )
        interval = None
        if grid.integrator == "cvodes":
            rows, costs = self._cvodes_rows(arguments)
        else:
            interval = shooting_interval(
                model, path_constraints, self.roots, grid.substeps, self.lifted_stages
            )
            rows, costs = interval.function.map(n, "thread", THREADS)(*arguments)
        g = self.constraints = Layout()
        first = 0
        for name, count in self._constraint_blocks():
            g.add_expression(name, rows[first : first + count, :])
            first += count
        nlp = {"x": v.vector, "p": ca.vertcat(p, mesh.T), "f": ca.sum2(costs), "g": g.vector}
        # with CVODES, CasADi's derivatives (its sensitivities)
        options = EXACT_BOUNDS | {"ipopt.mu_oracle": grid.mu_oracle}
        if interval is not None:
            symbols, layouts = (nlp["x"], nlp["p"]), (v, g)
            options |= nlp_derivatives(symbols, interval.derivatives, arguments, layouts, THREADS)
        self._solvers = Solvers("ocp_shooting", nlp, grid.tol, grid.max_iter, options, owner=self)
        self._cost_graph = (nlp["x"], nlp["p"], costs)

    @cached_property
    def interval_costs(self) -> ca.Function:
        """``(w, p) -> `` each interval's share of the scaled cost, as the NLP computes it."""
        w, p, costs = self._cost_graph
        return ca.Function("interval_costs", [w, p], [costs])

    def _cvodes_rows(self, arguments: tuple) -> tuple[ca.MX, ca.MX]:
        """The intervals' constraint rows and costs (as :func:`shooting_interval`'s) with
        CVODES (:func:`cvodes_interval`) and the path constraints at the nodes
        (:func:`node_paths`)."""
        n, grid = self.grid.intervals, self.grid
        start, end, _, controls, duration, p, tau0, widths = arguments
        flow = cvodes_interval(self.model, self.roots, grid.abstol, grid.reltol).map(n)
        data = ca.vertcat(controls, ca.repmat(duration, 1, n), ca.repmat(p, 1, n), tau0, widths)
        shot = flow(x0=start, p=data)
        rows = [end - shot["xf"]]
        if self.path_constraints:
            paths = node_paths(self.model, self.path_constraints, self.roots).map(n)
            rows.append(paths(start, end, controls, duration, p, tau0, widths))
        return ca.vertcat(*rows), shot["qf"]

    @property
    def _controls_shape(self) -> tuple[int, int]:
        """Shape of the controls block (class docstring)."""
        n, nu, d = self.grid.intervals, len(self.model.controls), len(self.roots)
        return (nu, n * (d - 1) + 1) if self.grid.control == "continuous" else (nu * d, n)

    def interval_controls(self, controls):
        """The control values of each interval as a column (point by point, ``n_u`` rows
        each) from the controls block, symbolic or numeric."""
        if self.grid.control == "points":
            return controls
        n, stride = self.grid.intervals, len(self.roots) - 1
        last = (n - 1) * stride + 1
        columns = [controls[:, j : j + last : stride] for j in range(stride + 1)]
        return ca.vertcat(*columns) if isinstance(controls, ca.MX) else np.vstack(columns)

    def _constraint_blocks(self) -> list[tuple[str, int]]:
        """The constraint blocks of an interval, each with its rows: the continuity of the
        state, the lifted stages' RK4 formulas, the path constraints at the interval's first
        node and at its last (free except on the last interval: every node once)."""
        nz, paths = len(self.model.states), len(self.path_constraints)
        blocks = [("continuity", nz)]
        if self.lifted_stages:
            blocks.append(("stages", nz * self.lifted_stages))
        if paths:
            blocks += [("path", paths), ("path_end", paths)]
        return blocks

    @property
    def lifted_stages(self) -> int:
        """Lifted stage states per interval: four per RK4 step less the node, or none."""
        return 4 * self.grid.substeps - 1 if self.grid.lifted else 0

    def _stage_offsets(self) -> np.ndarray:
        """Local times ``s ∈ [0, 1]`` of the lifted stages of an interval, in their order."""
        m = self.grid.substeps
        offsets = [(k + c) / m for k in range(m) for c in (0.0, 0.5, 0.5, 1.0)]
        return np.array(offsets[1:])

    def _bounds(self, problem: OcpProblem):
        """Variable and constraint bounds of ``problem``."""
        b, n = box_bounds(problem), self.grid.intervals
        sides = []
        for side in (0, 1):
            nodes = np.tile(b["states"][side][:, None], (1, n + 1))
            nodes[:, 0], nodes[:, -1] = b["first"][side], b["last"][side]
            copies = self._controls_shape[0] // len(self.model.controls)
            controls = np.tile(b["controls"][side], copies)[:, None]
            blocks = {"nodes": nodes, "controls": controls}
            if self.lifted_stages:
                blocks["inner"] = np.tile(b["states"][side][:, None], (1, n * self.lifted_stages))
            sides.append(self.variables.pack(blocks | {"duration": b["duration"][side]}))
        count = len(self.model.states) * n * (1 + self.lifted_stages)
        lower, upper = [np.zeros(count)], [np.zeros(count)]
        if self.path_constraints:
            low = np.array([c.lower for c in self.path_constraints])
            high = np.array([c.upper for c in self.path_constraints])
            free = np.full((n - 1) * low.size, np.inf)
            lower += [np.tile(low, n), -free, low]  # path_end: the last node only
            upper += [np.tile(high, n), free, high]
        return sides[0], sides[1], np.concatenate(lower), np.concatenate(upper)

    def _control_tau(self, mesh: np.ndarray) -> np.ndarray:
        """``τ`` of every control value on ``mesh``, in the order of the controls block
        (interval by interval, point by point; a continuous control's nodes once)."""
        local = _local_tau(mesh, np.array(self.roots)).T
        if self.grid.control == "points":
            return local.ravel()
        return np.append(local[:, :-1].ravel(), 1.0)

    def guess(self, problem: OcpProblem, coarse: Solution | None, mesh: np.ndarray) -> np.ndarray:
        """The ``coarse`` level interpolated in ``τ`` onto ``mesh``, or the problem's first
        guess."""
        tau_nodes, tau_u = node_positions(mesh), self._control_tau(mesh)
        tau_stages = _local_tau(mesh, self._stage_offsets()).T.ravel()
        if coarse is not None and "scaled" in coarse.extras:
            scaled = coarse.extras["scaled"]

            def states_at(tau):
                return np.vstack([np.interp(tau, scaled["tau"], r) for r in scaled["states"]])

            nodes, stages = states_at(tau_nodes), states_at(tau_stages)
            controls = np.vstack([np.interp(tau_u, scaled["tau"], r) for r in scaled["controls"]])
            duration = scaled["duration"]
        else:
            nodes, _, duration = first_guess(problem, tau_nodes)
            stages, _, _ = first_guess(problem, tau_stages)
            _, controls, _ = first_guess(problem, tau_u)
        blocks = {
            "nodes": nodes,
            "controls": controls.reshape(self._controls_shape, order="F"),
            "duration": duration,
        }
        if self.lifted_stages:
            blocks["inner"] = stages
        return self.variables.pack(blocks)

    def interpolated_duals(
        self, source: Solution | None, mesh: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Multipliers of a start from ``source``, a solution of the same model by plain
        shooting on another grid: its continuity multipliers, minus the scaled costates at the
        nodes (module docstring) and so independent of the widths, interpolated in ``τ``, and
        its multipliers of the fixed first and last node and of the duration; the others
        zero. None for lifted stages or path constraints (whose multipliers scale with the
        width), or another source.

        From them the finer level of a refinement starts where the coarser one ended: Zermelo's
        boat (``tests/test_one_solve.py``) at 40 intervals from its 20-interval optimum, a
        straight path, stops in 0 iterations; started cold, Ipopt left that point for another
        stationary one (1.133 s instead of 1.097 s) or not, by rounding differences of 1e-16
        in the start.
        """
        other = None if source is None or source.warm_start is None else source.warm_start
        key = other.key if other is not None else ()
        if self.lifted_stages or self.path_constraints or key[:3] != self.key[:3]:
            return None
        if key[3].lifted or other.lam_g is None or other.mesh is None:
            return None
        coarse = ocp_multiple_shooting(self.model, self.path_constraints, key[3])
        continuity = coarse.constraints.unpack(other.lam_g)["continuity"]
        tau, coarse_tau = node_positions(mesh)[1:], node_positions(other.mesh)[1:]
        rows = np.vstack([np.interp(tau, coarse_tau, row) for row in continuity])
        ends = coarse.variables.unpack(other.lam_w)
        blocks = self.variables.unpack(np.zeros(self.variables.size))
        blocks["nodes"][:, 0], blocks["nodes"][:, -1] = ends["nodes"][:, 0], ends["nodes"][:, -1]
        blocks["duration"] = ends["duration"]
        return self.variables.pack(blocks), self.constraints.pack({"continuity": rows})

    def node_controls(self, controls: np.ndarray) -> np.ndarray:
        """Scaled controls at the nodes (each interval's at its start, the last at its end;
        a continuous control's own values there)."""
        if self.grid.control == "continuous":
            return controls[:, :: len(self.roots) - 1]
        nu, d = len(self.model.controls), len(self.roots)
        at_start = np.array(lagrange_basis(self.roots, 0.0), dtype=float)
        at_end = np.array(lagrange_basis(self.roots, 1.0), dtype=float)
        values = controls.reshape(nu, d, -1, order="F")
        starts = np.einsum("udn,d->un", values, at_start)
        return np.hstack([starts, np.einsum("ud,d->u", values[:, :, -1], at_end)[:, None]])

    def _solution(self, problem: OcpProblem, result, mesh: np.ndarray) -> Solution:
        model, scaling = problem.model, Scaling.numeric(problem)
        blocks = self.variables.unpack(result.w)
        n, nu, d = self.grid.intervals, len(model.controls), len(self.roots)
        duration = float(blocks["duration"][0, 0]) * scaling.time_scale
        values = self.interval_controls(blocks["controls"]).reshape(nu, d, n, order="F")
        physical = scaling.control_offset[:, None, None] + scaling.control_scale[:, None, None] * (
            values
        )
        verification = {
            "roots": self.roots,
            "first": blocks["nodes"][:, 0],
            "last": blocks["nodes"][:, -1],
            "controls": physical.transpose(2, 0, 1),
            "duration": duration,
            "mesh": mesh,
        }
        node_u = self.node_controls(blocks["controls"])
        states = scaling.state_offset[:, None] + scaling.state_scale[:, None] * blocks["nodes"]
        controls = scaling.control_offset[:, None] + scaling.control_scale[:, None] * node_u
        tau = node_positions(mesh)
        duals = self.constraints.unpack(result.lam_g)["continuity"]
        first = self.variables.unpack(result.lam_w)["nodes"][:, :1]
        costate = -np.hstack([first, duals]) * (scaling.cost_scale / scaling.state_scale)[:, None]
        samples = {"t": tau * duration}
        samples |= {name: states[k] for k, name in enumerate(model.states)}
        samples |= {name: controls[k] for k, name in enumerate(model.controls)}
        samples |= {f"lambda_{name}": costate[k] for k, name in enumerate(model.states)}
        return Solution(
            problem=problem,
            method=self.method,
            status=Status.SOLVED,
            message=f"Ipopt: {result.stats['return_status']}",
            final_time=final_time(problem, duration, result.cost * scaling.cost_scale),
            stats={
                **result.stats,
                "intervals": n,
                "control_points": d,
                "control": self.grid.control,
                "integrator": self.grid.integrator,
            },
            samples=samples,
            warm_start=WarmStart(self.key, result.w, result.lam_w, result.lam_g, "time", mesh),
            extras={
                "verification": verification,
                "scaled": {
                    "tau": tau,
                    "states": blocks["nodes"],
                    "controls": node_u,
                    "duration": float(blocks["duration"][0, 0]),
                },
            },
        )


def node_positions(mesh: np.ndarray) -> np.ndarray:
    """``τ`` of the nodes of ``mesh`` (the last exactly 1)."""
    nodes = np.concatenate([[0.0], np.cumsum(mesh)])
    nodes[-1] = 1.0
    return nodes


def _local_tau(mesh: np.ndarray, local: np.ndarray) -> np.ndarray:
    """``τ`` of the interval-local times ``local`` in every interval of ``mesh``, shape
    ``(len(local), intervals)``."""
    return node_positions(mesh)[None, :-1] + np.asarray(local)[:, None] * np.asarray(mesh)[None, :]


@dataclass(frozen=True)
class ShootingInterval:
    """One shooting interval in SX, for every mesh (its start ``τ_k`` and width ``h_k`` in
    ``τ`` inputs): the interval function and its derivatives, from which those of the NLP
    are assembled (:func:`~brach_ocp.methods.interval_derivatives.nlp_derivatives`, as the
    collocation's; docs/aircraft.md §1).

    Attributes
    ----------
    function : casadi.Function
        ``(ζ_k, ζ_{k+1}, Y_k, U_k, Θ, p, τ_k, h) ->`` (the constraints of the interval,
        :meth:`OcpMultipleShooting._constraint_blocks` stacked; ``∫ L ds / t_ref``).
    derivatives : IntervalDerivatives
        Its derivatives with respect to ``(ζ_k, ζ_{k+1}, Y_k, U_k, Θ)``.
    """

    function: ca.Function
    derivatives: IntervalDerivatives


@dataclass(frozen=True)
class IntervalSymbols:
    """The SX inputs of one interval besides its states, and what they define: the control
    polynomial, the scaled rates and the path constraints at the nodes.

    Attributes
    ----------
    model : OptimalControlModel
        The model.
    roots : tuple of float
        Local times of the control values.
    coefficients, duration, p, tau0, width : casadi.SX
        The control values ``U_k`` (point by point), ``Θ``, the parameters, the interval's
        start ``τ_k`` and width ``h_k``.
    """

    model: OptimalControlModel
    roots: tuple[float, ...]
    coefficients: ca.SX
    duration: ca.SX
    p: ca.SX
    tau0: ca.SX
    width: ca.SX

    @classmethod
    def of(cls, model: OptimalControlModel, roots: tuple[float, ...]) -> IntervalSymbols:
        """New symbols of one interval of ``model`` under a control through ``roots``."""
        coefficients = ca.SX.sym("u", len(model.controls) * len(roots))
        duration, p = ca.SX.sym("T"), model.parameters.symbol("p")
        return cls(model, roots, coefficients, duration, p, ca.SX.sym("tau0"), ca.SX.sym("h"))

    @property
    def data(self) -> list[ca.SX]:
        """The inputs after the states, in the order of the interval functions."""
        return [self.coefficients, self.duration, self.p, self.tau0, self.width]

    def physical(self, zeta, s) -> tuple:
        """Physical state and control at local time ``s`` of the interval, and the scaling."""
        scaling = Scaling.symbolic(self.model, self.p)
        values = ca.reshape(self.coefficients, len(self.model.controls), len(self.roots))
        u = ca.mtimes(values, ca.vertcat(*lagrange_basis(self.roots, s)))
        z = scaling.state_offset + scaling.state_scale * zeta
        return z, scaling.control_offset + scaling.control_scale * u, scaling

    def time(self, scaling: Scaling, s):
        """The model's independent variable at local time ``s``."""
        return self.duration * scaling.time_scale * (self.tau0 + s * self.width)

    def rate(self, state, s) -> tuple:
        """``(dζ/ds, d(∫ L / t_ref)/ds)`` at the scaled ``state`` and local time ``s``."""
        z, u, scaling = self.physical(state, s)
        f, running = self.model.dynamics(self.time(scaling, s), z, u, self.p)
        factor = self.duration * scaling.time_scale * self.width
        span_per_cost = scaling.time_scale / scaling.cost_scale  # 1 for a model in time
        return (
            factor * f / scaling.state_scale,
            self.duration * self.width * span_per_cost * running,
        )

    def paths(self, path_constraints: tuple[PathConstraint, ...], start, end) -> list:
        """The path constraints at the interval's first node and at its last."""
        outputs = []
        for zeta, s in ((start, 0.0), (end, 1.0)):
            z, u, scaling = self.physical(zeta, s)
            args = (
                self.time(scaling, s),
                self.model.states.split(z),
                self.model.controls.split(u),
                self.model.parameters.split(self.p),
            )
            outputs.append(ca.vertcat(*(c.expression(*args) for c in path_constraints)))
        return outputs


@bounded_cache
def shooting_interval(
    model: OptimalControlModel,
    path_constraints: tuple[PathConstraint, ...],
    roots: tuple[float, ...],
    substeps: int,
    lifted_stages: int,
) -> ShootingInterval:
    """The :class:`ShootingInterval` of ``model``: RK4 in ``substeps`` steps (on
    ``lifted_stages`` lifted stages, or none) under the control polynomial through ``roots``,
    the path constraints at both nodes; built once for every number of intervals."""
    nz = len(model.states)
    start, end = ca.SX.sym("z0", nz), ca.SX.sym("z1", nz)
    lifted = ca.SX.sym("y", nz * lifted_stages)
    interval = IntervalSymbols.of(model, roots)
    stages = iter(ca.vertsplit(lifted, nz) if lifted_stages else ())
    defects = []

    def point(formula):
        """The lifted stage where the dynamics are evaluated, its defect recorded."""
        stage = next(stages)
        defects.append(stage - formula)
        return stage

    shot, cost, _ = rk4(interval.rate, start, substeps, point if lifted_stages else None)
    outputs = [end - shot, *([ca.vertcat(*defects)] if lifted_stages else [])]
    if path_constraints:
        outputs += interval.paths(path_constraints, start, end)
    inputs = [start, end, lifted, *interval.data]
    constraints = ca.vertcat(*outputs)
    function = ca.Function("shoot_interval", inputs, [constraints, cost])
    return ShootingInterval(function, interval_derivatives(inputs, constraints, cost))


@bounded_cache
def cvodes_interval(
    model: OptimalControlModel, roots: tuple[float, ...], abstol: float, reltol: float
) -> ca.Function:
    """One interval of ``model`` by SUNDIALS CVODES (BDF, adaptive) over the local time
    ``s ∈ [0, 1]``: ``(x0 = ζ_k, p = [U_k, Θ, p, τ_k, h_k]) -> (xf, qf)``, ``qf`` the
    interval's ``∫ L ds / t_ref`` as a quadrature in CVODES's error test (``quad_err_con``:
    without it the cost is left out of the test and inaccurate)."""
    state, clock = ca.SX.sym("z0", len(model.states)), ca.SX.sym("s")
    interval = IntervalSymbols.of(model, roots)
    rate, running = interval.rate(state, clock)
    dae = {"x": state, "t": clock, "p": ca.vertcat(*interval.data), "ode": rate, "quad": running}
    options = {
        "abstol": abstol,
        "reltol": reltol,
        "quad_err_con": True,
        "disable_internal_warnings": True,
        "show_eval_warnings": False,
    }
    return ca.integrator(f"shoot_cvodes_{model.name}", "cvodes", dae, 0, 1, options)


@bounded_cache
def node_paths(
    model: OptimalControlModel, path_constraints: tuple[PathConstraint, ...], roots: tuple
) -> ca.Function:
    """``(ζ_k, ζ_{k+1}, U_k, Θ, p, τ_k, h_k) ->`` the path constraints of one interval at its
    first node and at its last, stacked (those of :func:`shooting_interval`)."""
    nz = len(model.states)
    start, end = ca.SX.sym("z0", nz), ca.SX.sym("z1", nz)
    interval = IntervalSymbols.of(model, roots)
    values = ca.vertcat(*interval.paths(path_constraints, start, end))
    return ca.Function("node_paths", [start, end, *interval.data], [values])


@bounded_cache
def ocp_multiple_shooting(
    model: OptimalControlModel, path_constraints: tuple, grid: ShootingGrid
) -> OcpMultipleShooting:
    """The shooting transcription of ``model`` with ``path_constraints`` on ``grid``."""
    return OcpMultipleShooting(model, path_constraints, grid)


class OcpMultipleShootingMethod:
    """``bo.solve(ocp_problem, "multiple_shooting")``: refined until the final time settles."""

    name = "multiple_shooting"
    Options = OcpMultipleShootingOptions

    def solve(
        self,
        problem: OcpProblem,
        options: OcpMultipleShootingOptions,
        initial_guess: Solution | None,
    ) -> Solution:
        """Solve on doubling meshes from ``options.intervals`` until two levels agree to
        ``options.accuracy`` (:func:`~brach_ocp.methods.ocp_common.refinement`); with
        ``options.mesh = "refined"`` each finer level places its intervals where the coarser
        level's re-simulation found the local error
        (:func:`~brach_ocp.methods.ladder.level_mesh`), as the collocation does."""

        def transcription(intervals: int, tol: float) -> OcpMultipleShooting:
            grid = ShootingGrid(
                intervals,
                options.control_points,
                options.substeps,
                options.lifted,
                tol,
                options.max_iter,
                options.control,
                options.integrator,
                options.abstol,
                options.reltol,
                options.mu_oracle,
            )
            return ocp_multiple_shooting(problem.model, problem.path_constraints, grid)

        def attempt(intervals: int, coarse: Solution | None, tol: float) -> Solution:
            level = transcription(intervals, tol)
            if options.mesh == "uniform":
                return level.solve(problem, initial_guess, coarse)
            solved_at = options.tol if coarse is None else coarse.stats["ipopt_tol"]

            def coarser(n: int) -> FlooredIndicator:
                return FlooredIndicator(transcription(n, solved_at), options.accuracy / n)

            mesh = level_mesh(level, initial_guess, coarse, coarser, ERROR_ORDER)
            return level.solve(problem, initial_guess, coarse, mesh)

        return refinement(problem, options, options.intervals, attempt)

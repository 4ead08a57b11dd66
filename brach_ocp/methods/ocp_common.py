"""What the direct methods for any :class:`~brach_ocp.model.ocp_problem.OcpProblem` share.

Scaling by the model's declared references (docs/model.md §9), box bounds with the fixed ends,
the linear first guess, re-simulation of a solved control (by the RK4 of every direct method),
its per-interval misses and its densely sampled path, and the refinement ladder that doubles
the intervals until the final time settles.

Every transcription works in scaled variables ``ζ = (z - offset) / scale`` and the scaled
duration ``Θ = s_f / s_ref`` over ``τ = s / s_f ∈ [0, 1]``, so ``dζ/dτ = Θ s_ref f / scale``,
and the scaled cost ``∫ L ds / t_ref`` (``s_ref`` the reference of the independent variable,
``t_ref`` that of the time, the same for a model in time; docs/model.md §9).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from brach_ocp.methods.ladder import refinement_ladder, termination_error
from brach_ocp.methods.lagrange import lagrange_matrix
from brach_ocp.methods.resimulation import (
    DENSE_POINTS,
    chained_model_resimulator,
    dense_model_resimulator,
    model_interval_resimulator,
)
from brach_ocp.model.checks import shown
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import INDEPENDENT, Solution, Status


@dataclass(frozen=True)
class Scaling:
    """Offsets and scales of states and controls, the reference of the independent variable
    (``time_scale``, the span's) and that of the cost (``cost_scale``; docs/model.md §9).

    The cost is scaled by the reference of the original model's independent variable (the
    time, :attr:`~brach_ocp.model.ocp.OptimalControlModel.original`), as the glide's forms
    scale it: for the graph form ``s_ref = L`` and ``t_ref = L / V`` (docs/model.md §3).
    """

    state_offset: Any
    state_scale: Any
    control_offset: Any
    control_scale: Any
    time_scale: Any
    cost_scale: Any

    @classmethod
    def of(cls, model: OptimalControlModel, parameters: dict, stack: Callable) -> Scaling:
        """The references of ``model`` at ``parameters`` (numbers or symbols), stacked by
        ``stack`` (``np.array`` or ``ca.vertcat``); undeclared variables get ``(0, 1)``, an
        undeclared time the scale of the independent variable."""
        refs = model.references(parameters) if model.references else {}

        def pairs(names):
            values = [refs.get(name, (0.0, 1.0)) for name in names]
            return stack([v[0] for v in values]), stack([v[1] for v in values])

        z_off, z_sc = pairs(model.states.names)
        u_off, u_sc = pairs(model.controls.names)
        span = refs.get(model.independent.name, (0.0, 1.0))[1]
        cost = refs.get(model.original.independent.name, (0.0, span))[1]
        return cls(z_off, z_sc, u_off, u_sc, span, cost)

    @classmethod
    def numeric(cls, problem: OcpProblem) -> Scaling:
        """The references at the problem's parameter values, as arrays."""

        def stack(values):
            return np.array([float(v) for v in values])

        return cls.of(problem.model, dict(problem.parameters), stack)

    @classmethod
    def symbolic(cls, model: OptimalControlModel, p: ca.SX) -> Scaling:
        """The references as expressions of the parameter symbols ``p``."""
        return cls.of(model, model.parameters.split(p), lambda values: ca.vertcat(*values))


def _scaled(values: np.ndarray, offset: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return (values - offset) / scale


def box_bounds(problem: OcpProblem) -> dict[str, np.ndarray]:
    """Scaled bounds: ``states`` (lower, upper), ``first`` and ``last`` node (lower, upper),
    ``controls`` (lower, upper) and ``duration`` (lower, upper).

    Fixed initial states and fixed final states pin the end nodes; free initial states
    (``OcpProblem.free_initial``) keep their state bounds.
    """
    model, scaling = problem.model, Scaling.numeric(problem)
    inf = np.full(len(model.states), np.inf)
    low, high = -inf.copy(), inf.copy()
    for name, (lo, hi) in problem.state_bounds.items():
        low[model.states.index(name)], high[model.states.index(name)] = lo, hi
    ulow = np.full(len(model.controls), -np.inf)
    uhigh = -ulow
    for name, (lo, hi) in problem.control_bounds.items():
        ulow[model.controls.index(name)], uhigh[model.controls.index(name)] = lo, hi
    first_low, first_high = low.copy(), high.copy()
    for name, value in problem.initial.items():
        if name not in problem.free_initial:
            k = model.states.index(name)
            first_low[k] = first_high[k] = value
    last_low, last_high = low.copy(), high.copy()
    for name, value in problem.final.items():
        k = model.states.index(name)
        last_low[k] = last_high[k] = value
    z = (scaling.state_offset, scaling.state_scale)
    u = (scaling.control_offset, scaling.control_scale)
    return {
        "states": (_scaled(low, *z), _scaled(high, *z)),
        "first": (_scaled(first_low, *z), _scaled(first_high, *z)),
        "last": (_scaled(last_low, *z), _scaled(last_high, *z)),
        "controls": (_scaled(ulow, *u), _scaled(uhigh, *u)),
        "duration": tuple(np.array(problem.duration_bounds) / scaling.time_scale),
    }


def first_guess(problem: OcpProblem, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Scaled states, controls and duration of the first guess at the points ``tau``: the
    problem's own ``guess`` (:class:`~brach_ocp.model.ocp_problem.OcpProblem`) where it has
    one, else :func:`linear_guess`; the duration is ``duration_guess``."""
    if problem.guess is None:
        return linear_guess(problem, tau)
    model, scaling = problem.model, Scaling.numeric(problem)
    tau = np.asarray(tau, dtype=float)
    values = problem.guess(tau)
    wanted = (*model.states.names, *model.controls.names)
    if not isinstance(values, Mapping) or any(name not in values for name in wanted):
        got = sorted(values) if isinstance(values, Mapping) else shown(values)
        raise ValueError(f"guess: expected values of every state and control {wanted}, got {got}")

    def rows(names: tuple[str, ...]) -> np.ndarray:
        return np.vstack([np.broadcast_to(np.asarray(values[n], float), tau.shape) for n in names])

    states, controls = rows(model.states.names), rows(model.controls.names)
    return (
        _scaled(states, scaling.state_offset[:, None], scaling.state_scale[:, None]),
        _scaled(controls, scaling.control_offset[:, None], scaling.control_scale[:, None]),
        problem.duration_guess / scaling.time_scale,
    )


def linear_guess(problem: OcpProblem, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Scaled states, controls and duration of the straight first guess at the points ``tau``.

    States run linearly from the initial to the final values (a free final state keeps its
    initial value); controls sit in the middle of finite bounds, else at 0 clipped into them;
    the duration is ``duration_guess``.
    """
    model, scaling = problem.model, Scaling.numeric(problem)
    start = model.states.pack(problem.initial)
    end = np.array([problem.final.get(name, problem.initial[name]) for name in model.states])
    states = start[:, None] + (end - start)[:, None] * np.asarray(tau)[None, :]
    states = _scaled(states, scaling.state_offset[:, None], scaling.state_scale[:, None])
    lower, upper = box_bounds(problem)["controls"]
    finite = np.isfinite(lower) & np.isfinite(upper)
    middle = 0.5 * (np.where(finite, lower, 0.0) + np.where(finite, upper, 0.0))
    controls = np.tile(np.clip(middle, lower, upper)[:, None], (1, len(tau)))
    return states, controls, problem.duration_guess / scaling.time_scale


def final_time(problem: OcpProblem, span: float, cost: float) -> float:
    """The final value of the time: ``span`` for a model in its own independent variable, the
    optimal ``cost`` for one derived from a minimum-time model by a change of independent
    variable (``∫ L ds = ∫ dt``, docs/model.md §3; :class:`OcpProblem` refuses any other)."""
    return span if problem.model.original is problem.model else cost


def resimulate(
    problem: OcpProblem,
    roots: tuple[float, ...],
    first: np.ndarray,
    controls: np.ndarray,
    duration: float,
    mesh: np.ndarray | None = None,
) -> np.ndarray:
    """Scaled end state from the scaled ``first`` state under the solved control, the
    intervals chained in one call (``mapaccum``).

    ``controls`` has shape ``(intervals, n_u, d)``: each interval's values at ``roots``
    (physical units); ``mesh`` holds the interval widths in ``τ`` (uniform by default) and
    ``duration`` is in physical units.
    """
    intervals = controls.shape[0]
    chained = chained_model_resimulator(problem.model, roots, intervals)
    ends, _, _ = chained(
        np.asarray(first, dtype=float), *_interval_data(problem, controls, duration, mesh)
    )
    return np.array(ends)[:, -1]


def simulated_path(solution: Solution, points: int = DENSE_POINTS) -> dict[str, np.ndarray]:
    """The path of a direct ``solution`` integrated again from its initial state under its
    solved control, sampled densely: what :func:`verified` integrates to the end, at the end
    of each of ``points`` RK4 steps per interval
    (:func:`~brach_ocp.methods.resimulation.dense_model_resimulator`).

    Parameters
    ----------
    solution : Solution
        A solution of an :class:`OcpProblem` by a direct method, with
        ``extras["verification"]`` (:func:`verified`).
    points : int
        Samples (RK4 steps) per interval.

    Returns
    -------
    dict
        ``t`` (the independent variable), every state and every control (the solved control
        polynomial) by name, in the model's units: ``points × intervals + 1`` samples, the first
        the solution's initial state itself.

    Raises
    ------
    ValueError
        For a solution without ``extras["verification"]`` (not by a direct method, or failed
        before a solution).
    """
    data = solution.extras.get("verification")
    if data is None:
        raise ValueError(f"simulated_path: {solution.method} gave no control to re-simulate")
    problem, roots, controls = solution.problem, data["roots"], data["controls"]
    intervals, scaling = controls.shape[0], Scaling.numeric(problem)
    inputs = _interval_data(problem, controls, data["duration"], data.get("mesh"))
    dense = dense_model_resimulator(problem.model, roots, intervals, points)
    steps = np.array(dense(np.asarray(data["first"], dtype=float), *inputs)[3])
    scaled = np.column_stack([data["first"], steps])
    states = scaling.state_offset[:, None] + scaling.state_scale[:, None] * scaled
    local = np.arange(points + 1) / points
    starts, widths = inputs[1].ravel(), inputs[2].ravel()
    times = np.concatenate([[0.0], (starts[:, None] + widths[:, None] * local[1:]).ravel()])
    samples = {INDEPENDENT: times} | dict(zip(problem.model.states, states, strict=True))
    return samples | _control_path(problem, roots, controls, local)


def _control_path(
    problem: OcpProblem, roots: tuple[float, ...], controls: np.ndarray, local: np.ndarray
) -> dict[str, np.ndarray]:
    """Each control by name at the interval-local times ``local`` (``0`` and the ends of the
    steps) of every interval: its Lagrange polynomial on ``roots``, the first interval's value
    at ``0`` first, then each interval's at the ends of its steps."""
    basis = lagrange_matrix(np.asarray(roots, dtype=float), local)
    values = np.einsum("nud,sd->uns", controls, basis)
    path = np.concatenate([values[:, 0, :1], values[:, :, 1:].reshape(values.shape[0], -1)], axis=1)
    return dict(zip(problem.model.controls, path, strict=True))


def interval_misses(
    problem: OcpProblem,
    roots: tuple[float, ...],
    nodes: np.ndarray,
    controls: np.ndarray,
    duration: float,
    mesh: np.ndarray,
) -> np.ndarray:
    """The local error of each interval: the largest miss of its scaled end node when it is
    re-simulated from its own scaled start node (the error indicator of the mesh refinement,
    :func:`~brach_ocp.methods.ladder.refined_mesh`; docs/aircraft.md §1).

    ``nodes`` has a column per node; ``controls``, ``duration`` and ``mesh`` are those of
    :func:`resimulate`.
    """
    intervals = controls.shape[0]
    local = model_interval_resimulator(problem.model, roots).map(intervals)
    ends, _, _ = local(nodes[:, :intervals], *_interval_data(problem, controls, duration, mesh))
    return np.max(np.abs(np.array(ends) - nodes[:, 1:]), axis=0)


def with_neighbours(misses: np.ndarray) -> np.ndarray:
    """Each interval's miss, or its neighbour's where that is larger.

    Where the dynamics are not smooth (the climb's 1976 atmosphere at 11 km, docs/model.md
    §12) the local error sits in the one interval that holds the kink; the solution of the
    finer level moves the kink by its change, which can carry it over a node into the
    neighbouring interval. On the climb from 10 intervals, the kink of the 80-interval level
    lay 0.1 % of ``t_f`` before a node; refining that interval alone left it in the next one
    at 160 intervals, whose miss grew from 2.1e-7 to 7.1e-7 (docs/aircraft.md §1).
    """
    padded = np.concatenate([[0.0], misses, [0.0]])
    return np.maximum.reduce([padded[:-2], padded[1:-1], padded[2:]])


def _interval_data(
    problem: OcpProblem, controls: np.ndarray, duration: float, mesh: np.ndarray | None
) -> tuple:
    """The inputs of :func:`~brach_ocp.methods.resimulation.model_interval_resimulator` after
    the state, a column per interval: control values, start times, widths (physical), the
    parameters and the scaling."""
    scaling, intervals = Scaling.numeric(problem), controls.shape[0]
    widths = np.full(intervals, 1.0 / intervals) if mesh is None else np.asarray(mesh, float)
    dt = duration * widths
    values = np.column_stack([controls[k].ravel(order="F") for k in range(intervals)])
    starts = np.concatenate([[0.0], np.cumsum(dt)[:-1]])
    return (
        values,
        starts[None, :],
        dt[None, :],
        problem.parameter_vector,
        scaling.state_offset,
        scaling.state_scale,
    )


#: Ipopt options of the direct methods for any model, added to ``ipopt.ipopt_options``
#: (:class:`~brach_ocp.methods.ipopt.Solvers`): no relaxation of the bounds, so that a
#: solution lies exactly within them and restarts warm (with relaxed bounds, warm starts of the
#: climb on fine grids, where ``h >= 0`` is active along the take-off run, needed ~100
#: iterations or failed Ipopt's restoration).
EXACT_BOUNDS = {"ipopt.bound_relax_factor": 0.0}


def end_miss(problem: OcpProblem, simulated: np.ndarray, transcribed: np.ndarray) -> dict:
    """Largest difference of the re-simulated and the transcribed scaled end state, and the
    state where it occurs (``inf`` and ``"all"`` when the re-simulation failed)."""
    difference = np.abs(np.asarray(simulated) - np.asarray(transcribed))
    if not np.all(np.isfinite(difference)):
        return {"resimulation_miss": math.inf, "resimulation_worst": "all"}
    worst = problem.model.states.names[int(np.argmax(difference))]
    return {"resimulation_miss": float(np.max(difference)), "resimulation_worst": worst}


def verified(problem: OcpProblem, solution: Solution, tolerance: float) -> Solution:
    """A copy of ``solution`` with the miss of its re-simulated end state in ``stats``, marked
    ``Status.VERIFICATION_FAILED`` when that misses the transcribed one by more than
    ``tolerance`` (scaled units, docs/model.md §9).

    ``solution.extras["verification"]`` holds what the re-simulation needs: the control
    ``roots``, the ``first`` and ``last`` scaled nodes, the ``controls`` per interval, the
    ``duration`` and, on a non-uniform mesh, the interval widths ``mesh``.
    """
    data = solution.extras["verification"]
    simulated = resimulate(
        problem,
        data["roots"],
        data["first"],
        data["controls"],
        data["duration"],
        data.get("mesh"),
    )
    stats = solution.stats | end_miss(problem, simulated, data["last"])
    miss = stats["resimulation_miss"]
    if miss <= tolerance:
        return replace(solution, stats=stats)
    message = (
        f"re-simulating the solved control misses the transcribed end state by {miss:.1e} "
        f"(scaled, worst: {stats['resimulation_worst']}), more than "
        f"verify_tol = {tolerance:.1e}"
    )
    return replace(solution, stats=stats, status=Status.VERIFICATION_FAILED, message=message)


Level = Callable[[int, "Solution | None", float], Solution]

#: A level that only its NLP termination error keeps from the accuracy is solved again with
#: Ipopt's tolerance divided by this factor, down to :data:`TIGHTEST_TOL`.
TOL_FACTOR = 100.0
TIGHTEST_TOL = 1e-12


def refinement(problem: OcpProblem, options: Any, first: int, level: Level) -> Solution:
    """The ladder of every direct transcription
    (:func:`~brach_ocp.methods.ladder.refinement_ladder`) for an :class:`OcpProblem`: one
    form (the time), the intervals doubled from ``first`` until the final time changes by at
    most ``options.accuracy`` (relative); the accepted level is checked by :func:`verified`.

    ``level(intervals, coarse, tol)`` solves one level, started from the ``coarse`` level,
    with Ipopt's tolerance ``tol``. Where a bound holds along the path, Ipopt's stopping point
    leaves a termination error (:func:`~brach_ocp.methods.ladder.termination_error`; 4e-8 of
    the glide limit under ``|C_L| <= 0.1`` at ``tol = 1e-8``, docs/model.md §13) that
    refinement does not reduce: a level whose change from the coarser one plus that error
    exceeds the accuracy, while the error is at least half the change (which it then may
    explain), is solved again on the same mesh with the tolerance divided by
    :data:`TOL_FACTOR` (down to :data:`TIGHTEST_TOL`;
    ``stats["ipopt_tol"]`` is the one that answered). The accepted solution carries
    ``stats["error_estimate"]`` (that relative change plus the termination error; nan for a
    single level at ``accuracy = 0``), ``attempts`` and ``extras["coarser"]``.
    """

    def held_back(solution: Solution, coarse: Solution | None) -> bool:
        """Whether only the termination error keeps ``solution`` from the accuracy."""
        if coarse is None or not (solution.success and options.accuracy):
            return False
        change = abs(solution.final_time - coarse.final_time) / abs(solution.final_time)
        error = termination_error(solution)
        return change + error > options.accuracy and 2 * error >= change

    def attempt(form: str, intervals: int, coarse: Solution | None) -> Solution:
        tol = answered = options.tol
        solution = level(intervals, coarse, tol)
        while held_back(solution, coarse) and tol > TIGHTEST_TOL:
            tol = max(tol / TOL_FACTOR, TIGHTEST_TOL)
            tighter = level(intervals, coarse, tol)
            if not tighter.success:
                break
            solution, answered = tighter, tol
        return replace(solution, stats=solution.stats | {"ipopt_tol": answered})

    def check(solution: Solution) -> Solution:
        return verified(problem, solution, options.verify_tol)

    return refinement_ladder(problem, options, attempt, forms=("time",), first=first, check=check)

"""Single and multiple shooting of Pontryagin's conditions for any :class:`OcpProblem`.

:func:`solve_pontryagin` builds (once per model, fixed final states and settings) the system of
:mod:`brach_ocp.methods.pontryagin.system`, starts Newton from a direct solution or a guess
(:mod:`brach_ocp.methods.pontryagin.starts`), integrates the converged extremal on an output
grid and accepts it only if it verifies:

* the shooting residuals recomputed on the output integration are small;
* ``∂H/∂u`` stays zero along the path;
* where the model is autonomous, ``H`` is constant, and zero for a free span (docs/model.md
  §5); the costate of every cyclic state is constant (``model.first_integrals()``);
* a state named ``v`` stays positive (docs/model.md §10) after ``s = 0`` (a fixed initial
  ``v = 0``, a start from rest, is data);
* the state and control bounds, the duration bounds and the path constraints of the problem
  hold: the method assumes they are inactive, so a path that violates one does not solve it;
* the relative error estimate of the final time (:func:`final_time_estimate`) is within the
  accuracy.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from brach_ocp.methods.collocation_interval import path_values
from brach_ocp.methods.ocp_common import Scaling
from brach_ocp.methods.pontryagin.starts import start_vector
from brach_ocp.methods.pontryagin.system import (
    PontryaginSystem,
    ShootingSettings,
    pontryagin_system,
    quiet_casadi,
)
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import INDEPENDENT, Solution, Status, failure

METHOD = "pontryagin"
#: CVODES tolerance (absolute and relative) of every integration, by default.
INTEGRATOR_TOL = 1e-12
#: The verified residual may exceed Newton's tolerance by this factor (re-integration noise).
RESIDUAL_SLACK = 10.0
#: Re-integration noise in the end values, in units of the integrator tolerance.
NOISE_SLACK = 1e4
#: Largest deviation of ``H`` from zero and of the scaled ``∂H/∂u`` from zero on the path.
HAMILTONIAN_TOL = 1e-6
#: Largest drift of a cyclic state's scaled costate along the path.
COSTATE_DRIFT_TOL = 1e-6
#: Output points per segment, both ends included.
POINTS_PER_SEGMENT = 401
#: :func:`final_time_estimate` is this multiple of the measured change: it covers the reference
#: integration's own error, as in the glide's bound of the same form (near the glide's
#: constant-drag limit the reference at a 100 times tighter tolerance recovers 97 % of the
#: error; :func:`brach_ocp.methods.indirect.verification.final_time_bound`).
ESTIMATE_SAFETY = 2.0


@dataclass
class Newton:
    """One rootfinder call: unknowns, iterations, whether CasADi reported success, a message."""

    w: np.ndarray
    iterations: int
    success: bool
    message: str


def solve_pontryagin(
    problem: OcpProblem,
    start: Solution | Mapping | np.ndarray,
    segments: int = 1,
    tol: float = 1e-10,
    max_iter: int = 50,
    accuracy: float = 1e-8,
    integrator_tol: float = INTEGRATOR_TOL,
) -> Solution:
    """Solve ``problem`` by shooting on its Pontryagin conditions (docs/model.md §5).

    Parameters
    ----------
    problem : OcpProblem
        Minimum of ``∫ L ds`` with a free final ``s`` (``H(s_f) = 0``) or a fixed one (the
        span is data); every initial state fixed, final states fixed or free. Bounds and path
        constraints are assumed inactive (and checked).
    start : Solution, mapping or numpy.ndarray
        A solution whose ``samples`` carry ``"t"``, states, controls and ``"lambda_<state>"``,
        a glide-family solution with ``lam`` (converted by
        :func:`~brach_ocp.methods.pontryagin.starts.costates_from_glide_solution`), such
        columns as a mapping, or a guess ``{"duration", "lambda_<state>"..., <control>...}``
        at ``s = 0``, or the scaled unknowns of a solve on the same model and segments
        (its ``extras["w"]``).
    segments : int
        Shooting segments of equal length in ``s`` (1: single shooting).
    tol : float
        Newton tolerance on the max norm of the scaled residuals.
    max_iter : int
        Newton iterations.
    accuracy : float
        Largest relative final-time error estimate of an accepted extremal
        (:func:`final_time_estimate`, ``stats["error_estimate"]``); a refusal on it alone
        sets ``stats["refused"] = "accuracy"``, one of the start ``stats["refused"] = "start"``.
    integrator_tol : float
        CVODES tolerance (absolute and relative) of the shooting's integrations.

    Returns
    -------
    Solution
        ``Status.SOLVED`` with ``samples`` (the independent variable as ``"t"``, states,
        controls, ``"lambda_<state>"``, ``"H"``) if the extremal verifies; otherwise
        ``NOT_CONVERGED``, ``VERIFICATION_FAILED`` or ``SPEED_LIMIT`` and the reason in
        ``message``.

    Raises
    ------
    ValueError
        For ``segments < 1``, ``tol <= 0``, ``max_iter < 1`` or ``accuracy <= 0``.
    """
    if segments < 1 or not tol > 0 or max_iter < 1 or not accuracy > 0 or not integrator_tol > 0:
        raise ValueError(
            "segments, tol, max_iter, accuracy, integrator_tol: expected >= 1, > 0, >= 1, > 0, "
            f"> 0, got {segments}, {tol}, {max_iter}, {accuracy}, {integrator_tol}"
        )
    clock = time.perf_counter()
    settings = ShootingSettings(segments, integrator_tol, tol, max_iter, problem.fixed_span)
    fixed = tuple(name for name in problem.model.states if name in problem.final)
    system = pontryagin_system(problem.model, fixed, settings)
    with quiet_casadi():
        solution = _solve(problem, system, start, accuracy)
    solution.stats["wall_time"] = time.perf_counter() - clock
    solution.stats["integrator_tol"] = integrator_tol
    return solution


def _solve(problem: OcpProblem, system: PontryaginSystem, start, accuracy: float) -> Solution:
    """Start, Newton, then the verified extremal or the reason of failure."""
    data, segments = system.data(problem), system.segments
    try:
        w0 = start_vector(system, problem, start)
    except (ValueError, RuntimeError) as error:
        cause = str(error) if isinstance(error, ValueError) else f"start: {casadi_message(error)}"
        solution = _failure(problem, cause, segments)
        solution.stats["refused"] = "start"
        return solution
    newton = _newton(system, w0, data)
    if not newton.success:
        return _failure(problem, newton.message, segments, newton.iterations)
    solution = _extremal(problem, system, newton, data, accuracy)
    solution.stats["iterations"] = newton.iterations
    return solution


def _newton(system: PontryaginSystem, w0: np.ndarray, data: np.ndarray) -> Newton:
    """Run the rootfinder; CasADi errors and non-finite results become a failed call."""
    try:
        rootfinder = system.rootfinder
        w = np.array(rootfinder(w0, data)).ravel()
    except RuntimeError as error:
        return Newton(w0, 0, False, f"Newton: {casadi_message(error)}")
    stats = rootfinder.stats()
    iterations = int(stats.get("iter_count", 0))
    success = bool(stats.get("success")) and bool(np.all(np.isfinite(w)))
    if success:
        return Newton(w, iterations, True, f"Newton: success after {iterations} iterations")
    verdict = stats.get("return_status") or "stopped"
    where = _stopped_residual(system, w, data)
    message = f"Newton: {verdict} after {iterations} iterations {where}"
    return Newton(w, iterations, False, message)


def _stopped_residual(system: PontryaginSystem, w: np.ndarray, data: np.ndarray) -> str:
    """Where a failed Newton stopped: the max norm of its scaled residuals against its
    tolerance (CasADi's Newton also stops on a step too short to lower them)."""
    try:
        norm = float(np.max(np.abs(np.array(system.residual(w, data)))))
    except RuntimeError as error:
        return f"where {casadi_message(error)}"
    return f"at residual {norm:.3g} (tolerance {system.settings.tol:.0e})"


def _failure(problem: OcpProblem, message: str, segments: int, iterations: int = 0) -> Solution:
    return failure(
        problem,
        METHOD,
        Status.NOT_CONVERGED,
        f"{_shooting_name(segments)}: {message}",
        iterations=iterations,
        segments=segments,
    )


def _shooting_name(segments: int) -> str:
    return "single shooting" if segments == 1 else f"multiple shooting ({segments} segments)"


def _extremal(
    problem: OcpProblem, system: PontryaginSystem, newton: Newton, data, accuracy: float
) -> Solution:
    """Integrate the converged unknowns on the output grid, verify and wrap up."""
    where = _shooting_name(system.segments)
    try:
        big_w, residual, flight = system.trajectory(POINTS_PER_SEGMENT)(newton.w, data)
        path = _path(problem, system, newton.w, np.array(big_w))
    except RuntimeError as error:
        message = f"{where}: {casadi_message(error)}"
        return failure(problem, METHOD, Status.NOT_CONVERGED, message, segments=system.segments)
    # the span of a model in its own independent variable, as sampled (same value to an ulp)
    final = float(flight) if system.reports_cost else float(path["samples"][INDEPENDENT][-1])
    estimate = final_time_estimate(system, newton.w, data, final)
    checks = _checks(problem, system, path, np.array(residual).ravel())
    settings = system.settings
    status, verdict = _verdict(checks, settings.tol, settings.integrator_tol)
    stats = {"segments": system.segments, "error_estimate": estimate}
    if status is Status.SOLVED:
        status, verdict = _accuracy_verdict(verdict, estimate, accuracy)
        if status is not Status.SOLVED:
            stats["refused"] = "accuracy"
    if status is Status.SOLVED:
        verdict = f"{verdict} after {newton.iterations} Newton iterations"
    return Solution(
        problem=problem,
        method=METHOD,
        status=status,
        message=f"{where}: {verdict}",
        final_time=final,
        stats=stats,
        samples=path["samples"],
        extras={"residual_norm": checks["residual"], "checks": checks, "w": newton.w},
    )


def final_time_estimate(
    system: PontryaginSystem, w: np.ndarray, data: np.ndarray, final_time: float
) -> float:
    """Relative estimate of the error of the final time of the root ``w``.

    Newton solved the residuals ``r(w) = 0`` of one integration at the integrator tolerance,
    to its own tolerance: ``w`` is consistent with that integration, its time need not be
    right. Both errors, the integrator's and Newton's, are measured against a reference
    integration at a tighter tolerance (:attr:`~brach_ocp.methods.pontryagin.system.
    PontryaginSystem.time_check`, the glide's bound of docs/model.md §5 for any model): to
    first order the root of its residuals ``r_ref`` is ``w - J⁻¹ r_ref``
    (``J = ∂r_ref/∂w``), whose time is ``T_ref - ∇T_ref · J⁻¹ r_ref``. ``T`` is the span for a
    model in its own independent variable (an unknown for a free span: ``T_ref = T``; exact
    for a fixed one) and the integrated cost ``∫ dt`` for one derived by a change of
    independent variable.

    Parameters
    ----------
    system : PontryaginSystem
        The system ``w`` solves.
    w : numpy.ndarray
        The converged unknowns.
    data : numpy.ndarray
        The problem's data vector (:meth:`~brach_ocp.methods.pontryagin.system.
        PontryaginSystem.data`).
    final_time : float
        The final time ``T`` of the output integration.

    Returns
    -------
    float
        :data:`ESTIMATE_SAFETY` times ``|T_ref - T| + |∇T_ref · J⁻¹ r_ref|``, relative to
        ``T``; ``inf`` if the reference integration fails or ``J`` is singular.
    """
    try:
        out = system.time_check(w, data)
        step = np.linalg.solve(np.array(out[3]), np.array(out[1]).ravel())
    except (RuntimeError, np.linalg.LinAlgError):
        return math.inf
    shift = float(np.array(out[2]).ravel() @ step)
    estimate = ESTIMATE_SAFETY * (abs(float(out[0]) - final_time) + abs(shift)) / abs(final_time)
    return estimate if math.isfinite(estimate) else math.inf


def _accuracy_verdict(verdict: str, estimate: float, accuracy: float) -> tuple[Status, str]:
    """``SOLVED`` with the estimate in the verdict if it is within ``accuracy``, else
    ``NOT_CONVERGED`` naming both."""
    if not estimate <= accuracy:
        return Status.NOT_CONVERGED, (
            f"final-time error estimate {estimate:.3g} above accuracy {accuracy:.3g} ({verdict})"
        )
    return Status.SOLVED, f"{verdict}, final-time error estimate {estimate:.1e}"


def _path(problem: OcpProblem, system: PontryaginSystem, w: np.ndarray, big_w: np.ndarray):
    """Physical samples with ``H``, the scaled ``H_u`` and the scaled costates on the grid."""
    n, points = system.segments, POINTS_PER_SEGMENT
    scales = system.numeric_scales(problem.parameter_vector)
    duration = system.scaled_duration(w, problem)
    sigma = np.tile(np.linspace(0.0, 1.0, points), n)
    k = np.repeat(np.arange(n), points)
    parameters = np.repeat(problem.parameter_vector[:, None], n * points, 1)
    q = np.vstack([parameters, np.full(n * points, duration), k])
    _, hamiltonian, h_u, _ = system.scaled_rates.map(n * points)(sigma[None, :], big_w, q)
    keep = np.ones(n * points, dtype=bool)
    keep[points::points] = False  # a segment's first point repeats the previous one's last
    n_z = system.n_z
    offset = np.concatenate([scales["z_offset"], np.zeros(n_z), scales["u_offset"]])
    scale = np.concatenate([scales["z_scale"], scales["lam_scale"], scales["u_scale"]])
    physical = offset[:, None] + scale[:, None] * big_w[:, keep]
    model = problem.model
    names = [*model.states, *(f"lambda_{name}" for name in model.states), *model.controls]
    s = float(scales["s_scale"][0]) * duration * (k + sigma) / n
    samples = {INDEPENDENT: s[keep]}
    samples |= {name: physical[row] for row, name in enumerate(names)}
    samples["H"] = np.array(hamiltonian).ravel()[keep]
    return {
        "samples": samples,
        "H_u": np.array(h_u)[:, keep],
        "lam_scaled": big_w[n_z : 2 * n_z][:, keep],
    }


def _checks(
    problem: OcpProblem, system: PontryaginSystem, path: dict, residual: np.ndarray
) -> dict:
    """The measured quantities of the verification (see the module docstring)."""
    model, samples = problem.model, path["samples"]
    integrals = model.first_integrals()
    lam = path["lam_scaled"]
    checks = {
        "residual": float(np.max(np.abs(residual))),
        "finite": bool(all(np.all(np.isfinite(column)) for column in samples.values())),
        "H_u": float(np.max(np.abs(path["H_u"]))),
        "costate_drift": {
            name: float(np.max(np.abs(lam[row] - lam[row, 0])))
            for row, name in enumerate(model.states)
            if f"lambda_{name}" in integrals
        },
        "violations": _violations(problem, samples),
    }
    if "H" in integrals and problem.fixed_span:
        scales = system.numeric_scales(problem.parameter_vector)
        scaled = samples["H"] * float(scales["s_scale"][0] / scales["c_scale"][0])
        checks["H_drift"] = float(np.max(np.abs(scaled - scaled[0])))
    elif "H" in integrals:
        checks["H"] = float(np.max(np.abs(samples["H"])))
    if "v" in model.states:
        # a start from rest is data (the time form's v0 = 0), not the path reaching v = 0
        after = slice(1, None) if "v" in problem.initial else slice(None)
        checks["min_v"] = float(np.min(samples["v"][after]))
    return checks


def _violations(problem: OcpProblem, samples: dict) -> list[str]:
    """The bounds, duration bounds and path constraints of ``problem`` the path violates."""
    bounds = {**problem.state_bounds, **problem.control_bounds}
    found = [
        f"{name} outside [{low:g}, {high:g}]"
        for name, (low, high) in bounds.items()
        if np.min(samples[name]) < _slack(low, -1) or np.max(samples[name]) > _slack(high, 1)
    ]
    low, high = problem.duration_bounds
    if not (problem.fixed_span or low <= samples[INDEPENDENT][-1] <= high):
        found.append(f"the duration outside [{low:g}, {high:g}]")
    rows = path_rows(problem, samples)
    for constraint, values in zip(problem.path_constraints, rows, strict=True):
        if np.min(values) < constraint.lower or np.max(values) > constraint.upper:
            found.append(f"path constraint {constraint.name}")
    return found


#: A value beyond its bound by at most this fraction of the bound (at least of 1) is on it:
#: rounding of a control that Newton sets on its bound where ``∂H/∂u = 0`` puts it there (the
#: time form's ``θ(0) = -π/2`` of a start from rest, 8.9e-16 beyond it).
BOUND_SLACK = 1e-12


def _slack(bound: float, side: int) -> float:
    """``bound`` moved outward (``side`` -1: below, 1: above) by :data:`BOUND_SLACK`."""
    return bound + side * BOUND_SLACK * max(1.0, abs(bound))


def path_rows(problem: OcpProblem, samples: Mapping) -> np.ndarray:
    """The path constraints of ``problem`` at the points of ``samples``, one row each
    (:func:`~brach_ocp.methods.collocation_interval.path_values`)."""
    model = problem.model
    if not problem.path_constraints:
        return np.zeros((0, np.size(samples[INDEPENDENT])))
    z = np.vstack([samples[name] for name in model.states])
    u = np.vstack([samples[name] for name in model.controls])
    s = np.asarray(samples[INDEPENDENT], dtype=float)[None, :]
    p = np.repeat(problem.parameter_vector[:, None], s.shape[1], 1)
    rows = path_values(model, problem.path_constraints, s, z, u, p)
    return np.array(rows).reshape(len(problem.path_constraints), s.shape[1])


#: A bound counts as active on a direct solution where a sample lies within this distance of
#: it, in units of the quantity's reference scale (docs/model.md §9): an interior-point
#: solution holds an active bound to about ``μ / multiplier`` (1e-9 of the climb's height
#: scale along its take-off run), and an inactive one stays orders of magnitude further.
ACTIVE_TOL = 1e-6


def active_constraints(problem: OcpProblem, solution: Solution) -> list[str]:
    """The state and control bounds and path constraints that ``solution`` (a direct one,
    the start of the shooting) holds active, each with the span where it is active.

    Pontryagin's conditions of :func:`solve_pontryagin` leave bounds and path constraints
    out (docs/model.md §5): an extremal with an arc, or a touch point, on one needs junction
    conditions that are not built. A fixed end value on a bound (the climb's ``h(0) = 0``)
    does not count, nor does a control on its bound at an end of the span only (no arc: there
    ``∂H/∂u = 0`` may put it on the bound, as the time form's vertical start from rest,
    ``θ(0) = -π/2``; the verification checks the bound); a sample within :data:`ACTIVE_TOL`
    reference scales of a bound does.
    """
    model, samples = problem.model, solution.samples
    s = np.asarray(samples[INDEPENDENT], dtype=float)
    inner = np.ones(s.size, dtype=bool)
    scaling = Scaling.numeric(problem)
    scales = dict(zip(model.states.names, scaling.state_scale, strict=True))
    scales |= dict(zip(model.controls.names, scaling.control_scale, strict=True))
    found = []
    bounds = {**problem.state_bounds, **problem.control_bounds}
    for name, (low, high) in bounds.items():
        keep = inner.copy()
        control = name in problem.control_bounds
        keep[0] &= name not in problem.initial and not control
        keep[-1] &= name not in problem.final and not control
        values = np.asarray(samples[name], dtype=float)
        for side, bound, word in ((values - low, low, ">="), (high - values, high, "<=")):
            touching = keep & (side <= ACTIVE_TOL * abs(scales[name]))
            if np.isfinite(bound) and touching.any():
                found.append(f"{name} {word} {bound:g} {_span(s[touching], model)}")
    rows = path_rows(problem, samples)
    for constraint, values in zip(problem.path_constraints, rows, strict=True):
        scale = max(1.0, *(abs(b) for b in (constraint.lower, constraint.upper) if np.isfinite(b)))
        for side, bound, word in (
            (values - constraint.lower, constraint.lower, ">="),
            (constraint.upper - values, constraint.upper, "<="),
        ):
            touching = side <= ACTIVE_TOL * scale
            if np.isfinite(bound) and touching.any():
                found.append(f"{constraint.name} {word} {bound:g} {_span(s[touching], model)}")
    return found


def _span(points: np.ndarray, model) -> str:
    """Where the points of an active bound lie, in the independent variable's unit."""
    name, unit = model.independent.name, model.independent.unit
    if points.size == 1 or points[0] == points[-1]:
        return f"at {name} = {points[0]:.4g} {unit}"
    return f"for {name} from {points[0]:.4g} to {points[-1]:.4g} {unit}"


def _verdict(
    checks: dict, tol: float, integrator_tol: float = INTEGRATOR_TOL
) -> tuple[Status, str]:
    """The status and its reason from the measured checks, the first failure first."""
    limit = max(RESIDUAL_SLACK * tol, NOISE_SLACK * integrator_tol)
    residual = checks["residual"]
    if not (checks["finite"] and math.isfinite(residual)):
        return Status.NOT_CONVERGED, "non-finite values on the path"
    if residual > limit:
        return Status.NOT_CONVERGED, f"residual {residual:.3g} above {limit:.3g}"
    if checks.get("min_v", 1.0) <= 0:
        return Status.SPEED_LIMIT, "the speed reaches v <= 0 on the path"
    measured = {"∂H/∂u": (checks["H_u"], HAMILTONIAN_TOL)}
    if "H" in checks:
        measured["|H|"] = (checks["H"], HAMILTONIAN_TOL)
    if "H_drift" in checks:
        measured["the drift of H"] = (checks["H_drift"], HAMILTONIAN_TOL)
    drifts = checks["costate_drift"].items()
    measured |= {f"the drift of lambda_{k}": (d, COSTATE_DRIFT_TOL) for k, d in drifts}
    for what, (value, tolerance) in measured.items():
        if not value <= tolerance:
            return Status.VERIFICATION_FAILED, (
                f"{what} reaches {value:.1e} on the path, more than {tolerance:.0e}: "
                "the path is not an extremal"
            )
    if checks["violations"]:
        return Status.VERIFICATION_FAILED, (
            f"{', '.join(checks['violations'])}: the method assumes inactive bounds and "
            "path constraints, so this extremal does not solve the problem"
        )
    worst = max(value for value, _ in measured.values())
    return Status.SOLVED, f"residual {residual:.2e}, first integrals within {worst:.1e}"


def casadi_message(error: Exception) -> str:
    """A one-line account of a CasADi exception (the CVODES flag when there is one)."""
    text = str(error)
    flag = re.search(r"\b(CV_[A-Z_]+)\b", text)
    if flag:
        return f"integration failed (CVODES {flag.group(1)}: the path runs into a singularity)"
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return f"CasADi error ({lines[-1] if lines else type(error).__name__})"

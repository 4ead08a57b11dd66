"""``method="indirect"``: shooting of the Euler-Lagrange system (24) with conditions (25).

The extremal solves the boundary-value problem (24)-(25) for ``z = (y, y', v, λ)``:
``y(x0) = y0``, ``v(x0) = v0``, ``y(x1) = y1``, ``λ(x1) = 0``. The right-hand side is
:func:`~brach_ocp.model.dynamics.euler_lagrange`, derived by AD for any drag law, and the
flight time (1) is its quadrature. Everything is scaled to order one: the abscissa
``ξ = (x - x0) / L ∈ [0, 1]`` and ``Z = ((y - y0) / L, y', v / V, λ V³ / L)`` with
``V = sqrt(v0² + g L)`` (``λ' = -s / v³`` sets the scale of ``λ``); the time is ``t V / L``.

* Single shooting: the unknowns are ``y'(x0)`` and ``λ(x0)``; the residuals are
  ``y(x1) - y1`` and ``λ(x1)``.
* Multiple shooting: ``ξ`` is split into equal segments; the unknowns add the four states at
  every inner node and the residuals add their continuity. It tames the exponential
  sensitivity of single shooting under strong drag or over long flights.

CVODES integrates each segment (one integrator, mapped over the segments) and CasADi's Newton
rootfinder solves the residuals with the integrator's forward sensitivities. The integrator
and the rootfinder are built once per drag law and shooting structure: the problem data are
their parameters ``p = [x0, y0, x1, y1, v0, g, c]``.

Starts (``start="auto"`` tries them until one converges and verifies): an explicit
``guess = (y'(x0), λ(x0))``; a previous solution that carries ``λ(x)`` (``initial_guess``: an
indirect solution, or a collocation one, whose defect multipliers give ``λ = -p_v / v``);
continuation in the drag from the frictionless case, where the cycloid gives ``y'`` and ``λ``
exactly; the ``λ(x)`` of a fresh collocation solve. ``variant="auto"`` runs single shooting
(guess, ``initial_guess``, continuation), then multiple shooting (guess, ``initial_guess``,
collocation, continuation).

A solution is accepted only if the residuals recomputed on the output integration are small,
every value is finite and ``v > 0`` on the whole path; the drift of the first integrals ``C``
and ``H`` along it is reported as the accuracy check.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal

import casadi as ca
import numpy as np

from brach_ocp.methods.base import Capabilities, register
from brach_ocp.methods.collocation import Collocation
from brach_ocp.methods.layout import Layout
from brach_ocp.methods.options import bounded
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.drag import DragLaw
from brach_ocp.model.dynamics import euler_lagrange, first_integrals
from brach_ocp.model.glide import graph_model
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, failure

#: Index of the drag coefficient in the parameter vector ``p``.
#: CVODES settings: system (24) is not stiff, and Adams with functional iteration is both
#: more accurate per step and several times faster than BDF at tolerances near 1e-12; the
#: sensitivities only steer Newton, so they stay out of the error test. The step limit per
#: segment stops a path on which ``v -> 0``.
_CVODES_OPTIONS = {
    "linear_multistep_method": "adams",
    "nonlinear_solver_iteration": "functional",
    "fsens_err_con": False,
    "max_num_steps": 5_000,
    "disable_internal_warnings": True,
}
#: Newton iterations of one continuation step: a step that needs more is too long.
_TRIAL_MAX_ITER = 10
#: A continuation step that fails below this residual has stalled on integration noise
#: (single shooting too sensitive); shorter steps cannot help.
_STALL_RESIDUAL = 1e-6
#: The verified residual may exceed Newton's tolerance by this factor (re-integration noise).
_RESIDUAL_SLACK = 10.0
#: Re-integration noise in the end values, in units of the integrator tolerance.
_NOISE_SLACK = 1e4
#: Largest relative drift of the first integrals ``C`` and ``H`` along an accepted path.
DRIFT_TOL = 1e-6
#: Continuation gives up when its step falls below this fraction of the target.
_MIN_CONTINUATION_STEP = 1e-4
#: ``C`` and ``H`` (units s/m) smaller than this times ``1/V`` count as zero in their drift.
_INTEGRAL_FLOOR = 1e-3
#: Speeds and coefficients at which a drag law is probed for ``r(v; σ c) = σ r(v; c)``.
_PROBE_SPEEDS = (0.37, 3.1, 41.0, 230.0)
_PROBE_COEFFICIENTS = (0.013, 0.9)

StartKind = Literal["guess", "solution", "continuation", "collocation"]


@dataclass(frozen=True)
class IndirectOptions:
    """Options of ``method="indirect"``.

    Attributes
    ----------
    variant : {"auto", "single", "multiple"}
        Single or multiple shooting; ``"auto"`` tries single shooting first, then multiple.
    segments : int
        Number of equal segments in ``x`` of the multiple-shooting variant (2 to 256).
    start : {"auto", "continuation", "direct", "guess"}
        Where Newton starts. ``"continuation"``: from the frictionless cycloid, stepping the
        drag up; ``"direct"``: from the ``λ(x)`` of ``initial_guess`` if it has one, else of a
        collocation solve; ``"guess"``: from ``guess``; ``"auto"``: each in turn (see the
        module docstring), until one converges.
    guess : tuple of float, optional
        ``(y'(x0), λ(x0))``, the initial slope and multiplier (``λ`` in s³/m²).
    tol : float
        Newton tolerance on the max norm of the scaled shooting residuals.
    integrator_tol : float
        Absolute and relative tolerance of CVODES.
    max_iter : int
        Newton iterations per rootfinder call.
    continuation_steps : int
        Most rootfinder calls of one continuation (accepted and rejected steps).
    samples : int
        Least number of output abscissas (the multiple-shooting grid rounds it up).
    """

    variant: Literal["auto", "single", "multiple"] = "auto"
    segments: int = bounded(8, 2, 256)
    start: Literal["auto", "continuation", "direct", "guess"] = "auto"
    guess: tuple[float, float] | None = None
    tol: float = bounded(1e-10, 1e-14, 1e-3)
    integrator_tol: float = bounded(1e-12, 1e-14, 1e-4)
    max_iter: int = bounded(30, 1, 1000)
    continuation_steps: int = bounded(40, 1, 10000)
    samples: int = bounded(401, 3, 1_000_000)

    def __post_init__(self) -> None:
        if self.guess is not None:
            object.__setattr__(self, "guess", _checked_guess(self.guess))
        if self.start == "guess" and self.guess is None:
            raise ValueError(
                "option 'guess' of method 'indirect': start='guess' needs guess=(slope0, lam0)"
            )


def _checked_guess(guess: Any) -> tuple[float, float]:
    """``guess`` as two finite floats, or a ValueError naming the option."""
    try:
        values = tuple(guess)
    except TypeError:
        values = ()
    if len(values) != 2 or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values
    ):
        raise ValueError(
            "option 'guess' of method 'indirect': expected two finite numbers "
            f"(slope0, lam0), got {guess!r}"
        )
    return float(values[0]), float(values[1])


@dataclass(frozen=True)
class ShootingSettings:
    """What a built shooting system depends on besides the drag law."""

    segments: int
    integrator_tol: float
    tol: float
    max_iter: int


def _symbolic_scales(model: OptimalControlModel, p):
    """``L``, ``V = sqrt(v0² + g L)`` and ``λ`` scale ``L / V³`` from the parameters ``p``."""
    refs = model.references(model.parameters.split(p))
    length, speed = refs["x"][1], refs["v"][1]
    return length, speed, length / speed**3


def problem_scales(problem: Problem) -> np.ndarray:
    """Scales of ``z = (y, y', v, λ)``: ``(L, 1, V, L / V³)``."""
    length, speed = problem.length, problem.speed_scale
    return np.array([length, 1.0, speed, length / speed**3])


@lru_cache(maxsize=32)
def scaled_euler_lagrange(model: OptimalControlModel) -> ca.Function:
    """System (24) on ``ξ`` and scaled states: ``(Z, p) -> (dZ/dξ, d(t V/L)/dξ)``."""
    states, p = ca.SX.sym("Z", 4), model.parameters.symbol("p")
    length, speed, lam_scale = _symbolic_scales(model, p)
    scale = ca.vertcat(length, 1, speed, lam_scale)
    z = ca.vertcat(model.parameters.split(p)["y0"], 0, 0, 0) + scale * states
    dz_dx, dt_dx = euler_lagrange(model)(z, p)
    return ca.Function(
        f"scaled_euler_lagrange_{model.name}",
        [states, p],
        [length * dz_dx / scale, speed * dt_dx],
        ["Z", "p"],
        ["dZ", "dT"],
    )


@dataclass
class Root:
    """Outcome of one rootfinder call: the unknowns, the residual and whether it converged."""

    w: np.ndarray
    residual: np.ndarray
    iterations: int
    converged: bool
    message: str

    @property
    def residual_norm(self) -> float:
        """Max norm of the scaled residual (``inf`` when not computed)."""
        return float(np.max(np.abs(self.residual))) if self.residual.size else math.inf


class ShootingSystem:
    """Integrator, residual and Newton rootfinder of (24)-(25) for one law and structure.

    The unknowns ``w`` are the blocks ``start = (y'(x0), Λ(x0))`` and ``nodes`` (the scaled
    states at the inner nodes, ``4 × (segments - 1)``).
    """

    def __init__(self, model: OptimalControlModel, settings: ShootingSettings) -> None:
        self.model, self.settings = model, settings
        self._trajectories: dict[int, ca.Function] = {}
        n = settings.segments
        rhs = scaled_euler_lagrange(model)
        states, p = ca.SX.sym("Z", 4), model.parameters.symbol("p")
        rate, time_rate = rhs(states, p)
        self.dae = {"x": states, "p": p, "ode": rate / n, "quad": time_rate / n}
        self.step = self._integrator("shooting_step", 1.0)
        self.unknowns = Layout()
        self._blocks = {
            "start": self.unknowns.add_expression("start", ca.MX.sym("start", 2)),
            "nodes": self.unknowns.add_expression("nodes", ca.MX.sym("nodes", 4, n - 1)),
        }
        w, p = self.unknowns.vector, model.parameters.symbol("p", ca.MX)
        self._symbols = (w, p)
        named = model.parameters.split(p)
        length = named["x1"] - named["x0"]
        ends = self.step.map(n)(x0=self._initial_states(p), p=ca.repmat(p, 1, n))["xf"]
        rise = (named["y1"] - named["y0"]) / length
        terminal = ca.vertcat(ends[0, n - 1] - rise, ends[3, n - 1])
        residuals = ca.vertcat(ca.vec(ends[:, : n - 1] - self._blocks["nodes"]), terminal)
        self.residual = ca.Function("shooting_residual", [w, p], [residuals], ["w", "p"], ["r"])
        self.rootfinders = {
            trial: ca.rootfinder(
                f"shooting_{'trial' if trial else 'solve'}",
                "newton",
                self.residual,
                {
                    "abstol": settings.tol,
                    "error_on_fail": False,
                    "show_eval_warnings": False,
                    "max_iter": min(settings.max_iter, _TRIAL_MAX_ITER)
                    if trial
                    else settings.max_iter,
                },
            )
            for trial in (False, True)
        }

    def _initial_states(self, p: ca.MX) -> ca.MX:
        """Scaled states at the start of every segment, ``4 × segments``."""
        start, nodes = self._blocks["start"], self._blocks["nodes"]
        _, speed, _ = _symbolic_scales(self.model, p)
        v0 = self.model.parameters.split(p)["v0"]
        return ca.horzcat(ca.vertcat(0, start[0], v0 / speed, start[1]), nodes)

    def _integrator(self, name: str, grid) -> ca.Function:
        tol = self.settings.integrator_tol
        options = {**_CVODES_OPTIONS, "abstol": tol, "reltol": tol}
        return ca.integrator(name, "cvodes", self.dae, 0.0, grid, options)

    @property
    def segments(self) -> int:
        """Number of shooting segments (1: single shooting)."""
        return self.settings.segments

    def node_abscissas(self, problem: Problem) -> np.ndarray:
        """Abscissas of the inner nodes."""
        return problem.x0 + problem.length * np.arange(1, self.segments) / self.segments

    def pack(self, problem: Problem, sample: Callable[[np.ndarray], dict]) -> np.ndarray:
        """Unknowns from ``sample(x) -> {y, slope, v, lam}`` (physical) at ``x0`` and the nodes."""
        x = np.concatenate([[problem.x0], self.node_abscissas(problem)])
        values = sample(x)
        physical = np.vstack([values["y"], values["slope"], values["v"], values["lam"]])
        offset = np.array([problem.y0, 0.0, 0.0, 0.0])[:, None]
        scaled = (physical - offset) / problem_scales(problem)[:, None]
        return self.unknowns.pack({"start": scaled[[1, 3], :1], "nodes": scaled[:, 1:]})

    def propagate(self, problem: Problem, slope0: float, lam0: float) -> np.ndarray:
        """Unknowns of the initial-value problem from ``(y'(x0), λ(x0))``, segment by segment."""
        scales = problem_scales(problem)
        state = np.array([0.0, slope0, problem.v0 / scales[2], lam0 / scales[3]])
        nodes = []
        for _ in range(self.segments - 1):
            state = np.array(self.step(x0=state, p=problem.parameters)["xf"]).ravel()
            nodes.append(state)
        nodes_block = np.array(nodes).T if nodes else np.zeros((4, 0))
        start = np.array([[slope0], [lam0 / scales[3]]])
        return self.unknowns.pack({"start": start, "nodes": nodes_block})

    def newton(
        self, w0: np.ndarray, p: list[float], check: bool = True, trial: bool = False
    ) -> Root:
        """Solve the residuals from ``w0`` at parameters ``p``; CasADi errors become a message.

        ``check`` re-evaluates the residual at the result (else only a failure computes it);
        ``trial`` caps the iterations for a continuation step.
        """
        rootfinder = self.rootfinders[trial]
        try:
            w = np.array(rootfinder(w0, p)).ravel()
        except RuntimeError as error:
            iterations = int(rootfinder.stats().get("iter_count", 0))
            return Root(np.asarray(w0), np.zeros(0), iterations, False, _casadi_error(error))
        stats = rootfinder.stats()
        iterations = int(stats.get("iter_count", 0))
        verdict = stats.get("return_status") or ("success" if stats.get("success") else "stopped")
        message = f"Newton: {verdict} after {iterations} iterations"
        finite = bool(np.all(np.isfinite(w)))
        if finite and stats.get("success") and not check:
            return Root(w, np.zeros(0), iterations, True, message)
        try:
            residual = np.array(self.residual(w, p)).ravel() if finite else np.zeros(0)
        except RuntimeError as error:
            return Root(w, np.zeros(0), iterations, False, f"{message}; {_casadi_error(error)}")
        root = Root(w, residual, iterations, False, "")
        root.converged = root.residual_norm <= accepted_residual(
            self.settings.tol, self.settings.integrator_tol
        )
        root.message = f"{message}, residual {root.residual_norm:.3g}"
        return root

    def trajectory(self, points: int) -> ca.Function:
        """``(w, p) -> (Z, T)`` on ``points`` abscissas per segment (both ends included)."""
        if points not in self._trajectories:
            self._trajectories[points] = self._build_trajectory(points)
        return self._trajectories[points]

    def _build_trajectory(self, points: int) -> ca.Function:
        n = self.segments
        grid = self._integrator(f"shooting_grid_{points}", np.linspace(0.0, 1.0, points))
        w, p = self._symbols
        out = grid.map(n)(x0=self._initial_states(p), p=ca.repmat(p, 1, n))
        return ca.Function("shooting_trajectory", [w, p], [out["xf"], out["qf"]])


@lru_cache(maxsize=32)
def shooting_system(model: OptimalControlModel, settings: ShootingSettings) -> ShootingSystem:
    """The shooting system of ``model`` for ``settings``, built once and reused."""
    return ShootingSystem(model, settings)


def accepted_residual(tol: float, integrator_tol: float) -> float:
    """Largest max-norm residual accepted as converged: Newton's ``tol`` or, if larger, the
    noise that re-integrating at ``integrator_tol`` leaves in the end values."""
    return max(_RESIDUAL_SLACK * tol, _NOISE_SLACK * integrator_tol)


def _casadi_error(error: Exception) -> str:
    """A one-line account of a CasADi exception (the CVODES flag when there is one)."""
    text = str(error)
    flag = re.search(r"\b(CV_[A-Z_]+)\b", text)
    if flag:
        return f"integration failed (CVODES {flag.group(1)}: the path runs into a singularity)"
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return f"CasADi error ({lines[-1] if lines else type(error).__name__})"


@lru_cache(maxsize=32)
def scales_with_coefficient(law: DragLaw) -> bool:
    """True if ``r(v; σ c) = σ r(v; c)``: then continuation in ``c`` starts from ``r = 0``."""
    for v in _PROBE_SPEEDS:
        for c in _PROBE_COEFFICIENTS:
            base, double = float(law(v, c)), float(law(v, 2 * c))
            if float(law(v, 0.0)) != 0.0 or abs(double - 2 * base) > 1e-12 * abs(double):
                return False
    return True


@lru_cache(maxsize=32)
def homotopy_law(law: DragLaw, c: float) -> DragLaw:
    """``σ r(v; c)`` with the coefficient slot carrying ``σ`` (for laws not linear in ``c``)."""
    return DragLaw(f"{law.name}_homotopy", lambda v, sigma, y: sigma * law.expression(v, c, y))


def _with_coefficient(problem: Problem, value: float) -> list[float]:
    return problem.with_(c=value).parameters


@dataclass
class Attempt:
    """One (variant, start) try: its final root and the continuation steps it took."""

    variant: str
    start: str
    root: Root
    iterations: int
    continuation: dict[str, Any] | None = None
    solution: Solution | None = None


def continuation(problem: Problem, settings: ShootingSettings, max_calls: int) -> Attempt:
    """Newton solves along ``r_σ = σ r`` from the cycloid (``σ = 0``) to the problem (``σ = 1``).

    Steps double after a success and halve after a failure; each solve starts from the linear
    extrapolation of the last two accepted solutions. For laws linear in ``c`` (the laws
    (32)-(34)) this is continuation in ``c`` on the problem's own system.
    """
    law = problem.drag_law
    if scales_with_coefficient(law):
        system, target, name = shooting_system(problem.time_model, settings), problem.c, "c"
    else:
        homotopy = problem.with_(drag=homotopy_law(law, problem.c)).time_model
        system = shooting_system(homotopy, settings)
        target, name = 1.0, "sigma"
    history = [(0.0, system.pack(problem, solve_cycloid(problem).sample))]
    accepted, iterations, calls = [], 0, 0
    step, root = target, None
    while calls < max_calls:
        done, w = history[-1]
        trial = target if target == 0.0 else min(target, done + step)
        guess = w
        if len(history) > 1:
            before, w_before = history[-2]
            guess = w + (trial - done) / (done - before) * (w - w_before)
        root = system.newton(guess, _with_coefficient(problem, trial), trial=True)
        iterations, calls = iterations + root.iterations, calls + 1
        if root.converged:
            history.append((trial, root.w))
            accepted.append(trial)
            if trial >= target:
                break
            step = 2 * step
        else:
            step = step / 2
            too_short = step < _MIN_CONTINUATION_STEP * target or target == 0.0
            if too_short or root.residual_norm < _STALL_RESIDUAL:
                break
    steps = {"parameter": name, "target": target, "accepted": accepted, "calls": calls}
    if root is None or not root.converged or history[-1][0] < target:
        last = history[-1][0]
        message = (
            f"continuation in {name} stopped at {last:.6g} of {target:.6g} after {calls} "
            f"rootfinder calls ({root.message if root else 'no call'})"
        )
        failed = root if root is not None else Root(history[-1][1], np.zeros(0), 0, False, "")
        return Attempt(
            "",
            "continuation",
            Root(failed.w, failed.residual, 0, False, message),
            iterations,
            steps,
        )
    if name == "sigma":  # polish on the problem's own system
        final = shooting_system(problem.time_model, settings).newton(root.w, problem.parameters)
        return Attempt("", "continuation", final, iterations + final.iterations, steps)
    return Attempt("", "continuation", root, iterations, steps)


def solution_sampler(solution: Solution | None) -> Callable[[np.ndarray], dict] | None:
    """Interpolant ``x -> {y, slope, v, lam}`` of a solution that carries ``λ(x)``, else None."""
    if solution is None or solution.lam is None or solution.x.size < 2:
        return None
    x = np.asarray(solution.x, dtype=float)
    arrays = {k: np.asarray(getattr(solution, k), dtype=float) for k in ("y", "slope", "v", "lam")}
    if any(a.shape != x.shape or not np.all(np.isfinite(a)) for a in arrays.values()):
        return None
    if not np.all(np.diff(x) > 0):
        return None
    return lambda points: {k: np.interp(points, x, a) for k, a in arrays.items()}


def start_kinds(
    options: IndirectOptions, initial_guess: Solution | None, variant: str
) -> list[StartKind]:
    """The starts to try, in order, for ``options.start`` and the shooting ``variant``.

    ``"auto"``: the explicit guess, then ``initial_guess``; single shooting then continues
    from the cycloid (a collocation start would be as sensitive as single shooting itself),
    multiple shooting starts from a collocation solve (fast and accurate at every node) and
    falls back on continuation. A lone ``variant`` also gets the collocation start.
    """
    usable = solution_sampler(initial_guess) is not None
    if options.start == "guess":
        return ["guess"]
    if options.start == "continuation":
        return ["continuation"]
    if options.start == "direct":
        return ["solution"] if usable else ["collocation"]
    kinds: list[StartKind] = ["guess"] if options.guess is not None else []
    kinds += ["solution"] if usable else []
    if variant == "multiple":
        return [*kinds, "collocation", "continuation"]
    return [*kinds, "continuation", *(["collocation"] if options.variant == "single" else [])]


@register
class Indirect:
    """``method="indirect"``: single or multiple shooting of system (24)-(25)."""

    name = "indirect"
    Options = IndirectOptions
    capabilities = Capabilities("indirect")

    def solve(
        self, problem: Problem, options: IndirectOptions, initial_guess: Solution | None
    ) -> Solution:
        """Try the (variant, start) pairs in order; return the first verified solution."""
        clock = time.perf_counter()
        if problem.v0 <= 0:
            return failure(
                problem,
                self.name,
                Status.UNSUPPORTED,
                "v0 = 0 gives a vertical initial tangent, and system (24) divides by v: the "
                "indirect method needs v0 > 0 (use method='collocation', form='time')",
                iterations=0,
                wall_time=time.perf_counter() - clock,
            )
        variants = ("single", "multiple") if options.variant == "auto" else (options.variant,)
        context = _Context(problem, options, initial_guess)
        attempts: list[Attempt] = []
        for variant in variants:
            segments = 1 if variant == "single" else options.segments
            for kind in start_kinds(options, initial_guess, variant):
                attempt = context.attempt(variant, segments, kind)
                attempts.append(attempt)
                if attempt.solution is not None and attempt.solution.success:
                    return _finish(attempt.solution, attempts, clock)
        return _finish(_failed(problem, self.name, attempts), attempts, clock)


class _Context:
    """The problem, the options and the lazily computed starts of one solve."""

    def __init__(self, problem: Problem, options: IndirectOptions, initial_guess) -> None:
        self.problem, self.options, self.initial_guess = problem, options, initial_guess
        self._collocation: Solution | None = None

    def settings(self, segments: int) -> ShootingSettings:
        """Shooting settings for ``segments``."""
        o = self.options
        return ShootingSettings(segments, o.integrator_tol, o.tol, o.max_iter)

    def collocation(self) -> Solution:
        """A collocation solution of the problem (solved once per indirect solve)."""
        if self._collocation is None:
            direct = Collocation()
            try:
                self._collocation = direct.solve(self.problem, direct.Options(), None)
            except RuntimeError as error:
                message = f"collocation failed: {_casadi_error(error)}"
                self._collocation = failure(
                    self.problem, "collocation", Status.SOLVER_FAILED, message
                )
        return self._collocation

    def attempt(self, variant: str, segments: int, kind: StartKind) -> Attempt:
        """Run one (variant, start) pair and build its solution if Newton converged."""
        settings = self.settings(segments)
        system = shooting_system(self.problem.time_model, settings)
        if kind == "continuation":
            attempt = continuation(self.problem, settings, self.options.continuation_steps)
            attempt.variant = variant
        else:
            attempt = self._from_start(variant, system, kind)
        if attempt.root.converged:
            attempt.solution = build_solution(self.problem, system, attempt, self.options)
        return attempt

    def _from_start(self, variant: str, system: ShootingSystem, kind: StartKind) -> Attempt:
        problem = self.problem
        try:
            w0 = self._start_vector(system, kind)
        except (RuntimeError, ValueError) as error:
            message = str(error) if isinstance(error, ValueError) else _casadi_error(error)
            return Attempt(variant, kind, Root(np.zeros(0), np.zeros(0), 0, False, message), 0)
        root = system.newton(w0, problem.parameters, check=False)  # verified on the output grid
        return Attempt(variant, kind, root, root.iterations)

    def _start_vector(self, system: ShootingSystem, kind: StartKind) -> np.ndarray:
        problem = self.problem
        if kind == "guess":
            return system.propagate(problem, *self.options.guess)
        source = self.initial_guess if kind == "solution" else self.collocation()
        sampler = solution_sampler(source)
        if sampler is None:
            raise ValueError(f"no λ(x) to start from ({source.message if source else 'none'})")
        return system.pack(problem, sampler)


def build_solution(
    problem: Problem, system: ShootingSystem, attempt: Attempt, options: IndirectOptions
) -> Solution | None:
    """Integrate the converged extremal on the output grid, verify it and wrap it up."""
    n = system.segments
    points = max(2, math.ceil((options.samples - 1) / n) + 1)
    try:
        states, quad = system.trajectory(points)(attempt.root.w, problem.parameters)
    except RuntimeError as error:
        attempt.root = Root(
            attempt.root.w, np.zeros(0), attempt.root.iterations, False, _casadi_error(error)
        )
        return None
    states = np.array(states).reshape(4, n, points)
    quad = np.array(quad).reshape(n, points)
    residual = _trajectory_residual(problem, system, attempt.root.w, states)
    keep = [slice(0, points)] + [slice(1, points)] * (n - 1)
    scaled = np.hstack([states[:, k, keep[k]] for k in range(n)])
    offsets = np.concatenate([[0.0], np.cumsum(quad[:, -1])[:-1]])
    times = np.concatenate([(quad[k] + offsets[k])[keep[k]] for k in range(n)])
    xi = np.concatenate([((k + np.linspace(0, 1, points)) / n)[keep[k]] for k in range(n)])
    z = scaled * problem_scales(problem)[:, None] + np.array([problem.y0, 0, 0, 0])[:, None]
    time_scale = problem.length / problem.speed_scale
    drift, integrals = first_integral_drift(problem, z)
    status, message = _verify(attempt, residual, z, options, drift)
    return Solution(
        problem=problem,
        method="indirect",
        status=status,
        message=message,
        final_time=float(times[-1] * time_scale),
        x=problem.x0 + problem.length * xi,
        y=z[0],
        slope=z[1],
        v=z[2],
        lam=z[3],
        t=times * time_scale,
        stats={"variant": attempt.variant, "segments": n, "start": attempt.start},
        extras={
            "residual": residual,
            "residual_norm": float(np.max(np.abs(residual))),
            "first_integral_drift": drift,
            "first_integrals": integrals,
            "continuation": attempt.continuation,
            "shooting": {"variant": attempt.variant, "segments": n, "w": attempt.root.w},
        },
    )


def _trajectory_residual(problem, system, w, states) -> np.ndarray:
    """The shooting residuals recomputed from the output integration."""
    blocks = system.unknowns.unpack(w)
    ends = states[:, :, -1]
    terminal = [ends[0, -1] - (problem.y1 - problem.y0) / problem.length, ends[3, -1]]
    return np.concatenate([(ends[:, :-1] - blocks["nodes"]).ravel(order="F"), terminal])


def first_integral_drift(problem: Problem, z: np.ndarray) -> tuple[dict, dict]:
    """Max deviation of ``C`` and ``H`` from their values at ``x0``, relative to ``max |·|``.

    Returns the drifts and the values at ``x0``. A first integral that is nearly zero is
    measured against ``_INTEGRAL_FLOOR / V`` instead (both have the units of ``1 / v``).
    """
    model = problem.time_model
    values = np.array(first_integrals(model).map(z.shape[1])(z, problem.parameters))
    floor = _INTEGRAL_FLOOR / problem.speed_scale
    drift, integrals = {}, {}
    has = graph_model(model).first_integrals()
    for row, name in enumerate(("C", "H")):
        if {"C": "lambda_y", "H": "H"}[name] not in has:  # C needs y cyclic (docs/model.md §5)
            continue
        deviation = np.max(np.abs(values[row] - values[row, 0]))
        drift[name] = float(deviation / max(np.max(np.abs(values[row])), floor))
        integrals[name] = float(values[row, 0])
    return drift, integrals


def _verify(attempt: Attempt, residual, z, options, drift: dict) -> tuple[Status, str]:
    """Residual small, every value finite, ``v > 0`` everywhere, ``C`` and ``H`` constant."""
    norm = float(np.max(np.abs(residual)))
    where = f"{attempt.variant} shooting from {attempt.start}"
    limit = accepted_residual(options.tol, options.integrator_tol)
    if not (np.all(np.isfinite(z)) and np.isfinite(norm)):
        return Status.NOT_CONVERGED, f"{where}: non-finite values on the path"
    if norm > limit:
        return Status.NOT_CONVERGED, f"{where}: residual {norm:.3g} above {limit:.3g}"
    if np.min(z[2]) <= 0:
        return Status.SPEED_LIMIT, f"{where}: the speed reaches v <= 0 on the path"
    worst = max(drift, key=drift.get)
    if not drift[worst] <= DRIFT_TOL:
        return Status.VERIFICATION_FAILED, (
            f"{where}: the first integral {worst} drifts by {drift[worst]:.1e} along the path, "
            f"more than {DRIFT_TOL:.0e}: the path is not an extremal"
        )
    return Status.SOLVED, (
        f"{where}: residual {norm:.2e} after {attempt.iterations} Newton iterations"
    )


def _failed(problem: Problem, method: str, attempts: list[Attempt]) -> Solution:
    """The failure after every attempt: the smallest residual and every attempt's reason."""
    reasons = []
    for a in attempts:
        reason = a.solution.message if a.solution is not None else a.root.message
        reasons.append(f"{a.variant} from {a.start}: {reason}")
    speed = any(a.solution and a.solution.status is Status.SPEED_LIMIT for a in attempts)
    status = Status.SPEED_LIMIT if speed else Status.NOT_CONVERGED
    verdict = "reached v <= 0" if speed else "did not converge"
    best = min((a.root for a in attempts), key=lambda root: root.residual_norm)
    message = f"indirect shooting {verdict}: " + "; ".join(reasons)
    solution = failure(problem, method, status, message)
    solution.extras = {"residual": best.residual, "residual_norm": best.residual_norm}
    return solution


def _finish(solution: Solution, attempts: list[Attempt], clock: float) -> Solution:
    """Add the statistics of every attempt."""
    solution.stats["iterations"] = sum(a.iterations for a in attempts)
    solution.stats["wall_time"] = time.perf_counter() - clock
    solution.stats["attempts"] = [
        {
            "variant": a.variant,
            "start": a.start,
            "newton": a.root.message,
            "status": str(a.solution.status) if a.solution else "not_converged",
            "message": a.solution.message if a.solution else a.root.message,
        }
        for a in attempts
    ]
    return solution

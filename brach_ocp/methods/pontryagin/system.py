"""The scaled boundary-value problem of Pontryagin's conditions and its shooting residuals.

For a model ``dz/ds = f(s, z, u, p)`` with running cost ``L`` and Hamiltonian
``H = L + λᵀ f`` (docs/model.md §5) the extremal carries ``w = (z, λ, u)``:

* ``z' = f``, ``λ' = -∂H/∂z`` and ``u'`` from ``d/ds ∂H/∂u = 0``
  (:attr:`~brach_ocp.model.ocp.OptimalControlModel.pontryagin`), so that ``∂H/∂u`` keeps the
  value it has at ``s = 0``, where it is set to zero by a residual;
* at ``s = T``: ``z_i(T)`` equals its target for every fixed final state, ``λ_i(T) = 0`` for
  every free one (transversality), and ``H(T) = 0`` for a free span ``T``; a fixed span (the
  glide's graph form over ``x1 - x0``, docs/model.md §3) is data, not an unknown, and has no
  condition on ``H``.

A model derived by a change of independent variable reports the optimal cost ``∫ L ds = ∫ dt``
as its final time (docs/model.md §3): its integrations carry that cost as a quadrature.

Everything is scaled by the model's references (docs/model.md §9): ``Z = (z - z_ref) / z_scale``,
``Λ = λ z_scale / c_scale`` (a costate is a sensitivity of the cost, whose scale ``c_scale`` is
that of the original model's independent variable, the time: ``s_scale`` for a model in its own
independent variable), ``U = (u - u_ref) / u_scale`` (controls without a reference are left as
they are) and ``T̂ = T / s_scale``. Each of the ``n`` equal segments is integrated over a local
``σ ∈ [0, 1]`` with ``s = s_scale T̂ (k + σ) / n``.

The unknowns are ``Λ(0)``, ``U(0)``, ``T̂`` (for a free span) and, for multiple shooting, the
scaled ``W`` at the inner nodes; the residuals add the continuity of ``W`` at those nodes. The
built functions take the data ``d = (p, z(0), targets)`` (and the span ``T``, when fixed) as
their last argument, so one built system serves every problem of a model with the same fixed
final states and the same kind of span.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache, charged
from brach_ocp.methods.layout import Layout
from brach_ocp.model.ocp import OptimalControlModel

#: CVODES settings: the extremal's system is not stiff, Adams with functional iteration is
#: accurate and fast near 1e-12; the sensitivities only steer Newton, so they stay out of the
#: error test; the step limit stops a path that runs into a singularity.
CVODES_OPTIONS = {
    "linear_multistep_method": "adams",
    "nonlinear_solver_iteration": "functional",
    "fsens_err_con": False,
    "max_num_steps": 20_000,
    "disable_internal_warnings": True,
    "show_eval_warnings": False,
}

#: The reference integration of the final-time estimate (:meth:`PontryaginSystem.time_check`)
#: runs at the integrator tolerance divided by this factor, and no tighter than the floor
#: (CVODES refuses tolerances near the unit roundoff: ``CV_TOO_MUCH_ACC`` at 1e-16).
REFERENCE_FACTOR, REFERENCE_FLOOR = 100.0, 1e-15


@contextlib.contextmanager
def quiet_casadi() -> Iterator[None]:
    """Discard what CasADi writes to ``sys.stderr`` while a failed evaluation unwinds (it
    prints the inputs of every function on the way, whatever the options); the failure itself
    still arrives as a ``RuntimeError`` or a rootfinder status."""
    with contextlib.redirect_stderr(io.StringIO()):
        yield


@dataclass(frozen=True)
class ShootingSettings:
    """What a built system depends on besides the model and its fixed final states."""

    segments: int
    integrator_tol: float
    tol: float
    max_iter: int
    fixed_span: bool = False


#: The offsets and scales of :class:`Scales`, by name.
SCALE_NAMES = ("z_offset", "z_scale", "lam_scale", "u_offset", "u_scale", "s_scale", "c_scale")


@dataclass(frozen=True)
class Scales:
    """Offsets and scales of ``z``, ``u``, ``s`` and the cost (``c_scale``): SX or MX
    expressions in the parameters."""

    z_offset: Any
    z_scale: Any
    u_offset: Any
    u_scale: Any
    s_scale: Any
    c_scale: Any

    @property
    def lam_scale(self) -> Any:
        """``c_scale / z_scale``: the physical costate per unit of the scaled one."""
        return self.c_scale / self.z_scale

    def physical(self, big_z, big_lam, big_u) -> tuple:
        """``(z, λ, u)`` from their scaled values."""
        return (
            self.z_offset + self.z_scale * big_z,
            self.lam_scale * big_lam,
            self.u_offset + self.u_scale * big_u,
        )


def model_scales(model: OptimalControlModel, p) -> Scales:
    """The scales of docs/model.md §9 from ``model.references`` at parameters ``p``.

    A variable the references do not name has offset 0 and scale 1; the cost has the scale of
    the original model's independent variable (the time), by default that of ``s``.
    """
    refs = model.references(model.parameters.split(p)) if model.references else {}

    def pair(names) -> tuple:
        offsets = [refs.get(name, (0, 1))[0] for name in names]
        scales = [refs.get(name, (0, 1))[1] for name in names]
        return ca.vertcat(*offsets), ca.vertcat(*scales)

    z_offset, z_scale = pair(model.states)
    u_offset, u_scale = pair(model.controls)
    s_scale = refs.get(model.independent.name, (0, 1))[1]
    c_scale = refs.get(model.original.independent.name, (0, s_scale))[1]
    return Scales(z_offset, z_scale, u_offset, u_scale, ca.vertcat(s_scale), ca.vertcat(c_scale))


class PontryaginSystem:
    """Integrator, residuals and Newton rootfinder of one model's extremals.

    Parameters
    ----------
    model : OptimalControlModel
        The model; its :attr:`~brach_ocp.model.ocp.OptimalControlModel.pontryagin` gives the
        right-hand side.
    fixed : tuple of str
        The states whose final value is fixed (in the model's state order); the others are free.
    settings : ShootingSettings
        Segments, tolerances, Newton iterations and whether the span is fixed.
    """

    def __init__(
        self, model: OptimalControlModel, fixed: tuple[str, ...], settings: ShootingSettings
    ) -> None:
        self.model, self.fixed, self.settings = model, fixed, settings
        self.n_z, self.n_u = len(model.states), len(model.controls)
        self.n_w = 2 * self.n_z + self.n_u
        n_p = len(model.parameters)
        self.n_data = n_p + self.n_z + len(fixed) + int(settings.fixed_span)
        self.unknowns = Layout()
        self._lam0 = self.unknowns.add_expression("lam0", ca.MX.sym("lam0", self.n_z))
        self._u0 = self.unknowns.add_expression("u0", ca.MX.sym("u0", self.n_u))
        if not settings.fixed_span:
            self._duration = self.unknowns.add_expression("duration", ca.MX.sym("duration"))
        n = settings.segments
        self._nodes = self.unknowns.add_expression("nodes", ca.MX.sym("nodes", self.n_w, n - 1))
        self._data = ca.MX.sym("data", self.n_data)
        if settings.fixed_span:
            p = self.split_data(self._data)[0]
            self._duration = self._data[-1] / model_scales(model, p).s_scale
        self._trajectories: dict[int, ca.Function] = {}

    @property
    def segments(self) -> int:
        """Number of shooting segments (1: single shooting)."""
        return self.settings.segments

    @property
    def reports_cost(self) -> bool:
        """True for a model derived by a change of independent variable: its final time is the
        optimal cost ``∫ L ds = ∫ dt`` (docs/model.md §3), integrated as a quadrature."""
        return self.model.original is not self.model

    def split_data(self, data):
        """``(p, z(0), targets)`` from the data vector ``d``."""
        n_p, n_z = len(self.model.parameters), self.n_z
        return data[:n_p], data[n_p : n_p + n_z], data[n_p + n_z : n_p + n_z + len(self.fixed)]

    @cached_property
    def scaled_rates(self) -> ca.Function:
        """``(σ, W, q) -> (dW/dσ, H, H_u, dJ/dσ)`` on one segment, ``q = (p, T̂, k)``: ``H_u``
        in units of ``c_scale / (s_scale u_scale)`` (``1 / u_scale`` for a model in its own
        independent variable, where ``c_scale = s_scale``), ``J`` the cost in units of
        ``c_scale``."""
        model = self.model
        sigma, w = ca.SX.sym("sigma"), ca.SX.sym("W", self.n_w)
        p = model.parameters.symbol("p")
        duration, k = ca.SX.sym("duration"), ca.SX.sym("k")
        scales = model_scales(model, p)
        big_z, big_lam, big_u = self._split_w(w)
        z, lam, u = scales.physical(big_z, big_lam, big_u)
        span = scales.s_scale * duration / self.segments
        s = span * (k + sigma)
        hamiltonian, f, d_lam, h_u, d_u = model.pontryagin(s, z, lam, u, p)
        rate = span * ca.vertcat(f / scales.z_scale, d_lam / scales.lam_scale, d_u / scales.u_scale)
        cost_rate = span * model.dynamics(s, z, u, p)[1] / scales.c_scale
        if self.reports_cost:
            h_u = h_u * scales.s_scale / scales.c_scale
        q = ca.vertcat(p, duration, k)
        return ca.Function(
            f"{model.name}_pontryagin_scaled",
            [sigma, w, q],
            [rate, hamiltonian, h_u * scales.u_scale, cost_rate],
            ["sigma", "W", "q"],
            ["dW", "H", "H_u", "dJ"],
        )

    def _split_w(self, w) -> tuple:
        n_z = self.n_z
        return w[:n_z], w[n_z : 2 * n_z], w[2 * n_z :]

    def integrator(self, name: str, grid, tol: float | None = None) -> ca.Function:
        """CVODES over ``σ`` on ``grid`` (a float for the end only) at ``tol`` (by default the
        settings' integrator tolerance), with the cost as a quadrature (in its error test) where
        it is the final time (:attr:`reports_cost`)."""
        sigma, w = ca.SX.sym("sigma"), ca.SX.sym("W", self.n_w)
        q = ca.SX.sym("q", len(self.model.parameters) + 2)
        rates = self.scaled_rates(sigma, w, q)
        dae = {"t": sigma, "x": w, "p": q, "ode": rates[0]}
        tol = self.settings.integrator_tol if tol is None else tol
        options = {**CVODES_OPTIONS, "abstol": tol, "reltol": tol}
        if self.reports_cost:
            dae["quad"] = rates[3]
            options["quad_err_con"] = True
        return ca.integrator(name, "cvodes", dae, 0.0, grid, options)

    def _segment_data(self):
        """Initial ``W`` of every segment (``n_w × n``) and their parameters ``q`` (``· × n``)."""
        p, z_initial, _ = self.split_data(self._data)
        scales = model_scales(self.model, p)
        big_z0 = (z_initial - scales.z_offset) / scales.z_scale
        first = ca.vertcat(big_z0, self._lam0, self._u0)
        starts = ca.horzcat(first, self._nodes)
        n = self.segments
        q = ca.vertcat(ca.repmat(ca.vertcat(p, self._duration), 1, n), ca.DM(range(n)).T)
        return starts, q

    @cached_property
    def scales(self) -> ca.Function:
        """``p -> {name: value}`` for every name of :data:`SCALE_NAMES`."""
        p = self.model.parameters.symbol("p")
        scales = model_scales(self.model, p)
        outputs = [getattr(scales, name) for name in SCALE_NAMES]
        return ca.Function("pontryagin_scales", [p], outputs, ["p"], list(SCALE_NAMES))

    def numeric_scales(self, parameters: np.ndarray) -> dict[str, np.ndarray]:
        """:attr:`scales` at numeric ``parameters``, as flat arrays."""
        values = self.scales(p=parameters)
        return {name: np.array(values[name]).ravel() for name in SCALE_NAMES}

    def scaled_duration(self, w: np.ndarray, problem) -> float:
        """``T̂`` of the unknowns ``w``, or of the problem's fixed span."""
        if self.settings.fixed_span:
            span = problem.duration_bounds[0]
            return span / float(self.numeric_scales(problem.parameter_vector)["s_scale"][0])
        return float(self.unknowns.unpack(w)["duration"][0, 0])

    @cached_property
    def step(self) -> ca.Function:
        """One segment: ``(W(0), q) -> W(1)``."""
        return self.integrator("pontryagin_step", 1.0)

    @cached_property
    def residual(self) -> ca.Function:
        """``(w, d) -> r``: continuity, ``H_u(0)``, final conditions and, for a free span,
        ``H(T)``."""
        starts, q = self._segment_data()
        ends = self.step.map(self.segments)(x0=starts, p=q)["xf"]
        residuals = self._residuals(starts, q, ends)
        w = self.unknowns.vector
        return ca.Function("pontryagin_residual", [w, self._data], [residuals], ["w", "d"], ["r"])

    def _residuals(self, starts, q, ends):
        """The residuals from the start and end values ``W`` of every segment."""
        n = self.segments
        p, _, targets = self.split_data(self._data)
        scales = model_scales(self.model, p)
        _, h_u0 = self._hamiltonian(0, starts[:, 0], q[:, 0])
        big_z, big_lam, _ = self._split_w(ends[:, n - 1])
        targets = ca.vertsplit(targets) if self.fixed else []
        final = []
        for index, name in enumerate(self.model.states):
            if name in self.fixed:
                target = targets[self.fixed.index(name)]
                offset, scale = scales.z_offset[index], scales.z_scale[index]
                final.append(big_z[index] - (target - offset) / scale)
            else:
                final.append(big_lam[index])
        if not self.settings.fixed_span:
            final.append(self._hamiltonian(1, ends[:, n - 1], q[:, n - 1])[0])
        return ca.vertcat(ca.vec(ends[:, : n - 1] - self._nodes), h_u0, *final)

    def _hamiltonian(self, sigma, w, q) -> tuple:
        """``H`` and the scaled ``H_u`` at local ``σ`` of a segment (symbolic ``W`` and ``q``)."""
        _, hamiltonian, h_u, _ = self.scaled_rates(sigma, w, q)
        return hamiltonian, h_u

    def _final_time(self, quadratures, p):
        """The physical final time: the integrated cost (``n`` segment quadratures, in units of
        ``c_scale``) where it is the time, else the span ``s_scale T̂``."""
        scales = model_scales(self.model, p)
        if self.reports_cost:
            return scales.c_scale * ca.sum2(quadratures)
        return scales.s_scale * self._duration

    @cached_property
    def rootfinder(self) -> ca.Function:
        """CasADi's Newton on :attr:`residual`; failures are reported, not raised.

        Built on first use, with what it needs (the integrator, the residual), and charged to
        this system's cache entry (:func:`brach_ocp.cache.charged`).
        """
        with charged(self):
            return self._build_rootfinder()

    def _build_rootfinder(self) -> ca.Function:
        return ca.rootfinder(
            "pontryagin_newton",
            "newton",
            self.residual,
            {
                "abstol": self.settings.tol,
                "max_iter": self.settings.max_iter,
                "error_on_fail": False,
                "show_eval_warnings": False,
            },
        )

    @property
    def reference_tol(self) -> float:
        """The integrator tolerance of :meth:`time_check`."""
        return max(self.settings.integrator_tol / REFERENCE_FACTOR, REFERENCE_FLOOR)

    @cached_property
    def time_check(self) -> ca.Function:
        """``(w, d) -> (T, r, dT_dw, J)``: the physical final time and the residuals of a
        reference integration at :attr:`reference_tol`, and their derivatives in ``w``
        (the final-time estimate of :mod:`~brach_ocp.methods.pontryagin.shooting`). Built on
        first use and charged to this system's cache entry."""
        with charged(self):
            return self._build_time_check()

    def _build_time_check(self) -> ca.Function:
        reference = self.integrator("pontryagin_reference", 1.0, tol=self.reference_tol)
        starts, q = self._segment_data()
        out = reference.map(self.segments)(x0=starts, p=q)
        p = self.split_data(self._data)[0]
        flight = self._final_time(out["qf"] if self.reports_cost else None, p)
        residual = self._residuals(starts, q, out["xf"])
        w = self.unknowns.vector
        return ca.Function(
            "pontryagin_time_check",
            [w, self._data],
            [flight, residual, ca.jacobian(flight, w), ca.jacobian(residual, w)],
            ["w", "d"],
            ["T", "r", "dT_dw", "J"],
        )

    def trajectory(self, points: int) -> ca.Function:
        """``(w, d) -> (W, r, T)`` on ``points`` values of ``σ`` per segment
        (``n_w × (n points)``), with the residuals and the physical final time recomputed from
        this integration's segment ends."""
        if points not in self._trajectories:
            with charged(self):
                self._trajectories[points] = self._build_trajectory(points)
        return self._trajectories[points]

    def _build_trajectory(self, points: int) -> ca.Function:
        n = self.segments
        grid = self.integrator(f"pontryagin_grid_{points}", np.linspace(0.0, 1.0, points))
        starts, q = self._segment_data()
        result = grid.map(n)(x0=starts, p=q)
        out = result["xf"]
        ends = out[:, points - 1 :: points]
        residuals = self._residuals(starts, q, ends)
        p = self.split_data(self._data)[0]
        quadratures = result["qf"][:, points - 1 :: points] if self.reports_cost else None
        flight = self._final_time(quadratures, p)
        w = self.unknowns.vector
        return ca.Function("pontryagin_trajectory", [w, self._data], [out, residuals, flight])

    def data(self, problem) -> np.ndarray:
        """The data vector ``d = (p, z(0), targets)`` of an OcpProblem, and its span if fixed."""
        initial = self.model.states.pack(problem.initial)
        targets = [problem.final[name] for name in self.fixed]
        span = [problem.duration_bounds[0]] if self.settings.fixed_span else []
        return np.concatenate([problem.parameter_vector, initial, targets, span])


@bounded_cache
def pontryagin_system(
    model: OptimalControlModel, fixed: tuple[str, ...], settings: ShootingSettings
) -> PontryaginSystem:
    """The system of ``model`` with final states ``fixed`` for ``settings``, built once."""
    return PontryaginSystem(model, fixed, settings)

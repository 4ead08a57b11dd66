"""Re-simulation of a direct solution from its control, for verification, error estimates and
the re-simulated path drawn over a solution.

One builder (:func:`rk4_resimulator`) serves the glide's forms and every other model. The
collocated control polynomial of each interval is integrated again with classical RK4
(:func:`~brach_ocp.methods.integration.rk4`) on a fine sub-grid, from the initial state only
(no reset at the nodes). The mismatch between the re-simulated and the transcribed cost and
end state estimates the discretization error; the states at the ends of the RK4 steps
(:func:`dense_model_resimulator`) sample the re-simulated path densely
(:func:`~brach_ocp.methods.ocp_common.simulated_path`).
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.integration import rk4
from brach_ocp.methods.lagrange import lagrange_matrix
from brach_ocp.model.forms import FORMS, Form
from brach_ocp.model.ocp import OptimalControlModel

#: RK4 sub-steps per collocation interval.
SUBSTEPS = 8


def interval_resimulator(form: Form, roots: np.ndarray) -> ca.Function:
    """One interval of width ``h``: ``(X, U, T, p, h) -> (X_end, cost, lowest speed)`` by RK4.

    ``U`` holds the control values at the collocation ``roots`` (a column of length ``d``);
    the control between them is their Lagrange polynomial. Built once per form and roots.
    """
    return _interval_resimulator(form.name, form.time_model, tuple(roots))


@bounded_cache
def _interval_resimulator(form_name: str, model, roots: tuple[float, ...]) -> ca.Function:
    form = FORMS[form_name](model)
    dynamics = form.dynamics()
    duration, p, h = ca.SX.sym("T"), form.model.parameters.symbol("p"), ca.SX.sym("h")

    def rates(x, u, s):
        dx, dj = dynamics(x, u, duration, p)
        return h * dx, h * dj

    return rk4_resimulator(
        "resimulate_interval", form.n_states, 1, roots, {"T": duration, "p": p, "h": h}, rates
    )


def rk4_resimulator(
    name: str,
    n_states: int,
    n_controls: int,
    roots: tuple[float, ...],
    data: dict[str, ca.SX],
    rates: Callable,
    substeps: int = SUBSTEPS,
    dense: bool = False,
) -> ca.Function:
    """One interval ``(X, U, *data) -> (X_end, J, lowest[, X_steps])`` by :func:`rk4` in
    ``substeps`` steps.

    Parameters
    ----------
    name : str
        Name of the Function.
    n_states, n_controls : int
        Sizes of the state and of the control.
    roots : tuple of float
        Interval-local times of the control values ``U`` (``n_controls × len(roots)``,
        column-major); the control between them is their Lagrange polynomial.
    data : dict
        Named symbols of the interval's other inputs, in order (duration, parameters, width).
    rates : callable
        ``rates(X, u, s) -> (dX/ds, dJ/ds)`` in the symbols of ``data``.
    substeps : int
        RK4 steps in the interval.
    dense : bool
        Whether to output ``X_steps`` too: the state at the end of each step
        (``n_states × substeps``).

    Returns
    -------
    casadi.Function
        With outputs the end state, the cost ``J``, the least last state at the step ends
        (the speed of the glide: ``v -> 0`` shows there) and, if ``dense``, ``X_steps``.
    """
    states = ca.SX.sym("X", n_states)
    controls = ca.SX.sym("U", n_controls * len(roots))
    values = ca.reshape(controls, n_controls, len(roots))

    # The control at the 2 substeps + 1 distinct times of the stages, each built once (at
    # the same binary fractions k / (2 substeps) as the stages' times for 8 or 16 substeps).
    times = np.arange(2 * substeps + 1) / (2 * substeps)
    at_times = ca.mtimes(values, ca.DM(lagrange_matrix(np.array(roots), times).T))

    def control_rates(x, s):
        return rates(x, at_times[:, round(s * 2 * substeps)], s)

    end, cost, ends = rk4(control_rates, states, substeps)
    steps = ca.horzcat(*ends)
    outputs = {"X_end": end, "J": cost, "lowest": ca.mmin(steps[-1, :])}
    if dense:
        outputs["X_steps"] = steps
    return ca.Function(
        name,
        [states, controls, *data.values()],
        list(outputs.values()),
        ["X", "U", *data],
        list(outputs),
    )


#: RK4 sub-steps per interval of the verification of any model. On the climb the end-state
#: miss is 6.0e-8 at 320 intervals and 2.402e-6 at 80, where CVODES at tolerances 1e-12 /
#: 1e-11 gave 5.2e-8 and 2.396e-6: the integration error stays below 1e-8, far under
#: ``verify_tol``.
MODEL_SUBSTEPS = 16


#: RK4 steps per interval of the dense re-simulation (:func:`dense_model_resimulator`), each
#: step's end a sample of the path: more than :data:`MODEL_SUBSTEPS`, so the path is at least
#: as accurate as the verification's end state.
DENSE_POINTS = 20


@bounded_cache
def model_interval_resimulator(
    model: OptimalControlModel,
    roots: tuple[float, ...],
    substeps: int = MODEL_SUBSTEPS,
    dense: bool = False,
) -> ca.Function:
    """One interval of any model by :func:`rk4_resimulator` in ``substeps`` steps:
    ``(X = ζ, U, t0, dt, p, offset, scale) -> (X_end, J, lowest[, X_steps])``.

    ``U`` (``n_u × d``, column-major) are the control values at ``roots`` of the interval's
    local time ``s ∈ [0, 1]``; ``dζ/ds = Δt f(t0 + Δt s, offset + scale ζ, u, p) / scale``;
    ``dense`` adds the state at each step's end (``X_steps``).
    """
    nz = len(model.states)
    data = {
        "t0": ca.SX.sym("t0"),
        "dt": ca.SX.sym("dt"),
        "p": model.parameters.symbol("p"),
        "offset": ca.SX.sym("offset", nz),
        "scale": ca.SX.sym("scale", nz),
    }

    rate = _model_rate(model, data)

    def rates(zeta, u, s):
        return rate(zeta, u, s, *data.values()), 0

    name = f"resimulate_{model.name}"
    return rk4_resimulator(name, nz, len(model.controls), roots, data, rates, substeps, dense)


def _model_rate(model: OptimalControlModel, data: dict[str, ca.SX]) -> ca.Function:
    """``(ζ, u, s, t0, dt, p, offset, scale) -> Δt f(t0 + Δt s, offset + scale ζ, u, p) /
    scale`` as one SX function: called on symbols it is inlined by CasADi in one call, where
    the same expressions built operation by operation from Python took most of the
    re-simulator's build (64 evaluations of the rates for 16 RK4 steps)."""
    zeta, u, s = (
        ca.SX.sym("zeta", len(model.states)),
        ca.SX.sym("u", len(model.controls)),
        ca.SX.sym("s"),
    )
    time, state = data["t0"] + data["dt"] * s, data["offset"] + data["scale"] * zeta
    f, _ = model.dynamics(time, state, u, data["p"])
    return ca.Function("rate", [zeta, u, s, *data.values()], [data["dt"] * f / data["scale"]])


@bounded_cache
def chained_model_resimulator(
    model: OptimalControlModel, roots: tuple[float, ...], intervals: int
) -> ca.Function:
    """:func:`model_interval_resimulator` over ``intervals`` chained intervals (``mapaccum``),
    built once per model, roots and number of intervals."""
    return model_interval_resimulator(model, roots).mapaccum(intervals)


@bounded_cache
def dense_model_resimulator(
    model: OptimalControlModel, roots: tuple[float, ...], intervals: int, points: int
) -> ca.Function:
    """:func:`model_interval_resimulator` in ``points`` steps per interval with the state at
    each step's end (``X_steps``, a column per step, ``points`` per interval), over
    ``intervals`` chained intervals (``mapaccum``)."""
    return model_interval_resimulator(model, roots, points, True).mapaccum(intervals)

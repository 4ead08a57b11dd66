"""The Pontryagin system of the graph form written in the paper's variables (docs/model.md §4-5).

The paper's indirect method works with ``z = (y, y', v, λ)``: height, slope, speed and the
multiplier ``λ`` of constraint (12). Everything here is derived from the graph-form model
(:func:`~brach_ocp.model.glide.graph_model` of a glide-family model) and its Hamiltonian
``ℋ = L + p_y f_y + p_v f_v`` by automatic differentiation (:meth:`OptimalControlModel.pontryagin
<brach_ocp.model.ocp.OptimalControlModel.pontryagin>`), through the relations of §5:

* ``p_v = -λ v``;
* ``p_y`` from the stationarity ``∂ℋ/∂y' = 0`` (linear in the costates);
* ``C = -p_y`` and ``H = -ℋ`` (the paper's first integrals).

Written back in these variables, the system is system (24) as printed in the paper (a test
checks it), and it stays right for a height-dependent drag ``r(v, y)`` where ``C`` is no longer
constant.
"""

from __future__ import annotations

import casadi as ca

from brach_ocp.cache import bounded_cache
from brach_ocp.model.glide import graph_model
from brach_ocp.model.ocp import OptimalControlModel


def _paper_variables(time_model: OptimalControlModel) -> dict[str, ca.SX]:
    """Symbols ``z = (y, y', v, λ)`` and ``p``, with the costates and the Pontryagin terms."""
    model = graph_model(time_model)
    z, p = ca.SX.sym("z", 4), model.parameters.symbol("p")
    y, slope, v, lam = z[0], z[1], z[2], z[3]
    states = ca.vertcat(y, v)
    costate_y, costate_v = ca.SX.sym("p_y"), -lam * v
    unknown = ca.vertcat(costate_y, costate_v)
    stationarity = model.pontryagin(0, states, unknown, slope, p)[3]
    costate_y_value = -ca.substitute(stationarity, costate_y, 0) / ca.jacobian(
        stationarity, costate_y
    )
    costates = ca.vertcat(costate_y_value, costate_v)
    hamiltonian, rate, d_costate, _, d_slope = model.pontryagin(0, states, costates, slope, p)
    running = model.dynamics(0, states, slope, p)[1]
    return {
        "z": z, "p": p, "v": v, "lam": lam, "rate": rate, "running": running,
        "costates": costates, "d_costate": d_costate, "d_slope": d_slope, "H": hamiltonian,
    }  # fmt: skip


@bounded_cache
def euler_lagrange(model: OptimalControlModel) -> ca.Function:
    """System (24): ``(z, p) -> (z', dt/dx)`` with ``z = (y, y', v, λ)``.

    ``λ' = d(-p_v / v)/dx`` with ``p_v'`` from ``-∂ℋ/∂v`` and ``y''`` from ``d/dx ∂ℋ/∂y' = 0``.
    """
    s = _paper_variables(model)
    v, rate = s["v"], s["rate"]
    d_lam = -(s["d_costate"][1] * v - s["costates"][1] * rate[1]) / v**2
    rhs = ca.cse(ca.vertcat(rate[0], s["d_slope"], rate[1], d_lam))  # shared subexpressions once
    return ca.Function(
        f"euler_lagrange_{model.name}",
        [s["z"], s["p"]],
        [rhs, s["running"]],
        ["z", "p"],
        ["dz_dx", "dt_dx"],
    )


@bounded_cache
def first_integrals(model: OptimalControlModel) -> ca.Function:
    """The paper's ``C = -p_y`` and ``H = -ℋ`` along an extremal: ``(z, p) -> (C, H)``.

    ``H`` is constant because the graph form is autonomous in ``x``; ``C`` only where ``y`` is
    cyclic (a law free of ``y``; docs/model.md §5).
    """
    s = _paper_variables(model)
    values = ca.vertcat(-s["costates"][0], -s["H"])
    name = f"first_integrals_{model.name}"
    return ca.Function(name, [s["z"], s["p"]], [values], ["z", "p"], ["CH"])

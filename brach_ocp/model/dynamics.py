"""The equations of motion, the cost and the Euler equations, each written once in CasADi.

Every method builds on these Functions:

* :func:`tangential_acceleration` -- the kinetic-energy theorem (11): ``dv/dt = -g sin θ - r(v)``;
* :func:`graph_ode` -- the paper's graph form in ``x``: ``y' = u``, ``v'`` from constraint (12),
  and the time integrand ``F = s / v`` of (16);
* :func:`time_ode` -- the equivalent time-domain form, states ``(x, y, v)``, control ``θ``;
* :func:`euler_lagrange` -- system (24) for ``z = (y, y', v, λ)``, derived by automatic
  differentiation of ``F* = F + λ G`` (20) for any drag law;
* :func:`first_integrals` -- ``C = ∂F*/∂y'`` and ``H = y' C + λ v v' - F`` (model.md).
"""

from __future__ import annotations

from functools import cache

import casadi as ca

from brach_ocp.model.drag import DragLaw


def tangential_acceleration(law: DragLaw, v, sin_theta, c, g):
    """Tangential acceleration ``dv/dt = -g sin θ - r(v)`` (kinetic-energy theorem (11))."""
    return -g * sin_theta - law(v, c)


def constraint_g(law: DragLaw, slope, v, dv_dx, c, g):
    """Non-holonomic constraint (12): ``G = v v' + g y' + r(v) s`` (zero on a trajectory)."""
    s = ca.sqrt(1 + slope**2)
    return v * dv_dx - s * tangential_acceleration(law, v, slope / s, c, g)


def time_integrand(slope, v):
    """Integrand (16) of the flight time (1): ``F = sqrt(1 + y'²) / v``."""
    return ca.sqrt(1 + slope**2) / v


@cache
def graph_ode(law: DragLaw) -> ca.Function:
    """Graph form in ``x``: ``(y, v, u, c, g) -> (y', v', dt/dx)``.

    ``v'`` solves constraint (12) ``G = 0``, which is linear in ``v'``.
    """
    y, v, u, c, g = (ca.SX.sym(n) for n in ("y", "v", "u", "c", "g"))
    dv = ca.SX.sym("dv")
    constraint = constraint_g(law, u, v, dv, c, g)
    dv_dx = -ca.substitute(constraint, dv, 0) / ca.jacobian(constraint, dv)
    return ca.Function(
        f"graph_ode_{law.name}",
        [y, v, u, c, g],
        [u, ca.simplify(dv_dx), time_integrand(u, v)],
        ["y", "v", "u", "c", "g"],
        ["dy_dx", "dv_dx", "dt_dx"],
    )


@cache
def time_ode(law: DragLaw) -> ca.Function:
    """Time form: ``(x, y, v, θ, c, g) -> (ẋ, ẏ, v̇)`` with ``θ`` the path angle."""
    x, y, v, theta, c, g = (ca.SX.sym(n) for n in ("x", "y", "v", "theta", "c", "g"))
    dv_dt = tangential_acceleration(law, v, ca.sin(theta), c, g)
    return ca.Function(
        f"time_ode_{law.name}",
        [x, y, v, theta, c, g],
        [v * ca.cos(theta), v * ca.sin(theta), dv_dt],
        ["x", "y", "v", "theta", "c", "g"],
        ["dx_dt", "dy_dt", "dv_dt"],
    )


def _augmented_integrand(law: DragLaw) -> dict[str, ca.SX]:
    """Symbols and ``F* = F + λ G`` (20), with ``v'`` a free symbol ``dv``."""
    names = ("y", "slope", "v", "lam", "c", "g", "dv")
    sym = {name: ca.SX.sym(name) for name in names}
    constraint = constraint_g(law, sym["slope"], sym["v"], sym["dv"], sym["c"], sym["g"])
    sym["G"] = constraint
    sym["F*"] = time_integrand(sym["slope"], sym["v"]) + sym["lam"] * constraint
    sym["dv_dx"] = graph_ode(law)(0, sym["v"], sym["slope"], sym["c"], sym["g"])[1]
    sym["z"] = ca.vertcat(sym["y"], sym["slope"], sym["v"], sym["lam"])
    return sym


@cache
def euler_lagrange(law: DragLaw) -> ca.Function:
    """System (24): ``(z, c, g) -> (z', dt/dx)`` with ``z = (y, y', v, λ)``.

    Derived, not retyped: ``v'`` from ``G = 0``; ``λ'`` from the ``v`` Euler equation
    ``∂F*/∂v - d/dx (λ ∂G/∂v') = 0``; ``y''`` from ``dC/dx = 0`` with ``C = ∂F*/∂y'`` (the
    ``y`` equation, since ``F*`` does not depend on ``y``).
    """
    s = _augmented_integrand(law)
    slope, v, lam, dv = s["slope"], s["v"], s["lam"], s["dv"]
    weight = ca.jacobian(s["G"], dv)  # ∂G/∂v' = v
    d_lam = (ca.jacobian(s["F*"], v) - lam * ca.jacobian(weight, v) * dv) / weight
    first_integral = ca.jacobian(s["F*"], slope)
    curvature = -(
        ca.jacobian(first_integral, v) * dv + ca.jacobian(first_integral, lam) * d_lam
    ) / ca.jacobian(first_integral, slope)
    rhs = ca.substitute(ca.vertcat(slope, curvature, dv, d_lam), dv, s["dv_dx"])
    return ca.Function(
        f"euler_lagrange_{law.name}",
        [s["z"], s["c"], s["g"]],
        [ca.simplify(rhs), time_integrand(slope, v)],
        ["z", "c", "g"],
        ["dz_dx", "dt_dx"],
    )


@cache
def first_integrals(law: DragLaw) -> ca.Function:
    """First integrals along an extremal: ``(z, c, g) -> (C, H)`` (model.md, section 3).

    ``C = ∂F*/∂y'`` and ``H = y' ∂F*/∂y' + v' ∂F*/∂v' - F*``, evaluated with ``G = 0``.
    """
    s = _augmented_integrand(law)
    first_integral = ca.jacobian(s["F*"], s["slope"])
    hamiltonian = s["slope"] * first_integral + s["dv"] * ca.jacobian(s["F*"], s["dv"]) - s["F*"]
    values = ca.substitute(ca.vertcat(first_integral, hamiltonian), s["dv"], s["dv_dx"])
    return ca.Function(
        f"first_integrals_{law.name}", [s["z"], s["c"], s["g"]], [values], ["z", "c", "g"], ["CH"]
    )

"""The one fixed-step integrator of the direct methods: classical Runge-Kutta of order 4.

Multiple shooting integrates its intervals with it, collocation and multiple shooting
re-simulate their solved controls with it (docs/model.md §9), and the spline method of the
paper's section 4 steps the speed along the spline with it (30)-(31). Each caller gives the
rates of its own scaled variables on the interval-local time ``s ∈ [0, 1]``; the integrator
adds the cost as a quadrature and can evaluate the rates at lifted stage states instead of
the formulas (the lifted multiple shooting).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

#: The rates ``(dX/ds, dJ/ds)`` at the state and the interval-local time ``s``.
Rates = Callable[[Any, Any], tuple[Any, Any]]


def rk4(
    rates: Rates, state: Any, steps: int, stage: Callable[[Any], Any] | None = None
) -> tuple[Any, Any, list]:
    """Integrate ``dX/ds = f(X, s)`` and ``dJ/ds = L(X, s)`` over ``s ∈ [0, 1]``.

    Parameters
    ----------
    rates : callable
        ``rates(X, s) -> (f, L)``, symbolic (SX, MX) or numeric.
    state : casadi or array
        ``X`` at ``s = 0``.
    steps : int
        Number of equal RK4 steps.
    stage : callable, optional
        ``stage(X) -> X'``: the state at which the rates are evaluated, for every evaluation
        point after the first (lifted multiple shooting passes a new decision variable and
        records the defect ``X' - X``); by default the point itself.

    Returns
    -------
    tuple
        The state at ``s = 1``, the quadrature ``J``, and the state at the end of each step.
    """
    at = stage or (lambda point: point)
    h, cost, ends = 1.0 / steps, 0, []
    for k in range(steps):
        s = k * h
        if k:
            state = at(state)
        k1, j1 = rates(state, s)
        k2, j2 = rates(at(state + 0.5 * h * k1), s + 0.5 * h)
        k3, j3 = rates(at(state + 0.5 * h * k2), s + 0.5 * h)
        k4, j4 = rates(at(state + h * k3), s + h)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        cost = cost + h / 6 * (j1 + 2 * j2 + 2 * j3 + j4)
        ends.append(state)
    return state, cost, ends

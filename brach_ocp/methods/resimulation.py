"""Re-simulation of a direct solution from its control, for verification and error estimates.

The collocated control polynomial of each interval is integrated again with classical RK4
(:func:`~brach_ocp.methods.integration.rk4`) on a fine sub-grid, from the initial state only
(no reset at the nodes). The mismatch between the re-simulated and the transcribed cost and
end state estimates the discretization error.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.direct import lagrange_matrix
from brach_ocp.methods.integration import rk4
from brach_ocp.model.forms import FORMS, Form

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
    roots = np.array(roots)
    dynamics = form.dynamics()
    states = ca.SX.sym("X", form.n_states)
    controls = ca.SX.sym("U", len(roots))
    duration = ca.SX.sym("T")
    p = form.model.parameters.symbol("p")
    h = ca.SX.sym("h")

    def rates(x, s):
        u = ca.dot(ca.DM(lagrange_matrix(roots, np.array([s]))[0]), controls)
        dx, dj = dynamics(x, u, duration, p)
        return h * dx, h * dj

    x, cost, ends = rk4(rates, states, SUBSTEPS)
    lowest = ca.mmin(ca.horzcat(*ends)[-1, :])
    return ca.Function(
        "resimulate_interval",
        [states, controls, duration, p, h],
        [x, cost, lowest],
        ["X", "U", "T", "p", "h"],
        ["X_end", "J", "lowest"],
    )

"""The peer every brach-ocp timing is measured against: a plain CasADi Opti script.

What a user writes without the package: the graph form ``y(x)`` of docs/model.md §3 (states
``y, v``, control the slope ``u = y'``, cost ``∫ sqrt(1 + u²) / v dx``, ``dv/dx = -(g u + r(v)
sqrt(1 + u²)) / v``) transcribed by Legendre collocation of degree 3 on ``N`` uniform
intervals, with a straight-line guess, solved by Ipopt (tol 1e-10). No verification, no error
estimate, no refinement. Run alone it prints the paper's nine times.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

LAWS = {
    "constant": lambda v, c: c,
    "linear": lambda v, c: c * v,
    "quadratic": lambda v, c: c * v**2,
}


class PlainScript:
    """One Opti collocation problem of ``law`` on ``intervals`` uniform intervals (paper data)."""

    def __init__(self, law: str, intervals: int, x1=2000.0, dy=0.0, v0=200.0, g=9.81) -> None:
        d, length = 3, x1
        tau = np.append(0, ca.collocation_points(d, "legendre"))
        C, D, B = np.zeros((d + 1, d + 1)), np.zeros(d + 1), np.zeros(d + 1)
        for j in range(d + 1):
            p = np.poly1d([1])
            for r in range(d + 1):
                if r != j:
                    p *= np.poly1d([1, -tau[r]]) / (tau[j] - tau[r])
            D[j], C[j], B[j] = p(1.0), np.polyder(p)(tau), np.polyint(p)(1.0)
        opti = self.opti = ca.Opti()
        self.c = opti.parameter()
        h = length / intervals
        y, v = opti.variable(intervals + 1), opti.variable(intervals + 1)
        cost = 0
        opti.subject_to([y[0] == 0, v[0] == v0, y[-1] == dy])
        for k in range(intervals):
            yc, vc, uc = opti.variable(d), opti.variable(d), opti.variable(d)
            Y, V = ca.vertcat(y[k], yc), ca.vertcat(v[k], vc)
            for j in range(1, d + 1):
                root = ca.sqrt(1 + uc[j - 1] ** 2)
                opti.subject_to(ca.dot(C[:, j], Y) == h * uc[j - 1])
                rate = -(g * uc[j - 1] + LAWS[law](V[j], self.c) * root) / V[j]
                opti.subject_to(ca.dot(C[:, j], V) == h * rate)
                cost += B[j] * h * root / V[j]
                opti.set_initial(vc[j - 1], v0)
                opti.subject_to(V[j] >= 1e-3)
            opti.subject_to(y[k + 1] == ca.dot(D, Y))
            opti.subject_to(v[k + 1] == ca.dot(D, V))
        opti.set_initial(v, v0)
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10})
        self.cost = cost

    def solve(self, c: float, warm: ca.OptiSol | None = None) -> float:
        """The minimum time for coefficient ``c``, from ``warm``'s primal values if given."""
        self.opti.set_value(self.c, c)
        if warm is not None:
            self.opti.set_initial(warm.value_variables())
        self.solution = self.opti.solve()
        return float(self.solution.value(self.cost))


if __name__ == "__main__":
    for law, coefficients in {
        "constant": (1.0, 2.0, 4.0),
        "linear": (0.005, 0.01, 0.02),
        "quadratic": (2.5e-5, 5e-5, 1e-4),
    }.items():
        script = PlainScript(law, 20)
        print(law, [f"{script.solve(c):.10f}" for c in coefficients])

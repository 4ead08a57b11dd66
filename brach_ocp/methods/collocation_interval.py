"""One collocation interval, built once and differentiated once for every mesh (its width is an
input): the scheme of the collocation polynomial, and the interval's SX functions of any
model (:mod:`~brach_ocp.methods.ocp_collocation`; the glide's forms are models too), with
their derivatives
(:mod:`~brach_ocp.methods.interval_derivatives`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.interval_derivatives import (
    IntervalDerivatives,
    IntervalFunction,
    interval_derivatives,
)
from brach_ocp.methods.ocp_common import Scaling
from brach_ocp.model.ocp import OptimalControlModel


@dataclass(frozen=True)
class CollocationScheme:
    """Coefficients of the collocation polynomial on ``[0, 1]`` (``τ_0 = 0`` plus ``d`` roots)."""

    tau: np.ndarray  # d + 1 nodes, tau[0] = 0
    derivative: np.ndarray  # C[j, r] = ℓ_j'(τ_r)
    end: np.ndarray  # D[j] = ℓ_j(1)
    weights: np.ndarray  # B[j] = ∫ ℓ_j over the d roots (quadrature weights)
    integration: np.ndarray  # A[r, j] = ∫_0^{τ_r} of the basis on the roots

    @classmethod
    def make(cls, degree: int, points: str) -> CollocationScheme:
        """Build the scheme of ``degree`` on ``points`` ('legendre' or 'radau')."""
        roots = np.array(ca.collocation_points(degree, points))
        tau = np.concatenate([[0.0], roots])
        derivative = np.zeros((degree + 1, degree + 1))
        end = np.zeros(degree + 1)
        for j in range(degree + 1):
            basis = np.poly1d([1.0])
            for r in range(degree + 1):
                if r != j:
                    basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
            end[j] = basis(1.0)
            derivative[j] = np.polyder(basis)(tau)
        integration = np.zeros((degree + 1, degree))
        for j in range(degree):
            basis = np.poly1d([1.0])
            for r in range(degree):
                if r != j:
                    basis *= np.poly1d([1.0, -roots[r]]) / (roots[j] - roots[r])
            antiderivative = np.polyint(basis)
            integration[:, j] = antiderivative(np.concatenate([tau, [1.0]])[1:]) - antiderivative(0)
        return cls(tau, derivative, end, integration[-1], integration[:-1])

    def points(self, mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions of the nodes and of the inner points (interval by interval) on the mesh
        of interval widths ``mesh`` (summing to one)."""
        nodes = np.concatenate([[0.0], np.cumsum(mesh)])
        nodes[-1] = 1.0
        inner = nodes[:-1, None] + mesh[:, None] * self.tau[None, 1:]
        return nodes, inner.ravel()

    @property
    def ends_on_node(self) -> bool:
        """Whether the last root is the interval's end (Radau): the state there is the next
        node's and the control there is collocated, not extrapolated."""
        return bool(self.tau[-1] == 1.0)


@dataclass(frozen=True)
class IntervalFunctions:
    """The SX functions of one collocation interval of width ``h_k`` in ``τ``, for any mesh.

    Attributes
    ----------
    constraints : IntervalFunction
        ``(ζ_k, ζ_{k+1}, inner, U, Θ, p, τ_k, h_k) -> (defects, continuity, path)`` in scaled
        variables (docs/model.md §9, :mod:`~brach_ocp.methods.ocp_collocation`).
    cost : IntervalFunction
        ``(inner, U, Θ, p, τ_k, h_k) -> ∫ L ds / t_ref`` over the interval (the quadrature of
        the collocation points, Gauss or Radau; ``t_ref`` the cost's reference,
        :class:`~brach_ocp.methods.ocp_common.Scaling`).
    derivatives : IntervalDerivatives
        Those of the constraints and of the cost with respect to ``(ζ_k, ζ_{k+1}, inner, U,
        Θ)``.
    """

    constraints: IntervalFunction
    cost: IntervalFunction
    derivatives: IntervalDerivatives


@bounded_cache
def interval_functions(
    model: OptimalControlModel, path_constraints: tuple, degree: int, points: str = "legendre"
) -> IntervalFunctions:
    """The interval of ``model`` with ``path_constraints``, ``degree`` and collocation
    ``points`` (``"legendre"`` or ``"radau"``), built and differentiated once for every mesh (the
    width is an input).

    With Radau points the last collocation point is the end node: the continuity row reads
    ``ζ_{k+1} = ζ_{k,d}`` (``D = (0, …, 0, 1)``), the dynamics and path constraints hold at
    the end node with the interval's last control, and the cost is the Radau quadrature
    (docs/aircraft.md §1).

    Common subexpressions are merged (``ca.cse``) before and after differentiating: the
    model's expressions repeat some (a table evaluated twice), and merging them made the
    climb's Hessian a third smaller (docs/aircraft.md §2).
    """
    scheme = CollocationScheme.make(degree, points)
    nz, nu = len(model.states), len(model.controls)
    first, last = ca.SX.sym("z0", nz), ca.SX.sym("z1", nz)
    inner, controls = ca.SX.sym("zc", nz, degree), ca.SX.sym("u", nu, degree)
    duration, p, tau0 = ca.SX.sym("T"), model.parameters.symbol("p"), ca.SX.sym("tau0")
    width = ca.SX.sym("h")
    scaling = Scaling.symbolic(model, p)
    z = scaling.state_offset + scaling.state_scale * inner
    u = scaling.control_offset + scaling.control_scale * controls
    times = duration * scaling.time_scale * (tau0 + width * ca.DM(scheme.tau[1:]).T)
    rates, _ = model.dynamics.map(degree)(times, z, u, p)
    block = ca.horzcat(first, inner)
    defects = width * duration * scaling.time_scale * rates / scaling.state_scale - ca.mtimes(
        block, scheme.derivative[:, 1:]
    )
    continuity = last - ca.mtimes(block, scheme.end)
    path = path_values(model, path_constraints, times, z, u, p)
    outputs = ca.cse(ca.vertcat(ca.vec(defects), continuity, ca.vec(path)))
    running = ca.vertcat(
        *(
            model.cost(
                times[j],
                model.states.split(z[:, j]),
                model.controls.split(u[:, j]),
                model.parameters.split(p),
            )
            for j in range(degree)
        )
    )
    span_per_cost = scaling.time_scale / scaling.cost_scale  # 1 for a model in time
    cost = ca.cse(width * duration * span_per_cost * ca.dot(running, ca.DM(scheme.weights)))
    inputs = [first, last, ca.vec(inner), ca.vec(controls), duration, p, tau0, width]
    splits = [int(k) for k in np.cumsum((0, nz * degree, nz, len(path_constraints) * degree))]
    return IntervalFunctions(
        constraints=IntervalFunction.make("interval", inputs, ca.vertsplit(outputs, splits)),
        cost=IntervalFunction.make("interval_cost", inputs[2:], [cost]),
        derivatives=interval_derivatives(inputs, outputs, cost),
    )


def path_values(model, path_constraints, times, z, u, p) -> ca.SX:
    """Path constraints at every point (a column of ``times``, ``z``, ``u``, ``p``; symbols or
    numbers), one row per constraint."""
    if not path_constraints:
        return ca.SX(0, times.shape[1])
    s, zs, us, ps = (
        ca.SX.sym("s"),
        model.states.symbol("z"),
        model.controls.symbol("u"),
        model.parameters.symbol("p"),
    )
    args = (s, model.states.split(zs), model.controls.split(us), model.parameters.split(ps))
    values = ca.vertcat(*(c.expression(*args) for c in path_constraints))
    function = ca.Function("path", [s, zs, us, ps], [values])
    return function.map(times.shape[1])(times, z, u, p)

"""Ipopt's derivatives of a collocation NLP, assembled from those of one interval.

Both collocation transcriptions (the glide's, :mod:`~brach_ocp.methods.collocation_nlp`, and the
generic pipeline's, :mod:`~brach_ocp.methods.ocp_collocation`) stack their variables as the
blocks ``nodes`` (states at the ``N + 1`` nodes), ``inner`` (states at the collocation points),
``controls`` and ``duration``, and their constraints block by block, each block a column (or
``d`` columns) per interval; a continuous control (the generic multiple shooting's,
:mod:`~brach_ocp.methods.ocp_multiple_shooting`) has ``N q + 1`` columns, interval ``k`` those
from ``k q`` to ``(k + 1) q``, its end columns shared with its neighbours. Every constraint row
then belongs to one interval and depends only on that interval's ``(ζ_k, ζ_{k+1}, inner, U,
Θ)``. The constraint Jacobian's nonzeros
are the intervals' own, permuted; the Lagrangian Hessian's add up where intervals share a
variable (the duration). Differentiating one interval in SX and mapping the result over the
intervals (docs/aircraft.md §1) builds in time linear in ``N`` and spares CasADi the sparsity
detection and colouring of the whole NLP's derivatives: for the glide's SX NLP on 640
intervals they took 1.3 s of the ``nlpsol`` creation, growing faster than ``N``. (CasADi's
own MX derivatives of the mapped interval seed it with one direction per column colour,
about 30, which made the climb's constraint Jacobian 4.5 times as costly to evaluate.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from brach_ocp.methods.layout import Layout

#: Number of the interval inputs ``(ζ_k, ζ_{k+1}, inner, U, Θ)`` that are NLP variables; the
#: inputs after them (problem data, mesh) are parameters.
DECISIONS = 5

#: Intervals per call of a mapped interval function (:class:`IntervalFunction`).
BLOCK = 8


@dataclass(frozen=True)
class IntervalFunction:
    """An SX function of one interval, and the same of :data:`BLOCK` intervals side by side.

    Every call of a function mapped over the intervals costs about 0.2 µs besides its
    instructions, as much as a glide interval's constraints take: the intervals are
    evaluated :data:`BLOCK` at a time by the block function mapped over the mesh, the rest
    one by one.

    Attributes
    ----------
    single : casadi.Function
        The function of one interval.
    block : casadi.Function
        The same on :data:`BLOCK` intervals (inputs and outputs a column per interval).
    """

    single: ca.Function
    block: ca.Function

    @classmethod
    def make(cls, name: str, inputs: list[ca.SX], outputs: list[ca.SX]) -> IntervalFunction:
        """The interval function ``name`` of ``inputs`` (symbols) to ``outputs``."""
        single = ca.Function(name, inputs, outputs)
        return cls(single, single.map(BLOCK).expand())

    def __call__(self, arguments: Sequence, intervals: int, threads: int = 1) -> list:
        """The outputs on ``intervals`` intervals, a column per interval, from ``arguments``
        with a column per interval, or one value for all; on ``threads`` threads."""
        blocks, rest = divmod(intervals, BLOCK)
        pieces = []
        if blocks:
            block = self._columns(arguments, 0, blocks * BLOCK)
            pieces.append(_outputs(_mapped(self.block, blocks, threads), block))
        if rest:
            remaining = self._columns(arguments, blocks * BLOCK, intervals)
            pieces.append(_outputs(_mapped(self.single, rest, threads), remaining))
        return [ca.horzcat(*outputs) for outputs in zip(*pieces, strict=True)]

    def _columns(self, arguments: Sequence, first: int, last: int) -> list:
        """The arguments of the intervals ``first`` to ``last - 1``; one for all, whole."""
        columns = []
        for k, argument in enumerate(arguments):
            width = self.single.size2_in(k)
            whole = argument.shape[1] == width
            columns.append(argument if whole else argument[:, first * width : last * width])
        return columns


def _outputs(function: ca.Function, arguments: list) -> list:
    """The outputs of ``function`` on ``arguments``, as a list."""
    outputs = function(*arguments)
    return list(outputs) if isinstance(outputs, tuple) else [outputs]


@dataclass(frozen=True)
class IntervalDerivatives:
    """The nonzeros of one interval's derivatives and where they sit.

    Attributes
    ----------
    gradient : IntervalFunction
        The interval inputs ``->`` its cost and the nonzeros of the cost's gradient with
        respect to its :data:`DECISIONS` first inputs.
    jacobian : IntervalFunction
        The interval inputs ``->`` its constraints (stacked) and the nonzeros of their
        Jacobian with respect to the same inputs.
    hessian : IntervalFunction
        The interval inputs, then ``σ`` and ``λ`` ``->`` the nonzeros of the upper triangle of
        the Hessian of ``σ cost + λᵀ constraints`` with respect to the same inputs.
    gradient_pattern, jacobian_pattern, hessian_pattern : casadi.Sparsity
        The local sparsity of those nonzeros.
    """

    gradient: IntervalFunction
    jacobian: IntervalFunction
    hessian: IntervalFunction
    gradient_pattern: ca.Sparsity
    jacobian_pattern: ca.Sparsity
    hessian_pattern: ca.Sparsity


def interval_derivatives(inputs: list[ca.SX], outputs: ca.SX, cost: ca.SX) -> IntervalDerivatives:
    """Differentiate one interval: its constraints ``outputs`` and its ``cost``, SX expressions
    of the symbols ``inputs`` (the :data:`DECISIONS` variables first).

    Common subexpressions of the derivatives are merged (``ca.cse``). The value and its
    derivative come from one function: mapped, it is called once per interval, not twice.
    """
    decisions = ca.vertcat(*inputs[:DECISIONS])
    lam, sigma = ca.SX.sym("lam", outputs.numel()), ca.SX.sym("sigma")
    gradient = ca.cse(ca.gradient(cost, decisions))
    jacobian = ca.cse(ca.jacobian(outputs, decisions))
    lagrangian = sigma * cost + ca.dot(lam, outputs)
    hessian = ca.cse(ca.triu(ca.hessian(lagrangian, decisions)[0]))
    return IntervalDerivatives(
        gradient=IntervalFunction.make(
            "interval_grad", inputs, [cost, ca.vertcat(*gradient.nonzeros())]
        ),
        jacobian=IntervalFunction.make(
            "interval_jac", inputs, [outputs, ca.vertcat(*jacobian.nonzeros())]
        ),
        hessian=IntervalFunction.make(
            "interval_hess", [*inputs, sigma, lam], [ca.vertcat(*hessian.nonzeros())]
        ),
        gradient_pattern=gradient.sparsity(),
        jacobian_pattern=jacobian.sparsity(),
        hessian_pattern=hessian.sparsity(),
    )


def _mapped(function: ca.Function, intervals: int, threads: int = 1) -> ca.Function:
    """``function`` mapped over the intervals, serially or on ``threads`` threads."""
    if threads > 1:
        return function.map(intervals, "thread", threads)
    return function.map(intervals)


def nlp_derivatives(
    symbols: tuple[ca.MX, ca.MX],
    derivatives: IntervalDerivatives,
    arguments: tuple,
    layouts: tuple[Layout, Layout],
    threads: int = 1,
) -> dict[str, ca.Function]:
    """Ipopt's ``grad_f``, ``jac_g`` and ``hess_lag`` (nlpsol options) of an NLP whose cost
    is the sum of the interval costs and whose constraints are the intervals'.

    Parameters
    ----------
    symbols : tuple of casadi.MX
        The NLP's variables ``x`` and parameters ``p``.
    derivatives : IntervalDerivatives
        Those of one interval.
    arguments : tuple
        The inputs of the interval mapped over the intervals (a column per interval, or one
        value for all).
    layouts : tuple of Layout
        The NLP's variables and constraints (module docstring).
    threads : int
        Threads of the mapped derivatives.

    Returns
    -------
    dict
        The functions ``grad_f``, ``jac_g`` and ``hess_lag``.
    """
    x, p = symbols
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", layouts[1].size)
    f, gradient, g, jacobian, hessian = _assembled_derivatives(
        derivatives, arguments, layouts, (lam_f, lam_g), threads
    )
    return {
        "grad_f": ca.Function("nlp_grad_f", [x, p], [f, gradient], ["x", "p"], ["f", "grad_f_x"]),
        "jac_g": ca.Function("nlp_jac_g", [x, p], [g, jacobian], ["x", "p"], ["g", "jac_g_x"]),
        "hess_lag": ca.Function(
            "nlp_hess_l",
            [x, p, lam_f, lam_g],
            [hessian],
            ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"],
        ),
    }


def _assembled_derivatives(
    derivatives: IntervalDerivatives,
    arguments: tuple,
    layouts: tuple[Layout, Layout],
    multipliers: tuple[ca.MX, ca.MX],
    threads: int,
) -> tuple[ca.MX, ...]:
    """The NLP's cost, its gradient, the constraints, their Jacobian and the upper triangle of
    the Lagrangian's Hessian (``multipliers``: ``σ`` and ``λ``), from the intervals'."""
    variables, constraints = layouts
    columns, rows = _interval_indices(variables, constraints)
    intervals, placed = rows.shape[1], rows.ravel(order="F")
    lam_f, lam_g = multipliers
    lam_local = ca.reshape(lam_g[placed.tolist()], rows.shape[0], intervals)
    costs, grad_values = derivatives.gradient(arguments, intervals, threads)
    values, jac_values = derivatives.jacobian(arguments, intervals, threads)
    (hess_values,) = derivatives.hessian((*arguments, lam_f, lam_local), intervals, threads)
    size, first = variables.size, np.zeros((1, intervals), int)
    return (
        ca.sum2(costs),
        _assembled(derivatives.gradient_pattern, grad_values, columns, first, (size, 1)),
        ca.vec(values)[np.argsort(placed).tolist()],
        _assembled(
            derivatives.jacobian_pattern, jac_values, rows, columns, (constraints.size, size)
        ),
        _assembled(derivatives.hessian_pattern, hess_values, columns, columns, (size, size)),
    )


def _interval_indices(variables: Layout, constraints: Layout) -> tuple[np.ndarray, np.ndarray]:
    """NLP variable indices of each interval's inputs ``(ζ_k, ζ_{k+1}, inner, U, Θ)`` and
    constraint indices of its outputs (the constraint blocks in order): column ``k`` for
    interval ``k``.

    The local order of the inputs follows that of the NLP's variables, so the upper triangle
    of an interval's Hessian lands in the upper triangle of the NLP's.
    """
    blocks = _indices(variables)
    intervals = blocks["nodes"].shape[1] - 1
    columns = np.vstack(
        [
            blocks["nodes"][:, :intervals],
            blocks["nodes"][:, 1:],
            _per_interval(blocks.get("inner", np.zeros((0, intervals), int)), intervals),
            _interval_controls(blocks["controls"], intervals),
            np.tile(blocks["duration"], (1, intervals)),
        ]
    )
    rows = np.vstack([_per_interval(block, intervals) for block in _indices(constraints).values()])
    return columns, rows


def _interval_controls(block: np.ndarray, intervals: int) -> np.ndarray:
    """The controls block as one column per interval: :func:`_per_interval`, or for a block of
    ``N q + 1`` columns (a continuous control) interval ``k``'s columns ``k q`` to
    ``(k + 1) q``, its ends shared with its neighbours, in the order of the variables."""
    width = block.shape[1]
    if width % intervals == 0:
        return _per_interval(block, intervals)
    stride = (width - 1) // intervals
    last = (intervals - 1) * stride + 1
    columns = [block[:, j : j + last : stride] for j in range(stride + 1)]
    return np.vstack(columns)


def _indices(layout: Layout) -> dict[str, np.ndarray]:
    """The vector indices of each block of ``layout``, in the block's shape."""
    blocks = layout.unpack(np.arange(layout.size))
    return {name: block.astype(int) for name, block in blocks.items()}


def _per_interval(block: np.ndarray, intervals: int) -> np.ndarray:
    """A block with ``intervals`` (groups of) columns as one column per interval."""
    return block.reshape(-1, intervals, order="F")


def _assembled(
    pattern: ca.Sparsity, values: ca.MX, rows: np.ndarray, columns: np.ndarray, shape: tuple
) -> ca.MX:
    """The sparse NLP matrix of ``shape`` whose entries are the sums of the intervals'
    ``values`` (nonzeros of the local ``pattern``, a column per interval) placed at the
    NLP ``rows`` and ``columns`` of each interval's local rows and columns."""
    local_rows, local_columns = pattern.get_triplet()
    placed_rows = rows[local_rows, :].ravel(order="F")
    placed_columns = columns[local_columns, :].ravel(order="F")
    keys, entry = np.unique(placed_columns * shape[0] + placed_rows, return_inverse=True)
    summing = ca.DM(
        ca.Sparsity.triplet(keys.size, entry.size, entry.tolist(), list(range(entry.size))), 1.0
    )
    sparsity = ca.Sparsity.triplet(
        shape[0], shape[1], (keys % shape[0]).tolist(), (keys // shape[0]).tolist()
    )
    return ca.MX(sparsity, ca.mtimes(summing, ca.vec(values)))

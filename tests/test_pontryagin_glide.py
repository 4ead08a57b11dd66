"""The generic indirect method (``brach_ocp.methods.pontryagin``) on the glide posed in both its
forms (``form_ocp_problem``, docs/model.md §3): the time form over a free span, the graph form
over the fixed span ``x1 - x0`` (docs/model.md §5), against the glide's own shooting of system
(24)-(25) and the closed-form cycloid; its final-time error estimate; a fixed span of a model of
one's own.
"""

from __future__ import annotations

import math
import re
from functools import cache

import numpy as np
import pytest
from references import GLIDE_CASES, paper_problem, relative

import brach_ocp as bo
from brach_ocp.methods.lagrange import lagrange_matrix
from brach_ocp.methods.pontryagin import solve_pontryagin
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.glide_ocp import form_ocp_problem
from brach_ocp.model.ocp import NamedLayout, OptimalControlModel, Quantity
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Status

FORMS = ("time", "graph")
#: Generic against the glide's indirect final time, relative: the bar of the brief between two
#: shootings at CVODES 1e-12 (measured at most 2.7e-11, time form, and 8.4e-12, graph form).
GLIDE_TIME_RTOL = 1e-9
#: The graph form's ``λ = -p_v / v`` against (24)'s ``z4`` at the same ``x``, relative to
#: ``max |λ|``: both extremals meet their conditions to Newton's 1e-10 on scaled residuals at
#: CVODES 1e-12 (measured at most 1.1e-10 on GLIDE_CASES).
LAMBDA_RTOL = 1e-9
#: The closed-form checks of the fixed-span model below: the extremal at CVODES 1e-12 and
#: Newton's 1e-10 (measured at most 5.4e-11).
LQ_ATOL = 1e-9
#: Fixed span of the model below, in s.
LQ_SPAN = 1.5


@cache
def glide_solutions(case: tuple[str, float]) -> dict[str, bo.Solution]:
    """The glide's own indirect solution and the generic one of each form, each solved."""
    problem = paper_problem(*case)
    solutions = {"glide": bo.solve(problem, "indirect")}
    solutions |= {form: bo.solve(form_ocp_problem(problem, form), "indirect") for form in FORMS}
    for name, solution in solutions.items():
        assert solution.status is Status.SOLVED, f"{name}: {solution.message}"
    return solutions


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("case", GLIDE_CASES, ids=str)
def test_both_forms_give_the_glide_indirect_time(case, form):
    """Within the sum of the two error estimates, and within :data:`GLIDE_TIME_RTOL`."""
    solutions = glide_solutions(case)
    glide, generic = solutions["glide"], solutions[form]
    gap = relative(generic.final_time, glide.final_time)
    estimates = generic.stats["error_estimate"] + glide.stats["error_estimate"]
    assert gap <= estimates, (gap, estimates)
    assert gap <= GLIDE_TIME_RTOL


@pytest.mark.parametrize("form", FORMS)
def test_the_estimate_covers_the_cycloid_error(form):
    problem = paper_problem("none", 0.0)
    solution = glide_solutions(("none", 0.0))[form]
    error = relative(solution.final_time, solve_cycloid(problem).final_time)
    assert error <= solution.stats["error_estimate"], (error, solution.stats["error_estimate"])


def at(nodes: np.ndarray, values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``values`` (on increasing ``nodes``) at ``points`` by the cubic through the four nodes
    around each point: its error, ``O(h⁴)`` on the output grid, stays far below the bars."""
    first = np.clip(np.searchsorted(nodes, points) - 2, 0, nodes.size - 4)
    return np.array(
        [
            (lagrange_matrix(nodes[k : k + 4], [point]) @ values[k : k + 4])[0]
            for k, point in zip(first, points, strict=True)
        ]
    )


@pytest.mark.parametrize("case", GLIDE_CASES, ids=str)
def test_the_graph_form_costate_is_the_multiplier_of_24(case):
    """``λ = -p_v / v`` (docs/model.md §5) from the graph form's ``lambda_v`` sample."""
    solutions = glide_solutions(case)
    glide, samples = solutions["glide"], solutions["graph"].samples
    x = glide.problem.x0 + samples["t"]
    lam = at(x, -samples["lambda_v"] / samples["v"], glide.x)
    gap = np.max(np.abs(lam - glide.lam)) / np.max(np.abs(glide.lam))
    assert gap <= LAMBDA_RTOL


def test_an_estimate_above_the_accuracy_is_not_a_success():
    problem = form_ocp_problem(paper_problem("linear", 0.01), "graph")
    solution = bo.solve(problem, "indirect", accuracy=1e-14)
    assert solution.status is Status.NOT_CONVERGED
    estimate = solution.stats["error_estimate"]
    assert estimate > 1e-14
    assert re.search(rf"estimate {estimate:.3g} above accuracy 1e-14", solution.message)


def test_a_bad_accuracy_is_refused_on_one_line():
    problem = form_ocp_problem(paper_problem(), "graph")
    with pytest.raises(ValueError, match=r"^option 'accuracy' of method 'indirect': .*got 0\.0$"):
        bo.solve(problem, "indirect", accuracy=0.0)


def lq_model() -> OptimalControlModel:
    """``z' = u``, cost ``∫ (z² + u²) / 2 dt``: over a fixed span ``T`` from ``z(0) = 1`` with
    ``z(T)`` free, ``z = cosh(T - t) / cosh T`` and ``λ = sinh(T - t) / cosh T`` (the Riccati
    solution ``λ = tanh(T - t) z``), and ``H = (z² - λ²) / 2 = 1 / (2 cosh² T)``."""
    return OptimalControlModel(
        name="lq",
        independent=Quantity("t", "s"),
        states=NamedLayout((Quantity("z", "m"),)),
        controls=NamedLayout((Quantity("u", "m/s"),)),
        parameters=NamedLayout(()),
        rates=lambda t, z, u, p: {"z": u["u"]},
        cost=lambda t, z, u, p: (z["z"] ** 2 + u["u"] ** 2) / 2,
    )


@pytest.mark.parametrize("segments", [1, 4])
def test_a_fixed_span_of_a_model_of_ones_own(segments):
    """The closed form of :func:`lq_model`; the span, the final time, is exact (estimate 0)."""
    problem = OcpProblem(lq_model(), {}, {"z": 1.0}, {}, duration_bounds=(LQ_SPAN, LQ_SPAN))
    solution = solve_pontryagin(problem, {"lambda_z": 0.5, "u": -0.5}, segments=segments)
    assert solution.status is Status.SOLVED, solution.message
    t, samples = solution.samples["t"], solution.samples
    assert solution.final_time == LQ_SPAN and solution.stats["error_estimate"] == 0.0
    scale = math.cosh(LQ_SPAN)
    assert np.max(np.abs(samples["z"] - np.cosh(LQ_SPAN - t) / scale)) <= LQ_ATOL
    assert np.max(np.abs(samples["lambda_z"] - np.sinh(LQ_SPAN - t) / scale)) <= LQ_ATOL
    assert np.max(np.abs(samples["H"] - 0.5 / scale**2)) <= LQ_ATOL

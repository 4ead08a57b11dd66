"""The glide's hard cases of its own indirect method (tests/test_indirect.py) through the
generic one (``brach_ocp.methods.pontryagin``) on the glide's forms (``form_ocp_problem``,
docs/model.md §3, §5): strong drag, the near-limit constant drag, a user's drag law, a start
from rest; the finer segments a long flight needs, continuation in a model parameter from the
frictionless cycloid, and the failures that name their cause.
"""

from __future__ import annotations

import math
import re
from functools import cache

import pytest
from references import NEAR_LIMIT_C, NEAR_LIMIT_TIME, paper_problem, relative

import brach_ocp as bo
from brach_ocp.methods.pontryagin import costates_from_glide_solution
from brach_ocp.methods.pontryagin.shooting import INTEGRATOR_TOL
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.glide_ocp import form_ocp_problem
from brach_ocp.solution import Status

#: Generic against the glide's indirect final time, relative: the bar of
#: tests/test_pontryagin_glide.py between two shootings at CVODES 1e-12 (measured on the cases
#: below at most 1.1e-11, user law and strong drag, both forms).
GLIDE_TIME_RTOL = 1e-9
#: Generic shooting against collocation, relative (references.DIRECT_INDIRECT_TIME's bar;
#: measured 1.8e-11 at linear c = 0.3, time form).
DIRECT_TIME_RTOL = 1e-9
#: NEAR_LIMIT_TIME's own uncertainty, relative (references.py: collocation's estimate 7.8e-12).
NEAR_LIMIT_RTOL = 1e-11
#: The glide's indirect default accuracy, which the generic method reaches near the
#: constant-drag limit only at a tighter integrator tolerance (its estimate 7.4e-9 at CVODES
#: 1e-12, 7.0e-10 at 1e-13 on 16 segments, graph form; 5.6e-9 and 6.7e-10, time form).
GLIDE_ACCURACY = 1e-9
#: Newton iterations of a solve started from the neighbouring coefficient's extremal (the
#: glide's own bar, tests/test_indirect.py; measured 3 and 4, graph and time form).
WARM_MAX_ITERATIONS = 5
#: A paper case and its neighbour in the drag coefficient (tests/test_indirect.py).
NEAR, NEIGHBOUR = ("quadratic", 5e-5), ("quadratic", 4.5e-5)
#: A strong linear drag on the benchmark's start from rest (measured 1.2e-10 from collocation).
REST_DRAG = ("linear", 0.5)
#: The paper case of the glide's explicit-guess tests (tests/test_indirect.py), the factor of
#: its guess off the solution, and a guess no Newton iteration recovers from (its slope 40).
EXPLICIT, NEAR_FACTOR = ("linear", 0.01), 1.05
ABSURD_GUESS = {"lambda_y": 1.0, "lambda_v": 8000.0, "slope": 40.0}
#: An accuracy the strong-drag extremal misses at the default integrator tolerance (its
#: estimate 1.5e-10, graph form) and meets at a ten times tighter one (1.7e-11).
CONTINUATION_ACCURACY = 1e-10
#: Sixteen times the paper's strongest quadratic drag: the flight takes five times longer.
STRONG = ("quadratic", 2e-3)
#: Linear drag whose graph-form shooting from collocation fails on 16 and 32 segments.
LONG = ("linear", 0.2)
#: Linear drag beyond the glide's indirect method (tests/test_indirect.py): a 250 s flight.
BEYOND = ("linear", 0.3)


def user_law(v):
    """A user drag law (linear plus quadratic), written with CasADi-compatible operations."""
    return 1e-3 * v + 2e-5 * v**2


@cache
def glide(case: tuple) -> bo.Solution:
    """The glide's own indirect solution of the paper case (computed once per module)."""
    solution = bo.solve(paper_problem(*case), "indirect")
    assert solution.success, solution.message
    return solution


def generic(case: tuple, form: str, **options) -> bo.Solution:
    """The generic indirect solution of the paper case posed in ``form``."""
    return bo.solve(form_ocp_problem(paper_problem(*case), form), "indirect", **options)


def assert_glide_time(solution: bo.Solution, case: tuple) -> None:
    """Solved, within the sum of both estimates and :data:`GLIDE_TIME_RTOL` of the glide's."""
    assert solution.status is Status.SOLVED, solution.message
    reference = glide(case)
    gap = relative(solution.final_time, reference.final_time)
    assert gap <= solution.stats["error_estimate"] + reference.stats["error_estimate"]
    assert gap <= GLIDE_TIME_RTOL


@pytest.mark.parametrize("form", ["graph", "time"])
@pytest.mark.parametrize("case", [STRONG, (user_law, 0.0)], ids=["strong", "user_law"])
def test_strong_drag_and_a_users_law_from_collocation(case, form):
    assert_glide_time(generic(case, form), case)


def test_a_long_flight_needs_finer_segments():
    solution = generic(LONG, "graph")
    assert_glide_time(solution, LONG)
    # How many doublings the flight needs depends on the CasADi build (64 segments with 3.8,
    # 16 with 3.6.1); that each failure doubles them, and the cap below the last, do not.
    segments = [a.segments for a in solution.attempts]
    assert segments == [16 * 2**k for k in range(len(segments))]
    assert {a.start for a in solution.attempts} == {"direct"}
    assert all(a.status is Status.NOT_CONVERGED for a in solution.attempts[:-1])
    if len(segments) > 1:
        capped = generic(LONG, "graph", max_segments=segments[-2])
        assert capped.status is Status.NOT_CONVERGED


def test_the_time_form_solves_beyond_the_glides_indirect_reach():
    solution = generic(BEYOND, "time")
    assert solution.status is Status.SOLVED, solution.message
    assert solution.stats["segments"] == 128
    direct = bo.solve(paper_problem(*BEYOND), "collocation")
    assert direct.success, direct.message
    gap = relative(solution.final_time, direct.final_time)
    assert gap <= DIRECT_TIME_RTOL
    assert gap <= solution.stats["error_estimate"] + direct.stats["error_estimate"]


def test_a_failure_names_each_cause_once_with_its_segments():
    solution = generic(BEYOND, "time", max_segments=32)
    assert solution.status is Status.NOT_CONVERGED
    assert solution.message.count("CVODES") == 1
    assert re.fullmatch(
        r"shooting did not converge on 16 and 32 segments: Newton: integration failed "
        r"\(CVODES CV_TOO_MUCH_WORK: [^)]*\) \(16, 32\)",
        solution.message,
    )
    assert [a.segments for a in solution.attempts] == [16, 32]


def test_a_stopped_newton_reports_its_residual():
    solution = generic(BEYOND, "time", segments=64, max_segments=64)
    assert solution.status is Status.NOT_CONVERGED
    found = re.search(
        r"Newton: stopped after \d+ iterations at residual (\S+) \(tolerance 1e-10\)",
        solution.message,
    )
    assert found, solution.message
    assert float(found.group(1)) > 1e-10


def test_continuation_from_the_cycloid():
    """From ``c = 0`` (the frictionless extremal, docs/model.md §6) to sixteen times the
    paper's strongest quadratic drag, on the problem's own system; the answer, refused on its
    estimate at the default integrator, is refined at a tighter one."""
    solution = generic(STRONG, "graph", continuation="c", accuracy=CONTINUATION_ACCURACY)
    assert_glide_time(solution, STRONG)
    assert solution.stats["start"] == "continuation"
    record = solution.stats["continuation"]
    assert record["parameter"] == "c" and record["from"] == 0.0
    assert record["accepted"][-1] == STRONG[1] and len(record["accepted"]) > 1
    assert solution.stats["error_estimate"] <= CONTINUATION_ACCURACY
    assert solution.stats["integrator_tol"] < INTEGRATOR_TOL


def test_continuation_needs_a_parameter_of_the_model():
    with pytest.raises(ValueError, match=r"option 'continuation'.*parameters \[.*'c'.*got 'k'"):
        generic(STRONG, "graph", continuation="k")


def test_continuation_without_a_start_says_so():
    solution = generic(BEYOND, "graph", continuation="c", continuation_from=BEYOND[1])
    assert solution.status is Status.NOT_CONVERGED
    assert re.match(
        r"continuation in c: no extremal at c = 0.3 to start from \(no direct start: ",
        solution.message,
    )


@pytest.mark.parametrize("form", ["graph", "time"])
def test_near_the_constant_drag_limit_within_the_estimate(form):
    problem = form_ocp_problem(paper_problem("constant", NEAR_LIMIT_C), form)
    solution = bo.solve(problem, "indirect")
    assert solution.status is Status.SOLVED, solution.message
    error = relative(solution.final_time, NEAR_LIMIT_TIME)
    assert error <= solution.stats["error_estimate"] + NEAR_LIMIT_RTOL


@pytest.mark.parametrize("form", ["graph", "time"])
def test_near_the_limit_the_glides_accuracy_needs_a_tighter_integrator(form):
    problem = form_ocp_problem(paper_problem("constant", NEAR_LIMIT_C), form)
    solution = bo.solve(problem, "indirect", accuracy=GLIDE_ACCURACY)
    assert solution.status is Status.SOLVED, solution.message
    estimate = solution.stats["error_estimate"]
    assert estimate <= GLIDE_ACCURACY
    assert relative(solution.final_time, NEAR_LIMIT_TIME) <= estimate + NEAR_LIMIT_RTOL
    first = solution.attempts[0]
    assert first.status is Status.NOT_CONVERGED and first.error_estimate > GLIDE_ACCURACY
    assert re.search(r"final-time error estimate \S+ above accuracy 1e-09", first.message)
    assert solution.stats["integrator_tol"] < INTEGRATOR_TOL
    assert solution.stats["segments"] >= first.segments


def test_the_glides_indirect_refuses_a_start_from_rest_and_the_graph_form_cannot_pose_it():
    assert bo.solve(bo.Problem.benchmark(), "indirect").status is Status.UNSUPPORTED
    with pytest.raises(ValueError, match="vertical"):
        form_ocp_problem(bo.Problem.benchmark(), "graph")


def test_a_start_from_rest_in_the_time_form_is_the_cycloid():
    """``v0 = 0``: ``∂H/∂θ = 0`` puts ``θ(0) = -π/2`` on its bound, a touch at the start that
    is no arc; ``v(0) = 0`` is data, not the path reaching ``v = 0``."""
    problem = bo.Problem.benchmark()
    solution = bo.solve(form_ocp_problem(problem, "time"), "indirect")
    assert solution.status is Status.SOLVED, solution.message
    error = relative(solution.final_time, solve_cycloid(problem).final_time)
    assert error <= solution.stats["error_estimate"]
    assert solution.samples["theta"][0] == pytest.approx(-math.pi / 2, abs=1e-12)


def test_a_start_from_rest_with_drag_against_collocation():
    problem = bo.Problem.benchmark().with_(drag=REST_DRAG[0], c=REST_DRAG[1])
    solution = bo.solve(form_ocp_problem(problem, "time"), "indirect")
    assert solution.status is Status.SOLVED, solution.message
    direct = bo.solve(problem, "collocation")
    gap = relative(solution.final_time, direct.final_time)
    assert gap <= DIRECT_TIME_RTOL
    assert gap <= solution.stats["error_estimate"] + direct.stats["error_estimate"]


@pytest.mark.parametrize("form", ["graph", "time"])
def test_starts_from_a_glide_neighbour_and_a_glide_collocation(form):
    """A glide-family solution's ``λ`` as the costates of either form (docs/model.md §5)."""
    warm = generic(NEAR, form, initial_guess=glide(NEIGHBOUR))
    assert_glide_time(warm, NEAR)
    assert warm.stats["start"] == "solution"
    assert warm.stats["iterations"] <= WARM_MAX_ITERATIONS
    direct = bo.solve(paper_problem(*NEAR), "collocation")
    from_direct = generic(NEAR, form, initial_guess=direct)
    assert_glide_time(from_direct, NEAR)
    assert from_direct.stats["start"] == "solution"
    assert generic(NEAR, form).stats["start"] == "direct"


def glide_guess(case: tuple, factor: float) -> dict[str, float]:
    """The graph form's start at ``x0`` from the glide's indirect solution, its slope and
    ``λ_y`` times ``factor`` and its ``λ_v = -λ v`` divided by it (docs/model.md §5)."""
    reference = glide(case)
    costates = costates_from_glide_solution(reference)
    return {
        "lambda_y": costates["lambda_y"][0] * factor,
        "lambda_v": costates["lambda_v"][0] / factor,
        "slope": reference.slope[0] * factor,
    }


@pytest.mark.parametrize("segments", [1, 16])
def test_an_explicit_guess_near_the_solution_converges(segments):
    options = {"segments": segments, "max_segments": segments}
    solution = generic(EXPLICIT, "graph", guess=glide_guess(EXPLICIT, NEAR_FACTOR), **options)
    assert_glide_time(solution, EXPLICIT)
    assert solution.stats["start"] == "guess"


def test_an_absurd_guess_fails_with_the_integrators_cause():
    options = {"segments": 1, "max_segments": 1, "guess": ABSURD_GUESS}
    solution = generic(EXPLICIT, "graph", **options)
    assert solution.status is Status.NOT_CONVERGED
    assert re.fullmatch(
        r"single shooting: Newton: integration failed \(CVODES \w+: [^)]*\)", solution.message
    )


def test_an_incomplete_guess_is_refused_once_naming_what_is_missing():
    solution = generic(EXPLICIT, "graph", guess={"slope": 0.0})
    assert solution.status is Status.NOT_CONVERGED
    assert len(solution.attempts) == 1
    assert re.search(r"start: expected guess entries \['lambda_y', 'lambda_v'\]", solution.message)

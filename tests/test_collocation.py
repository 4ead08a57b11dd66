"""Direct collocation against the cycloid, between its two forms, and its order of convergence."""

import math
import time

import casadi as ca
import numpy as np
import pytest
from references import (
    BENCHMARK_TIME,
    COLLOCATION_CYCLOID_PATH,
    COLLOCATION_CYCLOID_TIME,
    PAPER_CASES,
    paper_problem,
)

import brach_ocp as bo
from brach_ocp.methods.collocation_nlp import Grid, collocation_transcription
from brach_ocp.methods.ladder import SINGLE_GRID_TOL
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.glide_ocp import form_ocp_problem

CYCLOID_TIME_TOL = COLLOCATION_CYCLOID_TIME  # the default grid, relative
PATH_TOL = COLLOCATION_CYCLOID_PATH  # m: the path within 1 mm
BENCHMARK_TOL = 1e-7  # relative, against the 8-digit value
FORMS_AGREE_TOL = 1e-8  # graph form against time form, relative
COSTATE_TOL = 1e-5  # λ from the defect multipliers against the exact cycloid λ, max-norm
ORDER_TOL = 0.3  # observed against theoretical order of the final-time error
WARM_ITERATIONS = 3  # a warm start from the solution itself converges at once
FIXED_GRID = {"form": "graph", "accuracy": 0.0}  # no automatic refinement or change of form


def test_cycloid_time_and_path_on_default_grid():
    problem = paper_problem()
    solution = bo.solve(problem, "collocation")
    exact = solve_cycloid(problem)
    assert solution.success, solution.message
    assert solution.final_time == pytest.approx(exact.final_time, rel=CYCLOID_TIME_TOL)
    assert np.max(np.abs(solution.y - exact.sample(solution.x)["y"])) < PATH_TOL
    assert solution.t[-1] == pytest.approx(exact.final_time, rel=CYCLOID_TIME_TOL)


@pytest.mark.parametrize("points", ["legendre", "radau"])
def test_costate_estimate_is_the_exact_multiplier(points):
    problem = paper_problem()
    solution = bo.solve(problem, "collocation", points=points)
    exact = solve_cycloid(problem).sample(solution.x)["lam"]
    assert np.max(np.abs(solution.lam - exact)) < COSTATE_TOL * np.max(np.abs(exact))


def test_classic_benchmark_in_time_form():
    solution = bo.solve(bo.Problem.benchmark(), "collocation", form="time")
    assert solution.success, solution.message
    assert solution.final_time == pytest.approx(BENCHMARK_TIME, rel=BENCHMARK_TOL)
    assert solution.v[0] == 0.0 and np.all(solution.v[1:] > 0)


def test_graph_form_refuses_a_start_from_rest():
    solution = bo.solve(bo.Problem.benchmark(), "collocation", form="graph")
    assert solution.status is bo.Status.UNSUPPORTED
    assert "form='time'" in solution.message


@pytest.mark.parametrize(("law", "c"), PAPER_CASES)
def test_graph_and_time_forms_agree(law, c):
    problem = paper_problem(law, c)
    graph = bo.solve(problem, "collocation", form="graph")
    time = bo.solve(problem, "collocation", form="time")
    assert graph.success and time.success, (graph.message, time.message)
    assert graph.final_time == pytest.approx(time.final_time, rel=FORMS_AGREE_TOL)


def observed_orders(problem, reference, grids, **options):
    """Orders from the final times on ``grids`` as asked (a grid whose re-simulation misses
    by more than the single-level check is refused on that grid, its time still the grid's)."""
    solutions = [
        bo.solve(problem, "collocation", intervals=n, **FIXED_GRID, **options) for n in grids
    ]
    assert [solution.stats["intervals"] for solution in solutions] == list(grids)
    errors = [abs(solution.final_time - reference) for solution in solutions]
    return np.diff(np.log(errors)) / np.diff(np.log(1.0 / np.asarray(grids)))


@pytest.mark.parametrize(
    ("points", "degree", "order", "grids"),
    [
        ("legendre", 1, 2, (4, 8, 16)),
        ("legendre", 2, 4, (4, 8, 16)),
        ("legendre", 3, 6, (2, 4, 8)),
        ("radau", 2, 3, (4, 8, 16)),
        ("radau", 3, 5, (2, 4, 8)),
    ],
)
def test_convergence_order_against_the_cycloid(points, degree, order, grids):
    problem = paper_problem()
    orders = observed_orders(
        problem, solve_cycloid(problem).final_time, grids, points=points, degree=degree
    )
    assert orders[-1] == pytest.approx(order, abs=ORDER_TOL)


@pytest.mark.parametrize(("degree", "order"), [(1, 2), (2, 4)])
def test_convergence_order_with_drag_against_a_fine_grid(degree, order):
    problem = paper_problem("quadratic", 1.25e-4)
    reference = bo.solve(problem, "collocation", intervals=200, degree=4, **FIXED_GRID).final_time
    orders = observed_orders(problem, reference, (4, 8, 16), degree=degree)
    assert orders[-1] == pytest.approx(order, abs=ORDER_TOL)


@pytest.mark.parametrize("form", ["graph", "time"])
@pytest.mark.parametrize(
    ("intervals", "degree", "points"),
    [
        (2, 2, "legendre"),
        (4, 2, "legendre"),
        (1, 3, "legendre"),
        (2, 1, "legendre"),
        (32, 1, "legendre"),
        (2, 2, "radau"),
    ],
)
def test_accuracy_zero_solves_exactly_the_grid_asked_for(intervals, degree, points, form):
    """The grid asked for is solved, however coarse: its re-simulation mismatch (the
    discretization error) is its error estimate, stated in the message."""
    problem = paper_problem("quadratic", 5e-5)
    solution = bo.solve(
        problem,
        "collocation",
        intervals=intervals,
        degree=degree,
        points=points,
        form=form,
        accuracy=0.0,
    )
    assert solution.success, solution.message
    assert solution.stats["intervals"] == intervals
    assert {a.intervals for a in solution.attempts} == {intervals}
    estimate = solution.stats["error_estimate"]
    assert f"{intervals} intervals asked for (accuracy=0)" in solution.message
    assert f"{estimate:.1e}" in solution.message and "\n" not in solution.message


#: The near-singular glide: the final speed falls to about 0.008 m/s.
NEAR_SINGULAR = {"x0": 635.837, "y0": 0.0, "x1": 739.701, "y1": 0.0, "v0": 0.0206}
#: Its least time, s: Legendre on 320 intervals (8.1530343987), Radau on 160 (8.1530344001)
#: and multiple shooting on 80 (8.153034372) agree to ``NEAR_SINGULAR_SPREAD`` (relative).
NEAR_SINGULAR_TIME = 8.15303440
NEAR_SINGULAR_SPREAD = 2e-10
#: An accuracy near the Ipopt tolerance, which its ladders meet or say they do not.
TIGHT_ACCURACY = 1e-10
#: A budget far below what its Radau ladder to 1e-10 takes (3.4 s on the loaded 2-core
#: machine), seconds.
BUDGET = 0.1
#: What a solve may overrun its budget by: the build of the level the deadline stops, one
#: Ipopt iteration and its re-simulation (each well under a second at these grids), seconds.
BUDGET_OVERRUN = 2.0


def test_a_grid_asked_for_whose_resimulation_misses_is_refused():
    """The graph form cannot follow the glide's near-vertical ends: on 40 intervals Ipopt
    solves the NLP, but its control re-simulated misses the final time by far more than
    ``SINGLE_GRID_TOL``."""
    problem = bo.Problem(**NEAR_SINGULAR, drag="constant", c=1.19e-6)
    solution = bo.solve(problem, "collocation", intervals=40, **FIXED_GRID)
    assert solution.status is bo.Status.VERIFICATION_FAILED
    assert "40 intervals asked for (accuracy=0) does not resolve" in solution.message
    assert solution.stats["error_estimate"] > SINGLE_GRID_TOL


@pytest.mark.parametrize("points", ["legendre", "radau"])
def test_the_near_singular_glide_to_a_tight_accuracy_is_right_or_says_it_is_not(points):
    """Refining towards the slow end, the ladder either meets 1e-10 with the right time or
    comes back ``NOT_CONVERGED`` (levels that do not agree) or ``TIME_LIMIT``, saying why."""
    problem = bo.Problem(**NEAR_SINGULAR, drag="constant", c=1.19e-6)
    solution = bo.solve(problem, "collocation", points=points, accuracy=TIGHT_ACCURACY)
    error = abs(solution.final_time - NEAR_SINGULAR_TIME) / NEAR_SINGULAR_TIME
    if solution.success:
        assert error <= TIGHT_ACCURACY + NEAR_SINGULAR_SPREAD
    else:
        assert solution.status in (bo.Status.NOT_CONVERGED, bo.Status.TIME_LIMIT)
        assert "accuracy 1.0e-10" in solution.message
        estimate = solution.stats["error_estimate"]
        assert error <= estimate + NEAR_SINGULAR_SPREAD


def test_a_solve_keeps_to_its_time_budget_and_says_so():
    problem = bo.Problem(**NEAR_SINGULAR, drag="constant", c=1.19e-6)
    start = time.perf_counter()
    solution = bo.solve(problem, "collocation", points="radau", accuracy=1e-10, time_limit=BUDGET)
    took = time.perf_counter() - start
    assert took < BUDGET + BUDGET_OVERRUN
    assert BUDGET <= solution.wall_time <= took  # the whole solve, not its last NLP
    assert solution.status is bo.Status.TIME_LIMIT and not solution.success
    assert f"time limit of {BUDGET:g} s" in solution.message


def test_warm_start_reuses_primal_and_dual_values():
    problem = paper_problem("linear", 0.01)
    cold = bo.solve(problem, "collocation")
    warm = bo.solve(problem, "collocation", initial_guess=cold)
    assert warm.stats["warm_start"] and warm.iterations <= WARM_ITERATIONS
    assert warm.final_time == pytest.approx(cold.final_time, rel=CYCLOID_TIME_TOL)


def test_a_multiple_shooting_solution_is_a_valid_initial_guess():
    problem = paper_problem("linear", 0.01)
    shooting = bo.solve(problem, "multiple_shooting")
    started = bo.solve(problem, "collocation", initial_guess=shooting)
    assert started.success, started.message
    reference = bo.solve(problem, "collocation")
    assert started.final_time == pytest.approx(reference.final_time, rel=FORMS_AGREE_TOL)


@pytest.mark.parametrize(
    ("problem", "status"),
    [
        (paper_problem("constant", 10.5), bo.Status.INFEASIBLE_DRAG),
        (paper_problem().with_(y1=6000.0), bo.Status.INFEASIBLE_ENERGY),
    ],
)
def test_energy_infeasible_cases_fail_before_solving(problem, status):
    solution = bo.solve(problem, "collocation")
    assert not solution.success and solution.status is status
    assert solution.iterations == 0


def test_a_start_from_the_other_form_is_accepted():
    problem = paper_problem("constant", 9.9)
    graph = bo.solve(problem, "collocation", form="graph")
    time = bo.solve(problem, "collocation", form="time", initial_guess=graph)
    assert graph.success and time.success, (graph.message, time.message)
    assert time.final_time == pytest.approx(graph.final_time, rel=FORMS_AGREE_TOL)


def _straight_segment(v: float, dx: float, dy: float, g: float, c: float) -> tuple[float, float]:
    """Time and end speed along a straight segment under linear drag ``r = c v`` (§2, §7).

    On the segment ``dv/dt = -a - c v`` with ``a = g sin θ``, so ``v(t) = k e^{-ct} - a/c`` and
    the distance ``s(t) = k (1 - e^{-ct}) / c - a t / c`` with ``k = v + a/c``; the time to run
    the segment's length comes by bisection. ``inf`` if the speed dies on the way.
    """
    length = math.hypot(dx, dy)
    a = g * dy / length
    k = v + a / c

    def distance(t: float) -> float:
        return k * -math.expm1(-c * t) / c - a * t / c

    if a > 0:
        high = math.log(k * c / a) / c  # the speed is zero there
        if distance(high) < length:
            return math.inf, 0.0
    else:
        high = 1.0
        while distance(high) < length:
            high *= 2
    low = 0.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if distance(middle) < length else (low, middle)
    t = 0.5 * (low + high)
    return t, k * math.exp(-c * t) - a / c


def test_strong_linear_drag_climbs_first_and_is_solved_in_the_time_form():
    # paper data, r = 0.3 v: a horizontal path stops after 667 m, but climbing 390 m over the
    # first 260 m sheds speed cheaply and the glide down reaches P1 (two segments: 253.7 s)
    problem = bo.Problem.paper(drag="linear", c=0.3)
    first, speed = _straight_segment(200.0, 260.0, 390.0, 9.81, 0.3)
    second, _ = _straight_segment(speed, 1740.0, -390.0, 9.81, 0.3)
    polyline = first + second
    assert polyline == pytest.approx(253.7198537, rel=1e-8)
    solution = bo.solve(problem, "collocation")
    assert solution.success, solution.message
    assert solution.stats["form"] == "time"
    assert solution.stats["speed_limit_retries"] == [40]
    assert solution.stats["error_estimate"] <= 1e-8
    assert solution.final_time == pytest.approx(250.691468569, rel=1e-9)
    assert solution.final_time < polyline
    assert np.max(solution.y) > problem.y0 + 380  # it climbs first
    shooting = bo.solve(problem, "multiple_shooting", form="time", intervals=60, accuracy=1e-3)
    assert shooting.success, shooting.message
    estimate = shooting.stats["error_estimate"]
    assert estimate <= 1e-3
    assert abs(shooting.final_time / solution.final_time - 1) <= estimate


DERIVATIVE_TOL = 1e-12  # relative to the largest entry: the same derivatives, summed otherwise


@pytest.mark.parametrize(("form", "points"), [("graph", "legendre"), ("time", "radau")])
def test_assembled_derivatives_are_casadis_derivatives_of_the_nlp(form, points):
    """Ipopt's gradient, Jacobian and Hessian assembled from the mapped interval derivatives
    equal CasADi's MX derivatives of the whole NLP, on a non-uniform mesh."""
    problem = bo.Problem.paper(drag="quadratic", c=5e-5)
    grid = Grid(form, 6, 3, points, 1e-10, 100)
    transcription = collocation_transcription(problem.time_model, grid)
    solvers = transcription.nlp._solvers
    nlp, solver = solvers._nlp, solvers["cold"]
    rng = np.random.default_rng(0)
    mesh = rng.uniform(0.5, 1.5, grid.intervals)
    mesh /= mesh.sum()
    noise = 0.01 * rng.standard_normal(transcription.variables.size)
    x = transcription.nlp.guess(form_ocp_problem(problem, form), None, mesh) + noise
    lam_g = rng.standard_normal(transcription.constraints.size)
    p = np.concatenate([problem.parameters, mesh])
    lam_f, lam = ca.MX.sym("lam_f"), ca.MX.sym("lam", lam_g.size)
    lagrangian = lam_f * nlp["f"] + ca.dot(lam, nlp["g"])
    reference = ca.Function(
        "reference",
        [nlp["x"], nlp["p"], lam_f, lam],
        [
            ca.gradient(nlp["f"], nlp["x"]),
            ca.jacobian(nlp["g"], nlp["x"]),
            ca.triu(ca.hessian(lagrangian, nlp["x"])[0]),
        ],
    )(x, p, 0.7, lam_g)
    assembled = (
        solver.get_function("nlp_grad_f")(x, p)[1],
        solver.get_function("nlp_jac_g")(x, p)[1],
        solver.get_function("nlp_hess_l")(x, p, 0.7, lam_g),
    )
    for ours, theirs in zip(assembled, reference, strict=True):
        ours, theirs = np.array(ca.densify(ours)), np.array(ca.densify(theirs))
        scale = np.max(np.abs(theirs))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=DERIVATIVE_TOL * scale)

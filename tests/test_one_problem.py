"""The glide as an OcpProblem of its form's model (``Problem.ocp_problem``, docs/model.md §3),
solved by the collocation of any model to the glide's own numbers.

Tolerances, each with its provenance:

* ``SAME_GRID`` (``tests/references.py``): the same transcription (Legendre degree 3, 20
  intervals, the same scaling by the model's references and the same cycloid start) solved
  to Ipopt's ``tol = 1e-12`` by both stacks; measured at most 2.8e-15 (graph) and 2.1e-13 (time) on
  the paper's ten cases.
* Default settings: the glide accepts its 10-interval level alone, the generic ladder its
  20-interval level; they must agree within the sum of their error estimates (measured: at
  most 3.2e-10 apart, estimates 9e-10 to 2.5e-9 and 2e-12 to 4.5e-10).
* ``CYCLOID = 1e-10`` relative against the closed form (docs/model.md §6), at the default
  settings with the glide's Ipopt tolerance ``GLIDE_TOL = 1e-10`` (the generic default 1e-8
  leaves the time form 9.8e-10 off).
* With ``mu_oracle="probing"`` (the glide's own collocation's barrier oracle) the generic
  collocation of the graph form takes the glide's own Ipopt iterations on the same grid: measured
  equal on the paper's nine cases (5 or 6 each; the default oracle took up to 22).
* ``SHOOTING_CYCLOID = 1e-9``: the README's collocation bar, for multiple shooting of the fixed
  span at its default settings (measured 5.1e-12).
"""

import math

import numpy as np
import pytest
from references import (
    GLIDE_CASES,
    PAPER_CASES,
    SAME_GRID,
    paper_problem,
    relative,
    zermelo_model,
)

import brach_ocp as bo
from brach_ocp.methods.ocp_common import first_guess
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.forms import FORMS
from brach_ocp.model.glide_ocp import form_ocp_problem

GLIDE_TOL = 1e-10
CYCLOID = 1e-10
SHOOTING_CYCLOID = 1e-9
FIXED_GRID = {"intervals": 20, "degree": 3, "accuracy": 0.0, "tol": 1e-12}


@pytest.mark.parametrize("form", ["graph", "time"])
@pytest.mark.parametrize(("law", "c"), GLIDE_CASES)
def test_the_generic_collocation_gives_the_glides_time_on_the_same_grid(law, c, form):
    problem = paper_problem(law, c)
    glide = bo.solve(problem, "collocation", form=form, **FIXED_GRID)
    generic = bo.solve(form_ocp_problem(problem, form), "collocation", **FIXED_GRID)
    assert glide.success and generic.success, (glide.message, generic.message)
    assert relative(generic.final_time, glide.final_time) < SAME_GRID


@pytest.mark.parametrize(("law", "c"), PAPER_CASES)
def test_with_the_glides_barrier_oracle_the_generic_collocation_takes_its_iterations(law, c):
    problem = paper_problem(law, c)
    glide = bo.solve(problem, "collocation", form="graph", **FIXED_GRID)
    ocp = form_ocp_problem(problem, "graph")
    generic = bo.solve(ocp, "collocation", mu_oracle="probing", **FIXED_GRID)
    assert generic.success, generic.message
    assert generic.stats["iterations"] == glide.stats["iterations"]
    assert relative(generic.final_time, glide.final_time) < SAME_GRID


@pytest.mark.parametrize(("law", "c"), GLIDE_CASES)
def test_at_default_settings_both_agree_within_their_error_estimates(law, c):
    problem = paper_problem(law, c)
    glide = bo.solve(problem, "collocation")
    generic = bo.solve(form_ocp_problem(problem, "graph"), "collocation")
    assert glide.success and generic.success, (glide.message, generic.message)
    bound = glide.stats["error_estimate"] + generic.stats["error_estimate"]
    assert relative(generic.final_time, glide.final_time) <= bound


@pytest.mark.parametrize("form", ["graph", "time"])
def test_the_cycloid_through_the_adapter(form):
    problem = paper_problem()
    solution = bo.solve(form_ocp_problem(problem, form), "collocation", tol=GLIDE_TOL)
    assert solution.success, solution.message
    assert relative(solution.final_time, solve_cycloid(problem).final_time) < CYCLOID


def test_multiple_shooting_of_the_fixed_span_reaches_the_cycloid():
    problem = paper_problem()
    solution = bo.solve(form_ocp_problem(problem, "graph"), "multiple_shooting")
    assert solution.success, solution.message
    assert relative(solution.final_time, solve_cycloid(problem).final_time) < SHOOTING_CYCLOID


def test_the_final_time_of_the_graph_form_is_its_cost_not_its_span():
    problem = paper_problem("linear", 0.01)
    solution = bo.solve(form_ocp_problem(problem, "graph"), "collocation", **FIXED_GRID)
    assert solution.final_time == solution.stats["cost"]
    assert solution.sample("t")[-1] == pytest.approx(problem.length, rel=1e-15)
    assert solution.summary_units()["final_time"] == "s"
    assert solution.final_speed == pytest.approx(solution.sample("v")[-1])


@pytest.mark.parametrize("form", ["graph", "time"])
def test_the_first_guess_is_the_forms_cycloid(form):
    problem = paper_problem("quadratic", 5e-5)
    tau = np.linspace(0.0, 1.0, 7)
    states, controls, duration = first_guess(form_ocp_problem(problem, form), tau)
    expected = FORMS[form](problem.time_model).guess(problem, tau)
    for got, want in zip((states, controls, duration), expected, strict=True):
        assert np.allclose(got, want, rtol=1e-14, atol=1e-15)


def test_the_forms_guess_is_sampled_once_per_geometry_and_kept_read_only():
    tau = np.linspace(0.0, 1.0, 7)
    first = form_ocp_problem(paper_problem("linear", 0.01), "graph").guess(tau)
    again = form_ocp_problem(paper_problem("quadratic", 5e-5), "graph").guess(tau)
    for name, values in first.items():
        assert again[name] is values and not values.flags.writeable


def test_the_graph_form_of_a_start_from_rest_is_refused():
    with pytest.raises(ValueError, match=r"^form 'graph': v0 = 0 m/s .*use form='time'$"):
        form_ocp_problem(bo.Problem.benchmark(), "graph")


def test_an_unknown_form_is_one_line():
    with pytest.raises(ValueError, match=r"^form: expected one of \['graph', 'time'\], got 'x'$"):
        form_ocp_problem(paper_problem(), "x")


def _zermelo(**fields) -> bo.OcpProblem:
    return bo.OcpProblem(
        zermelo_model(),
        parameters={"w": 0.5},
        initial={"x": 0.0, "y": 0.0},
        final={"y": 1.0},
        **fields,
    )


def test_a_fixed_span_is_lower_equal_to_upper_and_its_own_guess():
    fixed = _zermelo(duration_bounds=(2.0, 2.0))
    assert fixed.fixed_span and fixed.duration_guess == 2.0
    free = _zermelo()
    assert not free.fixed_span and free.duration_guess == 1.0


@pytest.mark.parametrize("bounds", [(0.0, 0.0), (2.0, 1.0)])
def test_a_span_fixed_at_zero_or_reversed_is_one_line(bounds):
    with pytest.raises(ValueError, match=r"^problem of model zermelo: duration_bounds: expected"):
        _zermelo(duration_bounds=bounds)


def test_the_fixed_span_of_a_model_in_time_is_its_final_time():
    """Least ``∫ θ² dt`` up ``y = 1`` in ``t = 2``: ``sin θ = 1/2`` throughout, the cost
    ``2 (π/6)²``."""
    model = zermelo_model(cost=lambda t, z, u, p: u["theta"] ** 2)
    problem = bo.OcpProblem(
        model, {"w": 0.5}, initial={"x": 0.0, "y": 0.0}, final={"y": 1.0}, duration_bounds=(2, 2)
    )
    solution = bo.solve(problem, "collocation", **FIXED_GRID)
    assert solution.success, solution.message
    assert solution.final_time == pytest.approx(2.0, rel=1e-15)
    assert solution.stats["cost"] == pytest.approx(2 * (math.pi / 6) ** 2, rel=1e-10)


def test_a_model_derived_from_another_cost_is_refused():
    model = zermelo_model(cost=lambda t, z, u, p: 1 + u["theta"] ** 2).change_independent("x")
    with pytest.raises(ValueError, match=r"derived from a minimum-time model, got one derived"):
        bo.OcpProblem(model, {"w": 0.5}, initial={"y": 0.0}, final={"y": 1.0})


def test_a_guess_that_is_no_function_is_one_line():
    with pytest.raises(TypeError, match=r"^problem of model zermelo: guess: expected a function"):
        _zermelo(guess=[1.0])


def test_a_guess_without_every_state_and_control_is_one_line():
    problem = _zermelo(guess=lambda tau: {"x": tau})
    with pytest.raises(ValueError, match=r"^guess: expected values of every state and control"):
        first_guess(problem, np.linspace(0.0, 1.0, 3))


def test_speed_floor_of_a_start_slower_than_it_is_the_start_speed():
    problem = form_ocp_problem(bo.Problem.benchmark(), "time")
    assert problem.state_bounds["v"] == (0.0, math.inf)


def test_with_parameters_is_the_problem_posed_anew_and_checks_the_values():
    posed = form_ocp_problem(paper_problem("quadratic", 5e-5), "graph")
    changed = posed.with_parameters({"c": 6e-5})
    anew = form_ocp_problem(paper_problem("quadratic", 6e-5), "graph")
    assert changed.parameters == anew.parameters and posed.parameters["c"] == 5e-5
    assert changed.state_bounds == anew.state_bounds and changed.final == anew.final
    with pytest.raises(ValueError, match=r"^parameters: expected names among .*, got 'mu'$"):
        posed.with_parameters({"mu": 0.1})
    with pytest.raises(ValueError, match=r"^parameters\.c: "):
        posed.with_parameters({"c": math.nan})

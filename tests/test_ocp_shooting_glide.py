"""The generic multiple shooting of the glide (``form_ocp_problem``, docs/model.md §3) against
the glide's own (:mod:`brach_ocp.methods.multiple_shooting`) on the same grid.

Both shoot the same NLP: the glide's form scaled by the model's references (docs/model.md §9),
the continuous piecewise-linear control with values at the nodes (the generic
``control="continuous"`` with two points, the glide's ``control="linear"``), the same
intervals and RK4 steps (or CVODES at the same tolerances), the same cycloid start (§6), Ipopt
to ``tol = 1e-12``, ``accuracy = 0``. Tolerances, each with its provenance:

* ``SAME_GRID`` (``tests/references.py``): relative final time of the two on the glide's
  default grid (15 intervals, 2 RK4 steps); measured at most 3.5e-16 (graph) and 2.5e-14
  (time) on the paper's ten cases, Ipopt iterations equal in the graph form on seven of them
  (5 or 6 each) and within 2 in the time form. With CVODES (``abstol = reltol = 1e-12``):
  at most 1.2e-13 (graph) and 2.1e-11 (time) on the three cases tested here, the
  integrators' own tolerances.
* The same bar tells the controls apart: on 5 intervals of the graph form the generic default,
  a line through two Legendre points per interval (discontinuous at the nodes), is 1.9e-9 to
  9.7e-8 off the glide's time (and 3e-12 to 2.9e-10 on 15 intervals), the continuous one
  at most 6.2e-16.
* A continuous control through three points per interval (a parabola, its ends on the nodes)
  on 20 intervals of the graph form at c = 5 is at least ten times closer to the reference
  time (``SAMPLE_GLIDE_TIMES``) than the line: measured 1.7e-10 against 5.1e-9.
* ``PATH_CVODES = 1e-9``: CVODES against RK4 in 8 steps per interval under an active path
  constraint (a floor on the height of the time form, 20 intervals); measured 7.1e-11.
* ``mesh="refined"`` on the graph form at constant drag c = 5 from 15 intervals to
  ``accuracy = 1e-9``: within that accuracy plus ``SAMPLE_REFERENCE_ERROR`` of the reference
  time (``SAMPLE_GLIDE_TIMES``, measured 4.7e-11), accepted on 60 intervals where the uniform
  ladder needs 120 (the glide's own ladder: 60), with Ipopt's ``tol = 1e-10`` below the
  accuracy: at the default 1e-8 a finer level started from the coarser one's primal-dual point
  stops after an iteration or two, and its termination error (1e-9 at 60 intervals) decides.
"""

from dataclasses import replace

import numpy as np
import pytest
from references import (
    GLIDE_CASES,
    SAME_GRID,
    SAMPLE_GLIDE_TIMES,
    SAMPLE_REFERENCE_ERROR,
    paper_problem,
    relative,
)

import brach_ocp as bo
from brach_ocp.model.glide_ocp import form_ocp_problem
from brach_ocp.model.ocp_problem import PathConstraint

PATH_CVODES = 1e-9
#: The glide's default grid (``MultipleShootingOptions``), solved as asked.
INTERVALS, STEPS = 15, 2
FIXED = {"accuracy": 0.0, "tol": 1e-12}
#: The generic counterpart of the glide's continuous piecewise-linear control.
CONTINUOUS = {"control": "continuous", "control_points": 2}
#: Three of the paper's cases for the slower CVODES solves: no drag and the strongest two.
CVODES_CASES = [GLIDE_CASES[0], ("constant", 5.0), ("quadratic", 1.25e-4)]


def _both(law: str, c: float, form: str, intervals: int = INTERVALS, **generic):
    """The glide's own multiple shooting and the generic one (``generic`` options) on the
    same grid."""
    problem = paper_problem(law, c)
    glide_options = {"integrator": generic.get("integrator", "rk"), "steps": STEPS}
    glide = bo.solve(
        problem, "multiple_shooting", form=form, intervals=intervals, **glide_options, **FIXED
    )
    ocp = form_ocp_problem(problem, form)
    shooting = bo.solve(
        ocp, "multiple_shooting", intervals=intervals, substeps=STEPS, **generic, **FIXED
    )
    assert glide.success and shooting.success, (glide.message, shooting.message)
    return glide, shooting


@pytest.mark.parametrize("form", ["graph", "time"])
@pytest.mark.parametrize(("law", "c"), GLIDE_CASES)
def test_the_generic_shooting_gives_the_glides_time_on_the_same_grid(law, c, form):
    glide, generic = _both(law, c, form, **CONTINUOUS)
    assert generic.stats["control"] == "continuous"
    assert relative(generic.final_time, glide.final_time) < SAME_GRID


@pytest.mark.parametrize(("law", "c"), GLIDE_CASES)
def test_on_a_coarse_grid_only_the_continuous_control_is_the_glides(law, c):
    glide, continuous = _both(law, c, "graph", intervals=5, **CONTINUOUS)
    _, legendre = _both(law, c, "graph", intervals=5)
    assert relative(continuous.final_time, glide.final_time) < SAME_GRID
    assert relative(legendre.final_time, glide.final_time) > SAME_GRID


@pytest.mark.parametrize("form", ["graph", "time"])
@pytest.mark.parametrize(("law", "c"), CVODES_CASES)
def test_with_cvodes_the_generic_shooting_gives_the_glides_time(law, c, form):
    glide, generic = _both(law, c, form, integrator="cvodes", **CONTINUOUS)
    assert relative(generic.final_time, glide.final_time) < SAME_GRID


def test_a_continuous_parabola_beats_the_continuous_line():
    case = ("constant", 5.0)
    ocp = form_ocp_problem(paper_problem(*case), "graph")
    errors = []
    for points in (2, 3):
        options = {"intervals": 20, "control": "continuous", "control_points": points}
        solution = bo.solve(ocp, "multiple_shooting", **options, **FIXED)
        assert solution.success, solution.message
        errors.append(relative(solution.final_time, SAMPLE_GLIDE_TIMES[case]))
    assert errors[1] < errors[0] / 10


def test_cvodes_holds_a_path_constraint_as_rk4_does():
    problem = paper_problem("constant", 2.0)
    floor = PathConstraint("floor", lambda t, z, u, p: z["y"], lower=2950.0)
    ocp = replace(form_ocp_problem(problem, "time"), path_constraints=(floor,))
    grid = {"intervals": 20, "accuracy": 0.0, "tol": 1e-10, **CONTINUOUS}
    rk4 = bo.solve(ocp, "multiple_shooting", substeps=8, **grid)
    cvodes = bo.solve(ocp, "multiple_shooting", integrator="cvodes", **grid)
    assert rk4.success and cvodes.success, (rk4.message, cvodes.message)
    assert np.min(cvodes.samples["y"]) == pytest.approx(2950.0, abs=1e-5)
    assert relative(cvodes.final_time, rk4.final_time) < PATH_CVODES


def test_a_refined_mesh_follows_the_error_and_needs_fewer_intervals():
    case = ("constant", 5.0)
    ocp = form_ocp_problem(paper_problem(*case), "graph")
    options = {"intervals": INTERVALS, "substeps": STEPS, "accuracy": 1e-9, "tol": 1e-10}
    options |= CONTINUOUS
    refined = bo.solve(ocp, "multiple_shooting", mesh="refined", **options)
    uniform = bo.solve(ocp, "multiple_shooting", mesh="uniform", **options)
    assert refined.success and uniform.success, (refined.message, uniform.message)
    widths = refined.warm_start.mesh
    assert widths.max() - widths.min() > 0.1 / widths.size
    assert np.ptp(uniform.warm_start.mesh) < 1e-15
    assert refined.stats["intervals"] < uniform.stats["intervals"]
    bar = 1e-9 + SAMPLE_REFERENCE_ERROR
    assert relative(refined.final_time, SAMPLE_GLIDE_TIMES[case]) < bar


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"control": "linear"}, r"^option 'control' .*expected one of \['points', 'continuous'\]"),
        ({"mesh": "adaptive"}, r"^option 'mesh' .*expected one of \['uniform', 'refined'\]"),
        ({"integrator": "rk4"}, r"^option 'integrator' .*expected one of \['rk', 'cvodes'\]"),
        (
            {"control": "continuous", "control_points": 1},
            r"^option 'control' .*needs control_points >= 2 .*got 1$",
        ),
        ({"integrator": "cvodes", "lifted": True}, r"^option 'integrator' .*use lifted=False$"),
        ({"abstol": 0.0}, r"^option 'abstol' .*expected a value in \[1e-16, 0.01\]"),
    ],
)
def test_a_bad_shooting_option_is_one_line(options, match):
    ocp = form_ocp_problem(paper_problem(), "graph")
    with pytest.raises(ValueError, match=match) as caught:
        bo.solve(ocp, "multiple_shooting", **options)
    assert "\n" not in str(caught.value)

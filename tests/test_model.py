"""The model equations: system (24) by AD, the first integrals, the cycloid, the energy bound."""

import casadi as ca
import numpy as np
import pytest
from references import (
    COLLOCATION_CYCLOID_TIME,
    PAPER_CYCLOID_LOWEST_Y,
    PAPER_CYCLOID_RADIUS,
    PAPER_CYCLOID_TIME,
    paper_problem,
)

import brach_ocp as bo
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.dynamics import euler_lagrange, first_integrals
from brach_ocp.model.feasibility import energy_precheck
from brach_ocp.model.glide import glide_graph_model
from brach_ocp.model.ocp import cancelled_quotient

ROUND_OFF = 1e-12  # relative agreement of two evaluations of the same formula
CYCLOID_TIME_TOL = 1e-13  # closed form against docs/model.md's 16 digits
RADIUS_TOL = 1e-3  # m: docs/model.md quotes a to 3 decimals
LOWEST_TOL = 1e-6  # m: docs/model.md quotes the trough to 6 decimals
FIRST_INTEGRAL_TOL = 1e-10  # relative: C and H on the exact cycloid
G = 9.81


def system_24_by_hand(z, r, dr):
    """System (24) as printed in docs/model.md, the reference for the AD derivation."""
    _y, slope, v, lam = z
    return np.array(
        [
            slope,
            G * (1 - dr * v**2 * lam) * (1 + slope**2) / (v**2 * (1 + r * v * lam)),
            -(G * slope + r * np.sqrt(1 + slope**2)) / v,
            np.sqrt(1 + slope**2) * (dr * v**2 * lam - 1) / v**3,
        ]
    )


@pytest.mark.parametrize(("law", "c"), [("constant", 2.0), ("linear", 0.01), ("quadratic", 5e-5)])
def test_euler_lagrange_by_ad_matches_system_24(law, c):
    drag = bo.DRAG_LAWS[law]
    rng = np.random.default_rng(7)
    for z in rng.uniform([2800, -1, 50, -1e-4], [3000, 1, 250, 1e-4], size=(5, 4)):
        r, dr = float(drag(z[2], c)), float(drag.derivative(z[2], c))
        problem = paper_problem(law, c)
        derived = np.array(euler_lagrange(problem.time_model)(z, problem.parameters)[0]).ravel()
        np.testing.assert_allclose(derived, system_24_by_hand(z, r, dr), rtol=ROUND_OFF)


#: SX operations of system (24) as the code derived it by hand from F* (20) before the model
#: became one object (commit 51724ae): the system derived from the Hamiltonian is not longer.
HAND_DERIVED_OPERATIONS = {"constant": 90, "linear": 100, "quadratic": 106}


@pytest.mark.parametrize("law", sorted(HAND_DERIVED_OPERATIONS))
def test_derived_system_24_is_as_short_as_by_hand(law):
    model = glide_graph_model(bo.DRAG_LAWS[law])
    rate, slope = model.symbols["f"], model.symbols["u"]
    assert ca.is_equal(rate[0], slope[0])  # y' = (v sin θ) / (v cos θ) cancels to u
    system = euler_lagrange(paper_problem(law, 1.0).time_model)
    assert system.n_instructions() <= HAND_DERIVED_OPERATIONS[law]


def test_cancelled_quotient_equals_the_quotient():
    a, b, c = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("c")
    numerator = a * b / c - 3 * (-b) ** 2 + ca.sin(a) - 1 / (c * b)
    denominator = -2 * b / (c * c)
    cancelled = cancelled_quotient(numerator, denominator)
    function = ca.Function("q", [a, b, c], [cancelled, numerator / denominator])
    for point in np.random.default_rng(3).uniform(0.5, 2.0, size=(20, 3)):
        value, reference = (float(out) for out in function(*point))
        assert value == pytest.approx(reference, rel=ROUND_OFF)
    assert ca.is_equal(cancelled_quotient(a * (b / c), a / c), b)


def test_derivative_of_user_law_is_automatic():
    law = bo.custom_drag_law(lambda v: 1e-3 * v + 2e-5 * v**2)
    assert float(law.derivative(100.0, 0.0)) == pytest.approx(1e-3 + 4e-5 * 100, rel=ROUND_OFF)


def test_graph_ode_is_constraint_12():
    drag = bo.DRAG_LAWS["quadratic"]
    y, v, u, c = 2950.0, 180.0, 0.3, 5e-5
    parameters = paper_problem(drag, c).parameters
    rate, running = glide_graph_model(drag).dynamics(0, [y, v], u, parameters)
    dv, dt = float(rate[1]), float(running)
    s = np.hypot(1, u)
    assert v * dv + G * u + c * v**2 * s == pytest.approx(0, abs=ROUND_OFF)
    assert dt == pytest.approx(s / v, rel=ROUND_OFF)


def test_paper_cycloid_matches_model_md():
    cycloid = solve_cycloid(paper_problem())
    assert cycloid.final_time == pytest.approx(PAPER_CYCLOID_TIME, rel=CYCLOID_TIME_TOL)
    assert cycloid.a == pytest.approx(PAPER_CYCLOID_RADIUS, abs=RADIUS_TOL)
    assert bo.solve(paper_problem(), "analytic").lowest_point[1] == pytest.approx(
        PAPER_CYCLOID_LOWEST_Y, abs=LOWEST_TOL
    )


@pytest.mark.parametrize(
    ("y1", "x1", "v0"), [(3000, 2000, 200), (2000, 500, 50), (3500, 3000, 150), (4900, 100, 300)]
)
def test_cycloid_meets_both_end_points_and_energy(y1, x1, v0):
    problem = bo.Problem(x0=0, y0=3000, x1=x1, y1=y1, v0=v0)
    cycloid = solve_cycloid(problem)
    end = cycloid.sample(np.array([problem.x0, problem.x1]))
    np.testing.assert_allclose(end["y"], [problem.y0, problem.y1], atol=1e-9 * problem.y0)
    speed = np.sqrt(problem.v0**2 + 2 * problem.g * (problem.y0 - end["y"]))
    np.testing.assert_allclose(end["v"], speed, rtol=1e-9)


def test_first_integrals_constant_on_the_cycloid():
    problem = paper_problem()
    sample = solve_cycloid(problem).sample(np.linspace(problem.x0, problem.x1, 50))
    z = np.vstack([sample["y"], sample["slope"], sample["v"], sample["lam"]])
    values = np.array(first_integrals(problem.time_model).map(50)(z, problem.parameters))
    spread = np.ptp(values, axis=1) / np.max(np.abs(values), axis=1)
    assert np.all(spread < FIRST_INTEGRAL_TOL)


def test_constant_drag_energy_limit_by_hand():
    # Paper data: v0²/2 = 20000 m²/s², y1 = y0, chord 2000 m: the limit is c = 10 m/s².
    assert energy_precheck(paper_problem("constant", 9.99)) is None
    status, reason = energy_precheck(paper_problem("constant", 10.0))
    assert status is bo.Status.INFEASIBLE_DRAG and "|P0P1| = 10 m/s^2" in reason


def test_energy_height_pre_check():
    status, _ = energy_precheck(paper_problem().with_(y1=paper_problem().energy_height))
    assert status is bo.Status.INFEASIBLE_ENERGY


def test_casadi_symbols_accepted_by_user_law():
    law = bo.custom_drag_law(lambda v, c: c * ca.sqrt(v))
    assert float(law(4.0, 3.0)) == pytest.approx(6.0, rel=ROUND_OFF)


@pytest.mark.parametrize("offset", [0.0, 1e-9, -1e-9])
def test_closed_form_with_the_target_at_or_next_to_the_trough(offset):
    # from rest, (0, 200/π) to (100, 0): P1 is the cycloid's lowest point (end angle π)
    problem = bo.Problem(x0=0, y0=200 / np.pi, x1=100 * (1 + offset), y1=0, v0=0, g=G)
    exact, direct = bo.solve(problem, "analytic"), bo.solve(problem, "collocation")
    assert exact.success and direct.success
    assert exact.final_time == pytest.approx(direct.final_time, rel=COLLOCATION_CYCLOID_TIME)

"""Physics of the point-mass aircraft: atmosphere, tables, aerodynamics, propulsion, dynamics.

Tolerances, each used for one kind of check:

* ``REFERENCE`` (relative 1e-4): published five-figure values of the U.S. Standard Atmosphere
  1976 (the formulas are exact; the table values are rounded, one of them down);
* ``EXACT`` (relative 1e-12): quantities the formulas reproduce to rounding (layer base
  temperatures, sea level pressure, table points, energy identities);
* ``TABLE`` (absolute 1e-10 after dividing by the table's largest value): the B-spline
  interpolant through its data points;
* ``NEARBY`` (relative 1e-9): values or slopes compared 1e-6 either side of a kink, and the
  blended atmosphere against the exact one far from the layer boundaries;
* ``KNOT`` (absolute 1e-5): the jump of a spline derivative across a knot, sampled 1e-9 either
  side;
* ``ROUNDED`` (relative 1e-5): SI numbers as the sources print them, to six figures;
* ``QUOTED`` (absolute 5e-3): Mach numbers quoted to two decimals (0.38 and 1.00).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from brach_ocp.aircraft import (
    AircraftSpec,
    ConstantAtmosphere,
    ConstantThrust,
    ExponentialAtmosphere,
    FlightEnvelope,
    FuelFlow,
    NoThrust,
    ParabolicPolar,
    Propulsion,
    SpecificImpulse,
    StandardAtmosphere1976,
    Table1D,
    Table2D,
    TabulatedThrust,
    ThrustFunction,
    aircraft_rates,
    bryson,
    dynamic_pressure,
    flight_condition,
    load_factor,
    mach_number,
    specific_energy,
)
from brach_ocp.aircraft.aerodynamics import dynamic_pressure as air_dynamic_pressure
from brach_ocp.aircraft.atmosphere import GAS_CONSTANT, MOLAR_MASS

REFERENCE = 1e-4
EXACT = 1e-12
TABLE = 1e-10
NEARBY = 1e-9
KNOT = 1e-5
ROUNDED = 1e-5
QUOTED = 5e-3

ISA = StandardAtmosphere1976()
ISA_GEOMETRIC = StandardAtmosphere1976(geometric=True)
STATE_NAMES = ("x", "h", "v", "gamma", "m")


def _value(expression, symbol, point):
    """Numeric value of ``expression(symbol = point)``."""
    return float(ca.Function("f", [symbol], [expression])(point))


# --- atmosphere -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("height", "field", "expected"),
    [
        (0.0, "temperature", 288.15),
        (0.0, "pressure", 101325.0),
        (0.0, "density", 1.225),
        (0.0, "speed_of_sound", 340.294),
        (11000.0, "temperature", 216.65),
        (11000.0, "density", 0.36391),
        (11000.0, "pressure", 22632.06),
        (20000.0, "temperature", 216.65),
        (20000.0, "pressure", 5474.889),
        (32000.0, "temperature", 228.65),
        (32000.0, "density", 0.013225),
        (32000.0, "pressure", 868.0187),
        (47000.0, "temperature", 270.65),
        (47000.0, "pressure", 110.9063),
    ],
)
def test_standard_atmosphere_matches_1976_tables_at_geopotential_heights(height, field, expected):
    assert getattr(ISA.state(height), field) == pytest.approx(expected, rel=REFERENCE)


@pytest.mark.parametrize(
    ("height", "field", "expected"),
    [
        (11000.0, "temperature", 216.774),
        (11000.0, "density", 0.36480),
        (20000.0, "density", 0.088910),
        (20000.0, "temperature", 216.65),
        (32000.0, "temperature", 228.490),
        (32000.0, "density", 0.013555),
    ],
)
def test_standard_atmosphere_matches_1976_tables_at_geometric_heights(height, field, expected):
    assert getattr(ISA_GEOMETRIC.state(height), field) == pytest.approx(expected, rel=REFERENCE)


@pytest.mark.parametrize(
    ("height", "temperature"), [(0.0, 288.15), (11000.0, 216.65), (32000.0, 228.65)]
)
def test_layer_base_temperatures_are_exact(height, temperature):
    assert ISA.state(height).temperature == pytest.approx(temperature, rel=EXACT)


def test_ideal_gas_law_holds_at_every_height():
    for height in np.linspace(-5000.0, 47000.0, 27):
        air = ISA.state(float(height))
        gas_constant = GAS_CONSTANT / MOLAR_MASS
        assert air.pressure == pytest.approx(air.density * gas_constant * air.temperature, EXACT)


@pytest.mark.parametrize("boundary", [11000.0, 20000.0, 32000.0])
def test_standard_atmosphere_is_continuous_with_a_documented_slope_jump(boundary):
    h = ca.SX.sym("h")
    air = ISA.state(h)
    slope = ca.jacobian(air.temperature, h)
    below, above = boundary - 1e-6, boundary + 1e-6
    for field in ("temperature", "pressure", "density", "speed_of_sound"):
        expression = getattr(air, field)
        assert _value(expression, h, below) == pytest.approx(_value(expression, h, above), NEARBY)
    jump = _value(slope, h, above) - _value(slope, h, below)
    lapse_change = {11000.0: 6.5e-3, 20000.0: 1.0e-3, 32000.0: 1.8e-3}[boundary]
    assert jump == pytest.approx(lapse_change, rel=NEARBY)


def test_blended_atmosphere_is_smooth_and_close_to_the_standard():
    blended = StandardAtmosphere1976(blend_width=100.0)
    h = ca.SX.sym("h")
    slope = ca.jacobian(blended.state(h).temperature, h)
    assert _value(slope, h, 11000.0 - 1e-6) == pytest.approx(_value(slope, h, 11000.0 + 1e-6))
    assert abs(blended.state(11000.0).temperature - 216.65) < 0.5
    for height in (5000.0, 15000.0, 25000.0):
        for field in ("temperature", "density"):
            exact = getattr(ISA.state(height), field)
            assert getattr(blended.state(height), field) == pytest.approx(exact, rel=NEARBY)


@pytest.mark.parametrize("symbol", [ca.SX.sym("h"), ca.MX.sym("h")])
def test_atmospheres_accept_casadi_symbols(symbol):
    for model in (ISA, ISA_GEOMETRIC, ConstantAtmosphere(), ExponentialAtmosphere()):
        air = model.state(symbol)
        function = ca.Function("air", [symbol], [air.density, air.speed_of_sound])
        density, speed = (float(v) for v in function(12345.0))
        assert density == pytest.approx(model.state(12345.0).density, rel=EXACT)
        assert speed == pytest.approx(model.state(12345.0).speed_of_sound, rel=EXACT)


def test_exponential_and_constant_atmospheres():
    exponential = ExponentialAtmosphere(density=1.2, scale_height=8000.0)
    assert exponential.state(8000.0).density == pytest.approx(1.2 / math.e, rel=EXACT)
    constant = ConstantAtmosphere(density=0.5, temperature=250.0)
    assert constant.state(30000.0).density == 0.5
    assert constant.state(0.0).speed_of_sound == pytest.approx(math.sqrt(1.4 * 287.05287 * 250))


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: ConstantAtmosphere(density=-1.0), r"ConstantAtmosphere\.density = -1\.0"),
        (lambda: ExponentialAtmosphere(scale_height=0.0), r"scale_height = 0\.0.*> 0"),
        (lambda: StandardAtmosphere1976(blend_width=-5.0), r"blend_width = -5\.0"),
    ],
)
def test_atmosphere_parameters_are_validated(build, match):
    with pytest.raises(ValueError, match=match):
        build()


def test_standard_atmosphere_rejects_heights_outside_its_layers():
    ISA.check_heights(0.0, 47000.0)
    with pytest.raises(ValueError, match=r"upper height 50000\.0 m is outside"):
        ISA.check_heights(0.0, 50000.0)
    with pytest.raises(ValueError, match=r"lower <= upper"):
        ISA.check_heights(1000.0, 0.0)


# --- tables ---------------------------------------------------------------------------------


def test_one_dimensional_table_passes_through_its_points():
    table = Table1D("CD0", bryson.AERO_MACH, bryson.ZERO_LIFT_DRAG)
    for mach, value in zip(bryson.AERO_MACH, bryson.ZERO_LIFT_DRAG, strict=True):
        assert abs(table(mach) - value) <= TABLE * max(bryson.ZERO_LIFT_DRAG)


def test_two_dimensional_table_passes_through_its_grid():
    table = bryson.thrust_table()
    largest = np.max(table.values)
    for i, mach in enumerate(table.x_breakpoints):
        for j, height in enumerate(table.y_breakpoints):
            assert abs(table(mach, height) - table.values[i, j]) <= TABLE * largest


def test_thrust_table_is_converted_to_newtons_and_metres():
    table = bryson.thrust_table()
    # Mach 0.4 at 10 000 ft: 21 900 lbf in the paper.
    assert table(0.4, 3048.0) == pytest.approx(21900 * 4.4482216152605, rel=EXACT)
    assert table.domain == ((0.0, 1.8), (0.0, 21336.0))


def test_two_dimensional_table_orders_its_axes():
    x, y = np.array([0.0, 1, 2, 3, 4]), np.array([0.0, 10, 20, 30])
    values = np.add.outer(x**2, 0.1 * y) + np.outer(x, y)
    table = Table2D("f", x, y, values)
    assert table(3.0, 10.0) == pytest.approx(values[3, 1], rel=EXACT)
    assert table(1.0, 30.0) == pytest.approx(values[1, 3], rel=EXACT)


def _derivative_jumps(table: Table1D, order: int) -> float:
    """Largest jump of the ``order``-th derivative across the interior breakpoints."""
    x = ca.SX.sym("x")
    derivative = table(x)
    for _ in range(order):
        derivative = ca.jacobian(derivative, x)
    function = ca.Function("d", [x], [derivative])
    jumps = []
    for point in table.breakpoints[1:-1]:
        left, right = float(function(point - 1e-9)), float(function(point + 1e-9))
        assert math.isfinite(left) and math.isfinite(right)
        jumps.append(abs(right - left))
    return max(jumps)


@pytest.mark.parametrize("order", [1, 2])
def test_table_derivatives_are_finite_and_continuous_inside(order):
    table = Table1D("CLalpha", bryson.AERO_MACH, bryson.LIFT_SLOPE)
    assert _derivative_jumps(table, order) < KNOT


def test_table_derivatives_of_two_dimensional_table_are_continuous():
    table = bryson.thrust_table()
    m, h = ca.SX.sym("m"), ca.SX.sym("h")
    gradient = ca.Function("g", [m, h], [ca.jacobian(table(m, h), ca.vertcat(m, h))])
    for mach in table.x_breakpoints[1:-1]:
        left = np.array(gradient(mach - 1e-9, 5000.0))
        right = np.array(gradient(mach + 1e-9, 5000.0))
        assert np.all(np.isfinite(left))
        np.testing.assert_allclose(left, right, atol=KNOT * np.max(np.abs(left)))


def test_pchip_table_matches_the_hermite_cubic_and_does_not_overshoot():
    table = Table1D("steps", [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 1.0, 2.0], method="pchip")
    # Slopes 1.5, 0, 0, 1.5 (Fritsch-Carlson); the Hermite cubic at the middle of [0, 1].
    assert table(0.5) == pytest.approx(0.125 * 1.5 + 0.5, rel=EXACT)
    assert table(1.5) == pytest.approx(1.0, rel=EXACT)
    drag = Table1D("CD0", bryson.AERO_MACH, bryson.ZERO_LIFT_DRAG, method="pchip")
    for mach in np.linspace(0.0, 0.8, 41):
        assert drag(mach) == pytest.approx(0.013, rel=EXACT)
    for k, mach in enumerate(drag.breakpoints):
        assert abs(drag(mach) - drag.values[k]) <= TABLE * max(drag.values)
    assert _derivative_jumps(drag, 1) < KNOT


def test_table_derivative_at_its_ends_is_the_inside_derivative():
    table = bryson.thrust_table()
    m, h = ca.SX.sym("m"), ca.SX.sym("h")
    slope = ca.Function("s", [m, h], [ca.jacobian(table(m, h), h)])
    at_end, inside = float(slope(0.38, 0.0)), float(slope(0.38, 1e-6))
    assert at_end == pytest.approx(inside, rel=NEARBY)
    assert at_end < 0


def test_table_holds_its_end_values_outside_its_range():
    table = Table1D("cube", [0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 8.0, 27.0])
    assert table(5.0) == pytest.approx(27.0, rel=EXACT)
    assert table(-1.0) == pytest.approx(0.0, abs=TABLE)


@pytest.mark.parametrize(
    ("points", "values", "match"),
    [
        ([0.0, 1.0, 1.0, 2.0], [0, 1, 2, 3], r"'drag'.*breakpoint 2 \(1\.0\) does not exceed"),
        ([0.0, 2.0, 1.0, 3.0], [0, 1, 2, 3], r"breakpoint 2 \(1\.0\)"),
        ([0.0, 1.0, 2.0, 3.0], [0, 1, 2], r"'drag'.*shape \(3,\).*need \(4,\)"),
        ([0.0, 1.0, 2.0, 3.0], [0, 1, np.nan, 3], r"value at index \(2,\) is nan"),
        ([0.0, 1.0, 2.0], [0, 1, 2], r"at least 4"),
    ],
)
def test_table_validation(points, values, match):
    with pytest.raises(ValueError, match=match):
        Table1D("drag", points, values)


def test_table_method_is_validated():
    with pytest.raises(ValueError, match=r"'drag': method 'akima' is not one of"):
        Table1D("drag", [0, 1, 2, 3], [0, 1, 2, 3], method="akima")


def test_two_dimensional_table_validation():
    with pytest.raises(ValueError, match=r"'T'.*y breakpoints.*breakpoint 3"):
        Table2D("T", [0, 1, 2, 3], [0, 1, 2, 2, 4], np.zeros((4, 5)))
    with pytest.raises(ValueError, match=r"shape \(5, 4\), breakpoints need \(4, 5\)"):
        Table2D("T", [0, 1, 2, 3], [0, 1, 2, 3, 4], np.zeros((5, 4)))


def test_covers_tells_whether_an_envelope_is_inside():
    table = bryson.thrust_table()
    assert table.covers((0.2, 1.8), (0.0, 20000.0))
    assert not table.covers((0.2, 2.0), (0.0, 20000.0))
    with pytest.raises(ValueError, match=r"'bryson_thrust' covers height.*\[0\.0, 25000\.0\]"):
        table.check_covers((0.2, 1.8), (0.0, 25000.0), what=("Mach", "height"))
    one = Table1D("eta", bryson.AERO_MACH, bryson.ETA)
    assert one.covers(0.0, 1.8) and not one.covers(-0.1, 1.0)


# --- aerodynamics and propulsion --------------------------------------------------------------


def _polar(**changes) -> ParabolicPolar:
    settings = {"reference_area": 20.0, "lift_slope": 5.0, "zero_lift_drag": 0.02, "induced": 0.05}
    return ParabolicPolar(**(settings | changes))


def test_polar_forces():
    forces = _polar().forces(density=1.0, speed=100.0, alpha=0.1, mach=0.3)
    q = 0.5 * 1.0 * 100.0**2
    assert forces.dynamic_pressure == pytest.approx(q, rel=EXACT)
    assert forces.lift == pytest.approx(q * 20.0 * 0.5, rel=EXACT)
    assert forces.drag == pytest.approx(q * 20.0 * (0.02 + 0.05 * 0.25), rel=EXACT)
    assert air_dynamic_pressure(1.0, 100.0) == pytest.approx(q, rel=EXACT)


def test_eta_form_is_the_parabolic_polar_with_k_equal_eta_over_lift_slope():
    eta = _polar(induced=0.6, induced_form="eta")
    k = _polar(induced=0.6 / 5.0)
    assert eta.drag_coefficient(0.07, 0.9) == pytest.approx(k.drag_coefficient(0.07, 0.9), EXACT)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"reference_area": -49.0}, r"reference_area = -49\.0: must be a finite area > 0"),
        ({"zero_lift_drag": -0.01}, r"zero_lift_drag = -0\.01: must be >= 0"),
        ({"induced_form": "K"}, r"induced_form = 'K'"),
        ({"alpha_bounds": (0.2, -0.2)}, r"alpha_bounds.*lower < upper"),
        ({"lift_slope": "5"}, r"lift_slope = '5': must be a number or a Table1D"),
    ],
)
def test_polar_validation(changes, match):
    with pytest.raises(ValueError, match=match):
        _polar(**changes)


def test_thrust_models():
    v, h = ca.SX.sym("v"), ca.SX.sym("h")
    user = ca.Function("T", [v, h], [1000.0 + v - 0.01 * h])
    assert float(ThrustFunction(user).thrust(200.0, 1000.0, 0.6)) == pytest.approx(1190.0)
    assert ThrustFunction(lambda v, h: 2 * v).thrust(3.0, 0.0, 0.0) == 6.0
    assert ConstantThrust(5.0).thrust(100.0, 0.0, 0.3) == 5.0
    assert NoThrust().thrust(100.0, 0.0, 0.3) == 0.0
    with pytest.raises(ValueError, match=r"ConstantThrust\.value = -1\.0"):
        ConstantThrust(-1.0)
    with pytest.raises(ValueError, match=r"function: ca.Function 'T1' must map \(v, h\)"):
        ThrustFunction(ca.Function("T1", [v], [v]))
    with pytest.raises(ValueError, match=r"ThrustFunction\.function = 3\.0: must be callable"):
        ThrustFunction(3.0)


def test_fuel_flow_models():
    assert SpecificImpulse(1600.0).mass_rate(9806.65, 0.0, 0.0) == pytest.approx(-1 / 1.6, EXACT)
    assert FuelFlow(2.5).mass_rate(1e5, 100.0, 0.0) == -2.5
    assert FuelFlow(lambda v, h: v / 100).mass_rate(0.0, 300.0, 0.0) == -3.0
    with pytest.raises(ValueError, match=r"SpecificImpulse\.isp = 0\.0"):
        SpecificImpulse(0.0)
    with pytest.raises(ValueError, match=r"FuelFlow\.rate = -1\.0"):
        FuelFlow(-1.0)


# --- dynamics -------------------------------------------------------------------------------


def _symbols(names=STATE_NAMES):
    states = {name: ca.SX.sym(name) for name in names}
    return states, {"alpha": ca.SX.sym("alpha")}


def _random_points(count: int, seed: int = 1) -> np.ndarray:
    """Random ``(x, h, v, gamma, m, alpha)`` inside the Bryson envelope."""
    rng = np.random.default_rng(seed)
    low = [0.0, 0.0, 60.0, -1.2, 15000.0, -0.3]
    high = [1e5, 20000.0, 500.0, 1.2, 20000.0, 0.3]
    return rng.uniform(low, high, size=(count, 6))


def _energy_check(spec: AircraftSpec):
    """``(m g dE/dt, (T cos(alpha) - D) v)`` as one Function of the states and control."""
    states, controls = _symbols()
    rates = aircraft_rates(states, controls, spec)
    g, v = spec.gravity, states["v"]
    energy_rate = rates["h"] + v * rates["v"] / g
    cond = flight_condition(states, controls, spec)
    power = (cond.thrust * ca.cos(controls["alpha"]) - cond.aero.drag) * v
    inputs = [*states.values(), controls["alpha"]]
    return ca.Function("e", inputs, [states["m"] * g * energy_rate, power])


def test_without_thrust_or_drag_the_energy_height_is_constant():
    frictionless = _polar(zero_lift_drag=0.0, induced=0.0)
    spec = AircraftSpec(ISA, frictionless, Propulsion(NoThrust(), SpecificImpulse(1000.0)))
    check = _energy_check(spec)
    for point in _random_points(50):
        work, power = (float(value) for value in check(*point))
        assert power == 0.0
        assert abs(work) <= EXACT * point[4] * spec.gravity * point[2]


def test_energy_height_changes_with_the_excess_power():
    spec = bryson.aircraft()
    check = _energy_check(spec)
    for point in _random_points(50, seed=2):
        work, power = (float(value) for value in check(*point))
        scale = abs(power) + point[4] * spec.gravity * point[2] * 1e-3
        assert abs(work - power) <= EXACT * scale


@pytest.mark.parametrize("method", ["bspline", "pchip"])
def test_rates_build_from_sx_and_mx_alike_with_finite_hessians(method):
    spec = bryson.aircraft(method=method)
    point = _random_points(1, seed=3)[0]
    values = []
    for kind in (ca.SX, ca.MX):
        z = kind.sym("z", 6)
        states = {name: z[i] for i, name in enumerate(STATE_NAMES)}
        rates = aircraft_rates(states, {"alpha": z[5]}, spec)
        rhs = ca.vertcat(*rates.values())
        hessian = ca.hessian(ca.sum1(rhs), z)[0]
        rhs_value, hessian_value = ca.Function("f", [z], [rhs, hessian])(point)
        assert np.all(np.isfinite(np.array(hessian_value)))
        values.append(np.array(rhs_value).ravel())
    np.testing.assert_allclose(values[0], values[1], rtol=EXACT)


def test_rates_at_the_bryson_start():
    spec = bryson.aircraft()
    start = bryson.ClimbConditions()
    states = {"x": 0.0, "h": 0.0, "v": start.initial_speed, "gamma": 0.0, "m": start.initial_mass}
    rates = aircraft_rates(states, {"alpha": 0.0}, spec)
    mach = start.initial_speed / ISA.state(0.0).speed_of_sound
    thrust = float(spec.propulsion.thrust.thrust(start.initial_speed, 0.0, mach))
    drag_coefficient = spec.aero.zero_lift_drag(mach)
    drag = (
        0.5
        * ISA.state(0.0).density
        * start.initial_speed**2
        * bryson.REFERENCE_AREA
        * drag_coefficient
    )
    assert mach == pytest.approx(0.38, abs=QUOTED)
    assert rates["x"] == pytest.approx(start.initial_speed, rel=EXACT)
    assert rates["h"] == 0.0
    assert rates["v"] == pytest.approx((thrust - drag) / start.initial_mass, rel=EXACT)
    assert rates["gamma"] == pytest.approx(-9.80665 / start.initial_speed, rel=EXACT)
    assert rates["m"] == pytest.approx(-thrust / (9.80665 * 1600.0), rel=EXACT)


def test_rates_are_keyed_like_the_states_and_mass_is_optional():
    glider = AircraftSpec(ConstantAtmosphere(), _polar(), mass=500.0)
    states, controls = _symbols(("h", "v", "gamma"))
    rates = aircraft_rates(states, controls, glider)
    assert list(rates) == ["h", "v", "gamma"]
    states, controls = _symbols(("gamma", "v", "h", "x", "m"))
    assert list(aircraft_rates(states, controls, bryson.aircraft())) == [
        "gamma",
        "v",
        "h",
        "x",
        "m",
    ]


@pytest.mark.parametrize(
    ("names", "controls", "spec", "match"),
    [
        (("h", "v"), ("alpha",), None, r"missing \['gamma'\]"),
        (("h", "v", "gamma", "q"), ("alpha",), None, r"unknown \['q'\]"),
        (("h", "v", "gamma", "m"), ("theta",), None, r"controls: got \['theta'\]"),
        (("h", "v", "gamma"), ("alpha",), None, r"fuel model, so the states need a mass"),
        (("h", "v", "gamma"), ("alpha",), "glider", r"no 'm' and AircraftSpec\.mass is None"),
    ],
)
def test_rates_reject_wrong_names(names, controls, spec, match):
    states = {name: ca.SX.sym(name) for name in names}
    controls = {name: ca.SX.sym(name) for name in controls}
    spec = AircraftSpec(ISA, _polar()) if spec == "glider" else bryson.aircraft()
    with pytest.raises(ValueError, match=match):
        aircraft_rates(states, controls, spec)


def test_derived_quantities():
    spec = AircraftSpec(ConstantAtmosphere(), _polar(), mass=1000.0)
    states = {"h": 100.0, "v": 50.0, "gamma": 0.0}
    q = 0.5 * 1.225 * 50.0**2
    assert dynamic_pressure(states, spec) == pytest.approx(q, rel=EXACT)
    assert mach_number(states, spec) == pytest.approx(50.0 / 340.294, rel=REFERENCE)
    assert specific_energy(states, spec) == pytest.approx(100.0 + 2500.0 / (2 * 9.80665), EXACT)
    assert load_factor(states, {"alpha": 0.1}, spec) == pytest.approx(
        q * 20.0 * 0.5 / (1000.0 * 9.80665), rel=EXACT
    )


def test_level_flight_at_unit_load_factor_keeps_the_path_angle():
    spec = AircraftSpec(ConstantAtmosphere(), _polar(), mass=1000.0)
    states = {"h": 0.0, "v": 60.0, "gamma": 0.0}
    alpha = 1000.0 * 9.80665 / (0.5 * 1.225 * 60.0**2 * 20.0 * 5.0)
    assert load_factor(states, {"alpha": alpha}, spec) == pytest.approx(1.0, rel=EXACT)
    assert abs(aircraft_rates(states, {"alpha": alpha}, spec)["gamma"]) <= EXACT * 9.80665 / 60


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: AircraftSpec(ISA, _polar(), mass=-5.0), r"AircraftSpec\.mass = -5\.0"),
        (lambda: AircraftSpec(ISA, _polar(), gravity=0.0), r"AircraftSpec\.gravity = 0\.0"),
        (lambda: FlightEnvelope(height=(0.0, 1e4), mach=(-0.1, 1.0)), r"Mach numbers must"),
        (lambda: bryson.ClimbConditions(initial_mass=-1.0), r"initial_mass = -1\.0"),
    ],
)
def test_spec_validation(build, match):
    with pytest.raises(ValueError, match=match):
        build()


@pytest.mark.parametrize(
    ("envelope", "match"),
    [
        (FlightEnvelope(height=(0.0, 20000.0), mach=(0.0, 2.0)), r"'bryson_CLalpha' covers Mach"),
        (FlightEnvelope(height=(0.0, 22000.0), mach=(0.0, 1.8)), r"'bryson_thrust' covers height"),
        (FlightEnvelope(height=(0.0, 50000.0), mach=(0.0, 1.8)), r"upper height 50000\.0 m"),
    ],
)
def test_spec_rejects_an_envelope_its_tables_do_not_cover(envelope, match):
    with pytest.raises(ValueError, match=match):
        AircraftSpec(
            StandardAtmosphere1976(geometric=True),
            bryson.aerodynamics(),
            bryson.propulsion(),
            envelope=envelope,
        )


def test_tabulated_thrust_checks_its_envelope():
    thrust = TabulatedThrust(bryson.thrust_table())
    thrust.check_envelope((0.0, 1.8), (0.0, 21000.0))
    with pytest.raises(ValueError, match=r"covers Mach"):
        thrust.check_envelope((0.0, 1.9), (0.0, 21000.0))


def test_bryson_data_in_si_units():
    assert pytest.approx(49.2386, rel=ROUNDED) == bryson.REFERENCE_AREA
    assert pytest.approx(19050.864, rel=ROUNDED) == bryson.INITIAL_MASS
    conditions = bryson.ClimbConditions()
    assert conditions.initial_speed == pytest.approx(129.314, rel=ROUNDED)
    assert conditions.final_height == pytest.approx(19994.88, rel=EXACT)
    final_mach = (
        conditions.final_speed / ISA_GEOMETRIC.state(conditions.final_height).speed_of_sound
    )
    assert conditions.final_speed == pytest.approx(295.092, rel=ROUNDED)
    assert final_mach == pytest.approx(1.0, abs=QUOTED)
    assert bryson.THRUST_FROM_PAPER.sum() == 77
    assert not bryson.THRUST_FROM_PAPER[0, 1] and bryson.THRUST_FROM_PAPER[0, 0]


#: The published thrust cells (thousands of lbf) per Mach row, as YAPSS transcribes the paper
#: independently of the filled PSOPT table in ``bryson``.
PUBLISHED_THRUST = (
    (24.2,),
    (28.0, 24.6, 21.1, 18.1, 15.2, 12.8, 10.7),
    (28.3, 25.2, 21.9, 18.7, 15.9, 13.4, 11.2, 7.3, 4.4),
    (30.8, 27.2, 23.8, 20.5, 17.3, 14.7, 12.3, 8.1, 4.9),
    (34.5, 30.3, 26.6, 23.2, 19.8, 16.8, 14.1, 9.4, 5.6, 1.1),
    (37.9, 34.3, 30.4, 26.8, 23.3, 19.8, 16.8, 11.2, 6.8, 1.4),
    (36.1, 38.0, 34.9, 31.3, 27.3, 23.6, 20.1, 13.4, 8.3, 1.7),
    (36.6, 38.5, 36.1, 31.6, 28.1, 24.2, 16.2, 10.0, 2.2),
    (38.7, 35.7, 32.0, 28.1, 19.3, 11.9, 2.9),
    (34.6, 31.1, 21.7, 13.3, 3.1),
)


def test_bryson_tables_agree_with_a_second_transcription():
    table = np.asarray(bryson.THRUST_KLBF)
    for row, mask, published in zip(table, bryson.THRUST_FROM_PAPER, PUBLISHED_THRUST, strict=True):
        assert tuple(row[mask]) == published
    # ceacoest's form: C_D0 in thousandths, eta in hundredths.
    assert np.allclose(bryson.ZERO_LIFT_DRAG, np.array([13, 13, 13, 14, 31, 41, 39, 36, 35]) / 1e3)
    assert np.allclose(bryson.ETA, np.array([54, 54, 54, 75, 79, 78, 89, 93, 93]) / 1e2)


def test_tables_equal_casadi_not_a_knot_b_splines():
    """The truncated-power tables (docs/aircraft.md §2) are ``ca.interpolant``'s splines."""
    machs = np.linspace(0.0, 1.8, 181)
    for table in bryson.aerodynamics().tables():
        reference = ca.interpolant("reference", "bspline", [table.breakpoints], table.values)
        for mach in machs:
            assert abs(table(mach) - float(reference(mach))) <= EXACT * max(table.values)
    thrust = bryson.thrust_table()
    reference = ca.interpolant(
        "reference",
        "bspline",
        [thrust.x_breakpoints, thrust.y_breakpoints],
        thrust.values.ravel(order="F"),
    )
    for mach in machs[::5]:
        for height in np.linspace(0.0, 21336.0, 43):
            expected = float(reference(ca.vertcat(mach, height)))
            assert abs(thrust(mach, height) - expected) <= TABLE * np.max(thrust.values)

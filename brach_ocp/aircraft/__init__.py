"""Physics of a point-mass aircraft in the vertical plane, as CasADi expressions.

* :mod:`~brach_ocp.aircraft.atmosphere` -- constant, exponential and 1976 standard atmospheres;
* :mod:`~brach_ocp.aircraft.tables` -- 1-D and 2-D tables as smooth cubic splines in SX;
* :mod:`~brach_ocp.aircraft.aerodynamics` -- lift and drag from a parabolic polar;
* :mod:`~brach_ocp.aircraft.propulsion` -- thrust and fuel-flow models;
* :mod:`~brach_ocp.aircraft.dynamics` -- the equations of motion and derived quantities;
* :mod:`~brach_ocp.aircraft.bryson` -- data of Bryson's supersonic minimum time to climb.
"""

from brach_ocp.aircraft.aerodynamics import AeroForces, ParabolicPolar
from brach_ocp.aircraft.atmosphere import (
    Atmosphere,
    AtmosphereState,
    ConstantAtmosphere,
    ExponentialAtmosphere,
    StandardAtmosphere1976,
)
from brach_ocp.aircraft.dynamics import (
    AircraftSpec,
    FlightCondition,
    FlightEnvelope,
    aircraft_rates,
    dynamic_pressure,
    flight_condition,
    load_factor,
    mach_number,
    specific_energy,
)
from brach_ocp.aircraft.propulsion import (
    ConstantThrust,
    FuelFlow,
    NoThrust,
    Propulsion,
    SpecificImpulse,
    TabulatedThrust,
    ThrustFunction,
)
from brach_ocp.aircraft.tables import Table1D, Table2D

__all__ = [
    "AeroForces",
    "AircraftSpec",
    "Atmosphere",
    "AtmosphereState",
    "ConstantAtmosphere",
    "ConstantThrust",
    "ExponentialAtmosphere",
    "FlightCondition",
    "FlightEnvelope",
    "FuelFlow",
    "NoThrust",
    "ParabolicPolar",
    "Propulsion",
    "SpecificImpulse",
    "StandardAtmosphere1976",
    "Table1D",
    "Table2D",
    "TabulatedThrust",
    "ThrustFunction",
    "aircraft_rates",
    "dynamic_pressure",
    "flight_condition",
    "load_factor",
    "mach_number",
    "specific_energy",
]

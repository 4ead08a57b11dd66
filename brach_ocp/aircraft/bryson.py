"""Data of Bryson's minimum time to climb of a supersonic interceptor (an F-4 with J79 engines).

Source: A. E. Bryson Jr., M. N. Desai and W. C. Hoffman, "Energy-state approximation in
performance optimization of supersonic aircraft", *J. Aircraft* 6(6):481-488, 1969,
doi:10.2514/3.44093; also J. T. Betts, *Practical Methods for Optimal Control Using Nonlinear
Programming*, SIAM, 2001, whose boundary conditions and bounds the GPOPS example copies.  The
numbers below were taken from public implementations of the problem, which agree with one
another on every thrust value the paper gives and on all of the aerodynamic data:

* the PSOPT example ``climb.cxx`` (V. M. Becerra, after the GPOPS manual) -- Mach breakpoints,
  ``C_Lalpha``, ``C_D0``, ``eta``, the full 10 x 10 thrust table in lbf, ``S = 530 ft^2``,
  ``Isp = 1600 s``, the 42 000 lb weight and the boundary conditions in ft and ft/s;
* the GPOPS (SI) example ``brysonMinimumClimbMain.m`` -- the same data in SI units
  (``S = 49.2386 m^2``, final height 19994.88 m, speeds 129.314 and 295.092 m/s, mass
  19050.864 kg); its thrust table is "extended via linear extrapolation" and differs from
  PSOPT's only in three cells the paper leaves empty (Mach 1.4, 1.6, 1.8 at sea level);
* the YAPSS (S. R. Hall) minimum-time-to-climb example -- the same aerodynamic data, and the
  thrust table with the cells the paper leaves empty marked (:data:`THRUST_FROM_PAPER`);
* the ceacoest minimum-time-to-climb example -- the same aerodynamic tables and the same
  published thrust cells, with yet another fill of the empty ones;
* dymos (OpenMDAO) ``examples/min_time_climb`` -- a flat-Earth SI variant (final ``h = 20 km``,
  ``M = 1``, ``alpha`` within 8 deg) whose published result is about 321 s; its aerodynamics are
  tanh fits and its thrust a smoothed table, so it serves only as a reference result.

Units: the sources are in U.S. customary units and are converted exactly here with
``1 ft = 0.3048 m``, ``1 lbf = 4.4482216152605 N``, ``1 lb = 0.45359237 kg``.  Thrust is tabulated
in thousands of lbf against Mach number and altitude in thousands of ft; the table below is in N
against Mach number and m.  The 42 000 lb weight at standard gravity is a mass of 42 000 lb =
19050.8795 kg; the SI examples' 19050.864 kg rounds 1 lb to 0.453592 kg (8e-7 relative).

The paper's induced drag is ``eta C_Lalpha alpha^2`` (``K = eta / C_Lalpha``), see
:class:`~brach_ocp.aircraft.aerodynamics.ParabolicPolar` with ``induced_form = "eta"``.
Thrust cells marked ``False`` in :data:`THRUST_FROM_PAPER` (high Mach near the ground, low
Mach aloft) lie away from the climb path; their values are PSOPT's fill and only keep the
spline well behaved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brach_ocp.aircraft.aerodynamics import ParabolicPolar
from brach_ocp.aircraft.atmosphere import Atmosphere, StandardAtmosphere1976
from brach_ocp.aircraft.dynamics import AircraftSpec, FlightEnvelope
from brach_ocp.aircraft.propulsion import Propulsion, SpecificImpulse, TabulatedThrust
from brach_ocp.aircraft.tables import Table1D, Table2D

FOOT = 0.3048
POUND_FORCE = 4.4482216152605
POUND_MASS = 0.45359237

#: Mach breakpoints of the aerodynamic tables.
AERO_MACH = (0.0, 0.4, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8)
#: Lift-curve slope ``C_Lalpha``, per radian.
LIFT_SLOPE = (3.44, 3.44, 3.44, 3.58, 4.44, 3.44, 3.01, 2.86, 2.44)
#: Zero-lift drag coefficient ``C_D0``.
ZERO_LIFT_DRAG = (0.013, 0.013, 0.013, 0.014, 0.031, 0.041, 0.039, 0.036, 0.035)
#: Induced-drag factor ``eta`` of ``C_D = C_D0 + eta C_Lalpha alpha^2``.
ETA = (0.54, 0.54, 0.54, 0.75, 0.79, 0.78, 0.89, 0.93, 0.93)

#: Mach breakpoints of the thrust table.
THRUST_MACH = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8)
#: Altitude breakpoints of the thrust table as published, thousands of ft.
THRUST_ALTITUDE_KFT = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 70.0)
#: Maximum thrust as published, thousands of lbf; row ``i`` is Mach ``i``, column ``j`` altitude.
THRUST_KLBF = (
    (24.2, 24.0, 20.3, 17.3, 14.5, 12.2, 10.2, 5.7, 3.4, 0.1),
    (28.0, 24.6, 21.1, 18.1, 15.2, 12.8, 10.7, 6.5, 3.9, 0.2),
    (28.3, 25.2, 21.9, 18.7, 15.9, 13.4, 11.2, 7.3, 4.4, 0.4),
    (30.8, 27.2, 23.8, 20.5, 17.3, 14.7, 12.3, 8.1, 4.9, 0.8),
    (34.5, 30.3, 26.6, 23.2, 19.8, 16.8, 14.1, 9.4, 5.6, 1.1),
    (37.9, 34.3, 30.4, 26.8, 23.3, 19.8, 16.8, 11.2, 6.8, 1.4),
    (36.1, 38.0, 34.9, 31.3, 27.3, 23.6, 20.1, 13.4, 8.3, 1.7),
    (34.3, 36.6, 38.5, 36.1, 31.6, 28.1, 24.2, 16.2, 10.0, 2.2),
    (32.5, 35.2, 42.1, 38.7, 35.7, 32.0, 28.1, 19.3, 11.9, 2.9),
    (30.7, 33.8, 45.7, 41.3, 39.8, 34.6, 31.1, 21.7, 13.3, 3.1),
)
#: Number of leading and trailing cells of each Mach row that the paper leaves empty.
_EMPTY_LEADING = (0, 0, 0, 0, 0, 0, 0, 1, 3, 5)
_EMPTY_TRAILING = (9, 3, 1, 1, 0, 0, 0, 0, 0, 0)
#: ``True`` where the thrust value is Bryson's, ``False`` where it is an extrapolated fill.
THRUST_FROM_PAPER = np.array(
    [
        [lead <= j < len(THRUST_ALTITUDE_KFT) - trail for j in range(len(THRUST_ALTITUDE_KFT))]
        for lead, trail in zip(_EMPTY_LEADING, _EMPTY_TRAILING, strict=True)
    ]
)

#: Wing reference area, 530 ft^2 in m^2.
REFERENCE_AREA = 530.0 * FOOT**2
#: Specific impulse of the two J79 engines, s.
SPECIFIC_IMPULSE = 1600.0
#: Initial mass: 42 000 lb, kg.
INITIAL_MASS = 42000.0 * POUND_MASS
#: Angle-of-attack bounds of the GPOPS/PSOPT formulation, rad (dymos uses +-8 deg).
ALPHA_BOUNDS = (-math.radians(20.0), math.radians(20.0))
#: Flight envelope: 0 to 69 000 ft, Mach 0 to 1.8 (the tables' range).
ENVELOPE = FlightEnvelope(height=(0.0, 69000.0 * FOOT), mach=(0.0, 1.8))


@dataclass(frozen=True)
class ClimbConditions:
    """Boundary conditions of the climb (SI); range, final mass and final time are free.

    The defaults are Bryson's: from sea level at 424.26 ft/s (Mach 0.38) in level flight to
    65 600 ft at 968.148 ft/s (Mach 1.0 at that height) in level flight.
    """

    initial_height: float = 0.0
    initial_speed: float = 424.26 * FOOT
    initial_flight_path_angle: float = 0.0
    initial_mass: float = INITIAL_MASS
    initial_range: float = 0.0
    final_height: float = 65600.0 * FOOT
    final_speed: float = 968.148 * FOOT
    final_flight_path_angle: float = 0.0

    def __post_init__(self) -> None:
        for name in ("initial_speed", "initial_mass", "final_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ClimbConditions.{name} = {value!r}: must be finite and > 0")


def aerodynamics(method: str = "bspline") -> ParabolicPolar:
    """Bryson's polar: ``C_Lalpha(M)``, ``C_D0(M)``, ``eta(M)`` tables and ``S``.

    Parameters
    ----------
    method : {"bspline", "pchip"}
        Interpolation of the Mach tables.  ``"bspline"`` (default) is the not-a-knot cubic
        spline (MATLAB's ``interp1(..., 'spline')``), which rings below Mach 0.8; ``"pchip"``
        follows the data without overshoot (as the ceacoest example does).
    """
    return ParabolicPolar(
        reference_area=REFERENCE_AREA,
        lift_slope=Table1D("bryson_CLalpha", AERO_MACH, LIFT_SLOPE, method),
        zero_lift_drag=Table1D("bryson_CD0", AERO_MACH, ZERO_LIFT_DRAG, method),
        induced=Table1D("bryson_eta", AERO_MACH, ETA, method),
        induced_form="eta",
        alpha_bounds=ALPHA_BOUNDS,
    )


def thrust_table() -> Table2D:
    """Maximum thrust ``T(M, h)`` in N against Mach number and altitude in m."""
    return Table2D(
        "bryson_thrust",
        THRUST_MACH,
        np.asarray(THRUST_ALTITUDE_KFT) * 1000.0 * FOOT,
        np.asarray(THRUST_KLBF) * 1000.0 * POUND_FORCE,
    )


def propulsion() -> Propulsion:
    """Full-throttle J79 pair: tabulated thrust, fuel flow ``T / (g0 Isp)``."""
    return Propulsion(
        thrust=TabulatedThrust(thrust_table()), fuel=SpecificImpulse(SPECIFIC_IMPULSE)
    )


def aircraft(atmosphere: Atmosphere | None = None, method: str = "bspline") -> AircraftSpec:
    """The interceptor as an :class:`AircraftSpec`, checked against :data:`ENVELOPE`.

    Parameters
    ----------
    atmosphere : Atmosphere, optional
        Default: the 1976 standard atmosphere at geometric height (Bryson used the 1962
        standard, identical below 51 km).
    method : {"bspline", "pchip"}
        Interpolation of the aerodynamic Mach tables, see :func:`aerodynamics`.
    """
    return AircraftSpec(
        atmosphere=atmosphere or StandardAtmosphere1976(geometric=True),
        aero=aerodynamics(method),
        propulsion=propulsion(),
        envelope=ENVELOPE,
    )

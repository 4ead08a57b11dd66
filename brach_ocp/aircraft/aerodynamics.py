"""Aerodynamic forces of a point-mass aircraft from a parabolic drag polar.

.. math::

    q = \\tfrac12 \\rho v^2, \\qquad L = q S C_L, \\qquad D = q S C_D, \\qquad
    C_L = C_{L\\alpha}(M)\\, \\alpha, \\qquad C_D = C_{D0}(M) + K(M)\\, C_L^2 .

Bryson, Desai & Hoffman (1969) write the induced drag as ``eta C_Lalpha alpha^2``; since
``C_L^2 = C_Lalpha^2 alpha^2`` this is the parabolic polar with ``K = eta / C_Lalpha``.
:class:`ParabolicPolar` takes either form (``induced_form = "k"`` or ``"eta"``) so that tabulated
``eta(M)`` is interpolated as published rather than as a ratio of two splines.

Each coefficient is a constant or a :class:`~brach_ocp.aircraft.tables.Table1D` in Mach number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from brach_ocp.aircraft.tables import Table1D

#: A coefficient: a constant, or a table in Mach number.
Coefficient = float | Table1D

_INDUCED_FORMS = ("k", "eta")


def dynamic_pressure(density: Any, speed: Any) -> Any:
    """Dynamic pressure ``q = rho v^2 / 2`` (Pa)."""
    return 0.5 * density * speed**2


def _evaluate(coefficient: Coefficient, mach: Any) -> Any:
    """Value of a constant or Mach-tabulated coefficient."""
    return coefficient(mach) if isinstance(coefficient, Table1D) else coefficient


def _check_coefficient(field: str, coefficient: Coefficient) -> None:
    """Raise ``ValueError`` unless a constant coefficient is finite (tables check themselves)."""
    if isinstance(coefficient, Table1D):
        return
    if isinstance(coefficient, bool) or not isinstance(coefficient, int | float):
        raise ValueError(
            f"ParabolicPolar.{field} = {coefficient!r}: must be a number or a Table1D in Mach"
        )
    if not math.isfinite(coefficient):
        raise ValueError(f"ParabolicPolar.{field} = {coefficient!r}: must be finite")


def _check_bounds(field: str, bounds: tuple[float, float] | None) -> None:
    """Raise ``ValueError`` unless ``bounds`` is ``None`` or finite with ``lower < upper``."""
    if bounds is None:
        return
    lower, upper = bounds
    if not (math.isfinite(lower) and math.isfinite(upper) and lower < upper):
        raise ValueError(
            f"ParabolicPolar.{field} = {bounds!r}: must be finite (lower, upper) with lower < upper"
        )


@dataclass(frozen=True)
class AeroForces:
    """Lift, drag and the dynamic pressure they were computed from (floats or expressions).

    Attributes
    ----------
    lift : float or casadi expression
        ``L = q S C_L``, N.
    drag : float or casadi expression
        ``D = q S C_D``, N.
    dynamic_pressure : float or casadi expression
        ``q = rho v^2 / 2``, Pa.
    """

    lift: Any
    drag: Any
    dynamic_pressure: Any


@dataclass(frozen=True)
class ParabolicPolar:
    """Linear lift curve and parabolic drag polar, coefficients constant or tabulated in Mach.

    Parameters
    ----------
    reference_area : float
        Wing reference area ``S`` the coefficients refer to, m^2 (> 0).
    lift_slope : float or Table1D
        ``C_Lalpha``, per radian.
    zero_lift_drag : float or Table1D
        ``C_D0`` (>= 0 when constant).
    induced : float or Table1D
        ``K`` of ``C_D = C_D0 + K C_L^2`` or ``eta`` of ``C_D = C_D0 + eta C_Lalpha alpha^2``,
        see ``induced_form`` (>= 0 when constant).
    induced_form : {"k", "eta"}
        Which of the two the ``induced`` coefficient is.
    alpha_bounds : tuple of float
        Angle-of-attack bounds ``(lower, upper)``, rad; data for the problem's control bounds.
    lift_coefficient_bounds : tuple of float or None
        Optional ``(C_L min, C_L max)``, data for a path constraint.
    """

    reference_area: float
    lift_slope: Coefficient
    zero_lift_drag: Coefficient
    induced: Coefficient
    induced_form: str = "k"
    alpha_bounds: tuple[float, float] = (-math.radians(20.0), math.radians(20.0))
    lift_coefficient_bounds: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        area = self.reference_area
        if not (math.isfinite(area) and area > 0):
            raise ValueError(
                f"ParabolicPolar.reference_area = {area!r}: must be a finite area > 0 (m^2)"
            )
        for name in ("lift_slope", "zero_lift_drag", "induced"):
            _check_coefficient(name, getattr(self, name))
        for name in ("zero_lift_drag", "induced"):
            value = getattr(self, name)
            if not isinstance(value, Table1D) and value < 0:
                raise ValueError(f"ParabolicPolar.{name} = {value!r}: must be >= 0")
        if self.induced_form not in _INDUCED_FORMS:
            raise ValueError(
                f"ParabolicPolar.induced_form = {self.induced_form!r}: must be one of "
                f"{_INDUCED_FORMS}"
            )
        _check_bounds("alpha_bounds", self.alpha_bounds)
        _check_bounds("lift_coefficient_bounds", self.lift_coefficient_bounds)

    def tables(self) -> tuple[Table1D, ...]:
        """The coefficients that are tables in Mach number."""
        coefficients = (self.lift_slope, self.zero_lift_drag, self.induced)
        return tuple(c for c in coefficients if isinstance(c, Table1D))

    def check_mach_range(self, lower: float, upper: float) -> None:
        """Raise ``ValueError`` unless every Mach table covers ``[lower, upper]``."""
        for table in self.tables():
            table.check_covers(lower, upper, what="Mach")

    def lift_coefficient(self, alpha: Any, mach: Any) -> Any:
        """``C_L = C_Lalpha(M) alpha``."""
        return _evaluate(self.lift_slope, mach) * alpha

    def drag_coefficient(self, alpha: Any, mach: Any) -> Any:
        """``C_D = C_D0(M) + K(M) C_L^2``, or ``C_D0 + eta C_Lalpha alpha^2`` (same polar)."""
        slope = _evaluate(self.lift_slope, mach)
        induced = _evaluate(self.induced, mach)
        if self.induced_form == "eta":
            induced_drag = induced * slope * alpha**2
        else:
            induced_drag = induced * (slope * alpha) ** 2
        return _evaluate(self.zero_lift_drag, mach) + induced_drag

    def forces(self, density: Any, speed: Any, alpha: Any, mach: Any) -> AeroForces:
        """Lift ``L = q S C_L`` and drag ``D = q S C_D`` at ``q = rho v^2 / 2``."""
        q = dynamic_pressure(density, speed)
        qs = q * self.reference_area
        return AeroForces(
            lift=qs * self.lift_coefficient(alpha, mach),
            drag=qs * self.drag_coefficient(alpha, mach),
            dynamic_pressure=q,
        )

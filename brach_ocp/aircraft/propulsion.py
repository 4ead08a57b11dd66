"""Thrust and fuel-flow models of a point-mass aircraft.

Thrust ``T`` acts along the body axis, at the angle of attack ``alpha`` to the velocity (the
engines' setting angle is neglected, as in Bryson, Desai & Hoffman 1969).  Every thrust model
has ``thrust(v, h, mach)``:

* :class:`NoThrust` -- a glider, ``T = 0``;
* :class:`ConstantThrust` -- ``T = T0``;
* :class:`ThrustFunction` -- a user function ``T(v, h)`` of CasADi expressions (a Python
  callable or a two-input ``ca.Function``);
* :class:`TabulatedThrust` -- a :class:`~brach_ocp.aircraft.tables.Table2D` in Mach number and
  height, ``T = T(M, h)``.

Fuel flow (rate of change of mass, negative when burning):

* :class:`SpecificImpulse` -- ``dm/dt = -T / (g0 Isp)``;
* :class:`FuelFlow` -- a given burn rate ``dm/dt = -mdot_f``, a constant or a function of
  ``(v, h)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca

from brach_ocp.aircraft.atmosphere import STANDARD_GRAVITY
from brach_ocp.aircraft.tables import Table2D


def _require_positive(owner: str, field: str, value: float) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite number > 0."""
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{field} = {value!r}: must be a finite number > 0")


def _check_function(owner: str, field_name: str, function: Any) -> None:
    """Raise ``ValueError`` unless ``function`` can be called as ``function(v, h)``."""
    if not callable(function):
        raise ValueError(f"{owner}.{field_name} = {function!r}: must be callable as f(v, h)")
    if isinstance(function, ca.Function) and (function.n_in() != 2 or function.n_out() != 1):
        raise ValueError(
            f"{owner}.{field_name}: ca.Function {function.name()!r} must map (v, h) to one "
            f"output, has {function.n_in()} inputs and {function.n_out()} outputs"
        )


@dataclass(frozen=True)
class NoThrust:
    """No engine: ``T = 0`` (a glider)."""

    def thrust(self, v: Any, h: Any, mach: Any) -> Any:
        """``T = 0``."""
        return 0 * v

    def check_envelope(self, mach: tuple[float, float], height: tuple[float, float]) -> None:
        """Defined everywhere."""


@dataclass(frozen=True)
class ConstantThrust:
    """Thrust independent of the flight condition, ``T = value`` (N, >= 0)."""

    value: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.value) and self.value >= 0):
            raise ValueError(f"ConstantThrust.value = {self.value!r}: must be finite and >= 0 N")

    def thrust(self, v: Any, h: Any, mach: Any) -> Any:
        """``T = T0``."""
        return self.value + 0 * v

    def check_envelope(self, mach: tuple[float, float], height: tuple[float, float]) -> None:
        """Defined everywhere."""


@dataclass(frozen=True)
class ThrustFunction:
    """User thrust ``T = function(v, h)`` (speed m/s, height m) built from CasADi operations."""

    function: Callable[..., Any] | ca.Function

    def __post_init__(self) -> None:
        _check_function("ThrustFunction", "function", self.function)

    def thrust(self, v: Any, h: Any, mach: Any) -> Any:
        """``T = f(v, h)``."""
        return self.function(v, h)

    def check_envelope(self, mach: tuple[float, float], height: tuple[float, float]) -> None:
        """The user function's domain is the user's responsibility."""


@dataclass(frozen=True)
class TabulatedThrust:
    """Thrust tabulated in Mach number (x axis) and height in m (y axis), times ``scale``.

    Parameters
    ----------
    table : Table2D
        ``T(M, h)`` in N.
    scale : float
        Throttle-like factor applied to the table (> 0), default 1.
    """

    table: Table2D
    scale: float = 1.0

    def __post_init__(self) -> None:
        _require_positive("TabulatedThrust", "scale", self.scale)

    def thrust(self, v: Any, h: Any, mach: Any) -> Any:
        """``T = scale * table(M, h)``."""
        return self.scale * self.table(mach, h)

    def check_envelope(self, mach: tuple[float, float], height: tuple[float, float]) -> None:
        """Raise ``ValueError`` unless the table covers the Mach and height ranges."""
        self.table.check_covers(mach, height, what=("Mach", "height"))


ThrustModel = NoThrust | ConstantThrust | ThrustFunction | TabulatedThrust


@dataclass(frozen=True)
class SpecificImpulse:
    """Fuel flow from a constant specific impulse: ``dm/dt = -T / (g0 Isp)``.

    Parameters
    ----------
    isp : float
        Specific impulse, s (> 0).
    g0 : float
        Standard gravity defining the impulse, m/s^2 (> 0); not the local gravity.
    """

    isp: float
    g0: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        _require_positive("SpecificImpulse", "isp", self.isp)
        _require_positive("SpecificImpulse", "g0", self.g0)

    def mass_rate(self, thrust: Any, v: Any, h: Any) -> Any:
        """``dm/dt = -T / (g0 Isp)`` (kg/s)."""
        return -thrust / (self.g0 * self.isp)


@dataclass(frozen=True)
class FuelFlow:
    """A given fuel burn rate ``mdot_f`` (kg/s): ``dm/dt = -mdot_f``.

    ``rate`` is a constant (>= 0) or a function of ``(v, h)`` (a callable or ``ca.Function``).
    """

    rate: float | Callable[..., Any] | ca.Function

    def __post_init__(self) -> None:
        if callable(self.rate):
            _check_function("FuelFlow", "rate", self.rate)
        elif not (math.isfinite(self.rate) and self.rate >= 0):
            raise ValueError(f"FuelFlow.rate = {self.rate!r}: must be finite and >= 0 kg/s")

    def mass_rate(self, thrust: Any, v: Any, h: Any) -> Any:
        """``dm/dt = -mdot_f(v, h)`` (kg/s)."""
        rate = self.rate(v, h) if callable(self.rate) else self.rate + 0 * v
        return -rate


FuelModel = SpecificImpulse | FuelFlow


@dataclass(frozen=True)
class Propulsion:
    """An engine: a thrust model and, for a mass that changes, a fuel-flow model.

    Parameters
    ----------
    thrust : ThrustModel
        How thrust depends on the flight condition.
    fuel : FuelModel or None
        How mass changes; ``None`` for constant mass (then the model has no mass rate).
    """

    thrust: ThrustModel = field(default_factory=NoThrust)
    fuel: FuelModel | None = None

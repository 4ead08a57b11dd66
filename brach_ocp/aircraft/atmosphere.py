"""Atmosphere models: air density, temperature, pressure and speed of sound versus height.

Three models share one interface, ``state(h) -> AtmosphereState``, where ``h`` is a float or a
CasADi expression (SX, MX or DM) and every field of the result is built from the same kind:

* :class:`ConstantAtmosphere` -- ``rho = rho0`` at every height;
* :class:`ExponentialAtmosphere` -- ``rho = rho0 exp(-h / H_s)`` (isothermal, scale height
  ``H_s``);
* :class:`StandardAtmosphere1976` -- the U.S. Standard Atmosphere 1976 (COESA, NOAA-S/T 76-1562,
  1976), which equals the ICAO/ISO International Standard Atmosphere below 32 km, from -5 km to
  47 km geopotential height.

The standard atmosphere is a chain of layers of constant lapse rate ``L_i`` starting at the
geopotential heights ``H_i`` (0, 11, 20, 32 km; -6.5, 0, +1, +2.8 K/km).  Within a layer

.. math::

    T = T_i + L_i (H - H_i), \\qquad
    p = p_i (T_i / T)^{g_0 M_0 / (R^* L_i)} \\;(L_i \\ne 0), \\qquad
    p = p_i \\exp(-g_0 M_0 (H - H_i) / (R^* T_i)) \\;(L_i = 0),

and ``rho = p M_0 / (R^* T)``, ``a = sqrt(gamma R^* T / M_0)`` (the standard's equations 23,
33a, 33b, 42 and 50).  **Choice for the optimiser:** instead of an ``if_else`` that selects a
layer (and evaluates every layer's formula at every height, where a gradient layer may have a
negative temperature), each layer contributes with its height clamped to the layer,
``clamp(H, H_i, H_{i+1})``.  The values are exactly the standard's and continuous; the first
derivatives jump at the layer boundaries (``dT/dH`` from -6.5 to 0 K/km at 11 km, and so the
slopes of ``rho``, ``p`` and ``a``), and exactly at a boundary CasADi returns the mean of the
two one-sided derivatives.  With ``blend_width = w > 0`` the clamps are replaced by
softplus-smoothed clamps, making every output infinitely differentiable at the price of a
deviation of order ``L w`` from the standard within a few ``w`` of a boundary (about 0.45 K at
11 km for ``w = 100 m``); far from the boundaries the deviation decays like ``exp(-d / w)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import casadi as ca

#: Standard gravity, m/s^2 (also the standard's ``g0``).
STANDARD_GRAVITY = 9.80665
#: Universal gas constant of the 1976 standard, J/(mol K).
GAS_CONSTANT = 8.31432
#: Molar mass of sea-level air, kg/mol.
MOLAR_MASS = 28.9644e-3
#: Ratio of specific heats of air.
HEAT_CAPACITY_RATIO = 1.4
#: Effective Earth radius for the geopotential height, m.
EARTH_RADIUS = 6356766.0
#: Sea-level temperature and pressure of the standard, K and Pa.
SEA_LEVEL_TEMPERATURE = 288.15
SEA_LEVEL_PRESSURE = 101325.0

#: Specific gas constant of air, J/(kg K).
_R_AIR = GAS_CONSTANT / MOLAR_MASS
#: ``g0 M0 / R*`` in K/m, the hydrostatic constant.
_HYDROSTATIC = STANDARD_GRAVITY * MOLAR_MASS / GAS_CONSTANT

#: Layer base geopotential heights (m) and lapse rates (K/m) of the 1976 standard.
_LAYERS = ((0.0, -6.5e-3), (11000.0, 0.0), (20000.0, 1.0e-3), (32000.0, 2.8e-3))
_TOP = 47000.0


@dataclass(frozen=True)
class AtmosphereState:
    """Air properties at one height (floats, or CasADi expressions of the height).

    Attributes
    ----------
    density : float or casadi expression
        ``rho``, kg/m^3.
    temperature : float or casadi expression
        ``T``, K.
    pressure : float or casadi expression
        ``p``, Pa.
    speed_of_sound : float or casadi expression
        ``a = sqrt(gamma R T)``, m/s.
    """

    density: Any
    temperature: Any
    pressure: Any
    speed_of_sound: Any


class Atmosphere(Protocol):
    """What the aircraft model needs of an atmosphere."""

    def state(self, h: Any) -> AtmosphereState:
        """Air properties at height ``h`` (m)."""

    def check_heights(self, lower: float, upper: float) -> None:
        """Raise ``ValueError`` if the model is not defined on ``[lower, upper]`` (m)."""


def _speed_of_sound(temperature: Any) -> Any:
    """``a = sqrt(gamma R T)`` (ideal gas)."""
    return ca.sqrt(HEAT_CAPACITY_RATIO * _R_AIR * temperature)


def _isothermal_state(density: Any, temperature: float) -> AtmosphereState:
    """State of an ideal gas at a fixed temperature: ``p = rho R T``."""
    return AtmosphereState(
        density=density,
        temperature=temperature,
        pressure=density * _R_AIR * temperature,
        speed_of_sound=_speed_of_sound(temperature),
    )


def _require_positive(owner: str, field: str, value: float) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite positive number."""
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{field} = {value!r}: must be a finite number > 0")


def _require_finite_range(owner: str, lower: float, upper: float) -> None:
    """Raise ``ValueError`` unless ``lower <= upper`` are finite."""
    if not (math.isfinite(lower) and math.isfinite(upper) and lower <= upper):
        raise ValueError(
            f"{owner}: height range ({lower!r}, {upper!r}) must be finite with lower <= upper"
        )


@dataclass(frozen=True)
class ConstantAtmosphere:
    """Uniform air: ``rho = density`` at every height.

    Parameters
    ----------
    density : float
        Air density, kg/m^3 (> 0); default the standard sea level value.
    temperature : float
        Temperature used for the pressure ``p = rho R T`` and the speed of sound, K (> 0).
    """

    density: float = 1.225
    temperature: float = SEA_LEVEL_TEMPERATURE

    def __post_init__(self) -> None:
        _require_positive("ConstantAtmosphere", "density", self.density)
        _require_positive("ConstantAtmosphere", "temperature", self.temperature)

    def state(self, h: Any) -> AtmosphereState:
        """Air properties at height ``h`` (all independent of ``h``)."""
        return _isothermal_state(self.density + 0 * h, self.temperature)

    def check_heights(self, lower: float, upper: float) -> None:
        """Defined at every finite height; only the range itself is checked."""
        _require_finite_range("ConstantAtmosphere", lower, upper)


@dataclass(frozen=True)
class ExponentialAtmosphere:
    """Isothermal exponential atmosphere ``rho = rho0 exp(-h / scale_height)``.

    Parameters
    ----------
    density : float
        Density at ``h = 0``, kg/m^3 (> 0).
    scale_height : float
        Scale height ``H_s``, m (> 0); for an isothermal gas ``H_s = R T / g``.
    temperature : float
        Temperature used for the pressure and the speed of sound, K (> 0).
    """

    density: float = 1.225
    scale_height: float = 8434.5
    temperature: float = SEA_LEVEL_TEMPERATURE

    def __post_init__(self) -> None:
        _require_positive("ExponentialAtmosphere", "density", self.density)
        _require_positive("ExponentialAtmosphere", "scale_height", self.scale_height)
        _require_positive("ExponentialAtmosphere", "temperature", self.temperature)

    def state(self, h: Any) -> AtmosphereState:
        """Air properties at height ``h`` (m)."""
        return _isothermal_state(self.density * ca.exp(-h / self.scale_height), self.temperature)

    def check_heights(self, lower: float, upper: float) -> None:
        """Defined at every finite height; only the range itself is checked."""
        _require_finite_range("ExponentialAtmosphere", lower, upper)


def _layer_bases() -> tuple[tuple[float, float, float, float], ...]:
    """``(H_i, L_i, T_i, ln p_i)`` of every layer, chained from sea level."""
    bases = []
    temperature, log_p = SEA_LEVEL_TEMPERATURE, math.log(SEA_LEVEL_PRESSURE)
    tops = [base for base, _ in _LAYERS[1:]] + [_TOP]
    for (base, lapse), top in zip(_LAYERS, tops, strict=True):
        bases.append((base, lapse, temperature, log_p))
        log_p += _layer_log_pressure(top - base, lapse, temperature)
        temperature += lapse * (top - base)
    return tuple(bases)


def _layer_log_pressure(dh: Any, lapse: float, base_temperature: float) -> Any:
    """``ln(p / p_i)`` a height ``dh`` above the base of a layer (hydrostatic equation)."""
    if lapse == 0.0:
        return -_HYDROSTATIC * dh / base_temperature
    return -_HYDROSTATIC / lapse * ca.log1p(lapse * dh / base_temperature)


def _softplus(x: Any, width: float) -> Any:
    """Overflow-free ``w ln(1 + exp(x / w))``, a smooth ``max(x, 0)``."""
    return ca.fmax(x, 0) + width * ca.log1p(ca.exp(-ca.fabs(x) / width))


@dataclass(frozen=True)
class StandardAtmosphere1976:
    """U.S. Standard Atmosphere 1976 (= ISA below 32 km), -5 km to 47 km geopotential.

    Parameters
    ----------
    geometric : bool
        If true, ``h`` is geometric height ``z`` and is converted to geopotential height
        ``H = r0 z / (r0 + z)`` (the standard's equation 18, ``r0 = 6356766 m``); otherwise
        (default) ``h`` is the geopotential height ``H`` itself.
    blend_width : float
        ``0`` (default): exact standard, continuous values with first derivatives that jump at
        the layer boundaries.  ``w > 0`` (m): softplus-smoothed layer clamps, infinitely
        differentiable, deviating from the standard by ``O(L w)`` near the boundaries.
    """

    geometric: bool = False
    blend_width: float = 0.0

    #: Geopotential height range (m) on which the layers are defined.
    lower: ClassVar[float] = -5000.0
    upper: ClassVar[float] = _TOP
    _bases: ClassVar = _layer_bases()

    def __post_init__(self) -> None:
        width = self.blend_width
        if not (math.isfinite(width) and 0.0 <= width <= 1000.0):
            raise ValueError(
                f"StandardAtmosphere1976.blend_width = {width!r}: must be in [0, 1000] m "
                "(0 for the exact piecewise standard)"
            )

    def geopotential(self, h: Any) -> Any:
        """Geopotential height ``H`` (m) of the input height ``h``."""
        return EARTH_RADIUS * h / (EARTH_RADIUS + h) if self.geometric else h

    def _clamp(self, x: Any, lower: float | None, upper: float | None) -> Any:
        """``x`` clamped to ``[lower, upper]`` (``None``: open side), hard or smoothed."""
        w = self.blend_width
        if lower is not None:
            x = lower + _softplus(x - lower, w) if w > 0 else ca.fmax(x, lower)
        if upper is not None:
            x = upper - _softplus(upper - x, w) if w > 0 else ca.fmin(x, upper)
        return x

    def _temperature_and_log_pressure(self, big_h: Any) -> tuple[Any, Any]:
        """Sum of the layer contributions, each with ``H`` clamped to its own layer."""
        _, _, temperature, log_p = self._bases[0]
        tops = [base[0] for base in self._bases[1:]] + [None]
        for index, ((base, lapse, base_temp, _), top) in enumerate(
            zip(self._bases, tops, strict=True)
        ):
            dh = self._clamp(big_h, None if index == 0 else base, top) - base
            temperature = temperature + lapse * dh
            log_p = log_p + _layer_log_pressure(dh, lapse, base_temp)
        return temperature, log_p

    def state(self, h: Any) -> AtmosphereState:
        """Air properties at height ``h`` (m): equations 23, 33a/b, 42 and 50 of the standard."""
        temperature, log_p = self._temperature_and_log_pressure(self.geopotential(h))
        pressure = ca.exp(log_p)
        return AtmosphereState(
            density=pressure / (_R_AIR * temperature),
            temperature=temperature,
            pressure=pressure,
            speed_of_sound=_speed_of_sound(temperature),
        )

    def check_heights(self, lower: float, upper: float) -> None:
        """Raise ``ValueError`` unless ``[lower, upper]`` (input heights, m) lies in the layers."""
        _require_finite_range("StandardAtmosphere1976", lower, upper)
        for name, value in (("lower", lower), ("upper", upper)):
            big_h = self.geopotential(value)
            if not self.lower <= big_h <= self.upper:
                raise ValueError(
                    f"StandardAtmosphere1976: {name} height {value!r} m is outside the tabulated "
                    f"range [{self.lower}, {self.upper}] m of geopotential height"
                )

"""Figures of an aircraft study (docs/aircraft.md): the path, the flight in the speed-height
plane over its envelope, and time histories of the states, the controls and the loads.

The drawing functions take data only (:class:`FlightData`: the study's title, its
trajectories, the atmosphere, gravity and the limits of the flight). :func:`flight_data`
reads that from a results folder (its resolved config, summary rows and trajectories) and the
config's problem, which the study hands over.
:func:`aircraft_figure` returns a figure, :func:`draw_aircraft_figure` writes it as PNG and
PDF under ``figures/`` (:func:`~brach_ocp.plotting.figures.save_figure`).

A run's legend label is its method and the swept values of its case, each a quantity with
its unit (``collocation, mass 350 kg``). Where a run has a re-simulated path (a direct
method's, ``trajectories/<case>.simulated.csv``), the path, state-history and Mach-height
figures draw the solution as points and the path re-simulated from its solved control as a
thin line of the same colour over them, as dymos draws its ``simulate``; other runs, and every
run of a folder without those files, are drawn as lines. A glider (a model whose thrust is
zero throughout) is drawn against its airspeed in m/s, a powered aircraft against its Mach
number.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.plotting.figures import save_figure
from brach_ocp.plotting.style import Figures, method_label
from brach_ocp.results.folder import ResultsFolder

if TYPE_CHECKING:
    from brach_ocp.aircraft.atmosphere import Atmosphere
    from brach_ocp.aircraft.energy_state import EnergyStatePath

#: Number of energy-height contours in the speed-height figure.
ENERGY_LEVELS = 12
#: A limit of the flight widens an axis of the speed-height figure when it lies within this
#: share of the data's span beyond the data (farther limits would leave the plot empty).
REACH = 0.5
#: Share of the shown range added on each side of an axis of the speed-height figure.
MARGIN = 0.04
#: Contour labels keep this far (axes fraction) from the frame.
EDGE = 0.05
#: Line styles per method, so that paths that coincide stay distinguishable.
STYLES = ({"ls": "-", "lw": 2.6, "alpha": 0.55}, {"ls": "--", "lw": 1.6}, {"ls": ":", "lw": 1.6})
#: A run's samples where its re-simulated path is drawn over them (open, a marker per run
#: index, at most :data:`MOST_POINTS` of them: one in every ``k`` samples, the legend says
#: which), and that path.
POINTS = {"ls": "none", "markersize": 3.6, "markerfacecolor": "none", "markeredgewidth": 0.7}
MARKERS = ("o", "s", "^")
MOST_POINTS = 90
SIMULATED = {"lw": 0.8}
#: The legend entry of the re-simulated paths.
SIMULATED_LABEL = "line: re-simulated (RK4) from the solved control"
#: The start and the target in the speed-height figure.
END_MARKERS = {
    "start": {"marker": "o", "color": "k", "markersize": 6},
    "target": {"marker": "*", "color": "k", "markersize": 11},
}
#: The flight envelope's bounds and the dynamic-pressure limit.
ENVELOPE = {"color": "C3", "lw": 1.2, "ls": "-."}
Q_LIMIT = {"color": "C4", "lw": 1.2, "ls": "--"}
#: The energy-state (Rutowski) path in the speed-height figure.
ENERGY_STATE = {"color": "k", "lw": 1.3, "ls": "-."}
#: Units of a config key by its suffix (configs/*.yaml), and of keys without one.
_SUFFIX_UNITS = {"_km": "km", "_kg": "kg", "_m": "m", "_deg": "deg", "_kpa": "kPa"}
_NAME_UNITS = {"speed": "m/s", "gravity": "m/s²"}
#: Words of config keys as a reader reads them; qualifiers go first (``final height``).
_WORDS = {"h": "height", "alpha": "α", "mach": "Mach"}
_QUALIFIERS = ("initial", "final", "max", "min")
#: The speed axis of the speed-height plane, in its title.
_PLANES = {"mach": "Mach", "v": "airspeed"}


@dataclass(frozen=True)
class Limits:
    """The limits of a flight that the speed-height figure draws (each None where there is
    none).

    Attributes
    ----------
    height : tuple of float or None
        Lowest and highest height, m.
    mach : tuple of float or None
        Lowest and highest Mach number (the aircraft's flight envelope).
    airspeed : tuple of float or None
        Lowest and highest airspeed, m/s.
    dynamic_pressure : tuple of float
        Upper limits of ``q = ρ v² / 2``, Pa (one per swept value; empty: none).
    load_factor : tuple of float or None
        Lowest and highest load factor ``n = L / (m g)``.
    """

    height: tuple[float, float] | None = None
    mach: tuple[float, float] | None = None
    airspeed: tuple[float, float] | None = None
    dynamic_pressure: tuple[float, ...] = ()
    load_factor: tuple[float, float] | None = None


@dataclass(frozen=True)
class FlightData:
    """Everything an aircraft figure is drawn from.

    Attributes
    ----------
    title : str
        The study's title.
    trajectories : dict
        ``{legend label: {column: values}}`` in SI units (angles in rad): ``t``, the states,
        ``alpha``, ``mach``, ``n``, ``thrust`` and the dynamic pressure ``q`` (Pa).
    atmosphere : Atmosphere
        Speed of sound and density against height.
    gravity : float
        ``g``, m/s².
    limits : Limits
        What bounds the flight.
    energy_state : EnergyStatePath or None
        The energy-state approximation's path (docs/aircraft.md §6), drawn in the Mach-height
        figure; None where it does not apply.
    simulated : dict
        ``{legend label: {column: values}}`` of the runs with a re-simulated path (the columns
        of their trajectories), a subset of the labels of ``trajectories``.
    """

    title: str
    trajectories: dict[str, dict[str, np.ndarray]]
    atmosphere: Atmosphere
    gravity: float
    limits: Limits = Limits()
    energy_state: EnergyStatePath | None = None
    simulated: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)


class Panel(NamedTuple):
    """A time-history panel: the column it plots, its axis label and the unit conversion."""

    column: str
    label: str
    convert: Callable[[np.ndarray], np.ndarray]


def _same(values: np.ndarray) -> np.ndarray:
    return values


def _kilo(values: np.ndarray) -> np.ndarray:
    return values / 1000.0


PANELS = {
    "h": Panel("h", "height h (km)", _kilo),
    "mach": Panel("mach", "Mach number M (–)", _same),
    "v": Panel("v", "airspeed v (m/s)", _same),
    "gamma": Panel("gamma", "path angle γ (deg)", np.degrees),
    "m": Panel("m", "mass m (kg)", _same),
    "alpha": Panel("alpha", "angle of attack α (deg)", np.degrees),
    "thrust": Panel("thrust", "thrust T (kN)", _kilo),
    "n": Panel("n", "load factor n (g)", _same),
    "q": Panel("q", "dynamic pressure q (kPa)", _kilo),
}
#: The quantities of each time-history figure (``speed``: Mach number or airspeed).
HISTORIES = {
    "state_histories": ("h", "speed", "gamma", "m"),
    "alpha_load_thrust": ("alpha", "thrust", "n", "q"),
}
#: The time-history figures that draw the re-simulated paths (of the states; the controls,
#: loads and pressure are those of the solution).
OVER_SIMULATED = ("state_histories",)
#: What a quantity is called in a title or a note.
_NAMES = {
    "h": "height",
    "mach": "Mach number",
    "v": "airspeed",
    "gamma": "path angle",
    "m": "mass",
    "alpha": "angle of attack",
    "thrust": "thrust",
    "n": "load factor",
    "q": "dynamic pressure",
}


# -- labels ---------------------------------------------------------------------------------
def quantity_label(key: str, value: float) -> str:
    """A config key and its value as a quantity with its unit: ``mass_kg, 350`` ->
    ``mass 350 kg``, ``h_final_km, 20`` -> ``final height 20 km``."""
    suffix = next((s for s in _SUFFIX_UNITS if key.endswith(s)), "")
    name = key.removesuffix(suffix) if suffix else key
    words = [_WORDS.get(word, word) for word in name.split("_")]
    words = [w for w in words if w in _QUALIFIERS] + [w for w in words if w not in _QUALIFIERS]
    return f"{' '.join(words)} {value:g} {key_unit(key)}".rstrip()


def key_unit(key: str) -> str:
    """The unit of a config key, by its suffix or its name: ``mass_kg`` -> ``kg``, ``speed``
    -> ``m/s``; ``""`` for a key without one (``mach_final``)."""
    suffix = next((s for s in _SUFFIX_UNITS if key.endswith(s)), "")
    return _SUFFIX_UNITS.get(suffix) or next((u for w, u in _NAME_UNITS.items() if w in key), "")


def run_label(method: str, values: Mapping[str, float]) -> str:
    """A run's legend label: its method and its swept values (``collocation, mass 350 kg``)."""
    shown = [quantity_label(key, value) for key, value in values.items()]
    return ", ".join([method_label(method), *shown])


# -- the data -------------------------------------------------------------------------------
def is_glider(trajectories: Mapping[str, Mapping[str, np.ndarray]]) -> bool:
    """True when no run has thrust: the figures then show the airspeed, not Mach."""
    return all(not np.any(c.get("thrust", 0.0)) for c in trajectories.values())


def _speed_column(trajectories: Mapping[str, Mapping[str, np.ndarray]]) -> str:
    return "v" if is_glider(trajectories) else "mach"


def history_panels(
    quantities: Sequence[str], trajectories: Mapping[str, Mapping[str, np.ndarray]]
) -> tuple[list[Panel], list[str]]:
    """The panels of ``quantities`` (keys of :data:`PANELS`, or ``speed``) that have
    something to show, and what is left out and why (``thrust (zero throughout)``).

    A quantity no run has, or that is zero throughout in every run, is left out; so is the
    mass when it does not vary (or is no state: a model without fuel burn).
    """
    shown, left_out = [], []
    for quantity in quantities:
        column = _speed_column(trajectories) if quantity == "speed" else quantity
        runs = [c[column] for c in trajectories.values() if column in c]
        if column == "m" and all(np.ptp(values) == 0 for values in runs):
            left_out.append(f"{_NAMES[column]} (constant)")
        elif not runs:
            left_out.append(f"{_NAMES[column]} (not in the data)")
        elif not any(np.any(values) for values in runs):
            left_out.append(f"{_NAMES[column]} (zero throughout)")
        else:
            shown.append(PANELS[column])
    return shown, left_out


def _joined(words: Sequence[str]) -> str:
    return ", ".join(words[:-1]) + (" and " if len(words) > 1 else "") + words[-1]


# -- figures --------------------------------------------------------------------------------
def _style(index: int) -> dict:
    return STYLES[index % len(STYLES)]


def _draw_runs(
    ax, data: FlightData, x: Callable, y: Callable, simulated: bool = True, **options: Any
) -> None:
    """Each run of ``data`` at ``(x(columns), y(columns))``: as a line, or where it has a
    re-simulated path (and ``simulated``) as points under that path's thin line of the same
    colour, with one legend entry for those lines (:data:`SIMULATED_LABEL`); ``options`` go
    to every ``plot``."""
    paths = data.simulated if simulated else {}
    for k, (label, columns) in enumerate(data.trajectories.items()):
        colour = f"C{k}"
        if label not in paths:
            ax.plot(x(columns), y(columns), label=label, color=colour, **_style(k), **options)
            continue
        every = math.ceil(len(columns["t"]) / MOST_POINTS)
        points = POINTS | {"marker": MARKERS[k % len(MARKERS)], "markevery": every} | options
        shown = f"{label} (points: 1 in {every} samples)" if every > 1 else label
        ax.plot(x(columns), y(columns), label=shown, color=colour, **points)
        line = SIMULATED | {"zorder": 3} | options
        ax.plot(x(paths[label]), y(paths[label]), color=colour, **line)
    if paths:
        ax.plot([], [], color="0.3", label=SIMULATED_LABEL, **SIMULATED)


def _path_figure(plt: Figures, data: FlightData) -> object:
    fig, ax = plt.subplots(figsize=(7, 4))
    _draw_runs(ax, data, lambda c: c["x"] / 1000, lambda c: c["h"] / 1000)
    first = next(iter(data.trajectories.values()))
    _mark_ends(ax, first["x"] / 1000, first["h"] / 1000)
    ax.set_xlabel("range x (km)")
    ax.set_ylabel("height h (km)")
    ax.set_title(f"{data.title}: height against range")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def _mark_ends(ax, x: np.ndarray, y: np.ndarray) -> None:
    """Mark the start and the target at the ends of one path."""
    for name, index in (("start", 0), ("target", -1)):
        ax.plot(
            x[index], y[index], ls="none", label=name, zorder=5, clip_on=False, **END_MARKERS[name]
        )


def _history_figure(plt: Figures, data: FlightData, name: str) -> object:
    panels, left_out = history_panels(HISTORIES[name], data.trajectories)
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(7, 1.9 * len(panels) + 0.9), sharex=True, squeeze=False
    )
    axes = axes[:, 0]
    for ax, panel in zip(axes, panels, strict=True):
        _draw_runs(
            ax,
            data,
            lambda c: c["t"],
            lambda c, panel=panel: panel.convert(c[panel.column]),
            simulated=name in OVER_SIMULATED,
        )
        _panel_limits(ax, panel, data.limits)
        ax.set_ylabel(panel.label)
        ax.grid(True, alpha=0.3)
    words = _joined([_NAMES[panel.column] for panel in panels])
    axes[0].set_title(f"{data.title}\n{words} against time")
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("time t (s)")
    if left_out:
        fig.text(0.01, 0.005, f"Not drawn: {_joined(left_out)}.", fontsize=7, va="bottom")
    fig.tight_layout(rect=(0, 0.025 if left_out else 0, 1, 1))
    return fig


def _panel_limits(ax, panel: Panel, limits: Limits) -> None:
    """The config's load-factor and dynamic-pressure limits as lines on their panels, each
    panel with a legend of its limit."""
    values, name = (), ""
    if panel.column == "n" and limits.load_factor:
        values = [v for v in limits.load_factor if math.isfinite(v)]
        name = "load-factor limit"
    elif panel.column == "q":
        values, name = [v / 1000 for v in limits.dynamic_pressure], "dynamic-pressure limit"
    handles = [ax.axhline(value, **Q_LIMIT) for value in values]
    if handles:
        ax.legend(handles[:1], [name], fontsize=7, loc="upper right")


def _envelope_figure(plt: Figures, data: FlightData) -> object:
    """The path in the speed-height plane over contours of the energy height, with the
    envelope's bounds, the dynamic-pressure limits and the start and target marked."""
    speed = _speed_column(data.trajectories)
    runs = data.trajectories.values()
    rutowski = data.energy_state if speed == "mach" else None
    extra = [] if rutowski is None else [{"mach": rutowski.mach, "h": rutowski.height}]
    speeds = np.concatenate([c[speed] for c in (*runs, *extra)])
    heights = np.concatenate([c["h"] for c in (*runs, *extra)])
    bounds = _speed_bounds(data.limits, speed)
    x_range = _shown_range(speeds, bounds)
    h_range = _shown_range(heights, data.limits.height)
    fig, ax = plt.subplots(figsize=(7, 4.8))
    ax.set_xlim(*x_range)  # fixed: the contour labels are placed in this frame
    ax.set_ylim(h_range[0] / 1000, h_range[1] / 1000)
    unit = _energy_contours(ax, data, speed, x_range, h_range)
    _envelope_lines(ax, data, speed, bounds, x_range, h_range)
    _draw_runs(ax, data, lambda c: c[speed], lambda c: c["h"] / 1000, clip_on=False)
    if rutowski is not None:
        label = f"energy-state path (Rutowski), {rutowski.time_to_climb:.1f} s"
        ax.plot(rutowski.mach, rutowski.height / 1000, label=label, **ENERGY_STATE)
    first = next(iter(runs))
    _mark_ends(ax, first[speed], first["h"] / 1000)
    ax.set_xlabel(PANELS[speed].label)
    ax.set_ylabel("height h (km)")
    ax.set_title(
        f"{data.title}: flight in the {_PLANES[speed]}-height plane\n"
        f"over contours of the energy height h + v²/(2g) ({unit})"
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=7)
    return fig


def _speed_bounds(limits: Limits, speed: str) -> tuple[float | None, float | None]:
    """The lower and upper bound of the speed axis (None: none; a lower bound of zero is no
    limit of a flight)."""
    low, high = (limits.mach if speed == "mach" else limits.airspeed) or (None, None)
    return (low if low else None), high


def _shown_range(values: np.ndarray, bounds: Sequence[float | None] | None) -> tuple[float, float]:
    """The data's range, widened to each bound within :data:`REACH` of its span, plus
    :data:`MARGIN` on each side (so a path along a bound, the take-off run, stays visible)."""
    low, high = float(np.min(values)), float(np.max(values))
    span = max(high - low, 1e-9 * max(abs(high), 1.0))
    lower, upper = bounds or (None, None)
    if lower is not None and low - REACH * span <= lower < low:
        low = lower
    if upper is not None and high < upper <= high + REACH * span:
        high = upper
    pad = MARGIN * (high - low)
    return low - pad, high + pad


def _energy_contours(ax, data: FlightData, speed: str, x_range, h_range) -> str:
    """Contours of ``h + v²/(2g)`` over the shown plane, labelled away from the paths; their
    unit."""
    heights = np.linspace(*h_range, 120)
    speeds = np.linspace(*x_range, 120)
    velocity = speeds[None, :] * np.ones_like(heights)[:, None]
    if speed == "mach":
        sound = np.asarray(data.atmosphere.state(heights).speed_of_sound, dtype=float).ravel()
        velocity = velocity * sound[:, None]
    energy = heights[:, None] + velocity**2 / (2 * data.gravity)
    unit, factor = ("km", 1000.0) if energy.max() > 5000.0 else ("m", 1.0)
    contours = ax.contour(
        speeds, heights / 1000, energy / factor, ENERGY_LEVELS, colors="0.7", linewidths=0.8
    )
    paths = np.concatenate(
        [np.column_stack([c[speed], c["h"] / 1000]) for c in data.trajectories.values()]
    )
    ax.clabel(
        contours,
        fmt=f"%.0f {unit}",
        fontsize=7,
        inline_spacing=4,
        manual=_label_points(ax, contours, paths),
    )
    return unit


def _label_points(ax, contours, paths: np.ndarray) -> list[tuple[float, float]]:
    """For each contour, its point inside the frame farthest from the paths (data units)."""
    to_axes = ax.transData + ax.transAxes.inverted()
    path = to_axes.transform(paths[:: max(1, len(paths) // 1500)])
    points = []
    for line in contours.get_paths():
        vertices = line.vertices
        if not len(vertices):
            continue
        fraction = to_axes.transform(vertices)
        inside = np.all((fraction > EDGE) & (fraction < 1 - EDGE), axis=1)
        if not inside.any():
            continue
        gap = np.min(np.linalg.norm(fraction[:, None, :] - path[None, :, :], axis=2), axis=1)
        points.append(tuple(vertices[int(np.argmax(np.where(inside, gap, -1.0)))]))
    return points


def _envelope_lines(ax, data: FlightData, speed: str, bounds, x_range, h_range) -> None:
    """The bounds of speed and height inside the plot, and each dynamic-pressure limit."""
    speeds = [v if v is not None and x_range[0] < v < x_range[1] else None for v in bounds]
    heights = [v if h_range[0] < v < h_range[1] else None for v in data.limits.height or ()]
    lines = [([v, v], [h_range[0] / 1000, h_range[1] / 1000]) for v in speeds if v is not None]
    lines += [(list(x_range), [v / 1000, v / 1000]) for v in heights if v is not None]
    symbol, unit = ("M", "") if speed == "mach" else ("v", " m/s")
    words = [_interval(symbol, speeds, unit, 1.0), _interval("h", heights, " km", 1000.0)]
    label = f"flight envelope: {', '.join(w for w in words if w)}"
    for k, (x, y) in enumerate(lines):
        ax.plot(x, y, label=label if k == 0 else None, zorder=1.5, **ENVELOPE)
    for k, q_max in enumerate(data.limits.dynamic_pressure):
        x, y = _pressure_curve(data, speed, q_max, h_range)
        ax.plot(
            x,
            y,
            label=f"q = {q_max / 1000:g} kPa (limit)",
            zorder=1.5,
            **(Q_LIMIT | {"color": f"C{4 + k}"}),
        )


def _interval(symbol: str, bounds: Sequence[float | None], unit: str, factor: float) -> str:
    """``0 ≤ h ≤ 21 km``, ``v ≤ 69.4 m/s`` from the bounds drawn (None: not drawn)."""
    low, high = [*bounds, None, None][:2]
    text = symbol if low is None else f"{low / factor:.3g} ≤ {symbol}"
    text = text if high is None else f"{text} ≤ {high / factor:.3g}"
    return "" if text == symbol else text + unit


def _pressure_curve(data: FlightData, speed: str, q_max: float, h_range) -> tuple:
    """The curve ``ρ(h) v² / 2 = q_max`` over the shown heights: speeds, heights in km."""
    heights = np.linspace(max(h_range[0], 0.0), h_range[1], 200)
    air = data.atmosphere.state(heights)
    velocity = np.sqrt(2 * q_max / np.asarray(air.density, dtype=float).ravel())
    if speed == "mach":
        velocity = velocity / np.asarray(air.speed_of_sound, dtype=float).ravel()
    return velocity, heights / 1000


def _builder(name: str) -> Callable[[Figures, FlightData], object]:
    return lambda plt, data: _history_figure(plt, data, name)


_BUILDERS: dict[str, Callable[[Figures, FlightData], object]] = {
    "height_vs_range": _path_figure,
    "mach_height": _envelope_figure,
    "state_histories": _builder("state_histories"),
    "alpha_load_thrust": _builder("alpha_load_thrust"),
}


def aircraft_figure(name: str, data: FlightData) -> object:
    """The figure ``name`` of :data:`_BUILDERS` drawn from ``data`` (not saved)."""
    return _BUILDERS[name](Figures(), data)


def left_out(name: str, data: FlightData) -> list[str]:
    """What the time-history figure ``name`` leaves out, and why (none for other figures)."""
    if name not in HISTORIES:
        return []
    return history_panels(HISTORIES[name], data.trajectories)[1]


# -- from a results folder ------------------------------------------------------------------
def _trajectories(
    folder: ResultsFolder, rows: list[dict[str, Any]], swept: Sequence[str], read: Callable
) -> dict[str, dict[str, np.ndarray]]:
    """``{label: {column: values}}`` of the rows that solved, in their order: the columns
    ``read(folder, case)`` gives (:meth:`ResultsFolder.trajectory` or
    :meth:`ResultsFolder.simulated`), named as in the files; a row without them is left out."""
    found = {}
    for row in rows:
        columns = read(folder, row["case"]) if row["success"] else None
        if columns:
            values = {k: row[k] for k in swept if _number(row.get(k))}
            label = run_label(row["method"], values)
            found[label] = dict(columns)
    return found


def _number(value: Any) -> bool:
    """True for a swept value (not None, not NaN: a row of a chain that sweeps another key)."""
    return value is not None and not math.isnan(value)


def flight_data(
    folder: ResultsFolder,
    rows: list[dict[str, Any]],
    swept: Sequence[str],
    problem: OcpProblem,
    energy_state: EnergyStatePath | None = None,
) -> FlightData:
    """The :class:`FlightData` of the runs of ``rows`` that solved (labelled by method and
    their ``swept`` values), the aircraft and limits those of the config's ``problem``, and
    the ``energy_state`` path the study hands over (None: none drawn)."""
    config = folder.resolved_config()
    spec = problem.model.notes["spec"]
    trajectories = _trajectories(folder, rows, swept, ResultsFolder.trajectory)
    simulated = _trajectories(folder, rows, swept, ResultsFolder.simulated)
    for columns in trajectories.values():
        density = spec.atmosphere.state(columns["h"]).density
        columns["q"] = 0.5 * np.asarray(density, dtype=float).ravel() * columns["v"] ** 2
    return FlightData(
        config["title"],
        trajectories,
        spec.atmosphere,
        spec.gravity,
        _limits(config, rows, spec, problem.state_bounds),
        energy_state,
        {label: columns for label, columns in simulated.items() if label in trajectories},
    )


def _limits(config: dict, rows: list[dict[str, Any]], spec, bounds: dict) -> Limits:
    """The envelope of ``spec`` (else the problem's height and speed ``bounds``), and the
    config's dynamic-pressure and load-factor limits (each swept value of the pressure's)."""
    problem, key = config["problem"], "dynamic_pressure_max_kpa"
    pressures = {row[key] for row in rows if row.get(key) is not None} | (
        {problem[key]} if key in problem else set()
    )
    load = (problem.get("load_factor_min", -math.inf), problem.get("load_factor_max", math.inf))
    envelope = spec.envelope
    return Limits(
        height=envelope.height if envelope else bounds.get("h"),
        mach=envelope.mach if envelope else None,
        airspeed=None if envelope else bounds.get("v"),
        dynamic_pressure=tuple(sorted(1000.0 * p for p in pressures if math.isfinite(p))),
        load_factor=load if any(map(math.isfinite, load)) else None,
    )


def _save(fig, folder: ResultsFolder, name: str) -> list[Path]:
    folder.figures.mkdir(parents=True, exist_ok=True)
    paths = [folder.figures / f"{name}.{suffix}" for suffix in ("png", "pdf")]
    for path in paths:
        save_figure(fig, path, bbox_inches="tight")
    return paths


def draw_aircraft_figure(
    folder: ResultsFolder,
    name: str,
    rows: list[dict[str, Any]],
    swept: Sequence[str],
    problem: OcpProblem,
    energy_state: EnergyStatePath | None = None,
) -> list[Path]:
    """Draw the figure ``name`` of :data:`_BUILDERS` from the runs of ``rows`` (labelled by
    method and their ``swept`` values) of the config's ``problem``, with the ``energy_state``
    path where given; its PNG and PDF files (none when no run has a path)."""
    data = flight_data(folder, rows, swept, problem, energy_state)
    if not data.trajectories:
        return []
    return _save(aircraft_figure(name, data), folder, name)

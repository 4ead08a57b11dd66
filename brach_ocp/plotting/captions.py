"""The captions of the figures of :mod:`brach_ocp.plotting` (for the report and notebooks)."""

from __future__ import annotations

from brach_ocp.plotting.style import law_title


def caption(name: str) -> str:
    """A caption for a figure of :mod:`brach_ocp.plotting`.

    Parameters
    ----------
    name : str
        The figure's file stem: ``paths_linear``, ``paths_all``, ``trends``, ...

    Returns
    -------
    str
        One or two sentences saying what is drawn; ``name`` itself for an unknown figure.
    """
    if name in _CAPTIONS:
        return _CAPTIONS[name]
    kind = next((k for k in _CAPTIONS if name.startswith(f"{k}_")), None)
    if kind is None:
        return name
    return _CAPTIONS[kind].format(law=law_title(name.removeprefix(f"{kind}_")))


_CAPTIONS = {
    "paths": "Minimum-time paths y(x) for each coefficient, {law}, with the frictionless "
    "cycloid dotted; squares mark P0 and P1, dots the lowest point of each path.",
    "paths_all": "The paths of each drag law side by side (the paper's Figs 2-4), on a shared "
    "height axis, with the frictionless cycloid dotted.",
    "paths_none": "Without drag: each method's path over the closed-form cycloid (top) and its "
    "height error against the cycloid (bottom).",
    "direct_vs_indirect": "Direct path (markers) over the indirect solution of system (24) "
    "(lines), {law} (top), and their height difference on a common grid (bottom).",
    "multiplier": "The multiplier λ(x) of system (24) (lines) against the direct estimate "
    "λ = −p_v/v from the defect multipliers (markers), {law}, and their difference.",
    "trends": "Minimum time, trough depth and final speed against the drag coefficient, a "
    "column per law; the dotted line is the frictionless value, vertical dashed lines mark "
    "coefficients that are infeasible or failed.",
}

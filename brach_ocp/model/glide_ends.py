"""The glide with other ends and the ground: a problem of the time model (docs/model.md §2).

The paper fixes both ends (``P1 = (x1, y1)``). With the time model and
:class:`~brach_ocp.model.ocp_problem.OcpProblem` the end may lie on a vertical line (only
``x1``), on a horizontal line (only ``y1``), behind the start (``x1 <= x0``, which the graph
form cannot represent), and the path may be kept above a minimum height (the ground). The free
end coordinate gets the transversality condition of docs/model.md §5 in the indirect method.
"""

from __future__ import annotations

import math

from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.model.problem import Problem

#: Path angles for a target ahead (about ``θ = 0``) and behind the start (about ``θ = π``):
#: a full turn either way, centred where the first guess points.
AHEAD, BEHIND = (-math.pi, math.pi), (0.0, 2 * math.pi)


def glide_problem(
    start: Problem, x1: float | None, y1: float | None, y_min: float | None = None
) -> OcpProblem:
    """The glide of ``start`` (its start, speed, gravity, model and drag) to a line or point.

    Parameters
    ----------
    start : Problem
        Gives ``x0, y0, v0, g``, the model and the drag law; its own ``x1, y1`` set only the
        reference magnitudes (docs/model.md §9).
    x1, y1 : float or None
        The fixed end coordinates; ``None`` leaves one free (not both).
    y_min : float, optional
        The ground: ``y >= y_min`` along the whole path.

    Raises
    ------
    ValueError
        If both ends are free, or the ground lies above the start.
    """
    if x1 is None and y1 is None:
        raise ValueError("x1, y1: expected at least one end coordinate, got neither")
    if y_min is not None and y_min > start.y0:
        raise ValueError(f"y_min: expected a ground at most y0 = {start.y0:g}, got {y_min:g}")
    model = start.time_model
    final = {name: value for name, value in (("x", x1), ("y", y1)) if value is not None}
    ground = {"y": (y_min, start.energy_height)} if y_min is not None else {}
    return OcpProblem(
        model=model,
        parameters=dict(zip(model.parameters.names, start.parameters, strict=True)),
        initial={"x": start.x0, "y": start.y0, "v": start.v0},
        final=final,
        state_bounds={"v": (0.0, math.inf), **ground},
        control_bounds={"theta": BEHIND if x1 is not None and x1 < start.x0 else AHEAD},
        duration_guess=start.length / start.speed_scale,
    )

"""Energy bounds that decide, before any solve, that a target is unreachable (docs/model.md §10)."""

from __future__ import annotations

import math

from brach_ocp.model.problem import Problem
from brach_ocp.solution import Status


def energy_precheck(problem: Problem) -> tuple[Status, str] | None:
    """Return ``(status, reason)`` if energy alone rules the case out, else ``None``.

    * Energy height (6): the target needs ``y1 < e = y0 + v0²/(2g)``.
    * Constant drag (32): the specific energy ``v²/2 + g y`` falls by ``c`` per metre of path,
      and the path is at least the chord ``D = |P0 P1|`` long, so ``v1²/2 <= v0²/2 + g (y0 - y1)
      - c D`` must stay positive: ``c < (v0²/2 + g (y0 - y1)) / D``.
    """
    e = problem.energy_height
    if problem.y1 >= e:
        return Status.INFEASIBLE_ENERGY, (
            f"target height y1 = {problem.y1:g} m is at or above the energy height "
            f"e = y0 + v0^2/(2 g) = {e:.6g} m: the target cannot be reached"
        )
    if problem.drag_name == "constant" and problem.c > 0:
        chord = math.hypot(problem.x1 - problem.x0, problem.y1 - problem.y0)
        limit = (0.5 * problem.v0**2 + problem.g * (problem.y0 - problem.y1)) / chord
        if problem.c >= limit:
            return Status.INFEASIBLE_DRAG, (
                f"constant drag c = {problem.c:g} m/s^2 is at or above the energy limit "
                f"(v0^2/2 + g (y0 - y1)) / |P0P1| = {limit:.6g} m/s^2: the aircraft stops "
                "before the target"
            )
    return None

"""The frictionless brachistochrone in closed form (paper section 2, eqs. (3)-(10)).

The extremal is a cycloid with its cusp on the energy line ``y = e``:
``x = x_cusp + a (φ - sin φ)``, ``y = e - a (1 - cos φ)``, travelled in ``t = sqrt(a/g) (φ1 - φ0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brach_ocp.model.problem import Problem

#: Radii scanned for sign changes: ``a_min`` to ``a_min 10^40`` (a near-vertical drop has
#: ``a ≈ 2 D³ / (9 L²)``, far above ``a_min = D / 2``).
_SCAN_DECADES = 40
_SCAN_POINTS = 8000
_BISECTIONS = 200
#: Below this ``φ``, ``φ - sin φ`` is summed as a series (no cancellation).
_SERIES_BELOW = 0.05


def _rolled(phi):
    """``φ - sin φ``, the rolled distance per unit radius (by its series near the cusp)."""
    phi = np.asarray(phi, dtype=float)
    series = phi**3 / 6 * (1 - phi**2 / 20 * (1 - phi**2 / 42 * (1 - phi**2 / 72)))
    return np.where(phi < _SERIES_BELOW, series, phi - np.sin(phi))


def _rolled_between(phi0, phi1):
    """``(φ1 - sin φ1) - (φ0 - sin φ0)`` without cancellation when ``φ1 - φ0`` is small."""
    delta, mean = phi1 - phi0, 0.5 * (phi1 + phi0)
    close = delta - 2 * np.cos(mean) * np.sin(0.5 * delta)
    return np.where(phi0 < _SERIES_BELOW, _rolled(phi1) - _rolled(phi0), close)


@dataclass(frozen=True)
class Cycloid:
    """A cycloid arc ``φ0 <= φ <= φ1`` through both end points.

    Attributes
    ----------
    a : float
        Radius of the rolling circle in m.
    phi0, phi1 : float
        Parameters of ``P0`` and ``P1``; the trough is at ``φ = π``.
    x0 : float
        Abscissa of ``P0`` (at ``φ0``).
    e : float
        Energy height (6), the cusp line.
    g : float
        Gravity.
    """

    a: float
    phi0: float
    phi1: float
    x0: float
    e: float
    g: float

    @property
    def final_time(self) -> float:
        """Flight time ``sqrt(a/g) (φ1 - φ0)``."""
        return float(np.sqrt(self.a / self.g) * (self.phi1 - self.phi0))

    def x_of(self, phi):
        """Abscissa at parameter ``φ``: ``x0 + a ((φ - sin φ) - (φ0 - sin φ0))``."""
        return self.x0 + self.a * _rolled_between(np.full_like(phi, self.phi0), phi)

    def at_phi(self, phi) -> dict[str, np.ndarray]:
        """``x``, ``y`` (``e - 2 a sin²(φ/2)``), ``v`` (energy (3)) and path angle at ``φ``."""
        phi = np.asarray(phi, dtype=float)
        half = 0.5 * phi
        return {
            "x": self.x_of(phi),
            "y": self.e - 2 * self.a * np.sin(half) ** 2,
            "v": 2 * np.sqrt(self.g * self.a) * np.sin(half),
            "theta": half - 0.5 * np.pi,
        }

    def end_errors(self, problem: Problem) -> dict[str, float]:
        """How far the arc misses the data: end heights, span and initial speed."""
        ends = self.at_phi(np.array([self.phi0, self.phi1]))
        return {
            "y0": abs(ends["y"][0] - problem.y0),
            "y1": abs(ends["y"][1] - problem.y1),
            "span": abs(ends["x"][1] - problem.x1),
            "v0": abs(ends["v"][0] - problem.v0),
        }

    def phi_at(self, x) -> np.ndarray:
        """Parameter ``φ`` at abscissa ``x`` (``x`` is increasing in ``φ``), by bisection."""
        x = np.asarray(x, dtype=float)
        low = np.full_like(x, self.phi0)
        high = np.full_like(x, self.phi1)
        for _ in range(_BISECTIONS):
            mid = 0.5 * (low + high)
            right = self.x_of(mid) < x
            low, high = np.where(right, mid, low), np.where(right, high, mid)
            if np.all(high - low <= 4 * np.finfo(float).eps * high):
                break
        return 0.5 * (low + high)

    def sample(self, x) -> dict[str, np.ndarray]:
        """Height, speed, slope, time and multiplier ``λ`` at abscissas ``x``.

        ``λ(x) = ∫_x^{x1} s / v³ dx`` solves ``λ' = -s/v³`` (system (24) with ``r = 0``) with
        ``λ(x1) = 0``; on the cycloid it is ``(cot(φ/2) - cot(φ1/2)) / (2 g^{3/2} sqrt(a))``.
        """
        phi = self.phi_at(x)
        half = 0.5 * phi
        point = self.at_phi(phi)
        with np.errstate(divide="ignore"):
            cot = np.cos(half) / np.sin(half)
            cot1 = np.cos(0.5 * self.phi1) / np.sin(0.5 * self.phi1)
        return {
            "y": point["y"],
            "v": point["v"],
            "slope": -cot,
            "t": np.sqrt(self.a / self.g) * (phi - self.phi0),
            "lam": (cot - cot1) / (2 * self.g**1.5 * np.sqrt(self.a)),
        }


def _half_angle_phi(drop, a):
    """``φ in [0, π]`` with ``a (1 - cos φ) = drop``, accurate at both ends of the range.

    With ``1 - cos φ = 2 sin²(φ/2)``: ``φ = 2 atan2(sqrt(drop / 2a), sqrt(1 - drop / 2a))``.
    """
    share = np.clip(drop / (2 * a), 0.0, 1.0)
    return 2 * np.arctan2(np.sqrt(share), np.sqrt(1 - share))


def _branch_phis(a: np.ndarray, drop0: float, drop1: float, branch: tuple[bool, bool]):
    """``φ0, φ1`` on the chosen branches (False: before the trough, True: after)."""
    alpha0, alpha1 = _half_angle_phi(drop0, a), _half_angle_phi(drop1, a)
    phi0 = np.where(branch[0], 2 * np.pi - alpha0, alpha0)
    phi1 = np.where(branch[1], 2 * np.pi - alpha1, alpha1)
    return phi0, phi1


def _span_error(a, drop0, drop1, branch, length):
    phi0, phi1 = _branch_phis(a, drop0, drop1, branch)
    valid = phi1 >= phi0
    return np.where(valid, a * _rolled_between(phi0, phi1) - length, np.nan)


def _roots(drop0, drop1, branch, length):
    """All radii ``a`` on one branch where the arc spans ``length``."""
    a_min = 0.5 * max(drop0, drop1)
    grid = a_min * np.logspace(0, _SCAN_DECADES, _SCAN_POINTS)
    error = _span_error(grid, drop0, drop1, branch, length)
    roots = []
    for k in np.flatnonzero(np.sign(error[:-1]) * np.sign(error[1:]) < 0):
        low, high = grid[k], grid[k + 1]
        low_sign = np.sign(error[k])
        for _ in range(_BISECTIONS):
            mid = 0.5 * (low + high)
            if np.sign(_span_error(mid, drop0, drop1, branch, length)) == low_sign:
                low = mid
            else:
                high = mid
            if high - low <= 2 * np.finfo(float).eps * high:
                break
        roots.append(0.5 * (low + high))
    return roots


def solve_cycloid(problem: Problem) -> Cycloid:
    """The frictionless extremal through ``P0`` and ``P1`` with initial speed ``v0``.

    Solves ``y(φ0) = y0``, ``y(φ1) = y1``, ``x(φ1) - x(φ0) = x1 - x0`` over the three branch
    combinations (both before the trough, across it, both after) and returns the fastest arc.

    Raises
    ------
    ValueError
        If the target is at or above the energy height, where no arc exists.
    """
    e = problem.energy_height
    drop0, drop1 = e - problem.y0, e - problem.y1
    if drop1 <= 0:
        raise ValueError(f"y1: expected a target below the energy height {e:g}, got {problem.y1}")
    best = None
    for branch in ((False, False), (False, True), (True, True)):
        for a in _roots(drop0, drop1, branch, problem.length):
            phi0, phi1 = (float(p) for p in _branch_phis(np.array(a), drop0, drop1, branch))
            time = np.sqrt(a / problem.g) * (phi1 - phi0)
            if best is None or time < best[0]:
                best = (time, a, phi0, phi1)
    if best is None:
        raise ValueError(
            f"x1: no cycloid arc spans x1 - x0 = {problem.length:g} m with a drop of "
            f"{problem.y0 - problem.y1:g} m within radii up to 1e{_SCAN_DECADES} a_min"
        )
    _, a, phi0, phi1 = best
    return Cycloid(a=a, phi0=phi0, phi1=phi1, x0=problem.x0, e=e, g=problem.g)

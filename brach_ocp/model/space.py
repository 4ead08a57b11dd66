"""A sampler of the problem space the package is tested on.

End points 10 m to 50 km apart, targets below or above the start (below the energy height),
v0 in [0, 500] m/s (one in ten from rest), g in [1, 25] m/s², no drag or one of the three
laws with c spread log-uniformly over six decades. tests/test_robustness.py solves samples of
it and ``bench/bench.py robust`` reports the outcome of a fixed sample of 200 (the README's
"Benchmarks" table).
"""

from __future__ import annotations

import numpy as np

from brach_ocp.model.problem import Problem

#: Per law, the decades of c sampled (six orders of magnitude each).
COEFFICIENT_DECADES = {"constant": (-4, 2), "linear": (-6, 0), "quadratic": (-8, -2)}


def random_problem(rng: np.random.Generator) -> Problem:
    """One problem drawn from the space (log-uniform distance and coefficient)."""
    length = 10 ** rng.uniform(1, np.log10(5e4))
    v0 = float(rng.choice([0.0, rng.uniform(0, 500)], p=[0.1, 0.9]))
    g = rng.uniform(1.0, 25.0)
    energy_rise = v0**2 / (2 * g)
    dy = rng.uniform(-2 * length, energy_rise + 0.2 * length)
    law = str(rng.choice(["none", *COEFFICIENT_DECADES]))
    c = 0.0 if law == "none" else 10 ** rng.uniform(*COEFFICIENT_DECADES[law])
    return Problem(x0=0.0, y0=0.0, x1=length, y1=dy, v0=v0, g=g, drag=law, c=c)

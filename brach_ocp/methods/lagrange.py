"""The Lagrange basis of every transcription: control polynomials through their values at the
roots of an interval (multiple shooting, re-simulation) and the collocated controls at the
nodes (collocation)."""

from __future__ import annotations

from typing import Any

import numpy as np


def lagrange_basis(roots: tuple[float, ...], s: Any) -> list:
    """``ℓ_j(s)`` of the Lagrange basis on ``roots`` (one root: the constant 1); ``s`` a
    number, an array or a CasADi symbol."""
    basis = []
    for j, root in enumerate(roots):
        value = 1
        for m, other in enumerate(roots):
            if m != j:
                value = value * (s - other) / (root - other)
        basis.append(value)
    return basis


def lagrange_matrix(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``M[i, j] = ℓ_j(points[i])`` for the Lagrange basis on ``nodes``."""
    points = np.asarray(points, dtype=float)
    basis = lagrange_basis(tuple(float(node) for node in nodes), points)
    return np.column_stack([np.broadcast_to(value, points.shape) for value in basis])

"""Named blocks of an NLP decision vector: no unpacking by stride."""

from __future__ import annotations

import casadi as ca
import numpy as np


class Layout:
    """Blocks of symbols or expressions stacked in one vector, each a ``rows × cols`` matrix."""

    def __init__(self, kind: type = ca.SX) -> None:
        self._blocks: dict[str, tuple[int, int, int]] = {}
        self._symbols: list[ca.SX] = []
        self._kind = kind
        self.size = 0

    def add(self, name: str, rows: int, cols: int = 1) -> ca.SX:
        """Add a block of new symbols (``SX``, or ``MX`` if the layout is of that kind)."""
        return self.add_expression(name, self._kind.sym(name, rows, cols))

    def add_expression(self, name: str, matrix: ca.SX) -> ca.SX:
        """Add a block holding given expressions (for instance a block of constraints)."""
        rows, cols = matrix.shape
        self._blocks[name] = (self.size, rows, cols)
        self._symbols.append(ca.vec(matrix))
        self.size += rows * cols
        return matrix

    @property
    def vector(self) -> ca.SX:
        """All blocks stacked in the order added."""
        return ca.vertcat(*self._symbols)

    def unpack(self, values) -> dict[str, np.ndarray]:
        """Split a numeric vector into its blocks (column-major, as CasADi stores them)."""
        flat = np.asarray(values, dtype=float).ravel()
        return {
            name: flat[start : start + rows * cols].reshape((rows, cols), order="F")
            for name, (start, rows, cols) in self._blocks.items()
        }

    def pack(self, blocks: dict[str, np.ndarray]) -> np.ndarray:
        """Stack block values (broadcast to each block's shape) into one vector."""
        parts = []
        for name, (_, rows, cols) in self._blocks.items():
            parts.append(np.broadcast_to(blocks[name], (rows, cols)).ravel(order="F"))
        return np.concatenate(parts)

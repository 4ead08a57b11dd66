"""The paper's nine cases, read from ``configs/paper.yaml`` (the one place they are written)."""

from __future__ import annotations

from pathlib import Path

import yaml

PAPER_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "paper.yaml"


def paper_cases() -> list[tuple[str, float]]:
    """``(drag law, c)`` of every case of the paper's study, in the config's order."""
    config = yaml.safe_load(PAPER_CONFIG.read_text())
    return [(sweep["drag"], float(c)) for sweep in config["sweeps"] for c in sweep["c"]]

"""The registry of models: each model module registers one :class:`ModelFamily` here.

A family builds its :class:`~brach_ocp.model.ocp.OptimalControlModel` for a drag law and says
which extra parameters it has and when it is frictionless (where the closed-form cycloid of
docs/model.md §6 applies). Names exist only at the edge (``Problem(model="...")``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from brach_ocp.model.drag import DragLaw
from brach_ocp.model.ocp import OptimalControlModel


@dataclass(frozen=True, eq=False)
class ModelFamily:
    """A model of the glide family: states ``x, y, v``, control ``θ``, the glide's parameters.

    Attributes
    ----------
    name : str
        Name in ``Problem(model=...)``.
    build : callable
        ``build(law) -> OptimalControlModel`` (built once per law).
    extra_parameters : tuple of str
        Parameters beyond the glide's, given in ``Problem(params={...})``.
    frictionless : callable
        ``frictionless(problem) -> bool``: True where the frictionless cycloid is the answer.
    """

    name: str
    build: Callable[[DragLaw], OptimalControlModel]
    extra_parameters: tuple[str, ...] = ()
    frictionless: Callable[[Any], bool] = lambda problem: False


MODELS: dict[str, ModelFamily] = {}


def register_model(family: ModelFamily) -> ModelFamily:
    """Add ``family`` to :data:`MODELS` and return it."""
    MODELS[family.name] = family
    return family


def get_model_family(name: Any) -> ModelFamily:
    """The family registered under ``name``.

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known ones.
    """
    if not isinstance(name, str) or name not in MODELS:
        raise ValueError(f"model: expected one of {sorted(MODELS)}, got {name!r}")
    return MODELS[name]

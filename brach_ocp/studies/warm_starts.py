"""Warm starts as plain data: names and numbers in an ``.npz`` archive, never code.

A warm start is the :class:`~brach_ocp.solution.Solution` the next case of a chain starts
from. It is stored in the results folder (``cases/<case>.warm``) and sent to Dask workers, so
it must be data that reading cannot turn into code: a JSON skeleton of the solution's fields
(names, strings, Python numbers) and its arrays as ``.npy`` members, read with
``allow_pickle=False``. The objects it rebuilds are a fixed list of plain dataclasses and the
problem, rebuilt from its field values (a glide :class:`~brach_ocp.model.problem.Problem`) or
from the plain recipe of its case (an aircraft's
:class:`~brach_ocp.model.ocp_problem.OcpProblem`,
:func:`~brach_ocp.studies.aircraft_config.case_problem`); a model or a path constraint is
named, and resolved to that of the problem it belongs to. float64 arrays and ``repr`` floats
round-trip exactly, so a stored start is the same start that passes on in memory.

Reading checks what it reads (:func:`read_warm`): the archive's size, the skeleton's form, the
arrays' kinds, shapes and finiteness, and that the solution is a success of the case it was
stored with. Anything else is :class:`WarmStartError`, which a caller treats as no warm start.
"""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from typing import Any

import numpy as np

from brach_ocp.methods.ocp_collocation import CollocationGrid
from brach_ocp.methods.ocp_multiple_shooting import ShootingGrid as OcpShootingGrid
from brach_ocp.methods.spline import SplineOptions
from brach_ocp.model.cycloid import Cycloid
from brach_ocp.model.forms import FORMS
from brach_ocp.model.glide import GLIDE_PARAMETERS
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.ocp_problem import OcpProblem, PathConstraint
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Attempt, Solution, Status, WarmStart

#: Largest warm-start archive read, and largest array member in it, in bytes (a solution of
#: thousands of intervals takes a few MB).
MAX_WARM_BYTES = 64_000_000
#: Format tag of the skeleton; a file with another tag is not read.
FORMAT = "brach-ocp warm start 1"
#: The dataclasses a warm start may hold, by their tag: the solutions, the keys of the
#: transcriptions that made them, the analytic method's cycloid; each of plain fields.
_CLASSES = {
    **{
        cls.__name__: cls
        for cls in (Solution, Attempt, WarmStart, SplineOptions, Cycloid)
    },
    "CollocationGrid": CollocationGrid,
    "OcpShootingGrid": OcpShootingGrid,
}
_TAGS = {cls: tag for tag, cls in _CLASSES.items()}
#: Array kinds stored: booleans, integers and floats (never objects).
_KINDS = "biuf"
_SKELETON = "skeleton"


class WarmStartError(ValueError):
    """A stored warm start that is not one: unreadable, malformed or of another case."""


def pack_warm(solution: Solution, recipe: Any = None) -> bytes:
    """``solution`` as an ``.npz`` archive of plain data (see the module docstring).

    ``recipe`` is the plain data that rebuilds its problem when that is an
    :class:`~brach_ocp.model.ocp_problem.OcpProblem`
    (:meth:`~brach_ocp.studies.kinds.StudyKind.recipe`).

    Raises
    ------
    TypeError
        For a value that is not plain data (a bug: every study method's solution is), or an
        ``OcpProblem`` without its recipe.
    """
    arrays: list[np.ndarray] = []
    encode = _Encoder(solution.problem, recipe, arrays).encode
    skeleton = {"format": FORMAT, "solution": encode(solution)}
    members = {f"a{k}": array for k, array in enumerate(arrays)}
    members[_SKELETON] = np.frombuffer(json.dumps(skeleton).encode(), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **members)
    return buffer.getvalue()


def unpack_warm(data: bytes) -> Solution:
    """The solution packed by :func:`pack_warm`.

    Raises
    ------
    WarmStartError
        If ``data`` is not such an archive (any other file, truncated, tampered with).
    """
    try:
        arrays, skeleton = _read_archive(data)
        if not isinstance(skeleton, dict) or skeleton.get("format") != FORMAT:
            raise WarmStartError("not a brach-ocp warm start")
        solution = _Decoder(arrays).decode(skeleton.get("solution"))
    except WarmStartError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, OSError, EOFError, RecursionError) as e:
        raise WarmStartError(f"unreadable warm start: {type(e).__name__}: {e}") from None
    except zipfile.BadZipFile as error:
        raise WarmStartError(f"unreadable warm start: {error}") from None
    if not isinstance(solution, Solution):
        raise WarmStartError("not a solution")
    _check_solution(solution)
    return solution


def read_warm(data: bytes, problem: Problem, method: str) -> Solution | None:
    """The stored warm start ``data`` if it is a solved solution of ``problem`` by ``method``
    (the case it was stored with), else None: a start that cannot be trusted is no start."""
    try:
        solution = unpack_warm(data)
    except WarmStartError:
        return None
    if not (solution.success and solution.method == method and solution.problem == problem):
        return None
    return solution


def _read_archive(data: bytes) -> tuple[dict[str, np.ndarray], Any]:
    if not isinstance(data, bytes) or len(data) > MAX_WARM_BYTES:
        raise WarmStartError("not a warm start of a bounded size")
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        if sum(info.file_size for info in archive.infolist()) > MAX_WARM_BYTES:
            raise WarmStartError("a warm start that expands past its size limit")
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        arrays = {name: npz[name] for name in npz.files}
    text = arrays.pop(_SKELETON)
    if text.dtype != np.uint8 or text.ndim != 1:
        raise WarmStartError("a warm start without its skeleton")
    return arrays, json.loads(text.tobytes().decode("utf-8"))


class _Encoder:
    """Builds the JSON skeleton of a solution; its arrays appended to ``arrays``.

    An :class:`~brach_ocp.model.ocp_problem.OcpProblem` is stored as ``recipe``, and only
    the solution's own problem (its coarser levels share it).
    """

    def __init__(self, problem: Any, recipe: Any, arrays: list[np.ndarray]) -> None:
        self.problem, self.recipe, self.arrays = problem, recipe, arrays

    def encode(self, value: Any) -> Any:
        """The skeleton of ``value``."""
        if isinstance(value, (np.ndarray, np.generic)):  # before float: np.float64 is a float
            array = np.asarray(value)
            if array.dtype.kind not in _KINDS:
                raise TypeError(f"warm start: cannot store an array of dtype {array.dtype}")
            self.arrays.append(array)
            tag = "$array" if isinstance(value, np.ndarray) else "$scalar"
            return {tag: len(self.arrays) - 1}
        if isinstance(value, Status):  # before str: a Status is a str
            return {"$status": value.value}
        if value is None or type(value) in (bool, int, float, str):
            return value
        if isinstance(value, list):
            return [self.encode(item) for item in value]
        if isinstance(value, tuple):
            return {"$tuple": [self.encode(item) for item in value]}
        if isinstance(value, dict):
            if not all(isinstance(key, str) for key in value):
                raise TypeError("warm start: cannot store a mapping with keys that are not strings")
            return {"$dict": [[key, self.encode(item)] for key, item in value.items()]}
        return self._named(value)

    def _named(self, value: Any) -> Any:
        """The skeleton of a model, a path constraint, a problem or a registered class."""
        if isinstance(value, OptimalControlModel):
            return {"$model": value.name}
        if isinstance(value, PathConstraint):
            return {"$constraint": value.name}
        if isinstance(value, Problem):
            return {"$problem": _problem_fields(value)}
        if isinstance(value, OcpProblem) and value is self.problem and self.recipe is not None:
            return {"$ocp_problem": self.recipe}
        tag = _TAGS.get(type(value))
        if tag is not None:
            fields = {f.name: self.encode(getattr(value, f.name)) for f in _init_fields(value)}
            return {"$class": tag, "fields": fields}
        raise TypeError(f"warm start: cannot store a {type(value).__name__} as plain data")


def _problem_fields(problem: Problem) -> dict[str, Any]:
    """The field values that rebuild ``problem`` (a registered drag law, by its name)."""
    if not isinstance(problem.drag, str):
        raise TypeError("warm start: cannot store a problem with a user drag law")
    fields = {name: getattr(problem, name) for name in GLIDE_PARAMETERS}
    return fields | {"drag": problem.drag, "model": problem.model, "params": problem.params}


def _init_fields(value: Any) -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(value) if f.init]


class _Decoder:
    """Rebuilds a skeleton; the models it names are those of the problems decoded before."""

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        self.arrays = arrays
        self.models: dict[str, OptimalControlModel] = {}
        self.constraints: dict[str, PathConstraint] = {}

    def decode(self, node: Any) -> Any:
        if node is None or isinstance(node, (bool, int, float, str)):
            return node
        if isinstance(node, list):
            return [self.decode(item) for item in node]
        if not isinstance(node, dict) or not node:
            raise WarmStartError("a malformed warm start")
        tag = next(iter(node))
        if set(node) != ({tag, "fields"} if tag == "$class" else {tag}):
            raise WarmStartError("a malformed warm start entry")
        handler = getattr(self, f"_{tag.removeprefix('$')}", None)
        if not tag.startswith("$") or handler is None:
            raise WarmStartError(f"a warm start with an unknown entry {tag[:40]!r}")
        return handler(node)

    def _array(self, node: dict) -> np.ndarray:
        array = self.arrays[f"a{int(node['$array'])}"]
        if array.dtype.kind not in _KINDS:
            raise WarmStartError(f"a warm start array of dtype {array.dtype}")
        return array

    def _scalar(self, node: dict) -> np.generic:
        array = self.arrays[f"a{int(node['$scalar'])}"]
        if array.ndim != 0 or array.dtype.kind not in _KINDS:
            raise WarmStartError("a malformed warm start scalar")
        return array[()]

    def _status(self, node: dict) -> Status:
        return Status(node["$status"])

    def _tuple(self, node: dict) -> tuple:
        return tuple(self.decode(item) for item in node["$tuple"])

    def _dict(self, node: dict) -> dict:
        pairs = node["$dict"]
        if not isinstance(pairs, list) or not all(
            isinstance(pair, list) and len(pair) == 2 and isinstance(pair[0], str) for pair in pairs
        ):
            raise WarmStartError("a malformed warm start mapping")
        return {key: self.decode(item) for key, item in pairs}

    def _model(self, node: dict) -> OptimalControlModel:
        name = node["$model"]
        if not isinstance(name, str) or name not in self.models:
            raise WarmStartError("a warm start naming a model of no problem it holds")
        return self.models[name]

    def _problem(self, node: dict) -> Problem:
        fields = node["$problem"]
        allowed = {*GLIDE_PARAMETERS, "drag", "model", "params"}
        if not isinstance(fields, dict) or set(fields) != allowed:
            raise WarmStartError("a malformed warm start problem")
        if not isinstance(fields["drag"], str) or not isinstance(fields["model"], str):
            raise WarmStartError("a malformed warm start problem")
        params = dict(tuple(pair) for pair in self.decode(fields["params"]))
        problem = Problem(**{**fields, "params": params})
        for form in FORMS.values():  # the model of each form (docs/model.md §3)
            model = form(problem.time_model).model
            self.models[model.name] = model
        return problem

    def _constraint(self, node: dict) -> PathConstraint:
        name = node["$constraint"]
        if not isinstance(name, str) or name not in self.constraints:
            raise WarmStartError("a warm start naming a path constraint of no problem it holds")
        return self.constraints[name]

    def _ocp_problem(self, node: dict) -> OcpProblem:
        from brach_ocp.studies.aircraft_config import case_problem

        recipe = node["$ocp_problem"]
        if not isinstance(recipe, dict):
            raise WarmStartError("a malformed warm start problem")
        problem = case_problem(**recipe)
        self.models[problem.model.name] = problem.model
        self.constraints |= {c.name: c for c in problem.path_constraints}
        return problem

    def _class(self, node: dict) -> Any:
        cls = _CLASSES.get(node["$class"])
        fields = node.get("fields")
        if cls is None or not isinstance(fields, dict):
            raise WarmStartError("a warm start with an unknown class")
        names = {f.name for f in dataclasses.fields(cls) if f.init}
        if not set(fields) <= names:
            raise WarmStartError(f"a warm start {cls.__name__} with unknown fields")
        return cls(**{name: self.decode(value) for name, value in fields.items()})


def _check_solution(solution: Solution) -> None:
    """Refuse a solution whose fields are not of their kinds, shapes and finite values."""
    if not isinstance(solution.problem, (Problem, OcpProblem)) or not isinstance(
        solution.status, Status
    ):
        raise WarmStartError("a warm start without its problem or status")
    if not isinstance(solution.method, str):
        raise WarmStartError("a warm start without its method")
    samples = [solution.x, solution.y, solution.v, solution.t, solution.slope]
    if not all(isinstance(a, np.ndarray) and a.ndim == 1 for a in samples):
        raise WarmStartError("a warm start whose path is not sampled")
    if len({a.size for a in samples if a.size}) > 1:
        raise WarmStartError("a warm start whose path samples differ in length")
    if not all(isinstance(part, dict) for part in (solution.stats, solution.extras)):
        raise WarmStartError("a warm start without its statistics")
    start = solution.warm_start
    if start is not None:
        if not isinstance(start, WarmStart) or not isinstance(start.key, tuple):
            raise WarmStartError("a malformed warm start point")
        vectors = [start.w, *(v for v in (start.lam_w, start.lam_g, start.mesh) if v is not None)]
        if not all(isinstance(v, np.ndarray) and v.ndim == 1 for v in vectors):
            raise WarmStartError("a warm start point that is not vectors")
    _check_finite(solution)
    coarser = solution.extras.get("coarser")
    if coarser is not None:
        if not isinstance(coarser, Solution):
            raise WarmStartError("a warm start whose coarser level is not a solution")
        _check_solution(coarser)


def _check_finite(value: Any) -> None:
    """Refuse a non-finite float array anywhere in ``value`` (a solved point has none)."""
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            raise WarmStartError("a warm start with values that are not finite")
    elif isinstance(value, dict):
        for key, item in value.items():
            if key != "coarser":
                _check_finite(item)
    elif isinstance(value, (list, tuple)):
        for item in value:
            _check_finite(item)
    elif isinstance(value, (Solution, WarmStart)):
        for f in dataclasses.fields(value):
            if f.name != "problem":
                _check_finite(getattr(value, f.name))

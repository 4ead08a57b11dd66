"""The results folder of a study run: atomic per-case files, the summary, and reading it back.

Layout::

    <folder>/.lock                  held (``flock``) by the run or plot using the folder
    <folder>/run.json               config hash and source, written first; marks the folder
    <folder>/config.resolved.yaml   the config with ranges expanded and every option filled in
    <folder>/versions.json          brach_ocp, casadi, Ipopt, Python, numpy
    <folder>/cases/<case>.json      one summary row per finished case (the completion mark)
    <folder>/cases/<case>.warm      the warm start the next case of its chain needs (plain
                                    data, :mod:`brach_ocp.studies.warm_starts`),
                                    for some finished cases only (to resume from), removed
                                    when every case is finished
    <folder>/trajectories/<case>.csv  the columns of its kind of study (the glide's x, y,
                                    slope, v, t[, lam]; an aircraft's t, states, controls
                                    and derived quantities), plain names whose units
                                    report.md lists: numpy, pandas, spreadsheets
    <folder>/trajectories/<case>.simulated.csv  an aircraft's direct solution that solved,
                                    re-simulated from its initial state under its solved
                                    control (the same columns, densely sampled)
    <folder>/summary.csv            every row plus the agreement metrics, assembled at the end
    <folder>/figures/*.png, *.pdf   and <folder>/report.md
    <folder>/figures.json           the digest of the data behind each figure (not redrawn
                                    while it holds)

Every file is written to a temporary name and renamed into place (``os.replace``), so a run
that is killed leaves complete files or none. A case counts as finished when its ``.json``
exists; that file is written after its trajectory, with the hash of the case definition it was
solved for. A warm start is stored after its case's ``.json``.

The rules every entry follows (its kind, no link out of the folder, the lock, one-line write
errors) are :mod:`brach_ocp.results.rules`; the files' text (atomic writes, CSV, versions)
:mod:`brach_ocp.results.files`.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from brach_ocp.results.errors import StudyError
from brach_ocp.results.files import (
    SUMMARY_COLUMNS,
    atomic_write,
    summary_rows,
    summary_text,
    versions,
)
from brach_ocp.results.rules import (
    FILES,
    FOLDERS,
    LOCK_NAME,
    acquire_lock,
    check_entries,
    probe_lock,
    release_lock,
    writing,
)


def read_text(path: Path) -> str:
    """The UTF-8 text of ``path``, a file of a results folder.

    Raises
    ------
    StudyError
        If the file is not UTF-8 text (replaced or damaged: nothing of it is used).
    OSError
        If it cannot be read (each caller says what that means for it).
    """
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise StudyError(
            f"{path}: not a text file that brach-ocp wrote (not UTF-8); run the study again "
            "with --force"
        ) from None


#: The LibYAML-based safe loader and dumper where the bindings are installed (the same
#: documents, several times faster; PyYAML's README, https://github.com/yaml/pyyaml).
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
#: Key of a case file holding the hash of the case definition (not part of the row).
CASE_HASH = "case_hash"
#: The name of a case's re-simulated path after its id, in ``trajectories/``.
SIMULATED = ".simulated.csv"


class ResultsFolder:
    """Read and write one run's folder (see the module docstring for the layout)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.cases = self.path / "cases"
        self.trajectories = self.path / "trajectories"
        self.figures = self.path / "figures"
        self.summary_csv = self.path / "summary.csv"
        self.report_md = self.path / "report.md"
        self.run_json = self.path / "run.json"
        self.config_yaml = self.path / "config.resolved.yaml"
        self.versions_json = self.path / "versions.json"
        self.figures_json = self.path / "figures.json"
        self._written: dict[str, dict[str, Any]] = {}  # rows this process wrote (no re-read)

    # -- preparing a run -------------------------------------------------------------------
    def check(self, digest: str, resume: bool, force: bool, locked: bool = False) -> None:
        """Refuse to run into a folder holding other results, before anything is written.

        ``locked`` tells that this process holds the folder's lock (the check is repeated
        under it); otherwise a folder in use by another run is refused first.

        Raises
        ------
        StudyError
            If the folder cannot be created or written, breaks a rule of
            :mod:`~brach_ocp.results.rules` (even with ``force``), is in use by another run,
            or holds another config's results (or files that are not results), unless
            ``force``.
        """
        self.check_usable(locked)
        if not self.path.exists():
            return
        if force or all(p.name == LOCK_NAME for p in self.path.iterdir()):
            return
        stored = self.stored_digest()
        if stored is None:
            raise StudyError(
                f"{self.path}: not empty and holds no brach-ocp results; choose another --out "
                "or pass --force to write into it"
            )
        if stored != digest:
            action = "resume" if resume else "run"
            raise StudyError(
                f"{self.path}: holds the results of another config (hash {stored[:12]}, this "
                f"config {digest[:12]}); refusing to {action} into it: pass --force to replace "
                "them or choose another --out"
            )

    def check_writable(self) -> None:
        """Refuse a folder that is a file, sits below a file, or cannot be written.

        Raises
        ------
        StudyError
            Naming the path and what is wrong with it.
        """
        existing = self.path.absolute()
        while not existing.exists() and existing != existing.parent:
            existing = existing.parent
        if not existing.is_dir():
            where = "" if existing == self.path.absolute() else f" {existing}"
            raise StudyError(f"{self.path}:{where} is a file, not a folder; choose another --out")
        if not os.access(existing, os.W_OK | os.X_OK):
            raise StudyError(f"{self.path}: no permission to write in {existing}")

    def check_usable(self, locked: bool = False) -> None:
        """Refuse a folder that cannot be written, breaks a rule of
        :mod:`~brach_ocp.results.rules`, or (unless ``locked`` by this process) is in use.

        Raises
        ------
        StudyError
            Naming the path and what is wrong with it.
        """
        self.check_writable()
        if self.path.exists():
            self.check_entries()
            if not locked:
                probe_lock(self.path)

    def check_entries(self) -> None:
        """Refuse a folder whose entries are not of their kind or link out of it
        (:func:`~brach_ocp.results.rules.check_entries`).

        Raises
        ------
        StudyError
            Naming the entry.
        """
        check_entries(self.path)

    @contextmanager
    def locked(self) -> Iterator[None]:
        """Hold the folder's lock (creating the folder) for the block.

        Raises
        ------
        StudyError
            If the folder cannot be created, its lock file cannot be (a read-only folder) or
            is not a plain file, or another process holds the lock: the message names its
            pid, host and start time.
        """
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise StudyError(
                f"{self.path}: cannot create the results folder: {error.strerror or error}"
            ) from None
        handle = acquire_lock(self.path)
        try:
            yield
        finally:
            release_lock(self.path, handle)

    def start(
        self, resolved: dict[str, Any], digest: str, source: str, resume: bool, kind: str
    ) -> None:
        """Create the folder and its metadata (``kind``: the kind of study, for ``run.json``).

        Earlier results here are cleared unless this resumes the same config; files that are
        not brach-ocp results are never touched.
        """
        stored = self.stored_digest()
        if stored is not None and not (resume and stored == digest):
            self.clear()
        with writing(self.path):
            for folder in (self.path, self.cases, self.trajectories, self.figures):
                folder.mkdir(parents=True, exist_ok=True)
            for stale in [
                *self.path.glob(".*.tmp"),
                *self.cases.glob(".*.tmp"),
                *self.trajectories.glob(".*.tmp"),
                *self.figures.glob(".*.tmp.*"),
            ]:
                stale.unlink()
        self.record_study(digest, source, kind)
        atomic_write(self.config_yaml, yaml.dump(resolved, Dumper=_YAML_DUMPER, sort_keys=False))
        atomic_write(self.versions_json, json.dumps(versions(), indent=2) + "\n")

    def record_study(self, digest: str, source: str | Path, kind: str) -> None:
        """Write ``run.json``: the config hash, its file and the kind of study held here."""
        record = {"config_hash": digest, "config_file": str(source), "study": kind}
        atomic_write(self.run_json, json.dumps(record, indent=2))

    def study_kind(self) -> str:
        """``"aircraft"`` for an aircraft study's folder, else ``"glide"``."""
        try:
            return json.loads(self.run_json.read_text())["study"]
        except (OSError, ValueError, KeyError, TypeError):
            return "glide"

    def read_report(self) -> str:
        """The text of ``report.md``.

        Raises
        ------
        StudyError
            If the folder has no readable report.
        """
        try:
            return read_text(self.report_md)
        except OSError as error:
            raise StudyError(f"{self.path}: cannot read report.md: {error}") from None

    def clear(self) -> None:
        """Remove what a previous run wrote here (only files this module writes)."""
        with writing(self.path):
            for name in FILES:
                (self.path / name).unlink(missing_ok=True)
            for name in FOLDERS:
                shutil.rmtree(self.path / name, ignore_errors=True)

    def stored_digest(self) -> str | None:
        """The config hash of the results held here, if any."""
        try:
            return json.loads(self.run_json.read_text())["config_hash"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    # -- cases -----------------------------------------------------------------------------
    def write_case(
        self, case: str, row: dict[str, Any], trajectory: str, digest: str, simulated: str = ""
    ) -> None:
        """Write one finished case: its trajectory and its re-simulated path (``simulated``;
        empty: none), then its row (the completion mark).

        ``digest`` is the hash of the case definition, stored with the row for ``--resume``.
        """
        if trajectory:
            atomic_write(self.trajectories / f"{case}.csv", trajectory)
        if simulated:
            atomic_write(self.trajectories / f"{case}{SIMULATED}", simulated)
        atomic_write(self.cases / f"{case}.json", json.dumps({**row, CASE_HASH: digest}))
        self._written[case] = dict(row)

    def verify_cases(self, digests: Mapping[str, str]) -> None:
        """Check that every stored case is one of ``digests`` (case id to definition hash).

        Raises
        ------
        StudyError
            Naming the first stored case that is not a case of this config, or that was
            solved for another definition.
        """
        for case in sorted(self.finished()):
            path = self.cases / f"{case}.json"
            try:
                stored = json.loads(path.read_text()).get(CASE_HASH)
            except (OSError, ValueError, AttributeError):
                stored = None
            if case not in digests or stored != digests[case]:
                raise StudyError(
                    f"{path}: not a result of this config's case {case} (its case hash "
                    f"differs); refusing to resume: pass --force to start over"
                )

    def finished(self) -> set[str]:
        """Ids of the finished cases."""
        return {p.stem for p in self.cases.glob("*.json")} if self.cases.is_dir() else set()

    def write_warm(self, case: str, warm: bytes) -> None:
        """Store the warm start the case after the finished ``case`` starts from."""
        atomic_write(self.cases / f"{case}.warm", warm)

    def warm(self, case: str) -> bytes | None:
        """The stored warm start written with ``case``, if any."""
        try:
            return (self.cases / f"{case}.warm").read_bytes()
        except OSError:
            return None

    def drop_warm_starts(self) -> None:
        """Delete the warm starts once every case is finished (nothing is left to resume)."""
        with writing(self.cases):
            for path in self.cases.glob("*.warm"):
                path.unlink()

    def case_rows(self, cases: Iterable[str]) -> list[dict[str, Any]]:
        """The stored rows of ``cases``, in that order (finished ones only)."""
        rows = []
        for case in cases:
            path = self.cases / f"{case}.json"
            if case in self._written:
                rows.append(dict(self._written[case]))
            elif path.exists():
                rows.append(_stored_row(path))
        return rows

    def trajectory(self, case: str) -> dict[str, np.ndarray] | None:
        """The stored trajectory of ``case`` as columns, or None.

        Raises
        ------
        StudyError
            If a header is not a plain name (``h [m]``: a folder written by an earlier
            brach-ocp, whose aircraft headers carried their units).
        """
        return _columns(self.trajectories / f"{case}.csv")

    def simulated(self, case: str) -> dict[str, np.ndarray] | None:
        """The stored re-simulated path of ``case`` as columns, or None (none written: not a
        direct solution, or a folder of an earlier brach-ocp).

        Raises
        ------
        StudyError
            As :meth:`trajectory`.
        """
        return _columns(self.trajectories / f"{case}{SIMULATED}")

    # -- summary ---------------------------------------------------------------------------
    def write_summary(
        self, rows: list[dict[str, Any]], leading: Sequence[str] = SUMMARY_COLUMNS
    ) -> None:
        """Write ``summary.csv``: the ``leading`` columns, then any others in order of
        appearance."""
        atomic_write(self.summary_csv, summary_text(rows, leading))

    def read_summary(self) -> list[dict[str, Any]]:
        """Rows of ``summary.csv`` with numbers and flags typed back.

        Raises
        ------
        StudyError
            If the folder has no summary.
        """
        try:
            text = read_text(self.summary_csv)
        except FileNotFoundError:
            raise StudyError(
                f"{self.path}: no summary.csv here; is it a finished brach-ocp results folder?"
            ) from None
        except OSError as error:
            raise StudyError(f"{self.summary_csv}: cannot read: {error.strerror}") from None
        return summary_rows(text)

    # -- figures -----------------------------------------------------------------------------
    def figure_digests(self) -> dict[str, str]:
        """The digest of the data each figure was drawn from, by file stem (none if unknown)."""
        try:
            stored = json.loads(self.figures_json.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        return stored if isinstance(stored, dict) else {}

    def record_figures(self, digests: Mapping[str, str]) -> None:
        """Add the digests of figures just drawn (file stem to digest) to ``figures.json``."""
        stored = {**self.figure_digests(), **digests}
        atomic_write(self.figures_json, json.dumps(stored, indent=2, sort_keys=True) + "\n")

    def resolved_config(self) -> dict[str, Any]:
        """The stored ``config.resolved.yaml``.

        Raises
        ------
        StudyError
            If it is missing or unreadable.
        """
        try:
            return yaml.load(read_text(self.config_yaml), Loader=_YAML_LOADER)
        except (OSError, yaml.YAMLError) as error:
            raise StudyError(
                f"{self.config_yaml}: cannot read the resolved config: {error}"
            ) from None


def _columns(path: Path) -> dict[str, np.ndarray] | None:
    """The columns of the trajectory file ``path`` by their headers, or None if there is none.

    Raises
    ------
    StudyError
        If the file is no table of numbers, or a header is not a plain name.
    """
    if not path.exists():
        return None
    header, _, body = read_text(path).partition("\n")
    names = header.strip().split(",")
    try:
        data = np.loadtxt(body.splitlines(), delimiter=",", ndmin=2)
    except ValueError:
        raise StudyError(
            f"{path}: not a trajectory that brach-ocp wrote (rows of numbers); run the "
            "study again with --force"
        ) from None
    unplain = [name for name in names if not name.isidentifier()]
    if unplain:
        raise StudyError(
            f"{path}: header {unplain[0]!r} is not a plain column name (written by an "
            "earlier brach-ocp, with units in the headers); run the study again with --force"
        )
    return {name: data[:, k] for k, name in enumerate(names)}


def _stored_row(path: Path) -> dict[str, Any]:
    """The row stored in a case file, without its case hash.

    Raises
    ------
    StudyError
        If the file is not a JSON object (replaced or damaged).
    """
    try:
        row = json.loads(read_text(path))
    except ValueError:
        row = None
    if not isinstance(row, dict):
        raise StudyError(
            f"{path}: not a case file that brach-ocp wrote (a JSON object); run the study "
            "again with --force"
        )
    row.pop(CASE_HASH, None)
    return row

"""The rules of a results folder (``brach_ocp/results/rules.py``) for run, resume, show, plot.

Entries of their kind, no link out of the folder, a lock that follows no link, atomic writes
that leave no temporary file, and one line naming the path when a write fails. A full disk and
a read-only folder are simulated in this process (the tests may run as root, whom permissions
do not stop): the calls that create or write files under the folder fail with the ``OSError``
the kernel gives.
"""

from __future__ import annotations

import builtins
import csv
import errno
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from snapshots import listing

from brach_ocp import cli
from brach_ocp.results.folder import ResultsFolder

ROOT = Path(__file__).resolve().parents[1]
#: Two cases of a quick sweep, solved one after the other (``--workers 1``).
SWEEP = {
    "title": "two cases",
    "problem": {"x0": 0, "y0": 3000, "x1": 2000, "y1": 3000, "v0": 200, "g": 9.81},
    "sweeps": [{"drag": "linear", "c": [0.01, 0.02]}],
    "methods": {"collocation": {"intervals": 10}},
    "compare": [],
    "figures": ["paths"],
    "output": "results/two",
}


def run(*args: object) -> int:
    return cli.main([str(a) for a in args])


def one_line_error(capsys, command: str = "run") -> str:
    """The single line of stderr, checked to be a user error of ``command``."""
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"brach-ocp {command}: error: "), err
    assert "internal error" not in err and "Traceback" not in err
    return err


def temporaries(folder: Path) -> list[Path]:
    return [p for p in folder.rglob(".*") if ".tmp" in p.name]


def cells(folder: Path) -> list[dict[str, str]]:
    """summary.csv as text cells without the wall time."""
    with open(folder / "summary.csv", newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_time"} for row in csv.DictReader(f)]



@pytest.fixture(scope="module")
def config(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("config") / "two.yaml"
    path.write_text(yaml.safe_dump(SWEEP, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def finished(tmp_path_factory, config) -> Path:
    """The sweep run to its end, uninterrupted."""
    out = tmp_path_factory.mktemp("finished") / "results"
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 0
    return out


@pytest.fixture(scope="module")
def half(tmp_path_factory, config) -> Path:
    """The sweep stopped after its first case (to resume)."""
    out = tmp_path_factory.mktemp("half") / "results"
    assert run("run", config, "--out", out, "--workers", 1, "--max-cases", 1, "--quiet") == 0
    return out


@pytest.fixture
def no_solving(monkeypatch):
    import brach_ocp.studies.solving as solving

    def refuse(*args, **kwargs):
        raise AssertionError("a refused folder must be refused before solving")

    monkeypatch.setattr(solving, "solve", refuse)


def copy(folder: Path, tmp_path: Path) -> Path:
    out = tmp_path / "results"
    shutil.copytree(folder, out, symlinks=True)
    return out


def under(path: object, folder: Path) -> bool:
    return str(path).startswith(str(folder))


def after_first_case(monkeypatch) -> list[bool]:
    """A flag that turns true once the run has written its first case."""
    armed = [False]
    write_case = ResultsFolder.write_case

    def written(self, *args, **kwargs):
        write_case(self, *args, **kwargs)
        armed[0] = True

    monkeypatch.setattr(ResultsFolder, "write_case", written)
    return armed


def read_only(monkeypatch, folder: Path, armed: list[bool] | None = None) -> None:
    """Creating a file below ``folder`` fails as on a read-only folder (``EACCES``), from
    the start or once ``armed``."""
    os_open, open_ = os.open, builtins.open

    def denied(path: object) -> bool:
        return under(os.path.abspath(path), folder) and (armed is None or armed[0])

    def refuse(path: object) -> OSError:
        return PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))

    def guarded_os_open(path, flags, *args, **kwargs):
        if flags & os.O_CREAT and denied(path):
            raise refuse(path)
        return os_open(path, flags, *args, **kwargs)

    def guarded_open(file, mode="r", *args, **kwargs):
        if isinstance(file, (str, os.PathLike)) and set(mode) & set("wxa") and denied(file):
            raise refuse(file)
        return open_(file, mode, *args, **kwargs)

    monkeypatch.setattr(os, "open", guarded_os_open)
    monkeypatch.setattr(builtins, "open", guarded_open)


# -- the lock follows no link --------------------------------------------------------------
@pytest.mark.parametrize("command", ["run", "plot"])
def test_the_lock_never_follows_a_symlink(command, finished, config, tmp_path):
    out = tmp_path / "d"
    if command == "plot":
        shutil.copytree(finished, out)
    else:
        out.mkdir()
    victim = tmp_path / "victim"
    victim.write_text("DATA\n")
    (out / ".lock").symlink_to(victim)
    before = listing(out)
    arguments = ["run", config, "--out", out] if command == "run" else ["plot", out]
    result = subprocess.run(
        [sys.executable, "-m", "brach_ocp", *map(str, arguments)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        check=False,
    )
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith(f"brach-ocp {command}: error: {out / '.lock'}: a symbolic")
    assert victim.read_text() == "DATA\n" and listing(out) == before


def test_a_hard_link_as_the_lock_is_refused(config, tmp_path, capsys):
    out, victim = tmp_path / "d", tmp_path / "victim"
    out.mkdir()
    victim.write_text("DATA\n")
    os.link(victim, out / ".lock")
    assert run("run", config, "--out", out) == 2
    assert "a file of 2 hard links" in one_line_error(capsys)
    assert victim.read_text() == "DATA\n"


def test_the_lock_file_of_a_dead_process_is_taken_over(config, tmp_path, capsys):
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    out = tmp_path / "d"
    out.mkdir()
    record = {"pid": int(dead.stdout), "host": "here", "started": "2026-01-01 00:00:00 UTC"}
    (out / ".lock").write_text(json.dumps(record))
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 0
    assert capsys.readouterr().err == "" and not (out / ".lock").exists()
    assert len(cells(out)) == 2


# -- every entry of its kind, no link out ----------------------------------------------------
@pytest.mark.parametrize("mode", ["", "--resume", "--force"])
@pytest.mark.parametrize(
    "entry, kind",
    [
        ("cases", "file"),
        ("cases", "dangling"),
        ("trajectories", "file"),
        ("trajectories", "dangling"),
        ("figures", "file"),
        ("figures", "dangling"),
        ("summary.csv", "folder"),
        ("run.json", "folder"),
    ],
)
def test_an_entry_of_another_kind_is_refused_before_solving(
    entry, kind, mode, half, config, tmp_path, no_solving, capsys
):
    out = copy(half, tmp_path)
    shutil.rmtree(out / entry) if (out / entry).is_dir() else (out / entry).unlink(True)
    if kind == "file":
        (out / entry).write_text("not a folder")
    elif kind == "dangling":
        (out / entry).symlink_to(tmp_path / "nowhere")
    else:
        (out / entry).mkdir()
    before = listing(out)
    assert run("run", config, "--out", out, "--workers", 1, *[mode] * bool(mode)) == 2
    expected = "a symbolic link" if kind == "dangling" else f"a {kind}"
    assert one_line_error(capsys).startswith(f"brach-ocp run: error: {out / entry}: {expected}")
    assert listing(out) == before and temporaries(out) == []


@pytest.mark.parametrize("command", ["run", "show", "plot"])
@pytest.mark.parametrize("where", [".", "cases", "figures"])
def test_a_link_pointing_out_of_the_folder_is_refused(
    where, command, finished, config, tmp_path, no_solving, capsys
):
    out = copy(finished, tmp_path)
    outside = tmp_path / "outside.txt"
    outside.write_text("DATA\n")
    link = out / where / "notes.txt"
    link.symlink_to(outside)
    arguments = {"run": ["run", config, "--out", out, "--resume"], "show": ["show", out]}
    assert run(*arguments.get(command, ["plot", out, "--workers", 1])) == 2
    assert one_line_error(capsys, command).startswith(
        f"brach-ocp {command}: error: {link}: a symbolic link pointing out of the results folder"
    )
    assert outside.read_text() == "DATA\n"


def test_a_link_inside_the_folder_is_kept(finished, config, tmp_path, capsys):
    out = copy(finished, tmp_path)
    (out / "latest.csv").symlink_to("summary.csv")
    assert run("run", config, "--out", out, "--resume", "--workers", 1, "--quiet") == 0
    assert run("show", out) == 0
    assert "2 rows, 0 failed" in capsys.readouterr().out
    assert (out / "latest.csv").read_text() == (out / "summary.csv").read_text()


# -- failed writes: one line naming the path, no temporary file left ------------------------
def test_a_full_disk_mid_run_is_one_line_and_leaves_no_temporary_file(
    config, finished, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "results"
    armed = after_first_case(monkeypatch)
    os_write = os.write

    def full(handle, data):
        if armed[0] and under(os.readlink(f"/proc/self/fd/{handle}"), out):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return os_write(handle, data)

    monkeypatch.setattr(os, "write", full)
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 2
    err = one_line_error(capsys)
    assert f"{out}/" in err and err.endswith(": cannot write: No space left on device\n")
    assert temporaries(out) == [] and len(list((out / "cases").glob("*.json"))) == 1
    monkeypatch.undo()
    assert run("run", config, "--out", out, "--resume", "--workers", 1, "--quiet") == 0
    assert cells(out) == cells(finished)


def test_an_interrupt_while_a_file_is_renamed_leaves_no_temporary_file(
    config, tmp_path, monkeypatch
):
    out = tmp_path / "results"
    armed = after_first_case(monkeypatch)
    replace = os.replace

    def interrupted(source, target, *args, **kwargs):
        if armed[0] and under(os.path.abspath(source), out):
            raise KeyboardInterrupt
        return replace(source, target, *args, **kwargs)

    monkeypatch.setattr(os, "replace", interrupted)
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 130
    assert temporaries(out) == [] and len(list((out / "cases").glob("*.json"))) == 1


def test_a_folder_made_read_only_mid_run_keeps_its_cases_to_resume(
    config, finished, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "results"
    read_only(monkeypatch, out, after_first_case(monkeypatch))
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 2
    err = one_line_error(capsys)
    assert f"{out}/" in err and err.endswith(": cannot write: Permission denied\n")
    assert temporaries(out) == [] and len(list((out / "cases").glob("*.json"))) == 1
    monkeypatch.undo()
    assert run("run", config, "--out", out, "--resume", "--workers", 1, "--quiet") == 0
    assert cells(out) == cells(finished)


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("where", [".", "figures"])
def test_plot_on_a_read_only_folder_says_what_is_wrong(
    where, workers, finished, tmp_path, monkeypatch, capsys
):
    out = copy(finished, tmp_path)
    before = listing(out)
    read_only(monkeypatch, (out / where).resolve())
    assert run("plot", out, "--workers", workers) == 2
    err = one_line_error(capsys, "plot")
    assert "cannot create the results folder" not in err
    if where == ".":
        assert f"{out / '.lock'}: cannot create the lock file: Permission denied" in err
    else:
        assert f"{out / 'figures'}" in err and err.endswith(": Permission denied\n")
    monkeypatch.undo()
    assert listing(out) == before and temporaries(out) == []


def test_a_read_only_figures_folder_at_drawing_time_is_one_line(
    config, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "results"
    read_only(monkeypatch, out / "figures")
    assert run("run", config, "--out", out, "--workers", 1, "--quiet") == 2
    err = one_line_error(capsys)
    assert f"{out / 'figures'}/" in err and err.endswith(": cannot write: Permission denied\n")
    assert temporaries(out) == [] and len(list((out / "cases").glob("*.json"))) == 2


@pytest.mark.parametrize("entry", ["trajectories", "summary.csv", ".lock"])
def test_an_aircraft_run_checks_its_folder_before_solving(entry, tmp_path, monkeypatch, capsys):
    import brach_ocp.studies.solving as solving

    def refuse(*args, **kwargs):
        raise AssertionError("a refused folder must be refused before solving")

    monkeypatch.setattr(solving, "solve", refuse)
    out, victim = tmp_path / "climb", tmp_path / "victim"
    out.mkdir()
    victim.write_text("DATA\n")
    {
        "trajectories": lambda path: path.write_text("not a folder"),
        "summary.csv": lambda path: path.mkdir(),
        ".lock": lambda path: path.symlink_to(victim),
    }[entry](out / entry)
    assert run("run", ROOT / "configs" / "min_time_climb.yaml", "--out", out) == 2
    assert one_line_error(capsys).startswith(f"brach-ocp run: error: {out / entry}: a ")
    assert victim.read_text() == "DATA\n" and [p.name for p in out.iterdir()] == [entry]


def test_a_loop_of_links_is_refused(finished, tmp_path, capsys):
    out = copy(finished, tmp_path)
    (out / "loop").symlink_to("loop")
    assert run("show", out) == 2
    assert f"{out / 'loop'}: a symbolic link that does not resolve" in one_line_error(
        capsys, "show"
    )


SAILPLANE = ROOT / "configs" / "sailplane.yaml"


def test_an_aircraft_run_into_a_glide_studys_folder_is_refused_before_solving(
    finished, tmp_path, monkeypatch, capsys
):
    import brach_ocp.studies.solving as solving

    def refuse(*args, **kwargs):
        raise AssertionError("a refused folder must be refused before solving")

    monkeypatch.setattr(solving, "solve", refuse)
    out = copy(finished, tmp_path)
    before = listing(out)
    assert run("run", SAILPLANE, "--out", out) == 2
    assert "holds the results of another config" in one_line_error(capsys)
    assert listing(out) == before


@pytest.fixture(scope="module")
def aircraft_over_glide(tmp_path_factory, finished) -> Path:
    """The sailplane study run with --force into a copy of the glide study's folder."""
    out = copy(finished, tmp_path_factory.mktemp("aircraft"))
    assert run("run", SAILPLANE, "--out", out, "--force", "--quiet") == 0
    return out


def test_force_replaces_a_glide_study_by_an_aircraft_one(aircraft_over_glide):
    names = sorted(p.name for p in aircraft_over_glide.iterdir())
    assert names == [
        "cases",
        "config.resolved.yaml",
        "figures",
        "figures.json",
        "report.md",
        "run.json",
        "summary.csv",
        "trajectories",
        "versions.json",
    ]
    assert json.loads((aircraft_over_glide / "run.json").read_text())["study"] == "aircraft"
    assert sorted(p.name for p in (aircraft_over_glide / "trajectories").iterdir()) == [
        "sailplane-0000-collocation.csv",
        "sailplane-0000-collocation.simulated.csv",
        "sailplane-0000-indirect.csv",
        "sailplane-0000-multiple_shooting.csv",
        "sailplane-0000-multiple_shooting.simulated.csv",
    ]


def test_a_glide_run_into_an_aircraft_folder_is_refused(
    aircraft_over_glide, config, no_solving, capsys
):
    before = listing(aircraft_over_glide)
    assert run("run", config, "--out", aircraft_over_glide, "--quiet") == 2
    assert "holds the results of another config" in one_line_error(capsys)
    assert listing(aircraft_over_glide) == before


def test_show_and_plot_on_an_aircraft_folder(aircraft_over_glide, capsys):
    assert run("show", aircraft_over_glide) == 0
    report = (aircraft_over_glide / "report.md").read_text()
    assert capsys.readouterr().out == report and report.startswith("# Sailplane glide")
    assert run("plot", aircraft_over_glide, "--figures", "mach_height") == 0
    assert capsys.readouterr().out == f"2 figure files in {aircraft_over_glide / 'figures'}\n"

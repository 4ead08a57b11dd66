"""The lock of a results folder: ``flock`` on its lock file, which records the holder.

The lock is released when the holding process dies; another run or plot refused by it is told
the holder's pid, host and start time.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from brach_ocp.studies.errors import StudyError

#: The lock file of a results folder.
LOCK_NAME = ".lock"


def acquire_lock(path: Path) -> int:
    """Lock ``path`` (``flock``, released when the process dies) and record the holder in it.

    Raises
    ------
    StudyError
        If another process holds the lock.
    """
    while True:
        handle = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        _lock(handle, path)
        if os.path.exists(path) and os.stat(path).st_ino == os.fstat(handle).st_ino:
            break
        os.close(handle)  # the holder removed the file between our open and lock: again
    started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    record = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
    os.ftruncate(handle, 0)
    os.write(handle, json.dumps(record).encode())
    return handle


def probe_lock(path: Path) -> None:
    """Refuse an existing lock file that another process holds (creating none).

    Raises
    ------
    StudyError
        If another process holds the lock of ``path``.
    """
    try:
        handle = os.open(path, os.O_RDWR)
    except OSError:
        return
    _lock(handle, path)
    os.close(handle)  # closing releases the lock


def _lock(handle: int, path: Path) -> None:
    """``flock`` the open lock file ``handle`` without waiting; closes it if that fails.

    Raises
    ------
    StudyError
        Naming the holder's pid, host and start time, if another process holds the lock.
    """
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = _holder(handle)
        os.close(handle)
        raise StudyError(
            f"{path.parent}: in use by another brach-ocp run ({holder}); wait for it to end "
            "or choose another --out"
        ) from None


def _holder(handle: int) -> str:
    """The pid, host and start time recorded in a lock file, as text."""
    try:
        record = json.loads(os.pread(handle, 4096, 0))
        return f"pid {record['pid']} on {record['host']}, started {record['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown"

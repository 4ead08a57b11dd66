"""The ``brach-ocp`` program: Ctrl-C and SIGTERM handled from the first instant.

Importing the command line loads CasADi and NumPy (about half a second). Before
that, with the standard library only, SIGINT and SIGTERM are given a handler that only records
the signal: an exception raised in the middle of an import can leave modules half initialised
or be swallowed by the code being imported. Once the import is done, a recorded signal ends
the program with exit code 130 and one line on stderr; from then on the command's own handling
(:func:`brach_ocp.studies.signals.handled`, see :mod:`brach_ocp.cli`) takes over, and it asks
:func:`raise_if_received` for a signal that came in between. No traceback either way.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence
from types import FrameType

#: The signals that end the program with exit code 130.
SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: Exit code of an interrupted program (128 + SIGINT).
INTERRUPTED = 130

_received: list[int] = []


def _record(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)


def raise_if_received() -> None:
    """Raise KeyboardInterrupt (named after the signal) if one arrived while starting up."""
    if _received:
        raise KeyboardInterrupt(signal.Signals(_received[0]).name)


def main(argv: Sequence[str] | None = None) -> int:
    """Record signals, import :mod:`brach_ocp.cli` and run its ``main``; returns the exit code
    (130 if a signal arrived during the import)."""
    _received.clear()
    for signum in SIGNALS:
        signal.signal(signum, _record)
    from brach_ocp import cli

    if _received:
        name = signal.Signals(_received[0]).name
        sys.stderr.write(f"brach-ocp: interrupted ({name})\n")
        sys.stderr.flush()
        return INTERRUPTED
    return cli.main(argv)


def run() -> None:
    """``python -m brach_ocp``: exit with :func:`main`'s code."""
    sys.exit(main())

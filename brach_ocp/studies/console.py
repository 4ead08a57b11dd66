"""Where the user's messages go, and the solvers' own output that must not reach the user.

CasADi and Ipopt write to the C-level standard error (file descriptor 2): function-input dumps,
warnings, solver banners. Inside :func:`native_output_hidden`, descriptor 2 points to
``os.devnull`` (inherited by worker processes started inside it), while the messages of
brach-ocp go to :func:`stream`, the original standard error.
"""

from __future__ import annotations

import io
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

_console: list[TextIO] = []


def stream() -> TextIO:
    """The stream for brach-ocp's own messages (``sys.stderr`` unless redirected)."""
    return _console[-1] if _console else sys.stderr


def _is_descriptor_2(text: TextIO) -> bool:
    try:
        return text.fileno() == 2
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return False


@contextmanager
def native_output_hidden(verbose: bool = False, until_exit: bool = False) -> Iterator[TextIO]:
    """Send descriptor 2 to ``os.devnull`` inside the block (unless ``verbose``).

    Yields the stream for brach-ocp's messages: a copy of the original standard error if
    ``sys.stderr`` writes to descriptor 2, else ``sys.stderr`` itself (e.g. under pytest's
    ``capsys``). With ``until_exit`` descriptor 2 is not restored after the block, so that
    what runs at interpreter exit (Dask's clean-up after an interrupt) cannot print either.
    """
    if verbose:
        yield sys.stderr
        return
    sys.stderr.flush()
    saved = os.dup(2)
    console = sys.stderr
    if _is_descriptor_2(sys.stderr):
        console = os.fdopen(os.dup(saved), "w", encoding="utf-8", errors="replace", buffering=1)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 2)
    os.close(null)
    _console.append(console)
    try:
        yield console
    finally:
        _console.pop()
        console.flush()
        sys.stderr.flush()
        if not until_exit:
            os.dup2(saved, 2)
            os.close(saved)
            if console is not sys.stderr:
                console.close()

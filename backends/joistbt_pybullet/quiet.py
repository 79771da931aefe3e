"""Silence the C-level banner PyBullet prints on import and connect ("pybullet build time",
"argv[0]="), which would otherwise mix into the CLI's output."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator


def _flush_c_stdout() -> None:
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _quiet_fd(fd: int) -> Iterator[None]:
    try:
        saved = os.dup(fd)
    except OSError:
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
            try:
                yield
            finally:
                _flush_c_stdout()  # C's buffers go to /dev/null, not to the terminal later
                os.dup2(saved, fd)
    finally:
        os.close(saved)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Send file descriptors 1 and 2 to /dev/null for the block (Python's own streams are
    flushed first); a no-op where descriptors cannot be duplicated."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    with _quiet_fd(1), _quiet_fd(2):
        yield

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
def quiet_stdout() -> Iterator[None]:
    """Redirect file descriptor 1 to /dev/null for the block (no-op if that is impossible)."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            try:
                yield
            finally:
                _flush_c_stdout()  # C's stdout buffer goes to /dev/null, not to the terminal later
                os.dup2(saved, 1)
    finally:
        os.close(saved)

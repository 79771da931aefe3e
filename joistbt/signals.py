"""SIGINT, SIGTERM and SIGHUP as one orderly stop: the first raises ``Interrupted`` (a
KeyboardInterrupt, so every Ctrl-C path stops the robot the same way for all three),
later ones never raise and only ask the shutdown under way to hurry.

What systemd, docker and a supervisor send (SIGTERM), a closed terminal (SIGHUP) and
Ctrl-C (SIGINT) all end a run with the robot held or seated, torque off on hardware, and
the result written; the exit code is 128 + the signal's number (130, 143, 129). While
the result and records are written (``deferred()``), a first signal waits until they
are complete. A signal ignored when the process started (``nohup``, a background job's
SIGINT) stays ignored.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from types import FrameType

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A stop signal: ``signum`` is which, ``exit_code`` is 128 + it."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal_name(signum))
        self.signum = signum
        # what was finished before it was raised, if any (a runtime.session.RunResult;
        # runtime.session.interrupted_run reads it typed)
        self.run: object | None = None

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def signal_name(signum: int) -> str:
    """'SIGTERM' for 15."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def signum_of(exc: BaseException) -> int:
    """The signal behind a KeyboardInterrupt (a plain one is Ctrl-C: SIGINT)."""
    return getattr(exc, "signum", signal.SIGINT)


def describe(signum: int) -> str:
    """How a reason names the signal: 'Ctrl-C' for SIGINT, else its name."""
    return "Ctrl-C" if signum == signal.SIGINT else signal_name(signum)


@dataclass
class _State:
    installed: bool = False
    raised: bool = False  # the one Interrupted of this command has been raised
    deferring: int = 0  # depth of deferred() blocks
    received: list[int] = field(default_factory=list)
    pending: int | None = None  # a first signal that came while deferring


_state = _State()


def received() -> list[int]:
    """Every stop signal received since the handlers were installed, in order."""
    return list(_state.received)


def count() -> int:
    """How many stop signals came so far (a shutdown compares it to hurry on a second)."""
    return len(_state.received)


def _handler(signum: int, frame: FrameType | None) -> None:
    del frame
    _state.received.append(signum)
    if _state.raised:
        sys.stderr.write(f"{signal_name(signum)} again: still stopping safely; the result is "
                         "written before exit\n")
        sys.stderr.flush()
        return
    if _state.deferring:
        if _state.pending is None:
            _state.pending = signum
            sys.stderr.write(f"{signal_name(signum)}: finishing writing the result first\n")
            sys.stderr.flush()
        return
    _state.raised = True
    sys.stderr.write(f"{signal_name(signum)}: stopping safely; the result is written before "
                     "exit\n")
    sys.stderr.flush()
    raise Interrupted(signum)


@contextlib.contextmanager
def handled(process: bool = False) -> Iterator[None]:
    """Install the handlers for the block (main thread only; a no-op elsewhere or nested).

    ``process``: the block is the whole process's command; once a stop signal came, further
    ones are ignored after the block too (the process is exiting; a KeyboardInterrupt in its
    teardown would only print a traceback), instead of the previous handlers coming back."""
    if _state.installed or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for signum in STOP_SIGNALS:
        old = signal.getsignal(signum)
        if old is signal.SIG_IGN:
            continue
        previous[signum] = old
        signal.signal(signum, _handler)
    _state.installed = True
    _state.raised = False
    _state.received.clear()
    _state.pending = None
    try:
        yield
    finally:
        stopping = process and bool(_state.received)
        for signum, old in previous.items():
            signal.signal(signum, signal.SIG_IGN if stopping else old)
        _state.installed = False
        _state.deferring = 0


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Within the block a first stop signal waits; at its end it is raised as Interrupted.

    Used while a finished run's result and records are written, so none is cut short.
    """
    _state.deferring += 1
    try:
        yield
    finally:
        _state.deferring -= 1
    if not _state.deferring and _state.pending is not None and not _state.raised:
        signum, _state.pending = _state.pending, None
        _state.raised = True
        raise Interrupted(signum)

"""The hostile-input harness: run ``joistbt.cli.main`` in-process on one bad input and check
how it is refused: the exit code, one line that names the file or the argument, no
traceback, nothing written, and within 10 s.

The 10 s is a bound on a hang, not a speed goal: an alarm interrupts a case still running
at 10 s (a FIFO opened for reading, /dev/zero read to the end), so a hang fails that one
case instead of stalling the suite."""

from __future__ import annotations

import contextlib
import io
import os
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

from joistbt.cli import main

ROOT = Path(__file__).resolve().parents[2]
LIMIT_S = 10.0

# A mission that needs no include: it declares the two detector parameters `run` reads.
MISSION = """\
name: hostile_walk
parameters:
  crop_forward: {type: number, default: 1.0, minimum: 0.3, maximum: 4.0, doc: "crop (m)"}
  min_line_height: {type: number, default: 0.05, minimum: 0.0, maximum: 0.4, doc: "lines (m)"}
tree:
  sequence:
    memory: false
    children:
      - UpdatePerception
      - WalkStraight: {distance_m: 3.0}
"""


class Hung(Exception):
    """A case was still running at ``LIMIT_S``."""


@dataclass
class Outcome:
    code: int
    out: str
    err: str
    seconds: float
    created: list[str]


def listing(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


@contextlib.contextmanager
def hang_guard(seconds: float = LIMIT_S) -> Iterator[None]:
    """Raise ``Hung`` in the case if it is still running after ``seconds`` (SIGALRM; only
    where a signal can reach the code, the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def alarm(signum: int, frame: FrameType | None) -> None:
        raise Hung(f"still running after {seconds:g} s")

    before = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, before)


def run_cli(argv: Sequence[str], folder: Path) -> Outcome:
    """``joistbt ARGV`` in ``folder`` (the working directory): code, output, what it made."""
    before = listing(folder)
    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    t0 = time.perf_counter()
    os.chdir(folder)
    try:
        with hang_guard(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(argv))
            except SystemExit as exc:  # argparse's own refusals
                code = exc.code if isinstance(exc.code, int) else 2
    finally:
        os.chdir(cwd)
    seconds = time.perf_counter() - t0
    return Outcome(code, out.getvalue(), err.getvalue(), seconds,
                   sorted(listing(folder) - before))


def assert_refused(o: Outcome, code: int, *names: str, stream: str = "err") -> str:
    """Refused with ``code``: one line naming each of ``names`` on ``stream`` ("err", or
    "out" for ``validate``, which prints its findings) and nothing on the other, no
    traceback, nothing written in the folder, in time. Returns the line."""
    shown, other = (o.err, o.out) if stream == "err" else (o.out, o.err)
    lines = shown.strip().splitlines()
    assert o.code == code, (o.code, o.err, o.out)
    assert len(lines) == 1, shown
    assert "Traceback" not in o.err + o.out, o.err
    if stream != "err":
        assert not other.strip(), other
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert not o.created, o.created
    assert o.seconds < LIMIT_S, o.seconds
    return lines[0]

"""Progress of a sweep on stderr: a redrawn bar on a terminal, plain lines in logs and CI.

A bar that redraws with carriage returns is unreadable in a CI log, so when
stderr is not a TTY the same progress is printed as a few whole lines instead.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    m, s = divmod(round(seconds), 60)
    return f"{m}:{s:02d}"


class Progress:
    """Counts ``done`` of ``total`` work items under ``label``; use as a context manager.

    ``tty`` forces the bar (True) or the plain lines (False); None asks the stream.
    Plain mode prints a line at each tenth of the work and at the end.
    """

    def __init__(self, label: str, total: int, stream: TextIO | None = None,
                 tty: bool | None = None, width: int = 24) -> None:
        self.label = label
        self.total = max(0, int(total))
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty() if tty is None else tty
        self.width = width
        self.done = 0
        self.failed = 0
        self._start = time.monotonic()
        self._next_line = 0.1
        self._closed = False
        if self.tty:
            self._draw()
        else:
            self._line(f"{self.label}: {self.total} to do")

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def advance(self, n: int = 1, failed: bool = False) -> None:
        """Count ``n`` more items done (``failed`` marks them as failed runs)."""
        self.done = min(self.total, self.done + n) if self.total else self.done + n
        if failed:
            self.failed += n
        if self.tty:
            self._draw()
        elif self.total and self.done / self.total >= self._next_line and self.done < self.total:
            self._line(self._status())
            while self._next_line <= self.done / self.total:
                self._next_line += 0.1

    def close(self) -> None:
        """Finish: the bar ends its line; plain mode prints the final count and time."""
        if self._closed:
            return
        self._closed = True
        if self.tty:
            self._draw()
            self.stream.write("\n")
            self.stream.flush()
        else:
            self._line(f"{self._status()} done")

    def _elapsed(self) -> float:
        return time.monotonic() - self._start

    def _status(self) -> str:
        elapsed = self._elapsed()
        text = f"{self.label}: {self.done}/{self.total} in {_clock(elapsed)}"
        if self.failed:
            text += f", {self.failed} failed"
        return text

    def _draw(self) -> None:
        frac = self.done / self.total if self.total else 1.0
        filled = round(frac * self.width)
        bar = "#" * filled + "-" * (self.width - filled)
        elapsed = self._elapsed()
        eta = ""
        if 0 < self.done < self.total:
            eta = f" eta {_clock(elapsed * (self.total - self.done) / self.done)}"
        fail = f" {self.failed} failed" if self.failed else ""
        self.stream.write(f"\r{self.label} [{bar}] {self.done}/{self.total} "
                          f"{_clock(elapsed)}{eta}{fail}\x1b[K")
        self.stream.flush()

    def _line(self, text: str) -> None:
        self.stream.write(text + "\n")
        self.stream.flush()

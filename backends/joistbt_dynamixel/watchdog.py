"""A watchdog thread: when the tree stops ticking, stop all motion within ``timeout`` s.

The control loop calls ``kick()`` on every tick; ``arm()`` when it starts a move and
``disarm()`` when the robot is still by design. If an armed watchdog is not kicked
for ``timeout`` seconds (a hang, a crash in a leaf, a blocked thread), it calls
``on_trip(silence)`` from its own thread; that returns True when it had to stop
motion (the watchdog then stays tripped) and False when nothing was moving.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class Watchdog:
    def __init__(self, timeout: float, on_trip: Callable[[float], bool],
                 poll: float = 0.02, clock: Callable[[], float] = time.monotonic) -> None:
        self.timeout = timeout
        self.clock = clock  # silence is measured on the backend's clock
        self.poll = poll
        self.on_trip = on_trip
        self._last = self.clock()
        self._armed = False
        self.tripped = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if self._thread is None:
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name="joistbt-watchdog",
                                            daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        self._thread = None

    def kick(self) -> None:
        self._last = self.clock()

    def arm(self) -> None:
        self._last = self.clock()
        self._armed = True

    def disarm(self) -> None:
        self._armed = False

    @property
    def armed(self) -> bool:
        return self._armed

    def _run(self) -> None:
        while not self._stop.wait(self.poll):
            silent = self.clock() - self._last
            if self._armed and not self.tripped and silent > self.timeout:
                self._armed = False
                self.tripped = self.on_trip(silent)

"""The backend's clock: wall time on the robot, physics time in a lock-stepped co-simulation.

Everything in the Dynamixel backend that keeps time (the tick rate, the I/O budget, the
settle and torque-ramp waits, the watchdog, reading stamps) asks its clock. ``WallClock``
is ``time.monotonic`` and ``time.sleep``. A co-simulation's clock (``cosim.LockstepClock``)
is the physics' own time: sleeping steps the physics, and the time the bus would take on
the wire (``spend``) steps it too, so a run does not depend on how loaded the machine is.
"""

from __future__ import annotations

import time
from typing import Protocol, runtime_checkable

USB_LATENCY_S = 0.001  # an FTDI adapter's latency timer at 1 ms: the wait before each reply
BITS_PER_BYTE = 10  # start bit, 8 data bits, stop bit


@runtime_checkable
class BackendClock(Protocol):
    """A monotonic clock in seconds that the backend also sleeps on."""

    def now(self) -> float:
        """Seconds from an arbitrary origin; never goes back."""

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass (nothing for 0 or less)."""

    def spend(self, seconds: float) -> None:
        """The bus was busy for ``seconds`` on the wire; a wall clock has already seen it."""


class WallClock:
    """The real robot's clock."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)

    def spend(self, seconds: float) -> None:
        pass


def wire_time(tx_bytes: int, rx_bytes: int, replies: int, baud: int,
              latency_s: float = USB_LATENCY_S) -> float:
    """Seconds a Protocol 1.0 exchange occupies: its bytes at ``baud`` plus the USB
    adapter's latency before each reply (Return Delay Time 0)."""
    return (tx_bytes + rx_bytes) * BITS_PER_BYTE / baud + replies * latency_s


__all__ = ["BackendClock", "WallClock", "wire_time"]

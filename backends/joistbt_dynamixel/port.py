"""Opening the serial port for the SDK: a clear error naming the port, a lock, the USB latency.

The lock is an ``flock`` on the device (as pyserial's ``exclusive`` takes), so a
second joistbt, or any program that locks the same way, is told the port is busy
instead of both writing packets onto one bus.

The SDK reads a status packet by polling a non-blocking port until the packet or its
timeout comes, a core's worth of CPU for every packet in flight. ``WaitingPortHandler``
sleeps in ``select`` until a byte arrives or the packet's timeout passes instead: the same
bytes in the same order, without the busy loop that takes the CPU perception needs.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import glob
import os
import select
from dataclasses import dataclass
from pathlib import Path

import serial
from dynamixel_sdk import PortHandler

from joistbt.errors import JoistbtError

USB_SERIAL_SYSFS = Path("/sys/bus/usb-serial/devices")


class PortError(JoistbtError):
    """The port cannot be used; the message names it and says what to do."""


def serial_ports() -> list[str]:
    """Serial adapters that look like a U2D2 / USB2Dynamixel on this machine."""
    found = sorted(glob.glob("/dev/ttyUSB*") + glob.glob("/dev/ttyACM*")
                   + glob.glob("/dev/serial/by-id/*"))
    return found


class WaitingPortHandler(PortHandler):
    """dynamixel_sdk's PortHandler whose reads wait for the first byte (up to the packet's
    timeout) instead of returning empty at once."""

    def readPort(self, length: int) -> bytes:  # the SDK's name
        data = self.ser.read(length)
        if data or length <= 0:
            return data
        wait_ms = self.packet_timeout - self.getTimeSinceStart()
        if wait_ms > 0:
            select.select([self.ser.fileno()], [], [], wait_ms / 1000.0)
            data = self.ser.read(length)
        return data


@dataclass
class OpenPort:
    """The SDK's port handler plus the lock that makes it ours."""

    name: str
    handler: PortHandler
    lock_fd: int

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.handler.closePort()
        if self.lock_fd >= 0:
            with contextlib.suppress(OSError):
                fcntl.flock(self.lock_fd, fcntl.LOCK_UN)
                os.close(self.lock_fd)
            self.lock_fd = -1


def open_port(name: str, baud: int) -> OpenPort:
    """Open ``name`` at ``baud`` through dynamixel_sdk's PortHandler, or raise PortError."""
    others = [p for p in serial_ports() if p != name]
    hint = f" (serial ports here: {', '.join(others)})" if others else " (no serial adapter found)"
    if not os.path.exists(name):
        raise PortError(f"port {name} does not exist{hint}; is the U2D2 plugged in?")
    try:
        lock_fd = os.open(name, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except PermissionError:
        raise PortError(f"port {name}: permission denied; add yourself to the 'dialout' "
                        "group (sudo usermod -aG dialout $USER) and log in again") from None
    except OSError as exc:
        if exc.errno == errno.EBUSY:
            raise PortError(f"port {name} is busy: another program has it open") from None
        raise PortError(f"port {name} cannot be opened: {exc.strerror}") from None
    try:
        fcntl.flock(lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(lock_fd)
        raise PortError(f"port {name} is busy: another program (another joistbt?) is using "
                        "it; stop that one first") from None
    handler = WaitingPortHandler(name)
    try:
        opened = handler.openPort() and handler.setBaudRate(baud)
    except (serial.SerialException, OSError) as exc:
        os.close(lock_fd)
        raise PortError(f"port {name} cannot be opened: {exc}") from None
    if not opened:
        os.close(lock_fd)
        raise PortError(f"port {name}: baud rate {baud} is not one the SDK can set "
                        "(AX-18A default: 1000000)")
    return OpenPort(name, handler, lock_fd)


def latency_timer_warning(name: str, sysfs: Path = USB_SERIAL_SYSFS) -> str | None:
    """A warning with the fix when the FTDI latency timer of ``name`` is not 1 ms, else None.

    The FTDI default of 16 ms makes every status packet wait up to 16 ms in the
    adapter; at 18 reads per tick that is the whole control budget.
    """
    device = Path(os.path.realpath(name)).name
    timer = sysfs / device / "latency_timer"
    if not timer.exists():
        return None
    try:
        ms = int(timer.read_text().strip())
    except (OSError, ValueError):
        return None
    if ms <= 1:
        return None
    return (f"USB latency timer of {device} is {ms} ms (should be 1 ms): every read waits "
            f"up to {ms} ms. Fix now: echo 1 | sudo tee {timer}; for good: a udev rule "
            f'ACTION=="add", SUBSYSTEM=="usb-serial", DRIVER=="ftdi_sio", '
            f'ATTR{{latency_timer}}="1" in /etc/udev/rules.d/99-dynamixel.rules')

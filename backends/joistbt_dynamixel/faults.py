"""What stops the robot, and what is said before it has to: the backend's fault record.

Every status packet's error byte comes here; the error bits in ``FAULT_BITS`` are faults
(a checksum error is a transmission problem: the bus retries it). A transaction that
failed after its retries, a port that failed (``BusLost``), a camera that went away and
the watchdog's trip are faults too. A fault stays until the backend is closed; the first
one disarms the watchdog (the stop that follows is the backend's ``halt``).
``HealthWatch`` says once per servo when the battery runs low or a servo runs hot.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from joistbt.backend import Fault
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import BusLost, Reply
from joistbt_dynamixel.servos import ServoMap, ServoReading

# Error bits that stop the robot (checksum is a transmission problem: it is retried).
FAULT_BITS = (ct.ERROR_INPUT_VOLTAGE | ct.ERROR_ANGLE_LIMIT | ct.ERROR_OVERHEATING
              | ct.ERROR_RANGE | ct.ERROR_OVERLOAD | ct.ERROR_INSTRUCTION)


class FaultLog:
    """The faults since the backend opened, oldest first; true when there is any.

    ``now`` is the backend clock; ``on_fault`` is called on a servo's fault, a lost bus
    and a lost camera (the backend disarms its watchdog there)."""

    def __init__(self, servos: ServoMap, now: Callable[[], float],
                 on_fault: Callable[[], None]) -> None:
        self.servos = servos
        self.now = now
        self.on_fault = on_fault
        self.faults: list[Fault] = []
        self.faulted_ids: set[int] = set()
        self.errors: dict[int, int] = {}  # last error byte per ID
        self._writing = ""  # what the start-up write under way sets, for its fault's detail

    def __bool__(self) -> bool:
        return bool(self.faults)

    def copy(self) -> list[Fault]:
        return list(self.faults)

    def kinds_of(self, sid: int) -> set[str]:
        """The kinds of fault servo ``sid`` raised."""
        return {f.kind for f in self.faults if f.servo_id == sid}

    def on_status(self, sid: int, error: int) -> None:
        """Every status packet's error byte comes here (from the bus)."""
        self.errors[sid] = error
        for bit, name in ct.ERROR_BITS:
            if error & bit & FAULT_BITS:
                self.add(sid, name)

    def checked(self, reply: Reply) -> Reply:
        """Turn a transaction that failed after its retries into a fault."""
        if not reply.ok:
            self.add(reply.servo_id, reply.failure or "timeout",
                     f"no valid status packet after {reply.attempts} tries")
        return reply

    @contextlib.contextmanager
    def writing(self, what: str) -> Iterator[None]:
        """Within the block a servo's fault says it came writing ``what`` (start-up writes)."""
        self._writing = what
        try:
            yield
        finally:
            self._writing = ""

    def add(self, sid: int, kind: str, detail: str = "") -> None:
        """A fault of servo ``sid`` (once per servo and kind)."""
        if any(f.servo_id == sid and f.kind == kind for f in self.faults):
            return
        joint = self.servos.joint_of(sid)
        if self._writing:  # a start-up write: say which
            detail = f"writing {self._writing}" + (f": {detail}" if detail else "")
        self.faults.append(Fault(self.now(), kind, sid, joint, detail))
        self.faulted_ids.add(sid)
        self.on_fault()

    def add_robot(self, kind: str, detail: str) -> None:
        """A fault of the robot as a whole (the watchdog's)."""
        self.faults.append(Fault(self.now(), kind, None, None, detail))

    def lose_bus(self, lost: BusLost) -> None:
        """The port failed: one ``bus_fault`` naming it and the servos last heard."""
        if not any(f.kind == "bus_fault" for f in self.faults):
            self.faults.append(Fault(self.now(), "bus_fault", None, None, lost.detail))
        self.on_fault()

    def lose_camera(self, why: str) -> None:
        """The camera went away: a ``camera_lost`` fault saying how it was noticed."""
        self.faults.append(Fault(self.now(), "camera_lost", None, None, why))
        self.on_fault()


class HealthWatch:
    """Says once per servo when the battery runs low or a servo runs hot, before the servo's
    own limits (and its alarm shutdown) stop the robot."""

    def __init__(self, servos: ServoMap, warn_voltage: float, warn_temperature_c: int,
                 note: Callable[[str], None]) -> None:
        self.servos = servos
        self.warn_voltage = warn_voltage  # V: a 3S LiPo near empty
        self.warn_temperature_c = warn_temperature_c
        self.note = note
        self._warned: set[tuple[str, int]] = set()

    def check(self, sid: int, r: ServoReading) -> None:
        joint = self.servos.joint_of(sid)
        if r.voltage_dv / 10.0 < self.warn_voltage and ("voltage", sid) not in self._warned:
            self._warned.add(("voltage", sid))
            self.note(f"servo {sid} ({joint}) reads {r.voltage_dv / 10.0:.1f} V, below "
                      f"{self.warn_voltage:.1f} V: charge the battery")
        if r.temperature_c >= self.warn_temperature_c and ("heat", sid) not in self._warned:
            self._warned.add(("heat", sid))
            self.note(f"servo {sid} ({joint}) is at {r.temperature_c} C (warning at "
                      f"{self.warn_temperature_c} C; it shuts down at its limit, 75 C by "
                      "default): let it cool")

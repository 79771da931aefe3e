"""One simulated AX-18A: its control table, its motion toward the goal, and injected faults.

The model follows the e-manual: Goal Position is approached at Moving Speed
(0 = the no-load maximum), only with torque on and a Torque Limit above 0;
overload and overheating raise their error bit and, when set in Alarm Shutdown,
drop Torque Limit to 0 so the horn stops where it is. Subclasses replace the
motion (``update``) and the load (``present_load``): ``joistbt_dynamixel.cosim``'s
servos are a physics simulation's joints.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from joistbt_dynamixel import control_table as ct

COUNTS_PER_DEG = 1023 / 300.0
SPEED_UNIT_RPM = 0.111
NO_LOAD_RPM = 97.0
FAULT_KINDS = ("silent", "overload", "overheating", "low_voltage", "corrupt", "late")
LATE_S = 0.045  # a "late" status packet comes after the SDK's 34 ms timeout


@dataclass
class InjectedFault:
    """A fault that becomes active ``after`` seconds past the bus's first sync write.

    ``count`` limits ``corrupt`` and ``late`` to that many status packets (0 = every one).
    """

    kind: str
    servo_id: int
    after: float = 0.0
    count: int = 1
    used: int = 0

    @classmethod
    def parse(cls, text: str) -> InjectedFault:
        """Read ``KIND:ID[@SECONDS][xCOUNT]``, e.g. ``overload:7@1.5`` or ``corrupt:5x2``."""
        m = _SPEC.match(text)
        if m is None or m["kind"] not in FAULT_KINDS:
            raise ValueError(f"fault '{text}': expected KIND:ID[@SECONDS][xCOUNT] with KIND one "
                             f"of {', '.join(FAULT_KINDS)}, e.g. overload:7@1.5")
        return cls(m["kind"], int(m["id"]), float(m["after"] or 0.0), int(m["count"] or 1))


_SPEC = re.compile(r"^(?P<kind>[a-z_]+):(?P<id>\d+)(?:@(?P<after>\d+(?:\.\d*)?))?"
                   r"(?:x(?P<count>\d+))?$")


@dataclass
class VirtualServo:
    """The firmware of one servo; times are the bus's clock in seconds."""

    servo_id: int
    position: float = 512.0  # counts, continuous
    voltage_dv: int = 120  # 12.0 V
    temperature_c: int = 32
    table: bytearray = field(default_factory=lambda: bytearray(ct.TABLE_SIZE))
    faults: list[InjectedFault] = field(default_factory=list)
    overloaded: bool = False
    last_update: float = 0.0
    speed_units: int = 0  # signed present speed
    registered: dict[int, bytes] | None = None
    settled_at: float = 0.0  # when the horn last came to rest (exact, between updates)

    def __post_init__(self) -> None:
        t = self.table
        self._put(ct.MODEL_NUMBER, ct.AX18A_MODEL_NUMBER)
        self._put(ct.FIRMWARE_VERSION, 24)
        self._put(ct.ID, self.servo_id)
        self._put(ct.BAUD_RATE, 1)  # 2000000 / (1 + 1) = 1 Mbps
        self._put(ct.RETURN_DELAY_TIME, 250)  # factory default: 500 us
        self._put(ct.CW_ANGLE_LIMIT, 0)
        self._put(ct.CCW_ANGLE_LIMIT, 1023)
        self._put(ct.TEMPERATURE_LIMIT, 75)
        self._put(ct.MIN_VOLTAGE_LIMIT, 60)
        self._put(ct.MAX_VOLTAGE_LIMIT, 140)
        self._put(ct.MAX_TORQUE, 1023)
        self._put(ct.STATUS_RETURN_LEVEL, 2)
        self._put(ct.ALARM_LED, 36)
        self._put(ct.ALARM_SHUTDOWN, ct.DEFAULT_ALARM_SHUTDOWN)
        self._put(ct.CW_COMPLIANCE_MARGIN, 1)
        self._put(ct.CCW_COMPLIANCE_MARGIN, 1)
        self._put(ct.CW_COMPLIANCE_SLOPE, 32)
        self._put(ct.CCW_COMPLIANCE_SLOPE, 32)
        self._put(ct.GOAL_POSITION, round(self.position))
        self._put(ct.TORQUE_LIMIT, 1023)  # copied from Max Torque at power-up
        self._put(ct.PUNCH, 32)
        del t

    def set_model(self, number: int) -> None:
        """Pretend to be another model (e.g. 12, an AX-12A) to exercise the model check."""
        self._put(ct.MODEL_NUMBER, number)

    # --- control table access ---
    def _put(self, reg: ct.Register, value: int) -> None:
        self.table[reg.address:reg.address + reg.size] = int(value).to_bytes(reg.size, "little")

    def get(self, reg: ct.Register) -> int:
        return int.from_bytes(self.table[reg.address:reg.address + reg.size], "little")

    def active(self, kind: str, now: float, motion_start: float | None) -> InjectedFault | None:
        """The injected fault of ``kind`` that is active at ``now``, if any."""
        for f in self.faults:
            if f.kind != kind:
                continue
            start = (motion_start if motion_start is not None else math.inf) + f.after
            if f.after == 0.0 or now >= start:
                if kind in ("corrupt", "late") and f.count and f.used >= f.count:
                    continue
                return f
        return None

    # --- physics ---
    def update(self, now: float, motion_start: float | None) -> None:
        """Move the horn toward the goal for the time since the last update."""
        dt = max(0.0, now - self.last_update)
        self.last_update = now
        self.apply_injected(now, motion_start)
        goal = self.get(ct.GOAL_POSITION)
        driving = self.driving
        if not driving or dt == 0.0:
            if not driving and self.speed_units:
                self.speed_units = 0
                self.settled_at = now
            return
        units = self.get(ct.MOVING_SPEED)
        rpm = NO_LOAD_RPM if units == 0 else min(NO_LOAD_RPM, units * SPEED_UNIT_RPM)
        rate = rpm * 6.0 * COUNTS_PER_DEG  # counts per second
        error = goal - self.position
        step = min(abs(error), rate * dt)
        if abs(error) > 1e-9 and step == abs(error):
            self.settled_at = now - dt + step / rate
        self.position += math.copysign(step, error)
        moving = abs(goal - self.position) > 1e-9
        self.speed_units = round(math.copysign(rpm / SPEED_UNIT_RPM, error)) if moving else 0

    def apply_injected(self, now: float, motion_start: float | None) -> None:
        """Raise the injected overload, overheating and low-voltage faults due at ``now``,
        and the alarm shutdown they call for."""
        if self.active("overload", now, motion_start) and not self.overloaded:
            self.overloaded = True
            self._alarm()
        if self.active("overheating", now, motion_start):
            self.temperature_c = 80
        if self.active("low_voltage", now, motion_start):
            self.voltage_dv = 55
        if self.temperature_c > self.get(ct.TEMPERATURE_LIMIT):
            self._alarm()

    @property
    def driving(self) -> bool:
        """Torque on with a Torque Limit above 0: the horn is pushed toward its goal."""
        return bool(self.get(ct.TORQUE_ENABLE)) and self.get(ct.TORQUE_LIMIT) > 0

    def _alarm(self) -> None:
        """Alarm shutdown: Torque Limit to 0 when the error is in Alarm Shutdown."""
        bits = self.error_bits()
        if bits & self.get(ct.ALARM_SHUTDOWN) and self.get(ct.TORQUE_LIMIT):
            self._put(ct.TORQUE_LIMIT, 0)
            self.speed_units = 0
            self.settled_at = self.last_update

    @property
    def moving(self) -> bool:
        return self.driving and abs(self.get(ct.GOAL_POSITION) - self.position) > 1e-9

    def error_bits(self) -> int:
        """Standing conditions reported in every status packet."""
        bits = 0
        if self.overloaded:
            bits |= ct.ERROR_OVERLOAD
        if self.temperature_c > self.get(ct.TEMPERATURE_LIMIT):
            bits |= ct.ERROR_OVERHEATING
        v = self.voltage_dv
        if v < self.get(ct.MIN_VOLTAGE_LIMIT) or v > self.get(ct.MAX_VOLTAGE_LIMIT):
            bits |= ct.ERROR_INPUT_VOLTAGE
        return bits

    def present_load(self) -> int:
        """Signed Present Load units: kinematic, so a share of the speed (full when overloaded)."""
        return 1023 if self.overloaded else min(1023, abs(self.speed_units) // 8)

    def _refresh_present(self) -> None:
        self._put(ct.PRESENT_POSITION, max(0, min(1023, round(self.position))))
        self._put(ct.PRESENT_SPEED, ct.encode_speed(self.speed_units))
        self._put(ct.PRESENT_LOAD, ct.encode_speed(self.present_load()))
        self._put(ct.PRESENT_VOLTAGE, self.voltage_dv)
        self._put(ct.PRESENT_TEMPERATURE, self.temperature_c)
        self._put(ct.REGISTERED, 1 if self.registered else 0)
        self._put(ct.MOVING, 1 if self.moving else 0)

    # --- instructions (each returns the error byte) ---
    def read(self, address: int, length: int) -> tuple[int, bytes]:
        if address + length > ct.TABLE_SIZE or length == 0:
            return self.error_bits() | ct.ERROR_RANGE, b""
        self._refresh_present()
        return self.error_bits(), bytes(self.table[address:address + length])

    def write(self, address: int, data: bytes) -> int:
        """WRITE DATA: apply ``data`` at ``address`` as the firmware would."""
        error = self.error_bits()
        if address + len(data) > ct.TABLE_SIZE or not data:
            return error | ct.ERROR_RANGE
        by_address = {r.address: r for r in ct.REGISTERS}
        i = 0
        while i < len(data):
            reg = by_address.get(address + i)
            if reg is None or not reg.writable:
                i += 1  # read-only or reserved byte: ignored, as the firmware does
                continue
            chunk = data[i:i + reg.size]
            if len(chunk) < reg.size:  # half a word: merge with the stored high byte
                chunk = chunk + bytes(self.table[reg.address + len(chunk):reg.address + reg.size])
            value = int.from_bytes(chunk, "little")
            error |= self._store(reg, value)
            i += reg.size
        return error

    def _store(self, reg: ct.Register, value: int) -> int:
        limit = {ct.GOAL_POSITION.address: 1023, ct.MOVING_SPEED.address: 1023,
                 ct.TORQUE_LIMIT.address: 1023, ct.MAX_TORQUE.address: 1023,
                 ct.TORQUE_ENABLE.address: 1, ct.LED.address: 1,
                 ct.CW_ANGLE_LIMIT.address: 1023, ct.CCW_ANGLE_LIMIT.address: 1023,
                 ct.PUNCH.address: 1023}
        if value > limit.get(reg.address, 255 if reg.size == 1 else 0xFFFF):
            return ct.ERROR_RANGE
        if reg is ct.GOAL_POSITION:
            low, high = self.get(ct.CW_ANGLE_LIMIT), self.get(ct.CCW_ANGLE_LIMIT)
            if not low <= value <= high:
                return ct.ERROR_ANGLE_LIMIT
        if reg is ct.TORQUE_ENABLE and value == 0:
            self.speed_units = 0
        if reg is ct.TORQUE_LIMIT and self.overloaded:
            return 0  # the alarm holds Torque Limit at 0 while the overload stands
        self._put(reg, value)
        return 0

    def reg_write(self, address: int, data: bytes) -> int:
        if address + len(data) > ct.TABLE_SIZE or not data:
            return self.error_bits() | ct.ERROR_RANGE
        self.registered = {address: bytes(data)}
        return self.error_bits()

    def action(self) -> int:
        """ACTION: apply the registered write; without one it is an instruction error."""
        if not self.registered:
            return self.error_bits() | ct.ERROR_INSTRUCTION
        (address, data), = self.registered.items()
        self.registered = None
        return self.write(address, data)

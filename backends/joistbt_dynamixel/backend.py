"""DynamixelBackend: the Backend protocol on 18 AX-18A servos over Protocol 1.0.

Per control tick (``advance``): one SYNC_WRITE of goal position + moving speed for
all 18 (address 30, 4 bytes), then present position/speed/load reads round-robin
within the tick's I/O budget and one slow health read (voltage, temperature).
Every status packet's error byte is checked; a fault stops all motion at once
and stays until the backend is closed. A watchdog stops motion when ticks stop.
A port that fails (``BusLost``) or a camera that goes away is a fault too: the
tick goes on without I/O to it, so the mission stops with the fault as its reason.
The camera (``camera="realsense"`` or any ``CameraSource``) gives depth frames and
its IMU's samples on the backend clock; the backend reckons no pose of its own. It plans
no move either: the runtime stands it up after ``open`` and sits it down after a stop
signal (``joistbt.runtime.shutdown``) through the ``ServoBackend`` calls it offers
(``settle``, ``read_all``, ``torque_off``, ...).
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import numpy as np

from joistbt.backend import BackendFault, Fault, GroundTruth, JointState, JointTargets
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import DEFAULT_ROBOT, RobotModel, load_robot
from joistbt.perception.camera import DepthFrame
from joistbt.sensors import ImuSample
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import BusLost, DynamixelBus, Reply
from joistbt_dynamixel.camera import CameraSource, camera_failure
from joistbt_dynamixel.clock import BackendClock, WallClock
from joistbt_dynamixel.port import latency_timer_warning
from joistbt_dynamixel.watchdog import Watchdog

# Error bits that stop the robot (checksum is a transmission problem: it is retried).
FAULT_BITS = (ct.ERROR_INPUT_VOLTAGE | ct.ERROR_ANGLE_LIMIT | ct.ERROR_OVERHEATING
              | ct.ERROR_RANGE | ct.ERROR_OVERLOAD | ct.ERROR_INSTRUCTION)
IGNORED_OPTIONS = ("world", "gui", "record", "seed")  # simulator options a runner may pass


@dataclass
class ServoReading:
    """The last values read from one servo (raw register values) and when."""

    counts: int
    speed: int = 0  # signed Present Speed units
    load: int = 0  # signed Present Load units (1023 = max torque)
    voltage_dv: int = 0
    temperature_c: int = 0
    stamp: float = -1.0
    health_stamp: float = -1.0


class DynamixelBackend:
    """The real robot. ``DynamixelBackend(port="/dev/ttyUSB0")`` then ``with backend: ...``
    (or ``joistbt.runtime.shutdown.opened(backend, robot)``, which also stands it up)."""

    name = "dynamixel"

    def __init__(self, port: str = "/dev/ttyUSB0", baud: int = ct.DEFAULT_BAUD,
                 robot: str | RobotModel = DEFAULT_ROBOT,
                 camera: str | CameraSource | None = None,
                 rate_hz: float = 25.0, retries: int = 2, watchdog_s: float = 0.35,
                 startup_speed: float = 0.6, io_budget: float = 0.6,
                 torque_ramp_s: float = 0.5,
                 warn_voltage: float = 10.5,
                 warn_temperature_c: int = 65,
                 warn: Callable[[str], None] | None = None,
                 clock: BackendClock | None = None, **options: Any) -> None:
        unknown = [k for k in options if k not in IGNORED_OPTIONS]
        if unknown:
            raise JoistbtError(f"dynamixel backend: unknown option(s) {', '.join(unknown)}")
        if (camera is not None and not isinstance(camera, CameraSource)
                and camera != "realsense"):
            raise JoistbtError(f"dynamixel backend: unknown camera '{camera}' (expected none, "
                               "'realsense' or an object with start/stop/latest/imu_samples)")
        self.robot = robot if isinstance(robot, RobotModel) else load_robot(robot)
        self.port = port
        self.rate_hz = rate_hz
        self.startup_speed = startup_speed
        self.io_budget = io_budget
        self.torque_ramp_s = torque_ramp_s  # s from Torque Limit 0 to full at start-up
        self.warn_voltage = warn_voltage  # V: a 3S LiPo near empty
        self.warn_temperature_c = warn_temperature_c
        self._warned: set[tuple[str, int]] = set()
        self.warn = warn or (lambda msg: print(f"warning: {msg}", file=sys.stderr))
        self.clock: BackendClock = clock or WallClock()
        self.bus = DynamixelBus(port, baud, retries=retries, on_status=self._on_status,
                                clock=self.clock)
        self.names = self.robot.joint_names
        self.channels = [self.robot.servos[n] for n in self.names]
        self.ids = [c.id for c in self.channels]
        self.spec = self.robot.servo
        self.camera_kind = camera if isinstance(camera, str) or camera is None else "source"
        self._camera_source = None if isinstance(camera, str) else camera
        self._camera: CameraSource | None = None
        self._faults: list[Fault] = []
        self._faulted_ids: set[int] = set()
        self.errors: dict[int, int] = {}  # last error byte per ID
        self._writing = ""  # what the start-up write under way sets, for its fault's detail
        self.readings: dict[int, ServoReading] = {}
        self.bulk_read = False
        self.warnings: list[str] = []
        self._goal_counts: dict[int, int] = {}
        self._goal_sent: dict[int, list[tuple[float, int, int]]] = {}  # when, goal, speed
        self._pending: JointTargets | None = None
        self._last_goal_q: np.ndarray | None = None
        self._cursor = 0
        self._health_cursor = 0
        self._t0 = self.clock.now()
        self._deadline: float | None = None
        self._opened = False
        self._torque = False
        self._halt_lock = threading.Lock()
        self._camera_lost = False
        self.watchdog = Watchdog(watchdog_s, self._watchdog_trip, clock=self.clock.now)
        self.halted_at: float | None = None

    # --- the protocol ---
    def now(self) -> float:
        return self.clock.now() - self._t0

    def open(self) -> None:
        """Start-up: camera, port, ping all, model check, return delay 0, compliance, torque
        ramp; then every servo holds where it is."""
        if self.camera_kind is not None and self._camera is None:
            camera = self._camera_source
            if camera is None:
                from joistbt_dynamixel.realsense import RealSenseCamera
                camera = RealSenseCamera(warn=self.warn)
            camera.start(self.now)  # a missing extra or camera stops here, before anything moves
            self._camera = camera
        try:
            self.bus.open()
        except BaseException:
            self.close()  # the camera, if it started
            raise
        try:
            self._startup()
        except KeyboardInterrupt:
            self._interrupted_startup()
            raise
        except BaseException:
            self.close()
            raise
        self._opened = True
        self.watchdog.start()

    def _interrupted_startup(self) -> None:
        """Ctrl-C during start-up: nothing carries the robot yet, so torque off and let go."""
        self.recover_link()
        if self._torque:
            self.torque_off()
        self.close()

    def close(self) -> None:
        """Stop all motion and release the port; the servos keep holding where they are."""
        self.watchdog.stop()
        if self._camera is not None:
            self._camera.stop()
            self._camera = None
        if self.bus.is_open:
            if self._opened and not self._faults:
                with contextlib.suppress(Exception):
                    self.hold()
            self._release_port()
        self._opened = False

    def __enter__(self) -> DynamixelBackend:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def advance(self, dt: float) -> None:
        """One control tick: send the pending goals, read states and health, keep the rate."""
        if dt <= 0:
            raise ValueError(f"advance: dt must be positive, found {dt}")
        if not self._opened:
            raise JoistbtError("dynamixel backend: not open (use it as a context manager)")
        start = self.clock.now()
        self.watchdog.kick()
        try:
            if not self._faults and self._pending is not None:
                self._send_goals(self._pending, dt)
                self._pending = None
            if not self._faults:
                self._read_round(start + self.io_budget * dt)
        except BusLost as lost:
            self._lose_bus(lost)
        self._check_camera()
        if self._faults:
            self._halt()
        # keep the tick rate: sleep to the deadline, catching up without bursts when late
        deadline = (self._deadline or start) + dt
        if deadline < start:
            deadline = start + dt
        self._deadline = deadline
        self.clock.sleep(deadline - self.clock.now())
        self.watchdog.kick()

    def command(self, targets: JointTargets) -> None:
        """Check the 18 goals against the joint limits and counts range; sent on ``advance``."""
        q = np.asarray(targets.positions, dtype=float)
        if q.shape != (18,) or not np.all(np.isfinite(q)):
            raise JoistbtError(f"joint targets: expected 18 finite angles, found shape {q.shape}")
        for i, name in enumerate(self.names):
            lo, hi = self.robot.limits[name.rsplit("_", 1)[1]]
            counts = self.channels[i].to_counts(q[i], self.spec)
            if not (lo - 1e-9 <= q[i] <= hi + 1e-9) or not 0 <= counts <= self.spec.counts - 1:
                raise JoistbtError(
                    f"joint targets: {name} = {math.degrees(q[i]):.1f} deg is outside its "
                    f"limits [{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg or the "
                    "servo's range; command refused")
        self._pending = JointTargets(q, targets.velocities)
        if not self._faults:
            self.watchdog.arm()

    def joint_state(self) -> JointState:
        pos = np.zeros(18)
        vel = np.zeros(18)
        eff = np.zeros(18)
        stamp = -1.0
        for i, ch in enumerate(self.channels):
            r = self.readings.get(ch.id)
            if r is None:
                continue
            pos[i] = ch.from_counts(r.counts, self.spec)
            rpm = r.speed * self.spec.speed_unit_rpm
            vel[i] = ch.direction * rpm * 2.0 * math.pi / 60.0
            eff[i] = ch.direction * r.load / 1023.0 * self.spec.stall_torque_nm
            stamp = max(stamp, r.stamp)
        return JointState(stamp, pos, vel, eff)

    def depth_frame(self) -> DepthFrame | None:
        if self._camera is None or self._camera_lost:
            return None
        try:
            return self._camera.latest()
        except Exception as exc:  # a camera that went away mid-run is a fault, not a crash
            self._lose_camera(f"reading a depth frame: {type(exc).__name__}: {exc}")
            return None

    def imu_samples(self) -> list[ImuSample]:
        """The camera IMU's samples since the previous call, oldest first, on this clock."""
        if self._camera is None or self._camera_lost:
            return []
        try:
            return self._camera.imu_samples()
        except Exception as exc:
            self._lose_camera(f"reading IMU samples: {type(exc).__name__}: {exc}")
            return []

    def faults(self) -> list[Fault]:
        return list(self._faults)

    def hold(self) -> None:
        """Stop all motion now: every servo's goal becomes where it is."""
        self.watchdog.disarm()
        self._pending = None
        self._write_hold()

    def ground_truth(self) -> GroundTruth | None:
        return None

    # --- ServoBackend: what the runtime's stand-up and stop need besides ---
    def settle(self, timeout: float = 2.0, tolerance: int = 3) -> bool:
        """Tick without new goals until every servo is still (Present Speed 0) within
        ``tolerance`` counts of its goal (a loaded AX stops a few counts short)."""
        dt = 1.0 / self.rate_hz
        end = self.clock.now() + timeout
        while self.clock.now() < end:
            self.advance(dt)
            if self._faults:
                raise BackendFault(self.faults())
            still = all(self.readings[i].speed == 0 for i in self.ids)
            if still and not self.unreached(tolerance):
                self.watchdog.disarm()
                return True
        self.watchdog.disarm()
        return False

    def unreached(self, tolerance: int = 3) -> list[Fault]:
        """A ``not_reached`` fault for every servo more than ``tolerance`` counts off its goal."""
        out = []
        for ch in self.channels:
            r = self.readings.get(ch.id)
            goal = self._goal_counts.get(ch.id)
            if r is not None and goal is not None and abs(r.counts - goal) > tolerance:
                out.append(Fault(self.now(), "not_reached", ch.id, ch.joint,
                                 f"at {r.counts} counts, goal {goal}"))
        return out

    def read_all(self) -> None:
        """Read the state of every servo that has no fault, now."""
        for sid in self.ids:
            if sid not in self._faulted_ids:
                self._read_state(sid)

    def torque_off(self) -> None:
        """Torque off on every servo (a sitting robot rests on its body)."""
        with contextlib.suppress(Exception):
            self.bus.sync_write(ct.TORQUE_ENABLE.address, 1, {i: b"\x00" for i in self.ids})
        self._torque = False
        self.watchdog.disarm()

    def recover_link(self) -> None:
        """A Ctrl-C inside an SDK transaction leaves its port flagged in use (every later
        packet would be refused as COMM_PORT_BUSY) and maybe half a reply in the buffer."""
        with contextlib.suppress(Exception):
            self.bus.handler.is_using = False
            self.bus.handler.clearPort()

    def link_lost(self) -> bool:
        """True once the port failed (``BusLost``): nothing more reaches the servos."""
        return self.bus.lost is not None

    def _lose_bus(self, lost: BusLost) -> None:
        """The port failed: a ``bus_fault`` naming it and the servos last heard. Nothing
        more goes to the bus (the servos keep their last goal: it is where each was sent)."""
        if not any(f.kind == "bus_fault" for f in self._faults):
            self._faults.append(Fault(self.now(), "bus_fault", None, None, lost.detail))
        self._pending = None
        self.watchdog.disarm()

    def _check_camera(self) -> None:
        """A camera source that says it is gone (unplugged) is a ``camera_lost`` fault."""
        if self._camera is not None and not self._camera_lost:
            why = camera_failure(self._camera)
            if why:
                self._lose_camera(why)

    def _lose_camera(self, why: str) -> None:
        self._camera_lost = True
        self._faults.append(Fault(self.now(), "camera_lost", None, None, why))
        self.watchdog.disarm()

    # --- start-up ---
    def _startup(self) -> None:
        port_warning = latency_timer_warning(self.port)
        if port_warning:
            self._note(port_warning)
        missing: list[Fault] = []
        for ch in self.channels:
            reply = self.bus.ping(ch.id)
            if not reply.ok:
                missing.append(Fault(self.now(), "missing", ch.id, ch.joint,
                                     f"no answer to ping: {reply.failure}"))
            elif reply.word() != ct.AX18A_MODEL_NUMBER:
                missing.append(Fault(self.now(), "wrong_model", ch.id, ch.joint,
                                     f"model number {reply.word()}, expected "
                                     f"{ct.AX18A_MODEL_NUMBER} ({self.spec.model})"))
        if missing:
            raise BackendFault(missing)
        if self._faults:
            raise BackendFault(self.faults())
        self.bulk_read = self.bus.probe_bulk_read(self.ids, *ct.STATE_BLOCK)
        if not self.bulk_read:
            self.bus.drain()
        for sid in self.ids:
            delay = self._checked(self.bus.read(sid, ct.RETURN_DELAY_TIME.address, 1))
            if delay.data and delay.data[0] != 0:  # EEPROM: write only when it differs
                self._startup_write(sid, ct.RETURN_DELAY_TIME.address, b"\x00",
                                    "Return Delay Time 0 (address 5)")
        self._write_compliance()
        for sid in self.ids:
            self._read_state(sid)
            self._read_health(sid)
        self._raise_faults()
        self._ramp_torque(self.torque_ramp_s)

    def _write_compliance(self) -> None:
        """Compliance margin and slope (CW and CCW alike) and punch from the robot file on
        every servo, so the servo's P-controller is the one the simulator models
        (``ServoModel.compliance_torque``). RAM registers: the firmware resets them to the
        factory values at power-up, so they are written at every start-up."""
        s = self.spec
        margin, slope, punch = s.compliance_margin, s.compliance_slope, s.punch
        block = bytes([margin, margin, slope, slope])  # addresses 26-29, one write
        for sid in self.ids:
            self._startup_write(sid, ct.CW_COMPLIANCE_MARGIN.address, block,
                                f"compliance margin {margin}, slope {slope} (addresses 26-29)")
            self._startup_write(sid, ct.PUNCH.address, punch.to_bytes(2, "little"),
                                f"punch {punch} (address 48)")

    def _startup_write(self, sid: int, address: int, data: bytes, what: str) -> Reply:
        """One checked WRITE: no valid status packet, or an error bit in it (a value out
        of the servo's range, say), is a fault of that servo saying what was written."""
        self._writing = what
        try:
            return self._checked(self.bus.write(sid, address, data))
        finally:
            self._writing = ""

    def _ramp_torque(self, seconds: float = 0.5, steps: int = 10) -> None:
        """Goal = present, Torque Limit 0, torque on, then Torque Limit up to 1023."""
        slow = self.spec.speed_to_units(0.2)
        goals = {}
        for sid in self.ids:
            counts = self.readings[sid].counts
            self._goal_counts[sid] = counts
            goals[sid] = counts.to_bytes(2, "little") + slow.to_bytes(2, "little")
        self.bus.sync_write(ct.TORQUE_LIMIT.address, 2, {i: b"\x00\x00" for i in self.ids})
        self.bus.sync_write(*ct.GOAL_BLOCK, goals)
        for sid in self.ids:
            self._remember_goal(sid, self.now(), self._goal_counts[sid], slow)
        self.bus.sync_write(ct.TORQUE_ENABLE.address, 1, {i: b"\x01" for i in self.ids})
        self._torque = True
        for k in range(1, steps + 1):
            limit = round(1023 * k / steps)
            self.bus.sync_write(ct.TORQUE_LIMIT.address, 2,
                                {i: limit.to_bytes(2, "little") for i in self.ids})
            self.clock.sleep(seconds / steps)
        for sid in self.ids:
            self._read_state(sid)
        self._raise_faults()

    # --- I/O ---
    def _send_goals(self, targets: JointTargets, dt: float) -> None:
        q = targets.positions
        if targets.velocities is not None:
            speeds = np.abs(np.asarray(targets.velocities, dtype=float))
        elif self._last_goal_q is not None:
            speeds = np.abs(q - self._last_goal_q) / dt
        else:
            speeds = np.full(18, self.startup_speed)
        speeds = np.maximum(speeds, 0.05)  # never 0: Moving Speed 0 means "no limit"
        payload = {}
        for i, ch in enumerate(self.channels):
            counts = ch.to_counts(q[i], self.spec)
            units = self.spec.speed_to_units(speeds[i])
            self._goal_counts[ch.id] = counts
            payload[ch.id] = counts.to_bytes(2, "little") + units.to_bytes(2, "little")
        sent = self.now()
        self.bus.sync_write(*ct.GOAL_BLOCK, payload)
        for sid, b in payload.items():
            self._remember_goal(sid, sent, int.from_bytes(b[:2], "little"),
                                int.from_bytes(b[2:], "little"))
        self._last_goal_q = q.copy()

    def _read_round(self, until: float) -> None:
        """States round-robin until the I/O budget is spent (at least one), then one health."""
        for _ in range(len(self.ids)):
            sid = self.ids[self._cursor]
            self._cursor = (self._cursor + 1) % len(self.ids)
            if sid not in self._faulted_ids:
                self._read_state(sid)
                self.watchdog.kick()  # the loop is alive, however slow the bus
            if self._faults or self.clock.now() > until:
                break
        if not self._faults:
            sid = self.ids[self._health_cursor]
            self._health_cursor = (self._health_cursor + 1) % len(self.ids)
            if sid not in self._faulted_ids:
                self._read_health(sid)

    def _read_state(self, sid: int) -> None:
        asked = self.now()
        reply = self._checked(self.bus.read(sid, *ct.STATE_BLOCK))
        if reply.ok:
            r = self.readings.setdefault(sid, ServoReading(reply.word()))
            r.counts = reply.word(0)
            r.speed = ct.decode_speed(reply.word(2))
            r.load = ct.decode_speed(reply.word(4))
            r.stamp = 0.5 * (asked + self.now())  # the servo sampled between ask and answer

    def _read_health(self, sid: int) -> None:
        reply = self._checked(self.bus.read(sid, *ct.HEALTH_BLOCK))
        if reply.ok and sid in self.readings:
            r = self.readings[sid]
            r.voltage_dv, r.temperature_c = reply.data[0], reply.data[1]
            r.health_stamp = self.now()
            self._health_warnings(sid, r)

    def _health_warnings(self, sid: int, r: ServoReading) -> None:
        """Say once per servo when the battery runs low or a servo runs hot, before the
        servo's own limits (and its alarm shutdown) stop the robot."""
        joint = self._joint_of(sid)
        if r.voltage_dv / 10.0 < self.warn_voltage and ("voltage", sid) not in self._warned:
            self._warned.add(("voltage", sid))
            self._note(f"servo {sid} ({joint}) reads {r.voltage_dv / 10.0:.1f} V, below "
                       f"{self.warn_voltage:.1f} V: charge the battery")
        if r.temperature_c >= self.warn_temperature_c and ("heat", sid) not in self._warned:
            self._warned.add(("heat", sid))
            self._note(f"servo {sid} ({joint}) is at {r.temperature_c} C (warning at "
                       f"{self.warn_temperature_c} C; it shuts down at its limit, 75 C by "
                       "default): let it cool")

    def _note(self, message: str) -> None:
        self.warnings.append(message)
        self.warn(message)

    def _checked(self, reply: Reply) -> Reply:
        """Turn a transaction that failed after its retries into a fault."""
        if not reply.ok:
            self._add_fault(reply.servo_id, reply.failure or "timeout",
                            f"no valid status packet after {reply.attempts} tries")
        return reply

    def _on_status(self, sid: int, error: int) -> None:
        """Every status packet's error byte comes here (from the bus)."""
        self.errors[sid] = error
        for bit, name in ct.ERROR_BITS:
            if error & bit & FAULT_BITS:
                self._add_fault(sid, name)

    def _add_fault(self, sid: int, kind: str, detail: str = "") -> None:
        if any(f.servo_id == sid and f.kind == kind for f in self._faults):
            return
        joint = self._joint_of(sid)
        if self._writing:  # a start-up write: say which
            detail = f"writing {self._writing}" + (f": {detail}" if detail else "")
        self._faults.append(Fault(self.now(), kind, sid, joint, detail))
        self._faulted_ids.add(sid)
        self.watchdog.disarm()

    def _joint_of(self, sid: int) -> str | None:
        try:
            return self.robot.channel_by_id(sid).joint
        except KeyError:
            return None

    def _raise_faults(self) -> None:
        if self._faults:
            self._halt()
            raise BackendFault(self.faults())

    def _halt(self) -> None:
        """On a fault: hold every servo that answers, torque off on the faulted ones."""
        with self._halt_lock:
            if self.halted_at is not None:
                return
            self.halted_at = self.now()
            self._pending = None
            self.watchdog.disarm()
            try:
                self._write_hold()
                for sid in sorted(self._faulted_ids):
                    kinds = {f.kind for f in self._faults if f.servo_id == sid}
                    if kinds & {"overload", "overheating"}:  # nothing keeps pushing
                        self.bus.write_byte(sid, ct.TORQUE_ENABLE.address, 0)
            except BusLost as lost:
                self._lose_bus(lost)

    def _write_hold(self) -> None:
        """One SYNC_WRITE: goal = where each servo is now (``_estimate``)."""
        if not self._torque or not self.bus.is_open or self.bus.lost is not None:
            return
        now = self.now()
        slow = self.spec.speed_to_units(0.3)
        payload = {}
        for sid in self.ids:
            if sid in self._faulted_ids or sid not in self.readings:
                continue
            counts = round(self._estimate(sid, now))
            # the estimate's small error is taken up at the move's own speed, not crept to
            sends = self._goal_sent.get(sid)
            units = max(slow, sends[-1][2]) if sends else slow
            self._goal_counts[sid] = counts
            payload[sid] = counts.to_bytes(2, "little") + units.to_bytes(2, "little")
        if payload:
            sent = self.now()
            self.bus.sync_write(*ct.GOAL_BLOCK, payload)
            for sid, b in payload.items():
                self._remember_goal(sid, sent, int.from_bytes(b[:2], "little"),
                                    int.from_bytes(b[2:], "little"))

    def _estimate(self, sid: int, now: float) -> float:
        """Where servo ``sid`` is at ``now``: its last read carried on through the goals sent
        since, each approached at its Moving Speed, as the firmware does (a read a tick old
        must not pull the servo back to where it was)."""
        r = self.readings[sid]
        sends = self._goal_sent.get(sid, [])
        active = None
        for ts, goal, units in sends:
            if ts <= r.stamp:
                active = (goal, units)
        pos, t = float(r.counts), r.stamp
        for ts, goal, units in sends:
            if ts > r.stamp:
                pos = self._approach(pos, active, ts - t)
                active, t = (goal, units), ts
        return self._approach(pos, active, now - t)

    def _approach(self, pos: float, active: tuple[int, int] | None, dt: float) -> float:
        if active is None or dt <= 0:
            return pos
        goal, units = active
        rpm = self.spec.no_load_speed_rpm if units == 0 else units * self.spec.speed_unit_rpm
        step = min(abs(goal - pos), rpm * 6.0 / math.degrees(self.spec.rad_per_count) * dt)
        return pos + math.copysign(step, goal - pos)

    def _remember_goal(self, sid: int, sent: float, goal: int, units: int) -> None:
        sends = self._goal_sent.setdefault(sid, [])
        sends.append((sent, goal, units))
        del sends[:-8]  # enough to cover the oldest read of a round-robin cycle

    def _watchdog_trip(self, silent: float) -> bool:
        """From the watchdog thread: the tree stopped ticking. If any servo is still on its
        way to a goal, hold everything and raise a ``watchdog`` fault; else nothing moves."""
        if self.bus.lost is not None:
            return False
        with self.bus.lock:
            now = self.now()
            moving = [sid for sid in self.ids if sid in self.readings
                      and abs(self._estimate(sid, now) - self._goal_counts.get(sid, 0)) > 1.0]
            if not moving or self._faults:
                return False
            self._add_fault_robot("watchdog", f"no control tick for {silent:.2f} s")
            self._halt()
            return True

    def _add_fault_robot(self, kind: str, detail: str) -> None:
        self._faults.append(Fault(self.now(), kind, None, None, detail))

    def _release_port(self) -> None:
        with contextlib.suppress(Exception):
            self.bus.close()

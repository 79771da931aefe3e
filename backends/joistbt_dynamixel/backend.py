"""DynamixelBackend: the Backend protocol on 18 AX-18A servos over Protocol 1.0.

This module is the protocol's face; the work is in the modules it composes:

- ``servos``: which servo drives which joint, counts to angles and back, the last reads;
- ``startup``: ping all, model check, return delay 0, compliance, the torque ramp;
- ``servo_io``: each tick's goal SYNC_WRITE, round-robin state reads, health reads, holds,
  and the halt on a fault; ``goals`` reckons where a servo is between reads;
- ``faults``: status error bits, failed transactions, a lost bus or camera, health warnings;
- ``watchdog``: stops motion when the ticks stop.

A fault stops all motion at once and stays until the backend is closed. A port that
fails (``BusLost``) or a camera that goes away is a fault too: the tick goes on without
I/O to it, so the mission stops with the fault as its reason. The camera
(``camera="realsense"`` or any ``CameraSource``) gives depth frames and its IMU's
samples on the backend clock; the backend reckons no pose of its own. It plans no move
either: the runtime stands it up after ``open`` and sits it down after a stop signal
(``joistbt.runtime.shutdown``) through the ``ServoBackend`` calls it offers (``settle``,
``read_all``, ``torque_off``, ...).
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from types import TracebackType
from typing import Any

from joistbt.backend import BackendFault, Fault, GroundTruth, JointState, JointTargets
from joistbt.errors import JoistbtError
from joistbt.perception.camera import DepthFrame
from joistbt.sensors import ImuSample
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import BusLost, DynamixelBus
from joistbt_dynamixel.camera import CameraSource, camera_failure
from joistbt_dynamixel.clock import BackendClock, WallClock
from joistbt_dynamixel.faults import FAULT_BITS, FaultLog, HealthWatch
from joistbt_dynamixel.servo_io import ServoIO
from joistbt_dynamixel.servos import DEFAULT_ROBOT, RobotModel, ServoMap, ServoReading
from joistbt_dynamixel.startup import start_up
from joistbt_dynamixel.watchdog import Watchdog

__all__ = ["FAULT_BITS", "IGNORED_OPTIONS", "DynamixelBackend", "ServoReading"]

IGNORED_OPTIONS = ("world", "gui", "record", "seed")  # simulator options a runner may pass


class DynamixelBackend:
    """The real robot. ``DynamixelBackend(port="/dev/ttyUSB0")`` then ``with backend: ...``
    (or ``joistbt.runtime.shutdown.opened(backend, robot)``, which also stands it up)."""

    name = "dynamixel"

    def __init__(self, port: str = "/dev/ttyUSB0", baud: int = ct.DEFAULT_BAUD,
                 robot: str | RobotModel = DEFAULT_ROBOT,
                 camera: str | CameraSource | None = None,
                 rate_hz: float = 25.0, retries: int = 2, watchdog_s: float = 0.35,
                 startup_speed: float = 0.6, io_budget: float = 0.6,
                 torque_ramp_s: float = 0.5, warn_voltage: float = 10.5,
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
        self.servos = ServoMap(robot)
        self.robot = self.servos.robot
        self.port = port
        self.rate_hz = rate_hz
        self.io_budget = io_budget  # share of a tick the state reads may take
        self.torque_ramp_s = torque_ramp_s  # s from Torque Limit 0 to full at start-up
        self.warnings: list[str] = []
        self.warn = warn or (lambda msg: print(f"warning: {msg}", file=sys.stderr))
        self.clock: BackendClock = clock or WallClock()
        self._fault_log = FaultLog(self.servos, self.now, on_fault=self._disarm)
        self.bus = DynamixelBus(port, baud, retries=retries,
                                on_status=self._fault_log.on_status, clock=self.clock)
        self.camera_kind = camera if isinstance(camera, str) or camera is None else "source"
        self._camera_source = None if isinstance(camera, str) else camera
        self._camera: CameraSource | None = None
        self._camera_lost = False
        self.bulk_read = False
        self._t0 = self.clock.now()
        self._deadline: float | None = None
        self._opened = False
        self.watchdog = Watchdog(watchdog_s, self._watchdog_trip, clock=self.clock.now)
        health = HealthWatch(self.servos, warn_voltage, warn_temperature_c, self._note)
        self.io = ServoIO(self.bus, self.servos, self._fault_log, health, self.clock, self.now,
                          self.watchdog, startup_speed)

    # --- what tests and tools read ---
    @property
    def readings(self) -> dict[int, ServoReading]:
        """The last raw values read from each servo, by ID."""
        return self.io.readings

    @property
    def errors(self) -> dict[int, int]:
        """The last status error byte of each servo, by ID."""
        return self._fault_log.errors

    @property
    def halted_at(self) -> float | None:
        """When a fault's halt went out (backend clock, s), None before any."""
        return self.io.halted_at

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
            self.bulk_read = start_up(self.io, self.port, self._note, self.torque_ramp_s)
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
        if self.io.torque_on:
            self.torque_off()
        self.close()

    def close(self) -> None:
        """Stop all motion and release the port; the servos keep holding where they are."""
        self.watchdog.stop()
        if self._camera is not None:
            self._camera.stop()
            self._camera = None
        if self.bus.is_open:
            if self._opened and not self._fault_log:
                with contextlib.suppress(Exception):
                    self.hold()
            with contextlib.suppress(Exception):
                self.bus.close()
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
        io, faults = self.io, self._fault_log
        start = self.clock.now()
        self.watchdog.kick()
        try:
            if not faults and io.pending is not None:
                io.send_goals(io.pending, dt)
                io.pending = None
            if not faults:
                io.read_round(start + self.io_budget * dt)
        except BusLost as lost:
            io.lose_bus(lost)
        self._check_camera()
        if faults:
            io.halt()
        # keep the tick rate: sleep to the deadline, catching up without bursts when late
        deadline = (self._deadline or start) + dt
        if deadline < start:
            deadline = start + dt
        self._deadline = deadline
        self.clock.sleep(deadline - self.clock.now())
        self.watchdog.kick()

    def command(self, targets: JointTargets) -> None:
        """Check the 18 goals against the joint limits and counts range; sent on ``advance``."""
        q = self.servos.checked_goals(targets)
        self.io.pending = JointTargets(q, targets.velocities)
        if not self._fault_log:
            self.watchdog.arm()

    def joint_state(self) -> JointState:
        return self.servos.joint_state(self.io.readings)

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
        return self._fault_log.copy()

    def hold(self) -> None:
        """Stop all motion now: every servo's goal becomes where it is."""
        self.watchdog.disarm()
        self.io.pending = None
        self.io.write_hold()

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
            if self._fault_log:
                raise BackendFault(self.faults())
            still = all(self.io.readings[i].speed == 0 for i in self.servos.ids)
            if still and not self.unreached(tolerance):
                self.watchdog.disarm()
                return True
        self.watchdog.disarm()
        return False

    def unreached(self, tolerance: int = 3) -> list[Fault]:
        """A ``not_reached`` fault for every servo more than ``tolerance`` counts off its goal."""
        out = []
        goals = self.io.goals.goal_counts
        for ch in self.servos.channels:
            r = self.io.readings.get(ch.id)
            goal = goals.get(ch.id)
            if r is not None and goal is not None and abs(r.counts - goal) > tolerance:
                out.append(Fault(self.now(), "not_reached", ch.id, ch.joint,
                                 f"at {r.counts} counts, goal {goal}"))
        return out

    def read_all(self) -> None:
        """Read the state of every servo that has no fault, now."""
        for sid in self.servos.ids:
            if sid not in self._fault_log.faulted_ids:
                self.io.read_state(sid)

    def torque_off(self) -> None:
        """Torque off on every servo (a sitting robot rests on its body)."""
        self.io.torque_off()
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

    # --- the watchdog, the camera, warnings ---
    def _disarm(self) -> None:
        self.watchdog.disarm()

    def _watchdog_trip(self, silent: float) -> bool:
        """From the watchdog thread: the tree stopped ticking. If any servo is still on its
        way to a goal, hold everything and raise a ``watchdog`` fault; else nothing moves."""
        if self.bus.lost is not None:
            return False
        with self.bus.lock:
            if not self.io.moving(self.now()) or self._fault_log:
                return False
            self._fault_log.add_robot("watchdog", f"no control tick for {silent:.2f} s")
            self.io.halt()
            return True

    def _check_camera(self) -> None:
        """A camera source that says it is gone (unplugged) is a ``camera_lost`` fault."""
        if self._camera is not None and not self._camera_lost:
            why = camera_failure(self._camera)
            if why:
                self._lose_camera(why)

    def _lose_camera(self, why: str) -> None:
        self._camera_lost = True
        self._fault_log.lose_camera(why)

    def _note(self, message: str) -> None:
        self.warnings.append(message)
        self.warn(message)

"""Co-simulation: the real robot's code path end to end, with a physics simulation as the robot.

A world process runs ``joistbt_pybullet.PyBulletBackend`` in real time (through its
public Backend methods only) and serves a virtual Protocol 1.0 bus on a pty whose 18
AX-18A servos are the physics' joints: Goal Position and Moving Speed writes become the
joints' targets; torque off, Torque Limit 0 or an alarm shutdown holds a joint where it
is; Present Position, Speed and Load are read from the physics, Present Voltage and
Temperature from a battery and a winding-heat model driven by the joint torques; a
physics overload raises the servo's overload error bit. ``DynamixelBackend`` opens that
pty through the real dynamixel_sdk, and the simulated L515's depth frames and IMU
samples reach it through ``CoSimCamera``, restamped onto its clock, as the RealSense's do.

``cosim_backend(world=..., seed=...)`` gives such a backend; ``with backend:`` starts the
world and the bus, closing it stops both. Torque Limits between 1 and 1022 and compliance
registers other than the robot file's reach no joint: the physics' servo model is the
robot file's (the values the backend writes); a different write is logged
(``compliance_differs``).
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import math
import os
import socket
import subprocess
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import IO, Any

import numpy as np

from joistbt.backend import Fault, GroundTruth, JointTargets
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import DEFAULT_ROBOT, RobotModel, load_robot
from joistbt.perception.camera import CameraIntrinsics, DepthFrame
from joistbt.sensors import ImuSample
from joistbt.servo import ServoModel
from joistbt.world import World, load_world
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.backend import DynamixelBackend
from joistbt_dynamixel.camera import Clock
from joistbt_dynamixel.virtual_bus import VirtualBus
from joistbt_dynamixel.virtual_servo import InjectedFault, VirtualServo

STEP_S = 0.005  # s of physics per advance: the PyBullet backend's 200 Hz step
MAX_LAG_S = 0.25  # a world this far behind wall time gives the lost time up, not races
IMU_BATCH_S = 0.02  # IMU samples go to the backend's process this often
SPEED_WINDOW_S = 0.1  # the firmware's speed measurement: counts moved over this window
SPEED_DEADBAND_COUNTS = 2  # fewer counts over the window read as still (encoder jitter)
START_TIMEOUT_S = 60.0
LOCKSTEP_WIRE_TIMEOUT_S = 2.0  # s of wall time the SDK waits for a reply in lock step
BARRIER_TIMEOUT_S = 5.0  # s the lock-stepped world waits for the bus to take the bytes sent
REQUEST_TIMEOUT_S = 5.0
IMU_BUFFER = 4000
_DRIVE_FIRST = ct.TORQUE_ENABLE.address  # the registers that decide a joint's target
_DRIVE_END = ct.TORQUE_LIMIT.address + ct.TORQUE_LIMIT.size
BUS_PRIORITY = 10  # SCHED_FIFO priority of the world process's bus thread, where allowed


@dataclass(frozen=True)
class HeatModel:
    """Winding heat of one AX-18A and the 3S LiPo behind the bus, from joint torques.

    Current is torque over the motor's torque constant (stall torque at stall current);
    the winding heats by I^2 R through a thermal resistance to the air with a time
    constant of minutes; the battery sags by its internal resistance.
    """

    stall_current_a: float = 2.2
    winding_ohm: float = 5.45  # 12 V / 2.2 A
    thermal_k_per_w: float = 15.0
    time_constant_s: float = 300.0
    ambient_c: float = 30.0
    battery_v: float = 12.0
    battery_ohm: float = 0.05
    idle_current_a: float = 0.05  # per servo, the MCU and LED


@dataclass(frozen=True)
class PhysicsState:
    """The physics' joints at one step: ``mono`` is time.monotonic() of that step."""

    mono: float
    stamp: float
    positions: np.ndarray  # rad, as the servos' encoders give them
    speeds: np.ndarray  # rad/s over SPEED_WINDOW_S, 0 inside the deadband
    efforts: np.ndarray  # N m
    faults: tuple[Fault, ...]


@dataclass
class CoSimServo(VirtualServo):
    """An AX-18A whose horn is a physics joint: its firmware (control table, error bits,
    alarm shutdown, injected faults) is VirtualServo's, its motion the physics'."""

    load_units: int = 0  # signed Present Load, from the joint torque
    hold_counts: int | None = None  # where the joint is held while not driven
    heat_c: float = 30.0  # winding temperature, continuous

    def update(self, now: float, motion_start: float | None) -> None:
        """The physics moved the horn (``PhysicsBus.refresh``); only injected faults and
        the overheating alarm are due."""
        self.last_update = now
        if self.faults:
            self.apply_injected(now, motion_start)
        elif self.temperature_c > self.table[ct.TEMPERATURE_LIMIT.address]:
            self._alarm()

    def observe(self, counts: int, speed_units: int, load_units: int, now: float) -> None:
        """Present Position, Speed and Load as the physics gives them at ``now``."""
        if self.speed_units and not speed_units:
            self.settled_at = now
        self.position = float(counts)
        self.speed_units = speed_units
        self.load_units = load_units

    def present_load(self) -> int:
        return self.load_units

    @property
    def moving(self) -> bool:
        return self.speed_units != 0


class PhysicsBus:
    """The bus model joining the virtual servos to the physics world (world process side)."""

    def __init__(self, robot: RobotModel, world: PhysicsWorld, heat: HeatModel | None = None,
                 event: Callable[..., None] | None = None) -> None:
        self.robot = robot
        self.world = world
        self.heat = heat or HeatModel()
        self.model = ServoModel(robot)
        self.spec = robot.servo
        self.channels = [robot.servos[n] for n in robot.joint_names]
        self.event = event or (lambda _ev, **_kw: None)
        counts = self.model.to_counts(world.state.positions)
        self.servos: dict[int, CoSimServo] = {}
        for ch, c in zip(self.channels, counts, strict=True):
            servo = CoSimServo(ch.id, position=float(c), temperature_c=round(self.heat.ambient_c),
                               heat_c=self.heat.ambient_c)
            servo.voltage_dv = round(self.heat.battery_v * 10)
            self.servos[ch.id] = servo
        self._refreshed: PhysicsState | None = None
        self._seen_faults = 0
        self._posted: tuple[tuple[int, int], ...] | None = None
        self._regs: tuple[bytes, ...] = ()
        self._checked_compliance: set[int] = set()
        kt = self.spec.stall_torque_nm / self.heat.stall_current_a
        self._per_nm = 1.0 / kt  # A per N m

    def refresh(self, now: float) -> None:
        state = self.world.state
        last = self._refreshed
        if state is last:
            return
        self._refreshed = state
        counts = self.model.to_counts(state.positions)
        direction = self.model.direction
        speed = np.rint(direction * state.speeds * 60.0 / (2.0 * math.pi)
                        / self.spec.speed_unit_rpm).astype(int)
        load = np.rint(direction * state.efforts / self.spec.stall_torque_nm * 1023.0)
        load = np.clip(load, -1023, 1023).astype(int)
        for i, ch in enumerate(self.channels):
            self.servos[ch.id].observe(int(counts[i]), int(np.clip(speed[i], -1023, 1023)),
                                       int(load[i]), now)
        self._heat(state, 0.0 if last is None else state.mono - last.mono)
        for f in state.faults[self._seen_faults:]:
            servo = self.servos.get(f.servo_id) if f.servo_id is not None else None
            if f.kind == "overload" and servo is not None and not servo.overloaded:
                servo.overloaded = True  # the error bit; alarm shutdown drops its Torque Limit
                servo._alarm()
                self.event("physics_fault", id=f.servo_id, kind=f.kind, detail=f.detail)
        self._seen_faults = len(state.faults)

    def _heat(self, state: PhysicsState, dt: float) -> None:
        h = self.heat
        current = np.abs(state.efforts) * self._per_nm
        amps = float(current.sum()) + h.idle_current_a * len(self.channels)
        volts = max(0.0, h.battery_v - h.battery_ohm * amps)
        alpha = 1.0 - math.exp(-dt / h.time_constant_s) if dt > 0 else 0.0
        for i, ch in enumerate(self.channels):
            servo = self.servos[ch.id]
            steady = h.ambient_c + current[i] ** 2 * h.winding_ohm * h.thermal_k_per_w
            servo.heat_c += (steady - servo.heat_c) * alpha
            servo.temperature_c = round(servo.heat_c)
            servo.voltage_dv = round(volts * 10)

    def applied(self, now: float) -> None:
        """Post the joints' targets when a packet changed a goal, a speed or the torque."""
        # torque enable (24) to torque limit (34-35): unchanged bytes post nothing new
        regs = tuple(bytes(self.servos[ch.id].table[_DRIVE_FIRST:_DRIVE_END])
                     for ch in self.channels)
        if regs == self._regs and self._posted is not None:
            return
        self._regs = regs
        goals: list[tuple[int, int]] = []
        for ch in self.channels:
            servo = self.servos[ch.id]
            if servo.driving:
                servo.hold_counts = None
                if ch.id not in self._checked_compliance:
                    self._checked_compliance.add(ch.id)
                    self._check_compliance(ch.id, servo)
                goals.append((servo.get(ct.GOAL_POSITION), servo.get(ct.MOVING_SPEED)))
            else:
                if servo.hold_counts is None:
                    servo.hold_counts = round(servo.position)
                goals.append((servo.hold_counts, 0))
        key = tuple(goals)
        if key == self._posted:
            return
        self._posted = key
        q = np.array([ch.from_counts(g, self.spec) for ch, (g, _) in zip(self.channels, goals,
                                                                           strict=True)])
        q = np.clip(q, self.model.lower, self.model.upper)
        units = np.array([u for _, u in goals], dtype=float)
        speeds = np.where(units == 0, self.spec.max_speed,
                          units * self.spec.speed_unit_rpm * 2.0 * math.pi / 60.0)
        self.world.post(JointTargets(q, np.minimum(speeds, self.spec.max_speed)))

    def _check_compliance(self, sid: int, servo: CoSimServo) -> None:
        s = self.spec
        want = (s.compliance_margin, s.compliance_margin, s.compliance_slope, s.compliance_slope,
                s.punch)
        got = (servo.get(ct.CW_COMPLIANCE_MARGIN), servo.get(ct.CCW_COMPLIANCE_MARGIN),
               servo.get(ct.CW_COMPLIANCE_SLOPE), servo.get(ct.CCW_COMPLIANCE_SLOPE),
               servo.get(ct.PUNCH))
        if got != want:
            self.event("compliance_differs", id=sid, written=list(got), physics=list(want))


class PhysicsWorld:
    """The physics and what the bus and the backend's process see of it: the joints' state
    after each step, targets posted by the bus, sensors sent on with ``send``."""

    def __init__(self, physics: Any, send: Callable[[tuple], None], rad_per_count: float,
                 step_s: float = STEP_S, origin: float = 0.0) -> None:
        self.physics = physics
        self.rad_per_count = rad_per_count
        self.send = send
        self.step_s = step_s
        self._imu = getattr(physics, "imu_samples", None)  # the honest-sensing protocol's
        self._pending: JointTargets | None = None
        self._window: deque[tuple[float, np.ndarray]] = deque()
        self._origin = origin  # time.monotonic() at physics time 0 (real time); 0 in lock step
        self._last_frame: DepthFrame | None = physics.depth_frame()
        self._imu_rows: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._imu_sent = 0.0
        self.max_lag = 0.0
        self.lost_s = 0.0  # wall time given up when the world fell behind
        self.error: str | None = None
        self.state = self._snapshot()

    def start(self) -> None:
        """Begin stepping (a lock-stepped world steps only when asked)."""

    def stop(self) -> None:
        """Stop stepping; safe to call twice."""

    def post(self, targets: JointTargets) -> None:
        """New joint targets, applied before the next physics step (from the bus thread)."""
        self._pending = targets

    def mono(self, stamp: float) -> float:
        """Physics time ``stamp`` on the clock the backend's process restamps from."""
        return self._origin + stamp

    def _step(self) -> None:
        targets, self._pending = self._pending, None
        if targets is not None:
            try:
                self.physics.command(targets)
            except JoistbtError as exc:
                self.send(("event", "command_refused", {"detail": str(exc)}))
        self.physics.advance(self.step_s)
        self.state = self._snapshot()

    def _snapshot(self) -> PhysicsState:
        js = self.physics.joint_state()
        now = self.physics.now()
        window = self._window
        window.append((now, js.positions))
        while len(window) > 1 and window[1][0] <= now - SPEED_WINDOW_S:
            window.popleft()
        t0, q0 = window[0]
        speeds = np.zeros(18)
        if now > t0:
            moved = js.positions - q0
            still = np.abs(moved) < SPEED_DEADBAND_COUNTS * self.rad_per_count
            speeds = np.where(still, 0.0, moved / (now - t0))
        return PhysicsState(self.mono(now), now, js.positions, speeds, js.efforts,
                            tuple(self.physics.faults()))

    def _forward_sensors(self, flush: bool = False) -> None:
        frame = self.physics.depth_frame()
        if frame is not None and frame is not self._last_frame:
            self._last_frame = frame
            self.send(("depth", self.mono(frame.stamp), frame.depth, frame.intrinsics))
        if self._imu is not None:
            self._imu_rows.extend((self.mono(s.stamp), np.asarray(s.accel), np.asarray(s.gyro))
                                  for s in self._imu())
        now = time.monotonic()
        if self._imu_rows and (flush or now - self._imu_sent >= IMU_BATCH_S):
            self._imu_sent = now
            rows, self._imu_rows = self._imu_rows, []
            self.send(("imu", rows))

    def ground_truth(self) -> GroundTruth | None:
        truth = getattr(self.physics, "ground_truth", None)
        return truth() if truth is not None else None


class RealTimeWorld(PhysicsWorld):
    """The physics stepped in real time in a background thread (a live co-simulation)."""

    def __init__(self, physics: Any, send: Callable[[tuple], None], rad_per_count: float,
                 step_s: float = STEP_S) -> None:
        super().__init__(physics, send, rad_per_count, step_s,
                         origin=time.monotonic() - physics.now())
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        self._origin = time.monotonic() - self.physics.now()
        self._thread = threading.Thread(target=self._run, name="cosim-physics", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                # a step is taken once its end is due, so no state comes from the future
                ahead = self.mono(self.physics.now() + self.step_s) - time.monotonic()
                if ahead > 0:
                    self._stop.wait(ahead)
                elif -ahead > MAX_LAG_S:
                    self.lost_s += -ahead
                    self._origin += -ahead
                self.max_lag = max(self.max_lag, -ahead)
                self._step()
                self._forward_sensors()
        except Exception:
            self.error = traceback.format_exc()
            self.send(("error", f"co-sim physics stopped: {self.error}"))


class LockstepWorld(PhysicsWorld):
    """The physics stepped only when the backend's clock says so (``advance_to``): the
    backend's process waits, so a run is the same however loaded the machine is."""

    bus: VirtualBus | None = None  # set once the bus exists: its bytes are the barrier

    def advance_to(self, target: float, sent_bytes: int) -> float:
        """Step the physics up to ``target`` s, once the bus has acted on the first
        ``sent_bytes`` bytes the backend wrote (so goals written before land first)."""
        bus = self.bus
        if bus is not None and not bus.wait_handled(sent_bytes, BARRIER_TIMEOUT_S):
            raise JoistbtError(f"co-simulation: the bus did not take the backend's bytes "
                               f"within {BARRIER_TIMEOUT_S:.0f} s")
        while self.physics.now() + self.step_s <= target + 1e-9:
            self._step()
            self._forward_sensors()
        self._forward_sensors(flush=True)
        return self.physics.now()


# --- the world process ----------------------------------------------------------------

def serve(conn: Connection) -> int:
    """The world process: build the physics and the bus from the config sent first, then
    serve until told to stop or the backend's process is gone."""
    send_lock = threading.Lock()

    def send(message: tuple) -> None:
        with send_lock, contextlib.suppress(OSError, ValueError):
            conn.send(message)

    try:
        config = conn.recv()
    except EOFError:
        return 1
    log: IO[str] | None = None
    bus: VirtualBus | None = None
    world: RealTimeWorld | LockstepWorld | None = None
    physics: Any = None
    try:
        with contextlib.suppress(OSError):
            os.setpriority(os.PRIO_PROCESS, 0, config.get("nice", -10))
        sys.setswitchinterval(0.0005)  # the bus thread answers within its SDK's 34 ms
        from joistbt_pybullet import PyBulletBackend

        robot: RobotModel = config["robot"]
        physics = PyBulletBackend(world=config["world"], robot=robot, seed=config["seed"],
                                  camera=config["camera"], realtime=False,
                                  **config.get("physics", {}))
        physics.open()
        lockstep = config.get("lockstep", True)
        if lockstep:
            world = LockstepWorld(physics, send, robot.servo.rad_per_count)
        else:
            world = RealTimeWorld(physics, send, robot.servo.rad_per_count)
        log = open(config["log"], "w") if config.get("log") else None  # noqa: SIM115
        faults = [InjectedFault.parse(f) for f in config.get("faults", ())]
        model = PhysicsBus(robot, world, event=lambda ev, **kw: bus._event(ev, **kw)
                           if bus is not None else None)
        bus = VirtualBus(baud=config["baud"], faults=faults, log=log, servos=model.servos,
                         model=model, clock=physics.now if lockstep else None)
        if isinstance(world, LockstepWorld):
            world.bus = bus
        port = bus.open()
        serving = threading.Thread(target=_serve_bus, args=(bus,), name="cosim-bus",
                                   daemon=True)
        serving.start()
        bus._thread = serving  # stopped and joined by bus.stop()
        world.start()
        send(("ready", port, physics.now()))
    except Exception as exc:
        send(("error", f"co-sim world cannot start: {type(exc).__name__}: {exc}"))
        _shutdown(bus, world, physics, log)
        return 1
    try:
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                break
            kind = message[0]
            if kind == "stop":
                break
            if kind == "request":
                _, req_id, what, arg = message
                try:
                    answer = _answer(what, world, physics, arg)
                except Exception as exc:  # said to the backend, which stops the robot
                    answer = RequestFailed(f"{type(exc).__name__}: {exc}")
                send(("reply", req_id, answer))
    finally:
        _shutdown(bus, world, physics, log)
    return 0


def _serve_bus(bus: VirtualBus) -> None:
    """Serve the bus at a real-time priority where allowed: a servo's MCU answers within
    microseconds whatever else runs, and the SDK gives up after 34 ms."""
    with contextlib.suppress(OSError, AttributeError):
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(BUS_PRIORITY))
    bus.serve()


@dataclass(frozen=True)
class RequestFailed:
    """The world process's answer when a request raised: what went wrong."""

    detail: str


def _answer(what: str, world: PhysicsWorld, physics: Any, arg: Any = None) -> Any:
    if what == "advance" and isinstance(world, LockstepWorld):
        target, sent_bytes = arg
        return world.advance_to(float(target), int(sent_bytes))
    if what == "ground_truth":
        return world.ground_truth()
    if what == "joints":
        return world.state
    if what == "timing":
        return {"max_lag_s": world.max_lag, "lost_s": world.lost_s,
                "physics_s": physics.now(), "lockstep": isinstance(world, LockstepWorld)}
    return None


def _shutdown(bus: VirtualBus | None, world: PhysicsWorld | None, physics: Any,
              log: IO[str] | None) -> None:
    if bus is not None:
        bus.stop()
    if world is not None:
        world.stop()
    if physics is not None:
        with contextlib.suppress(Exception):
            physics.close()
    if log is not None:
        log.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m joistbt_dynamixel.cosim",
                                     description="the co-simulation's world process (started "
                                                 "by CoSimWorld, not by hand)")
    parser.add_argument("--fd", type=int, required=True, help="socket to the backend's process")
    args = parser.parse_args(argv)
    return serve(Connection(args.fd))


# --- the backend's process --------------------------------------------------------------

class CoSimCamera:
    """The simulated L515 as a ``CameraSource``: depth frames and IMU samples from the world
    process, restamped from the world's clock onto the backend's."""

    def __init__(self) -> None:
        self.clock: Clock | None = None
        # now on the clock the world stamps with: time.monotonic() in real time, the
        # lock-stepped physics' time otherwise
        self.world_now: Clock = time.monotonic
        self._latest: DepthFrame | None = None
        self._imu: deque[ImuSample] = deque(maxlen=IMU_BUFFER)
        self._lock = threading.Lock()
        self.frames = 0
        self.lost: str | None = None  # set when the world process delivering frames ended

    def failure(self) -> str | None:
        """Why no more frames will come (the world process ended), or None."""
        return self.lost

    def start(self, clock: Clock) -> None:
        self.clock = clock

    def stop(self) -> None:
        self.clock = None

    def latest(self) -> DepthFrame | None:
        return self._latest

    def imu_samples(self) -> list[ImuSample]:
        with self._lock:
            out = list(self._imu)
            self._imu.clear()
        return out

    def _restamp(self, mono: float) -> float | None:
        clock = self.clock
        return None if clock is None else clock() - (self.world_now() - mono)

    def deliver_depth(self, mono: float, depth: np.ndarray, intrinsics: CameraIntrinsics
                      ) -> None:
        stamp = self._restamp(mono)
        if stamp is not None:
            self._latest = DepthFrame(stamp, depth, intrinsics)
            self.frames += 1

    def deliver_imu(self, rows: Sequence[tuple[float, np.ndarray, np.ndarray]]) -> None:
        clock = self.clock
        if clock is None:
            return
        offset = clock() - self.world_now()
        with self._lock:
            self._imu.extend(ImuSample(mono + offset, accel, gyro) for mono, accel, gyro in rows)


@dataclass
class CoSimWorld:
    """The world process seen from the backend's: start it, ask it things, stop it."""

    world: World
    robot: RobotModel
    seed: int = 0
    camera: bool | None = None
    faults: Sequence[str] = ()
    log: Path | None = None
    baud: int = ct.DEFAULT_BAUD
    physics: Mapping[str, Any] = field(default_factory=dict)
    lockstep: bool = True
    sensors: CoSimCamera = field(default_factory=CoSimCamera)
    port: str = ""
    physics_start: float = 0.0  # the physics' time when the world became ready
    events: list[tuple[str, dict]] = field(default_factory=list)
    error: str = ""

    def __post_init__(self) -> None:
        self._process: subprocess.Popen | None = None
        self._conn: Connection | None = None
        self._reader: threading.Thread | None = None
        self._ready = threading.Event()
        self._replies: dict[int, Any] = {}
        self._reply_cv = threading.Condition()
        self._next_id = 0
        self._send_lock = threading.Lock()
        self._stopping = False

    @property
    def running(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def start(self, timeout: float = START_TIMEOUT_S) -> str:
        """Start the world process; returns the bus's pty once physics and bus are up."""
        for f in self.faults:
            InjectedFault.parse(f)  # a bad spec is said here, not in the world process
        self._stopping = False
        self.sensors.lost = None
        ours, theirs = socket.socketpair()
        roots = {str(Path(__file__).resolve().parents[1]),
                 str(Path(inspect.getfile(load_world)).resolve().parents[1])}
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [*sorted(roots), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))])}
        with theirs:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "joistbt_dynamixel.cosim", "--fd", str(theirs.fileno())],
                pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, env=env,
                # a Ctrl-C is the controlling process's to handle (the runtime sits the
                # robot down, then the backend closes the world), not the world process's:
                # it does not get the terminal's signals
                start_new_session=True)
        self._conn = Connection(ours.detach())
        self._send({"world": self.world, "robot": self.robot, "seed": self.seed,
                    "camera": self.camera, "faults": list(self.faults),
                    "log": str(self.log) if self.log else None, "baud": self.baud,
                    "physics": dict(self.physics), "lockstep": self.lockstep})
        self._reader = threading.Thread(target=self._read, name="cosim-reader", daemon=True)
        self._reader.start()
        if not self._ready.wait(timeout) or not self.port:
            error = self.error or f"no answer in {timeout:.0f} s"
            self.stop()
            raise JoistbtError(f"co-simulation of world '{self.world.name}': {error}")
        return self.port

    def _send(self, message: Any) -> None:
        if self._conn is None:
            raise JoistbtError("co-simulation: the world process is not running")
        with self._send_lock:
            self._conn.send(message)

    def _read(self) -> None:
        conn = self._conn
        assert conn is not None
        while True:
            try:
                message = conn.recv()
            except (EOFError, OSError):
                break
            kind = message[0]
            if kind == "depth":
                self.sensors.deliver_depth(*message[1:])
            elif kind == "imu":
                self.sensors.deliver_imu(message[1])
            elif kind == "reply":
                with self._reply_cv:
                    self._replies[message[1]] = message[2]
                    self._reply_cv.notify_all()
            elif kind == "ready":
                self.port, self.physics_start = message[1], message[2]
                self._ready.set()
            elif kind == "error":
                self.error = message[1]
                print(f"joistbt co-sim: {self.error}", file=sys.stderr)
                self._ready.set()
            elif kind == "event":
                self.events.append((message[1], message[2]))
        if not self._stopping:
            self.sensors.lost = "the co-simulation's world process ended (simulated L515 gone)"
        self._ready.set()
        with self._reply_cv:
            self._reply_cv.notify_all()

    def request(self, what: str, arg: Any = None, timeout: float = REQUEST_TIMEOUT_S) -> Any:
        """Ask the world process: "ground_truth", "joints" (a PhysicsState), "timing", or
        in lock step "advance" (``arg``: target time and bytes sent; answers the time
        reached)."""
        with self._reply_cv:
            self._next_id += 1
            req_id = self._next_id
        self._send(("request", req_id, what, arg))
        end = time.monotonic() + timeout
        with self._reply_cv:
            while req_id not in self._replies:
                left = end - time.monotonic()
                if left <= 0 or not self.running:
                    raise JoistbtError(f"co-simulation: no answer to '{what}' from the world "
                                       "process" + (f" ({self.error})" if self.error else ""))
                self._reply_cv.wait(min(left, 0.1))
            answer = self._replies.pop(req_id)
        if isinstance(answer, RequestFailed):
            raise JoistbtError(f"co-simulation: '{what}' failed in the world process: "
                               f"{answer.detail}")
        return answer

    def stop(self) -> None:
        """Stop the world process (bus and physics); safe to call twice."""
        self._stopping = True
        if self._conn is not None:
            with contextlib.suppress(OSError, ValueError, JoistbtError):
                self._send(("stop",))
        if self._process is not None:
            try:
                self._process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._process = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._reader is not None:
            self._reader.join(timeout=2.0)
            self._reader = None


class LockstepClock:
    """The lock-stepped physics' time as the backend's clock: sleeping steps the physics
    to the time slept to; bus time spent steps it once a physics step's worth is due, so
    a reply reads the joints at most one step before its stamp."""

    def __init__(self, advance: Callable[[float], float], step_s: float = STEP_S) -> None:
        self._advance = advance  # steps the physics to a target time, returns time reached
        self.step_s = step_s
        self._now = 0.0
        self._physics = 0.0
        self._lock = threading.RLock()

    def start(self, physics_now: float) -> None:
        """The world is up, its physics at ``physics_now``."""
        with self._lock:
            self._now = max(self._now, physics_now)
            self._physics = physics_now

    def now(self) -> float:
        return self._now

    def sleep(self, seconds: float) -> None:
        with self._lock:
            self._now += max(0.0, seconds)
            self._sync()

    def spend(self, seconds: float) -> None:
        self.sleep(seconds)  # in lock step, time on the wire passes as a sleep does

    def _sync(self) -> None:
        if self._now - self._physics >= self.step_s - 1e-9:
            self._physics = self._advance(self._now)


_DYNAMIXEL_OPTIONS = frozenset(inspect.signature(DynamixelBackend.__init__).parameters) - {
    "self", "port", "robot", "camera", "options"}


class CoSimBackend(DynamixelBackend):
    """The Dynamixel backend on a co-simulated robot; ``with backend:`` starts the world."""

    name = "cosim"

    def __init__(self, world: World | str | Path = "paper-test-1",
                 robot: str | RobotModel = DEFAULT_ROBOT, seed: int = 0,
                 camera: bool | None = None, faults: Sequence[str] = (),
                 bus_log: str | Path | None = None, physics: Mapping[str, Any] | None = None,
                 realtime: bool = False, **options: Any) -> None:
        robot_model = robot if isinstance(robot, RobotModel) else load_robot(robot)
        own = {k: v for k, v in options.items() if k in _DYNAMIXEL_OPTIONS - {"clock"}}
        self.world_link = CoSimWorld(load_world(world), robot_model, seed=seed, camera=camera,
                                     faults=tuple(faults),
                                     log=Path(bus_log) if bus_log else None,
                                     baud=own.get("baud", ct.DEFAULT_BAUD),
                                     physics=dict(physics or {}), lockstep=not realtime)
        self.lockstep = None if realtime else LockstepClock(self._advance_world)
        if self.lockstep is not None:
            self.world_link.sensors.world_now = self.lockstep.now
        super().__init__(port="(co-sim pty, made on open)", robot=robot_model,
                         camera=self.world_link.sensors, clock=self.lockstep, **own)
        if self.lockstep is not None:
            # a reply's wall-clock delay says nothing of the modelled wire: a machine busy
            # elsewhere must not turn into a servo timeout
            self.bus.wire_timeout_s = LOCKSTEP_WIRE_TIMEOUT_S

    def _advance_world(self, target: float) -> float:
        return float(self.world_link.request("advance", (target, self.bus.bytes_sent)))

    def open(self) -> None:
        """Start the world process and its bus, then the Dynamixel start-up on its pty."""
        if not self.world_link.running:
            self.port = self.world_link.start()
            self.bus.port_name = self.port
            if self.lockstep is not None:
                self.lockstep.start(self.world_link.physics_start)
        try:
            super().open()
        except BaseException:
            self.world_link.stop()
            raise

    def close(self) -> None:
        super().close()
        self.world_link.stop()

    def ground_truth(self) -> GroundTruth | None:
        """The physics' ground truth (to judge and record a run; robot-side code cannot see
        it through a RobotPort)."""
        if not self.world_link.running:
            return None
        return self.world_link.request("ground_truth")

    def physics_state(self) -> PhysicsState:
        """The physics' joints now, as the world process has them (for tests and tools)."""
        return self.world_link.request("joints")

    def timing(self) -> dict[str, float]:
        """How well the world keeps real time: worst lag and wall time given up (s)."""
        return self.world_link.request("timing")


def cosim_backend(world: World | str | Path = "paper-test-1",
                  robot: str | RobotModel = DEFAULT_ROBOT, seed: int = 0,
                  **options: Any) -> CoSimBackend:
    """The entry point: ``create_backend("cosim", world=..., seed=...)``. Dynamixel backend
    options (``rate_hz``, ``torque_ramp_s``, ...) and co-sim ones (``camera``, ``faults``,
    ``bus_log``, ``physics``, ``realtime``) are taken; other keywords (``gui``, ...) are
    ignored. By default the physics runs in lock step with the backend's clock;
    ``realtime=True`` runs it on the wall clock, as the robot's would (a live demo)."""
    return CoSimBackend(world=world, robot=robot, seed=seed, **options)


__all__ = ["CoSimBackend", "CoSimCamera", "CoSimServo", "CoSimWorld", "HeatModel",
           "LockstepClock", "LockstepWorld", "PhysicsBus", "PhysicsState", "PhysicsWorld",
           "RealTimeWorld", "cosim_backend"]

if __name__ == "__main__":
    # run the imported module's serve, so what it pickles names joistbt_dynamixel.cosim
    from joistbt_dynamixel.cosim import main as _main
    sys.exit(_main())

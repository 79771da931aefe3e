"""The Backend protocol every backend implements, and how backends are found by name.

A backend is the robot as its own sensors and actuators give it: a clock, 18 joint
targets and the servos' reported states, the latest depth frame, the camera's IMU
samples, and faults. It offers no pose: where the robot is comes from joistbt's state
estimator (``joistbt.estimation``), fed only by these observations. A simulator may
also offer ground truth (``TruthSource``), which only the code that judges and records
a run reads; the robot-side code is handed a ``RobotPort`` that has no way to it.
The PyBullet simulator and the Dynamixel robot are interchangeable behind it, as
hardware interfaces are in ros2_control. A backend only drives its hardware or physics:
moves, the stand-up and the sit-down included, are planned by ``joistbt.locomotion`` and
played by the runtime. What only real servos need besides (settling, a fresh read of
every servo, torque off) is the optional ``ServoBackend`` protocol. Backends are found
through the ``joistbt.backends`` entry-point group, so a third party adds one without
touching joistbt.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.metadata import entry_points
from types import TracebackType
from typing import Any, Protocol, runtime_checkable

import numpy as np

from joistbt.errors import JoistbtError, did_you_mean
from joistbt.perception.camera import DepthFrame
from joistbt.pose import Pose2D
from joistbt.sensors import ImuSample

ENTRY_POINT_GROUP = "joistbt.backends"


@dataclass(frozen=True)
class JointTargets:
    """Goal positions (rad) for all 18 joints in ``RobotModel.joint_names`` order.

    ``velocities`` are the speeds (rad/s, > 0) to move at, as the servos'
    Moving Speed; None lets the backend use its default speed.
    """

    positions: np.ndarray
    velocities: np.ndarray | None = None


@dataclass(frozen=True)
class JointState:
    """Measured joint positions (rad), velocities (rad/s) and efforts (N m) at ``stamp``."""

    stamp: float
    positions: np.ndarray
    velocities: np.ndarray
    efforts: np.ndarray


@dataclass(frozen=True)
class Fault:
    """A servo or sensor fault; ``str()`` is what a person reads, e.g.
    ``servo 7 (left_front_coxa): overload``."""

    stamp: float
    kind: str  # overload, overheating, input_voltage, timeout, perception, ...
    servo_id: int | None = None
    joint: str | None = None
    detail: str = ""

    def __str__(self) -> str:
        who = f"servo {self.servo_id} ({self.joint})" if self.servo_id is not None else "robot"
        return f"{who}: {self.kind}" + (f" ({self.detail})" if self.detail else "")


@dataclass(frozen=True)
class JoistTruth:
    """Ground truth for one joist, as the result file reports it (docs/design.md section 5):
    whether the robot went over it or around an end and is now past it, what touched it, and
    the seconds from the body first within 0.3 m of it to all of the robot past it (None
    until both)."""

    index: int
    crossed: bool
    touched_by_body: bool
    shin_contacts: int
    gone_around: bool = False
    time_s: float | None = None


@dataclass(frozen=True)
class GroundTruth:
    """What only a simulator knows: the true body pose and what touched what."""

    stamp: float
    pose: Pose2D
    roll: float
    pitch: float
    body_height: float
    fell: bool
    joists: list[JoistTruth] = field(default_factory=list)
    # the largest |torque| (N m) each joint pushed so far, in JOINT_NAMES order, sampled at
    # the simulator's truth rate (None where the backend cannot measure it)
    torque_peaks: tuple[float, ...] | None = None


class BackendFault(JoistbtError):
    """Raised when a backend cannot go on safely; carries the faults that stopped it."""

    exit_code = 1

    def __init__(self, faults: list[Fault]) -> None:
        self.faults = faults
        super().__init__("; ".join(str(f) for f in faults))


@runtime_checkable
class Backend(Protocol):
    """The robot, simulated or real. Times are on the backend's clock, in seconds."""

    name: str

    def open(self) -> None:
        """Connect and bring the robot to a safe state: torque on, every joint holding.

        A simulator spawns its robot standing; a ``ServoBackend`` holds the legs where they
        are, and the runtime stands it up (``joistbt.runtime.shutdown.opened``)."""

    def close(self) -> None:
        """Stop all motion and release the robot; safe to call twice."""

    def __enter__(self) -> Backend: ...

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None: ...

    def now(self) -> float:
        """The backend clock (simulated time in a simulator, monotonic time on hardware)."""

    def advance(self, dt: float) -> None:
        """Let ``dt`` seconds pass: step the physics, or wait on hardware; I/O happens here."""

    def command(self, targets: JointTargets) -> None:
        """Set goal positions for all 18 joints; they are sent on the next ``advance``."""

    def joint_state(self) -> JointState:
        """The latest measured joint state."""

    def depth_frame(self) -> DepthFrame | None:
        """The latest depth frame, or None before the first; check its stamp for freshness."""

    def imu_samples(self) -> list[ImuSample]:
        """The camera IMU's samples since the previous call, oldest first (empty if none came)."""

    def faults(self) -> list[Fault]:
        """Faults raised since the backend opened; a non-empty list means stop."""

    def hold(self) -> None:
        """Stop all motion now: every joint holds its present position."""


@runtime_checkable
class ServoBackend(Backend, Protocol):
    """A backend of real servos (the Dynamixel robot and its co-simulation), which opens with
    the legs where they are and must be stood up, and on a stop signal sat down, torque off.

    The runtime does both (``joistbt.runtime.shutdown``) through these calls and the
    Backend protocol's; a simulator offers none of them (its robot spawns standing, and a
    stop signal holds it). ``isinstance(backend, ServoBackend)`` tells them apart.
    """

    rate_hz: float  # Hz: the tick rate of the backend's own waits (``settle``) and its poses

    def settle(self, timeout: float = 2.0) -> bool:
        """Tick without new goals until every servo is still at its goal; False if
        ``timeout`` (s) passed first. Raises BackendFault on a fault."""

    def unreached(self) -> list[Fault]:
        """A ``not_reached`` fault for every servo off its goal (after ``settle`` failed)."""

    def read_all(self) -> None:
        """Read every servo that answers now, so ``joint_state`` is of one moment, not of
        reads spread over the last ticks."""

    def torque_off(self) -> None:
        """Torque off on every servo: the robot goes limp (a sitting robot rests on its body)."""

    def recover_link(self) -> None:
        """Make the link usable again after a stop signal cut a transaction short."""

    def link_lost(self) -> bool:
        """True once the link to the servos failed: nothing sent reaches them any more."""

    def warn(self, message: str) -> None:
        """Say ``message`` to the person at the robot (stderr by default)."""


class RobotIO(Protocol):
    """The robot-side part of the protocol: what a ``RobotPort`` forwards (no time stepping,
    no ground truth). The motion runner, the estimator and the pipeline need no more."""

    def now(self) -> float: ...

    def command(self, targets: JointTargets) -> None: ...

    def joint_state(self) -> JointState: ...

    def depth_frame(self) -> DepthFrame | None: ...

    def imu_samples(self) -> list[ImuSample]: ...

    def faults(self) -> list[Fault]: ...

    def hold(self) -> None: ...


@runtime_checkable
class TruthSource(Protocol):
    """What only a simulator offers: ground truth, to judge and record a run, never to steer it."""

    def ground_truth(self) -> GroundTruth | None:
        """The simulator's ground truth now."""


def ground_truth_of(backend: object) -> GroundTruth | None:
    """The backend's ground truth if it is a simulator that offers one, else None."""
    return backend.ground_truth() if isinstance(backend, TruthSource) else None


class RobotPort:
    """The robot as robot-side code (estimation, perception, behaviours, locomotion) sees it.

    It forwards exactly the Backend protocol's sensing and actuation and holds the backend
    in a name-mangled slot, so ground truth is out of reach of anything given a port.
    """

    __slots__ = ("__backend", "name")

    def __init__(self, backend: Backend) -> None:
        self.__backend = backend
        self.name = backend.name

    def now(self) -> float:
        return self.__backend.now()

    def command(self, targets: JointTargets) -> None:
        self.__backend.command(targets)

    def joint_state(self) -> JointState:
        return self.__backend.joint_state()

    def depth_frame(self) -> DepthFrame | None:
        return self.__backend.depth_frame()

    def imu_samples(self) -> list[ImuSample]:
        return self.__backend.imu_samples()

    def faults(self) -> list[Fault]:
        return self.__backend.faults()

    def hold(self) -> None:
        self.__backend.hold()


def backend_names() -> list[str]:
    """The names of every installed backend."""
    return sorted({ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)})


def create_backend(name: str, **options: Any) -> Backend:
    """Build the backend registered as ``name``; an unknown name says what is available."""
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return ep.load()(**options)
    names = backend_names()
    raise JoistbtError(f"unknown backend '{name}'{did_you_mean(name, names)} "
                       f"(installed: {', '.join(names) or 'none'})")

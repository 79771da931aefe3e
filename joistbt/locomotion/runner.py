"""MotionRunner: plays Motions on a Backend, one control period per ``step()``.

The caller owns time (it calls ``backend.advance``); the runner only reads
``backend.now()`` and sends ``JointTargets``. Velocities are the trajectory's speed
over the next control period, floored so a servo never gets 0 ("no limit" on an AX).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from joistbt.backend import JointTargets, RobotIO
from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.motion import Motion

MIN_VELOCITY = 0.2  # rad/s: the slowest Moving Speed sent (a joint holding still)


@dataclass
class Played:
    """One motion as the runner played it, on the backend's clock (s): ``end`` is None while
    it plays; ``how`` is "done" (its end was sent), "halted" (it ended in its safe stop) or
    "replaced" (another motion was submitted over it)."""

    name: str
    start: float
    planned_s: float
    end: float | None = None
    how: str = ""


class MotionRunner:
    """Plays one Motion at a time: ``submit``, then ``step`` every control period.
    ``played`` lists every motion submitted, in order, with when it started and ended."""

    def __init__(self, backend: RobotIO, robot: RobotModel, rate_hz: float = 50.0,
                 min_velocity: float = MIN_VELOCITY) -> None:
        if rate_hz <= 0:
            raise ValueError(f"rate_hz: expected a positive rate, found {rate_hz}")
        self.backend = backend
        self.robot = robot
        self.rate_hz = rate_hz
        self.min_velocity = min_velocity
        self.current: Motion | None = None
        self.last_joints: np.ndarray | None = None
        self.last_velocities: np.ndarray | None = None
        self.finished: Motion | None = None
        self._t0 = 0.0
        self._last_t = 0.0
        self.played: list[Played] = []
        self._halting = False  # the last motion submitted is playing its safe stop

    def _ended(self, how: str) -> None:
        if self.played and self.played[-1].end is None:
            self.played[-1].end = float(self.backend.now())
            self.played[-1].how = how
        self._halting = False

    @property
    def busy(self) -> bool:
        return self.current is not None

    @property
    def progress(self) -> float:
        """Fraction 0..1 of the current motion commanded so far (1.0 when idle after a motion)."""
        if self.current is None:
            return 1.0 if self.finished is not None else 0.0
        return min(1.0, self._last_t / self.current.duration) if self.current.duration else 1.0

    @property
    def elapsed(self) -> float:
        """Time into the current motion at the last step (s)."""
        return self._last_t

    def submit(self, motion: Motion) -> None:
        """Start ``motion`` now (backend.now()); a running motion is replaced where it stands."""
        self._ended("replaced")
        self.current = motion
        self.finished = None
        self._t0 = self.backend.now()
        self._last_t = 0.0
        self.played.append(Played(motion.name, float(self._t0), float(motion.duration)))

    def step(self) -> None:
        """Send the targets for the current time; finishes the motion once its end is sent."""
        m = self.current
        if m is None:
            return
        t = min(max(self.backend.now() - self._t0, 0.0), m.duration)
        q = m.joints(t)
        ahead = m.joints(t + 1.0 / self.rate_hz)
        v = np.abs(ahead - q) * self.rate_hz
        v = np.clip(v, self.min_velocity, self.robot.servo.max_speed)
        self.backend.command(JointTargets(positions=q, velocities=v))
        self.last_joints = q
        self.last_velocities = v
        self._last_t = t
        if t >= m.duration:
            self.finished = m
            self.current = None
            self._ended("halted" if self._halting else "done")

    def halt(self) -> None:
        """Replace the current motion by its safe ending from the last commanded time."""
        m = self.current
        if m is None:
            return
        ending = m.halt(self._last_t)
        self._halting = True  # the motion ends when its safe stop has been sent
        self.current = ending
        self.finished = None
        self._t0 = self.backend.now()
        self._last_t = 0.0

    def planned_contact(self) -> np.ndarray | None:
        """The feet (6,) the motion being played has on the ground now (None when idle)."""
        if self.current is None:
            return None
        return self.current.contact_at(self._last_t)

    def measured_joints(self) -> np.ndarray:
        """The 18 joint angles (rad) the servos report now: the feedback the commands are
        checked against."""
        return np.asarray(self.backend.joint_state().positions, dtype=float)

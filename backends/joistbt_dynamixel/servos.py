"""The robot's 18 joints as AX-18A servos: which ID drives which joint, joint angles to
servo counts and back, and the last raw values read from each servo.

The map comes from the robot file (``joistbt.locomotion.geometry``: each joint's servo ID,
direction and zero offset, the joint limits, the servo's units), the one thing of the
robot's description the backend needs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from joistbt.backend import JointState, JointTargets
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import DEFAULT_ROBOT, RobotModel, load_robot

__all__ = ["DEFAULT_ROBOT", "RobotModel", "ServoMap", "ServoReading"]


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


class ServoMap:
    """The robot file's joints in ``RobotModel.joint_names`` order, each with its servo."""

    def __init__(self, robot: str | RobotModel = DEFAULT_ROBOT) -> None:
        self.robot = robot if isinstance(robot, RobotModel) else load_robot(robot)
        self.names = self.robot.joint_names
        self.channels = [self.robot.servos[n] for n in self.names]
        self.ids = [c.id for c in self.channels]
        self.spec = self.robot.servo

    def joint_of(self, sid: int) -> str | None:
        """The joint servo ``sid`` drives (None for an ID the robot file does not have)."""
        try:
            return self.robot.channel_by_id(sid).joint
        except KeyError:
            return None

    def checked_goals(self, targets: JointTargets) -> np.ndarray:
        """The 18 goal angles (rad), checked against the joint limits and the servos' counts
        range; a goal outside either refuses the whole command."""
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
        return q

    def joint_state(self, readings: Mapping[int, ServoReading]) -> JointState:
        """Joint positions, velocities and efforts from the servos' last reads, stamped with
        the newest (a servo never read reads 0)."""
        pos = np.zeros(18)
        vel = np.zeros(18)
        eff = np.zeros(18)
        stamp = -1.0
        for i, ch in enumerate(self.channels):
            r = readings.get(ch.id)
            if r is None:
                continue
            pos[i] = ch.from_counts(r.counts, self.spec)
            rpm = r.speed * self.spec.speed_unit_rpm
            vel[i] = ch.direction * rpm * 2.0 * math.pi / 60.0
            eff[i] = ch.direction * r.load / 1023.0 * self.spec.stall_torque_nm
            stamp = max(stamp, r.stamp)
        return JointState(stamp, pos, vel, eff)

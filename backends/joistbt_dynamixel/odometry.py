"""Odometry on the real robot: dead reckoning from the executed gait, or a plug-in source.

The default, ``LegOdometry``, runs forward kinematics on the measured joint angles:
feet on the ground do not slide, so the body's planar motion between two joint
states is the rigid transform that carries the stance feet back onto themselves.
The report used SSL-SLAM on the L515 instead; any external source (a SLAM node, a
motion-capture bridge) plugs in as an object with ``update(state)`` and ``latest()``,
given as ``odometry=obj`` or ``odometry="package.module:factory"``.
"""

from __future__ import annotations

import importlib
import math
from typing import Protocol, runtime_checkable

import numpy as np

from joistbt.backend import JointState
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import feet_in_body
from joistbt.pose import Pose2D, StampedPose


@runtime_checkable
class OdometrySource(Protocol):
    """Anything that turns the backend's joint states (or its own sensors) into poses."""

    def update(self, state: JointState) -> None: ...

    def latest(self) -> StampedPose | None: ...


def rigid_2d(src: np.ndarray, dst: np.ndarray) -> Pose2D:
    """The planar pose T minimising |T(src) - dst| over matched points (N, 2), N >= 2."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    yaw = math.atan2(float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])),
                     float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])))
    c, s = math.cos(yaw), math.sin(yaw)
    t = cd - np.array([c * cs[0] - s * cs[1], s * cs[0] + c * cs[1]])
    return Pose2D(float(t[0]), float(t[1]), yaw)


class LegOdometry:
    """Planar dead reckoning of ``base_footprint`` from the feet that bear the robot.

    A foot counts as on the ground when it is within ``contact_band`` (m) of the
    lowest foot and below the belly (else the body rests on the floor and the legs
    move in the air); at least three such feet, in both states, make a step.
    """

    def __init__(self, robot: RobotModel, contact_band: float = 0.01) -> None:
        self.robot = robot
        self.contact_band = contact_band
        self.belly = -robot.body.thickness / 2.0 - 0.005  # m below base_link
        self.pose = Pose2D()
        self._feet: np.ndarray | None = None
        self._latest: StampedPose | None = None

    def update(self, state: JointState) -> None:
        if state.stamp < 0:
            return
        feet = feet_in_body(self.robot, state.positions)
        if self._feet is not None:
            down = self._down(feet) & self._down(self._feet)
            if down.sum() >= 3:
                # feet fixed in the world: new body-frame points map onto the old ones by
                # the body's motion expressed in the old body frame
                step = rigid_2d(feet[down, :2], self._feet[down, :2])
                self.pose = self.pose.compose(step)
        self._feet = feet
        self._latest = StampedPose(state.stamp, self.pose)

    def _down(self, feet: np.ndarray) -> np.ndarray:
        z = feet[:, 2]
        return (z <= z.min() + self.contact_band) & (z < self.belly)

    def latest(self) -> StampedPose | None:
        return self._latest


def resolve_odometry(source: OdometrySource | str | None, robot: RobotModel) -> OdometrySource:
    """``None``/"legs" -> LegOdometry; "module:factory" -> factory(robot); objects as given."""
    if source is None or source == "legs":
        return LegOdometry(robot)
    if isinstance(source, str):
        module, _, attr = source.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError, ValueError) as exc:
            raise JoistbtError(f"odometry source '{source}' cannot be loaded: {exc}") from None
        source = factory(robot)
    if not isinstance(source, OdometrySource):
        raise JoistbtError(f"odometry source {source!r} has no update(state)/latest()")
    return source

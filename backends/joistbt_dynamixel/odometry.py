"""Odometry on the real robot: dead reckoning from the executed gait, or a plug-in source.

``LegOdometry`` runs forward kinematics on joint angles: feet on the ground do not
slide, so the body's planar motion between two joint states is the rigid transform
that carries the support feet back onto themselves. By default (``"gait"``) it is fed
the joint goals the backend sent, the gait as executed; ``"measured"`` feeds it the
joint angles read back, which on AX servos (10-bit counts, reads spread over a tick)
is coarser. The report used SSL-SLAM on the L515 instead; any external source (a
SLAM node, a motion-capture bridge) plugs in as an object with ``update(state)`` and
``latest()``, given as ``odometry=obj`` or ``odometry="package.module:factory"``; it
is fed the measured states.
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

    The support is the three lowest feet (and any level with them, within 0.1 mm)
    in both of two successive states, and only feet below the belly (else the body
    rests on the floor and the legs move in the air); when a late tick spans a change
    of support and no three are common, the feet of either support. Feet lifted by even a few mm
    move in the world, so a wider height band would bias the estimate; feet on a
    joist top sit higher than the floor feet and are left out.
    """

    TIE = 1e-4  # m: feet this close to the third lowest count as level with it

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.belly = -robot.body.thickness / 2.0 - 0.005  # m below base_link
        self.pose = Pose2D()
        self._feet: np.ndarray | None = None
        self._latest: StampedPose | None = None
        self.steps = 0  # state pairs that moved the estimate
        self.skipped = 0  # state pairs with fewer than three support feet

    def update(self, state: JointState) -> None:
        if state.stamp < 0:
            return
        feet = feet_in_body(self.robot, state.positions)
        if self._feet is not None:
            new, old = self._support(feet), self._support(self._feet)
            down = new & old
            if down.sum() < 3:
                # a late tick spanned the change of support: the feet lifting and the
                # feet landing each move mostly up and down there, so fit on them all
                down = new | old
            if down.sum() >= 3:
                # feet fixed in the world: new body-frame points map onto the old ones by
                # the body's motion expressed in the old body frame
                step = rigid_2d(feet[down, :2], self._feet[down, :2])
                self.pose = self.pose.compose(step)
                self.steps += 1
            else:
                self.skipped += 1
        self._feet = feet
        self._latest = StampedPose(state.stamp, self.pose)

    def reset(self, pose: Pose2D | None = None) -> None:
        """Start again from ``pose`` (the origin by default) at the next state."""
        self.pose = pose or Pose2D()
        self._feet = None
        self._latest = None

    def _support(self, feet: np.ndarray) -> np.ndarray:
        z = feet[:, 2]
        return (z <= np.sort(z)[2] + self.TIE) & (z < self.belly)

    def latest(self) -> StampedPose | None:
        return self._latest


def resolve_odometry(source: OdometrySource | str | None, robot: RobotModel
                     ) -> tuple[OdometrySource, str]:
    """The source and what it is fed ("commanded" or "measured" joint states).

    ``None``/"gait" -> LegOdometry on the goals sent; "measured" -> LegOdometry on the
    angles read; "module:factory" -> factory(robot); objects as given (measured).
    """
    if source is None or source == "gait":
        return LegOdometry(robot), "commanded"
    if source == "measured":
        return LegOdometry(robot), "measured"
    if isinstance(source, str):
        module, _, attr = source.partition(":")
        try:
            factory = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError, ValueError) as exc:
            raise JoistbtError(f"odometry source '{source}' cannot be loaded: {exc}") from None
        source = factory(robot)
    if not isinstance(source, OdometrySource):
        raise JoistbtError(f"odometry source {source!r} has no update(state)/latest()")
    return source, "measured"

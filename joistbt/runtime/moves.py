"""The moves the leaves ask for, planned with joistbt.locomotion from where the robot stands.

One adapter between the leaves and the locomotion API: every motion starts from the
runner's last commanded joints (the end of the previous motion), so consecutive moves
chain without a jump. It also remembers the joist a climb started on, so the middle
and back stages re-plan from it once the camera no longer sees it. No py_trees here.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from joistbt.locomotion import (
    GaitParams,
    Motion,
    body_press,
    concat,
    sidestep,
    sit_down,
    stand_pose,
    stand_up,
)
from joistbt.locomotion import turn as plan_turn
from joistbt.locomotion import walk as plan_walk
from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.ik import feet_in_body
from joistbt.locomotion.stance import infer_stance
from joistbt.pose import Pose2D, StampedPose


class LocomotionMoves:
    """Plans walk / turn / sidestep / stand / sit / climb stages for the mission's leaves."""

    def __init__(self, robot: RobotModel, runner: Any, gait: GaitParams | None = None) -> None:
        self.robot = robot
        self.runner = runner
        self.gait = gait or GaitParams()
        self._target: tuple[Any, Pose2D] | None = None

    def start(self) -> np.ndarray:
        """Joints the next motion starts from: the last commanded ones, or the stand pose."""
        q = getattr(self.runner, "last_joints", None)
        return np.array(q, dtype=float) if q is not None else stand_pose(self.robot)

    # -- gait ------------------------------------------------------------------------------
    def walk(self, distance: float, stride: float) -> Motion:
        params = dataclasses.replace(self.gait, stride=stride)
        return plan_walk(self.robot, distance, start=self.start(), params=params)

    def turn(self, angle: float) -> Motion:
        return plan_turn(self.robot, angle, start=self.start(), params=self.gait)

    def sidestep(self, distance: float) -> Motion:
        return sidestep(self.robot, distance, start=self.start(), params=self.gait)

    def stand(self) -> Motion:
        return stand_up(self.robot, start=self.start())

    def sit(self) -> Motion:
        return sit_down(self.robot, start=self.start())

    # -- geometry the leaves plan with ------------------------------------------------------
    def _stance_feet(self) -> list[tuple[float, float]]:
        r = self.robot.stance.foot_radius  # coxa joint to foot, along the mount yaw
        return [(leg.x + r * math.cos(leg.yaw), leg.y + r * math.sin(leg.yaw))
                for leg in self.robot.legs]

    def front_reach(self) -> float:
        """How far ahead of base_footprint the front feet stand (m)."""
        return max(x for x, _ in self._stance_feet())

    def rear_reach(self) -> float:
        """How far behind base_footprint the back feet stand (m, positive)."""
        return -min(x for x, _ in self._stance_feet())

    def half_width(self) -> float:
        """Half the robot's width over its feet (m): the corridor a sidestep must clear."""
        return max(abs(y) for _, y in self._stance_feet())

    # -- climbing ---------------------------------------------------------------------------
    def climb_target(self, estimate: Any, pose: StampedPose | None, fresh: bool) -> Any:
        """The joist to climb, in base_footprint now: the blackboard's estimate when a climb
        starts (remembered with the pose), the remembered one moved by odometry later."""
        from joistbt.perception import compensate

        if fresh:
            if estimate is None or pose is None:
                return None
            self._target = (estimate, pose.pose)
            return estimate
        if self._target is None:
            return estimate
        if pose is None:
            return self._target[0]
        est, then = self._target
        return compensate(est, then, pose.pose)

    def forget_climb_target(self) -> None:
        self._target = None

    def held_feet(self, tolerance: float, measured: np.ndarray | None = None
                  ) -> list[tuple[str, float]]:
        """Feet (leg name, m) that the measured joints (default: what the servos report now)
        put more than ``tolerance`` from where the last command sends them: a foot held back
        by something it met (a joist's face)."""
        commanded = getattr(self.runner, "last_joints", None)
        if commanded is None:
            return []
        if measured is None:
            measured = self.runner.measured_joints()
        gap = np.linalg.norm(feet_in_body(self.robot, np.asarray(measured, dtype=float))
                             - feet_in_body(self.robot, commanded), axis=1)
        return [(name, float(d)) for name, d in zip(LEG_NAMES, gap, strict=True)
                if d > tolerance]

    def climb(self, stage: str, distance: float, height: float, width: float,
              press: float = 0.0, yaw: float = 0.0) -> Motion:
        """One climb stage over a joist ``distance`` m ahead (near face, along +X) with a
        residual ``yaw`` (rad) the planner sweeps across the robot's width.

        With ``press`` > 0 the stage starts by raising the body that much and lowering it
        back (down and up when the body is at its maximum height), so all six feet carry the
        load before the first lift: feet settle unevenly after a walk, and the tripod set
        down last may barely touch; it costs 0.3 s (docs/simulation.md).
        """
        from joistbt.locomotion.climb import JoistGeometry, climb_back, climb_front, climb_middle

        joist = JoistGeometry(distance=distance, height=height, width=width, yaw=yaw)
        planner = {"front": climb_front, "middle": climb_middle, "back": climb_back}[stage]
        start = self.start()
        parts: list[Motion] = []
        if press > 0.0:
            height_now = float(infer_stance(self.robot, start)[0][2])
            if height_now + press > self.robot.max_body_height:
                press = -press  # no room above (a high joist's stance): press down instead
            up, down = body_press(self.robot, start, press)
            parts, start = [up, down], down.end
        motion = planner(self.robot, joist, start)
        return concat(motion.name, [*parts, motion]) if parts else motion

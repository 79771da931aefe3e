"""What a leaf may call: the mission context and the runner, planner and perception behind it.

The leaves own these interfaces and ``joistbt.runtime`` implements them
(``MissionContext``, ``MotionRunner``, ``LocomotionMoves``, ``PerceptionPipeline``), so a
type checker follows a joist estimate from the blackboard into the planner while the
behaviours import nothing of the runtime. Planners refuse a motion by raising
``joistbt.locomotion.MotionRefused``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from joistbt.locomotion.motion import Motion
from joistbt.perception.camera import CameraMount
from joistbt.perception.joist import JoistEstimate
from joistbt.perception.state import PerceptionState
from joistbt.pose import Pose2D, StampedPose


class Runner(Protocol):
    """Plays one Motion at a time on the robot."""

    @property
    def busy(self) -> bool:
        """A motion (or the safe ending of a halted one) is still playing."""
        ...

    def submit(self, motion: Motion) -> None:
        """Start ``motion`` now; a running motion is replaced where it stands."""

    def halt(self) -> None:
        """Bring the robot to a safe stand on the feet that are down."""


class Moves(Protocol):
    """Plans the moves a leaf asks for, each from where the last one ends."""

    def walk(self, distance: float, stride: float) -> Motion:
        """Walk ``distance`` m straight ahead (negative: back) in strides of ``stride`` m."""
        ...

    def turn(self, angle: float) -> Motion:
        """Turn in place by ``angle`` rad (counter-clockwise positive)."""
        ...

    def sidestep(self, distance: float) -> Motion:
        """Step ``distance`` m sideways (left positive)."""
        ...

    def stand(self) -> Motion:
        """Stand up to the stance pose."""
        ...

    def sit(self) -> Motion:
        """Sit down."""
        ...

    def front_reach(self) -> float:
        """How far ahead of base_footprint the front feet stand (m)."""
        ...

    def rear_reach(self) -> float:
        """How far behind base_footprint the back feet stand (m, positive)."""
        ...

    def half_width(self) -> float:
        """Half the robot's width over its feet (m)."""
        ...

    def climb_target(self, estimate: JoistEstimate | None, pose: StampedPose | None,
                     fresh: bool) -> JoistEstimate | None:
        """The joist to climb, in base_footprint now (remembered when ``fresh``)."""
        ...

    def forget_climb_target(self) -> None:
        """Drop the remembered joist (the climb is over)."""

    def held_feet(self, tolerance: float, measured: np.ndarray | None = None
                  ) -> list[tuple[str, float]]:
        """Feet (leg name, m) further than ``tolerance`` from where they were sent."""
        ...

    def climb(self, stage: str, distance: float, height: float, width: float,
              press: float = 0.0, yaw: float = 0.0) -> Motion:
        """One climb stage (front, middle, back) over a joist ``distance`` m ahead."""
        ...


class Perception(Protocol):
    """The perception pipeline as the leaves use it."""

    def update(self) -> PerceptionState:
        """One control period's perception: what goes on the blackboard."""
        ...

    def forget(self, beyond_m: float = 0.0) -> None:
        """The held joist is crossed: it must not steer the next stage; the next joist
        known more than ``beyond_m`` ahead in the path is held instead."""


class LeafContext(Protocol):
    """Everything a leaf reaches besides the blackboard (``tree.setup(context=...)``)."""

    planning_wall_s: float  # wall time the leaves spent planning motions (s)

    @property
    def runner(self) -> Runner: ...

    @property
    def moves(self) -> Moves: ...

    @property
    def perception(self) -> Perception: ...

    @property
    def mount(self) -> CameraMount: ...

    @property
    def goal_x(self) -> float | None: ...

    @property
    def outcomes(self) -> list[str]: ...

    def now(self) -> float:
        """The backend clock (s)."""
        ...

    def world_pose(self, sample: StampedPose | None) -> Pose2D | None:
        """An estimated pose expressed in ``world``."""
        ...

"""The mission context: what every leaf reaches through ``tree.setup(context=...)``.

It holds the robot's port (clock, sensing and actuation, no ground truth), the robot
model, the motion runner that plays locomotion trajectories, the state estimator, the
perception pipeline, the camera mount and the goal line. Leaves stay thin: they read the
blackboard, ask the context for a motion and hand it to the runner.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from joistbt.backend import RobotPort
from joistbt.behaviours.interfaces import LeafContext
from joistbt.estimation import StateEstimator
from joistbt.locomotion import MotionRunner, RobotModel
from joistbt.perception.camera import CameraMount
from joistbt.pose import Pose2D, StampedPose
from joistbt.runtime.moves import LocomotionMoves
from joistbt.runtime.pipeline import PerceptionPipeline


@dataclass
class MissionContext:
    """Everything a leaf needs besides the blackboard.

    ``moves`` builds locomotion ``Motion`` objects (walk, turn, sidestep, stand, sit,
    climb stages) from the present joint state; ``runner`` plays them on the backend.
    ``start_pose`` is the robot's start pose in ``world`` (from the world file), used
    with the estimator's first pose to express its poses in the world frame.
    """

    backend: RobotPort
    robot: RobotModel
    runner: MotionRunner
    perception: PerceptionPipeline
    moves: LocomotionMoves
    estimator: StateEstimator | None = None  # the one the control loop updates
    mount: CameraMount = field(default_factory=CameraMount)
    goal_x: float | None = None
    start_pose: Pose2D = field(default_factory=Pose2D)
    outcomes: list[str] = field(default_factory=list)
    planning_wall_s: float = 0.0  # wall time leaves spent planning motions (for the bench)
    _odom_origin: Pose2D | None = None

    def now(self) -> float:
        """The backend's clock (s)."""
        return float(self.backend.now())

    def world_pose(self, sample: StampedPose | None) -> Pose2D | None:
        """An estimated pose expressed in ``world``: the estimate is anchored at the start pose."""
        if sample is None:
            return None
        if self._odom_origin is None:
            # world <- odom: the first sample is where the world file put the robot.
            self._odom_origin = self.start_pose.compose(sample.pose.inverse())
        return self._odom_origin.compose(sample.pose)


def leaf_context(context: MissionContext) -> LeafContext:
    """The context as the leaves see it; the type checker proves that it fits."""
    return context

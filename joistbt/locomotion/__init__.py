"""Locomotion: the hexapod's kinematics and every move as a time-parameterised joint trajectory.

Nothing here knows py_trees, PyBullet or Dynamixel: a move turns "walk 0.3 m" or "climb
the front legs over this joist" into a Motion, and MotionRunner plays it on a Backend.
A move that cannot be made raises MotionRefused.
"""

from joistbt.locomotion.body import body_move, body_press
from joistbt.locomotion.climb import (
    ClimbParams,
    ClimbRefused,
    JoistGeometry,
    climb,
    climb_back,
    climb_front,
    climb_middle,
    stage_distance_range,
)
from joistbt.locomotion.gait import sidestep, turn, walk
from joistbt.locomotion.geometry import RobotModel, load_robot
from joistbt.locomotion.ik import BodyPose, KinematicsError, body_fk, body_ik, leg_fk, leg_ik
from joistbt.locomotion.motion import Motion, concat
from joistbt.locomotion.params import BODY_PRESS, GaitParams, PoseParams
from joistbt.locomotion.refusal import MotionRefused
from joistbt.locomotion.runner import MotionRunner
from joistbt.locomotion.stance import sit_down, sit_pose, stand_pose, stand_up

__all__ = [
    "BODY_PRESS",
    "BodyPose",
    "ClimbParams",
    "ClimbRefused",
    "GaitParams",
    "JoistGeometry",
    "KinematicsError",
    "Motion",
    "MotionRefused",
    "MotionRunner",
    "PoseParams",
    "RobotModel",
    "body_fk",
    "body_ik",
    "body_move",
    "body_press",
    "climb",
    "climb_back",
    "climb_front",
    "climb_middle",
    "concat",
    "leg_fk",
    "leg_ik",
    "load_robot",
    "sidestep",
    "sit_down",
    "sit_pose",
    "stage_distance_range",
    "stand_pose",
    "stand_up",
    "turn",
    "walk",
]

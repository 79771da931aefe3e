"""The checked numbers of one planned climb stage: duration, clearances, stability margin,
peak static torque (``joistbt plot-climb`` and ``joistbt bench locomotion`` print them)."""

from __future__ import annotations

from joistbt.locomotion.clearance import Box2D, point_box_distance, segment_box_distance
from joistbt.locomotion.climb import JoistGeometry
from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.stability import centre_of_mass, leg_points_in_plan, margins
from joistbt.locomotion.statics import static_torques


def stage_summary(robot: RobotModel, motion: Motion, joist: JoistGeometry) -> dict[str, float]:
    """Checked numbers of one stage: duration, clearances, stability margin, peak torque."""
    box = Box2D(joist.distance, joist.far, 0.0, joist.height)
    col = robot.collision
    pts = leg_points_in_plan(robot, motion.body, motion.positions)
    sphere = pts[:, :, 3] + [0.0, 0.0, col.foot_radius]
    lifted = ~motion.contact
    foot = point_box_distance(box, sphere[..., [0, 2]][lifted]) - col.foot_radius
    knee = pts[:, :, 2][..., [0, 2]]
    tibia = segment_box_distance(box, knee, sphere[..., [0, 2]]) - col.tibia_radius
    femur = segment_box_distance(box, pts[:, :, 1][..., [0, 2]], knee) - col.femur_radius
    com = centre_of_mass(robot, motion.body, motion.positions)
    return {
        "duration": motion.duration,
        "foot_clearance": float(foot.min()) if foot.size else float("nan"),
        "leg_clearance": float(min(tibia.min(), femur.min())),
        "stability": float(margins(motion.feet, motion.contact, com[:, :2]).min()),
        "torque": float(static_torques(robot, motion, stride=2).max()),
        "torque_uneven": float(static_torques(robot, motion, stride=2, share_factor=2.0).max()),
        "body_height": float(motion.body[:, 2].max()),
    }

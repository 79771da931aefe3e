"""Standing and sitting: the nominal stance, reading a stance back from joints, stand_up/sit_down.

Every generator starts from a joint vector. ``infer_stance`` turns it into the
body pose and feet in the motion's plan frame: when the six feet lie on one plane
that plane is the floor (the body may be tilted); otherwise the body is taken as
level with the floor under the lowest foot (e.g. front feet resting on a joist).
"""

from __future__ import annotations

import math

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import KinematicsError, feet_in_body, joints_for_feet_in_body
from joistbt.locomotion.motion import Motion, concat
from joistbt.locomotion.params import PoseParams
from joistbt.locomotion.plan import Planner, feet_from_link

PLANE_TOLERANCE = 0.004  # m: six feet within this of a plane are standing on a floor


def stand_feet(robot: RobotModel, height: float | None = None,
               radius: float | None = None) -> np.ndarray:
    """Nominal feet (6, 3) in base_footprint: each ``radius`` out from its coxa along the mount
    yaw, on the floor (z = 0). ``height`` is unused for the footprint but kept for symmetry."""
    del height
    r = robot.stance.foot_radius if radius is None else radius
    return np.array([[leg.x + r * math.cos(leg.yaw), leg.y + r * math.sin(leg.yaw), 0.0]
                     for leg in robot.legs])


def stand_pose(robot: RobotModel, height: float | None = None) -> np.ndarray:
    """Joint vector (18,) of the nominal stance with base_link ``height`` m above the floor."""
    h = robot.stance.height if height is None else height
    feet = stand_feet(robot)
    return joints_for_feet_in_body(robot, feet - np.array([0.0, 0.0, h]))


def sit_pose(robot: RobotModel) -> np.ndarray:
    """Joint vector (18,) of the sitting pose: wide footprint, body just above the floor."""
    feet = stand_feet(robot, radius=robot.stance.sit_radius)
    return joints_for_feet_in_body(robot, feet - np.array([0.0, 0.0, robot.stance.sit_height]))


def resolve_start(robot: RobotModel, start: np.ndarray | None) -> np.ndarray:
    """The start joint vector: a copy of ``start`` checked to be (18,), or the stand pose."""
    if start is None:
        return stand_pose(robot)
    q = np.asarray(start, dtype=float).copy()
    if q.shape != (18,):
        raise ValueError(f"start: expected 18 joint angles, found shape {q.shape}")
    return q


def infer_stance(robot: RobotModel, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Body (6,) and feet (6, 3) in the plan frame for ``joints``, and whether the feet are flat.

    The plan frame is base_footprint: origin on the floor under base_link, yaw 0.
    """
    link = feet_in_body(robot, joints)
    centroid = link.mean(axis=0)
    _, _, vt = np.linalg.svd(link - centroid)
    n = vt[2] if vt[2, 2] > 0 else -vt[2]
    flat = bool(np.max(np.abs((link - centroid) @ n)) < PLANE_TOLERANCE and n[2] > math.cos(0.6))
    if flat:
        pitch = -math.asin(float(np.clip(n[0], -1.0, 1.0)))
        roll = math.atan2(float(n[1]), float(n[2]))
        height = float(-n @ centroid)
    else:
        pitch = roll = 0.0
        height = float(-link[:, 2].min())
    body = np.array([0.0, 0.0, height, roll, pitch, 0.0])
    feet = feet_from_link(body[None], link[None])[0]
    if flat:
        feet[:, 2] = 0.0  # on the plane by construction; remove round-off
    return body, feet, flat


def _is_regular(robot: RobotModel, q: np.ndarray) -> bool:
    """True when ``q`` is the IK's own (knee-up) solution of its feet, so Cartesian planning
    from it starts without a jump."""
    try:
        back = joints_for_feet_in_body(robot, feet_in_body(robot, q))
    except KinematicsError:
        return False
    return bool(np.allclose(back, q, atol=1e-6))


def body_time(params: PoseParams, a: np.ndarray, b: np.ndarray) -> float:
    """Duration of a body move from pose ``a`` to ``b`` (6,) at the pose speeds."""
    lin = float(np.linalg.norm(b[:3] - a[:3])) / params.body_speed
    ang = float(np.max(np.abs(b[3:] - a[3:]))) / params.body_turn_rate
    return max(params.min_phase_time, 1.875 * max(lin, ang))  # min-jerk peak = 1.875 x mean


def reposition_feet(plan: Planner, targets: np.ndarray, params: PoseParams) -> None:
    """Move feet to ``targets`` (6, 3) by tripod steps, skipping feet already there."""
    for tripod in ((0, 4, 2), (3, 1, 5)):
        swings = {}
        for leg in tripod:
            if np.linalg.norm(plan.feet[leg] - targets[leg]) > params.footprint_tolerance:
                top = max(plan.feet[leg][2], targets[leg][2]) + params.step_height
                swings[leg] = [[plan.feet[leg][0], plan.feet[leg][1], top],
                               [targets[leg][0], targets[leg][1], top], targets[leg]]
        if swings:
            longest = max(float(np.sum(np.linalg.norm(np.diff(
                np.vstack([plan.feet[leg][None], pts]), axis=0), axis=1)))
                for leg, pts in swings.items())
            plan.move(max(params.step_time, 1.875 * longest / params.foot_speed), swings=swings)


def _to_footprint_at(robot: RobotModel, name: str, start: np.ndarray | None, height: float,
                     radius: float, params: PoseParams) -> Motion:
    """From any start: the footprint of ``radius`` with the body level at ``height``. Feet are
    stepped at the higher of the two body heights (raise first, or step first then lower)."""
    q0 = resolve_start(robot, start)
    body, feet, flat = infer_stance(robot, q0)
    final = np.array([0.0, 0.0, height, 0.0, 0.0, 0.0])
    if flat and _is_regular(robot, q0):
        plan = Planner(robot, name, body, feet, start_joints=q0)
        level = np.array([0.0, 0.0, body[2], 0.0, 0.0, 0.0])
        if not np.allclose(level, body, atol=1e-9):
            plan.move(body_time(params, body, level), body=level)
        raise_first = height > body[2]
        if raise_first:
            plan.move(body_time(params, level, final), body=final)
        reposition_feet(plan, stand_feet(robot, radius=radius), params)
        if not raise_first and abs(height - body[2]) > 1e-9:
            plan.move(body_time(params, level, final), body=final)
        if plan.time == 0.0:
            plan.hold(params.min_phase_time)  # already there: a short hold, never empty
        try:
            return plan.build()
        except KinematicsError:
            pass  # the start is a stance the Cartesian path cannot leave: go by joints
    # Unknown start (e.g. legs hanging at power-up): joints to the sitting pose, then on.
    sit = sit_pose(robot)
    dq = float(np.max(np.abs(sit - q0)))
    plan = Planner(robot, name, body, feet, start_joints=q0)
    plan.joint_move(max(params.min_phase_time, 1.875 * dq / params.joint_speed), q0, sit)
    first = plan.build()
    if np.allclose(sit, joints_for_feet_in_body(
            robot, stand_feet(robot, radius=radius) - final[:3]), atol=1e-9):
        return first
    return concat(name, [first, _to_footprint_at(robot, name, sit, height, radius, params)])


def stand_up(robot: RobotModel, start: np.ndarray | None = None, height: float | None = None,
             params: PoseParams | None = None) -> Motion:
    """From any joint vector to the nominal stance at ``height`` (default the robot file's),
    slowly: level the body, raise it, then step the feet onto the nominal footprint."""
    h = robot.stance.height if height is None else height
    return _to_footprint_at(robot, "stand_up", start, h, robot.stance.foot_radius,
                            params or PoseParams())


def sit_down(robot: RobotModel, start: np.ndarray | None = None,
             params: PoseParams | None = None) -> Motion:
    """From any joint vector to the sitting pose: feet stepped out to the wide sitting
    footprint, then the body lowered slowly to just above the floor."""
    return _to_footprint_at(robot, "sit_down", start, robot.stance.sit_height,
                            robot.stance.sit_radius, params or PoseParams())

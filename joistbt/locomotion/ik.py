"""Analytic 3-DOF leg kinematics and whole-body IK (joint convention in geometry.py).

An unreachable foot or one past a joint limit raises KinematicsError naming the
leg and the joint: never a silent clamp. ``body_ik`` checks all six legs before
returning, so a whole-body command is either entirely valid or refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import JOINT_KINDS, LEG_NAMES, RobotModel

_EPS = 1e-9


class KinematicsError(JoistbtError):
    """A foot target no leg pose reaches, or that needs a joint past its limit."""

    def __init__(self, leg: str, joint: str, message: str, sample: int = 0) -> None:
        self.leg = leg
        self.joint = joint
        self.detail = message
        self.sample = sample
        super().__init__(f"{leg} {joint}: {message}")


@dataclass(frozen=True)
class BodyPose:
    """Where ``base_link`` is relative to ``base_footprint``'s frame: m and rad.

    ``height`` is above the floor; ``shift_x``/``shift_y`` move the body over the
    feet; ``roll``, ``pitch``, ``yaw`` rotate it (applied yaw, then pitch, then roll).
    """

    height: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    shift_x: float = 0.0
    shift_y: float = 0.0

    def rotation(self) -> np.ndarray:
        return rotation_rpy(self.roll, self.pitch, self.yaw)

    def translation(self) -> np.ndarray:
        return np.array([self.shift_x, self.shift_y, self.height])


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3x3 rotation Rz(yaw) @ Ry(pitch) @ Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def leg_fk(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """Foot position (..., 3) in the leg frame for joints ``q`` (..., 3) = (coxa, femur, tibia)."""
    q = np.asarray(q, dtype=float)
    q0, q1, q2 = q[..., 0], q[..., 1], q[..., 2]
    r = robot.coxa + robot.femur * np.cos(q1) + robot.tibia * np.sin(q1 + q2)
    z = robot.femur * np.sin(q1) - robot.tibia * np.cos(q1 + q2)
    return np.stack([r * np.cos(q0), r * np.sin(q0), z], axis=-1)


def _first(mask: np.ndarray) -> int:
    """Flat index of the first True in ``mask`` (a sample index for (N,) targets)."""
    return int(np.flatnonzero(np.asarray(mask).ravel())[0])


def leg_ik(robot: RobotModel, foot: np.ndarray, leg: str = "leg") -> np.ndarray:
    """Joint angles (coxa, femur, tibia) putting the foot at ``foot`` in the leg frame.

    ``foot`` has shape (..., 3); the knee-up solution is returned. Raises
    KinematicsError naming ``leg`` and the joint when out of reach or past a limit; its
    ``sample`` is the flat index of the first failing target.
    """
    p = np.asarray(foot, dtype=float)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    r = np.hypot(x, y)
    flat = p.reshape(-1, 3)
    if np.any(r < _EPS):
        k = _first(r < _EPS)
        raise KinematicsError(leg, "coxa", "foot target on the coxa axis (no defined yaw)", k)
    q0 = np.arctan2(y, x)
    u = r - robot.coxa
    d2 = u * u + z * z
    f, t = robot.femur, robot.tibia
    c = (d2 - f * f - t * t) / (2.0 * f * t)
    bad = (c > 1.0 + 1e-12) | (c < -1.0 - 1e-12)
    if np.any(bad):
        k = _first(bad)
        d = float(np.sqrt(np.ravel(d2)[k]))
        pt = flat[k]
        raise KinematicsError(
            leg, "tibia", f"foot target ({pt[0]:.3f}, {pt[1]:.3f}, {pt[2]:.3f}) m is out of reach: "
            f"{d:.3f} m from the femur joint, reach is {abs(f - t):.3f}..{f + t:.3f} m", k)
    theta2 = -np.arccos(np.clip(c, -1.0, 1.0))  # knee up: the tibia bends down from the femur
    q1 = np.arctan2(z, u) - np.arctan2(t * np.sin(theta2), f + t * np.cos(theta2))
    q2 = theta2 + math.pi / 2.0
    q = np.stack([q0, q1, q2], axis=-1)
    for j, kind in enumerate(JOINT_KINDS):
        lo, hi = robot.limits[kind]
        out = (q[..., j] < lo - 1e-9) | (q[..., j] > hi + 1e-9)
        if np.any(out):
            k = _first(out)
            v = float(np.ravel(q[..., j])[k])
            raise KinematicsError(
                leg, kind, f"needs {math.degrees(v):.1f} deg, past its limit "
                f"[{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg", k)
    return q


def leg_frames(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Per-leg coxa positions in ``base_link`` (6, 3) and rotations leg->base_link (6, 3, 3)."""
    pos = np.array([[leg.x, leg.y, 0.0] for leg in robot.legs])
    rot = np.array([rotation_rpy(0.0, 0.0, leg.yaw) for leg in robot.legs])
    return pos, rot


def feet_in_body(robot: RobotModel, joints: np.ndarray) -> np.ndarray:
    """FK of all six legs: foot positions in ``base_link`` (..., 6, 3) for joints (..., 18)."""
    q = np.asarray(joints, dtype=float).reshape(*np.shape(joints)[:-1], 6, 3)
    pos, rot = leg_frames(robot)
    local = leg_fk(robot, q)  # (..., 6, 3)
    return np.matmul(rot, local[..., None])[..., 0] + pos  # per leg: rot @ local


def joints_for_feet_in_body(robot: RobotModel, feet_link: np.ndarray) -> np.ndarray:
    """IK of all six legs for foot positions in ``base_link`` (..., 6, 3) -> joints (..., 18)."""
    p = np.asarray(feet_link, dtype=float)
    pos, rot = leg_frames(robot)
    local = np.matmul(rot.transpose(0, 2, 1), (p - pos)[..., None])[..., 0]  # rot^T (p - coxa)
    out = np.empty((*p.shape[:-2], 6, 3))
    for k, name in enumerate(LEG_NAMES):
        out[..., k, :] = leg_ik(robot, local[..., k, :], name)
    return out.reshape(*p.shape[:-2], 18)


def body_ik(robot: RobotModel, feet_body: np.ndarray, body_pose: BodyPose) -> np.ndarray:
    """Joint vector (18,) for feet (6, 3) in ``base_footprint`` and the body at ``body_pose``.

    All six legs are solved before returning; the first leg that fails raises
    KinematicsError, so nothing partial is ever produced.
    """
    feet = np.asarray(feet_body, dtype=float)
    if feet.shape != (6, 3):
        raise ValueError(f"feet_body: expected shape (6, 3), found {feet.shape}")
    rot = body_pose.rotation()
    feet_link = (feet - body_pose.translation()) @ rot  # rot^T (p - t), row-wise
    return joints_for_feet_in_body(robot, feet_link)


def body_fk(robot: RobotModel, joints: np.ndarray, body_pose: BodyPose) -> np.ndarray:
    """Feet (6, 3) in ``base_footprint`` for a joint vector and a body pose (inverse of body_ik)."""
    return feet_in_body(robot, joints) @ body_pose.rotation().T + body_pose.translation()

"""Analytic 3-DOF leg kinematics and whole-body IK (joint convention in geometry.py).

An unreachable foot or one past a joint limit raises KinematicsError naming the
leg and the joint: never a silent clamp. ``body_ik`` checks all six legs before
returning, so a whole-body command is either entirely valid or refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.locomotion.geometry import JOINT_KINDS, LEG_NAMES, RobotModel
from joistbt.locomotion.refusal import MotionRefused

_EPS = 1e-9


class KinematicsError(MotionRefused):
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


def _solve_legs(robot: RobotModel, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                             np.ndarray]:
    """Knee-up joints (..., 3) for leg-frame feet ``p`` (..., 3), unchecked, with the planar
    radius r, the squared femur-joint distance d2 and the knee cosine c the checks read."""
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    r = np.hypot(x, y)
    q0 = np.arctan2(y, x)
    u = r - robot.coxa
    d2 = u * u + z * z
    f, t = robot.femur, robot.tibia
    c = (d2 - f * f - t * t) / (2.0 * f * t)
    theta2 = -np.arccos(np.clip(c, -1.0, 1.0))  # knee up: the tibia bends down from the femur
    q1 = np.arctan2(z, u) - np.arctan2(t * np.sin(theta2), f + t * np.cos(theta2))
    q2 = theta2 + math.pi / 2.0
    return np.stack([q0, q1, q2], axis=-1), r, d2, c


def _out_of_reach(c: np.ndarray) -> np.ndarray:
    return (c > 1.0 + 1e-12) | (c < -1.0 - 1e-12)


def leg_ik(robot: RobotModel, foot: np.ndarray, leg: str = "leg") -> np.ndarray:
    """Joint angles (coxa, femur, tibia) putting the foot at ``foot`` in the leg frame.

    ``foot`` has shape (..., 3); the knee-up solution is returned. Raises
    KinematicsError naming ``leg`` and the joint when out of reach or past a limit; its
    ``sample`` is the flat index of the first failing target.
    """
    p = np.asarray(foot, dtype=float)
    q, r, d2, c = _solve_legs(robot, p)
    _check_leg(robot, leg, p, q, r, d2, c)
    return q


def _check_leg(robot: RobotModel, leg: str, p: np.ndarray, q: np.ndarray, r: np.ndarray,
               d2: np.ndarray, c: np.ndarray) -> None:
    """Raise leg_ik's KinematicsError for the first failing target of ``leg``, if any."""
    flat = p.reshape(-1, 3)
    if np.any(r < _EPS):
        k = _first(r < _EPS)
        raise KinematicsError(leg, "coxa", "foot target on the coxa axis (no defined yaw)", k)
    bad = _out_of_reach(c)
    if np.any(bad):
        k = _first(bad)
        f, t = robot.femur, robot.tibia
        d = float(np.sqrt(np.ravel(d2)[k]))
        pt = flat[k]
        raise KinematicsError(
            leg, "tibia", f"foot target ({pt[0]:.3f}, {pt[1]:.3f}, {pt[2]:.3f}) m is out of reach: "
            f"{d:.3f} m from the femur joint, reach is {abs(f - t):.3f}..{f + t:.3f} m", k)
    for j, kind in enumerate(JOINT_KINDS):
        lo, hi = robot.limits[kind]
        out = (q[..., j] < lo - 1e-9) | (q[..., j] > hi + 1e-9)
        if np.any(out):
            k = _first(out)
            v = float(np.ravel(q[..., j])[k])
            raise KinematicsError(
                leg, kind, f"needs {math.degrees(v):.1f} deg, past its limit "
                f"[{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg", k)


@dataclass(frozen=True)
class _LegConstants:
    """Per-robot arrays the whole-body kinematics reuse on every call."""

    pos: np.ndarray  # (6, 3) coxa positions in base_link
    rot: np.ndarray  # (6, 3, 3) rotations leg -> base_link
    lo: np.ndarray  # (3,) lower joint limits less the tolerance (coxa, femur, tibia)
    hi: np.ndarray  # (3,) upper joint limits plus the tolerance


_CONSTANTS: dict[int, tuple[RobotModel, _LegConstants]] = {}


def _constants(robot: RobotModel) -> _LegConstants:
    """The robot's _LegConstants, computed once (the cache holds the robot, so ids stay unique)."""
    hit = _CONSTANTS.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    pos = np.array([[leg.x, leg.y, 0.0] for leg in robot.legs])
    rot = np.array([rotation_rpy(0.0, 0.0, leg.yaw) for leg in robot.legs])
    lo = np.array([robot.limits[kind][0] - 1e-9 for kind in JOINT_KINDS])
    hi = np.array([robot.limits[kind][1] + 1e-9 for kind in JOINT_KINDS])
    for a in (pos, rot, lo, hi):
        a.flags.writeable = False
    if len(_CONSTANTS) >= 64:
        _CONSTANTS.clear()
    consts = _LegConstants(pos, rot, lo, hi)
    _CONSTANTS[id(robot)] = (robot, consts)
    return consts


def leg_frames(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Per-leg coxa positions in ``base_link`` (6, 3) and rotations leg->base_link (6, 3, 3)
    (cached per robot: read-only)."""
    consts = _constants(robot)
    return consts.pos, consts.rot


def feet_in_body(robot: RobotModel, joints: np.ndarray) -> np.ndarray:
    """FK of all six legs: foot positions in ``base_link`` (..., 6, 3) for joints (..., 18)."""
    q = np.asarray(joints, dtype=float).reshape(*np.shape(joints)[:-1], 6, 3)
    pos, rot = leg_frames(robot)
    local = leg_fk(robot, q)  # (..., 6, 3)
    return np.matmul(rot, local[..., None])[..., 0] + pos  # per leg: rot @ local


def joints_for_feet_in_body(robot: RobotModel, feet_link: np.ndarray) -> np.ndarray:
    """IK of all six legs for foot positions in ``base_link`` (..., 6, 3) -> joints (..., 18).

    Solved for the six legs at once; the error raised is leg_ik's for the first failing leg
    in LEG_NAMES order, as when solving leg by leg."""
    p = np.asarray(feet_link, dtype=float)
    consts = _constants(robot)
    rot_t = consts.rot.transpose(0, 2, 1)
    local = np.matmul(rot_t, (p - consts.pos)[..., None])[..., 0]  # rot^T (p - coxa)
    q, r, d2, c = _solve_legs(robot, local)
    bad = (r < _EPS) | _out_of_reach(c) | np.any((q < consts.lo) | (q > consts.hi), axis=-1)
    if bad.any():
        for k in np.flatnonzero(bad.reshape(-1, 6).any(axis=0)):  # the first one raises
            _check_leg(robot, LEG_NAMES[k], local[..., k, :], q[..., k, :], r[..., k],
                       d2[..., k], c[..., k])
    return q.reshape(*p.shape[:-2], 18)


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

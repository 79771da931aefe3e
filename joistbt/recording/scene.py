"""Geometry a recording draws: legs from joint angles, rotations as quaternions, a frame's
points, and a motion's planned footholds and swing paths in the world."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import leg_frames
from joistbt.locomotion.motion import Motion
from joistbt.perception.camera import CameraIntrinsics, DepthFrame
from joistbt.perception.cloud import depth_to_points
from joistbt.pose import Pose2D

CLOUD_STRIDE = 8  # every 8th pixel each way: a 320 x 240 frame gives at most 1200 points
SWING_STRIDE = 3  # plan samples (100 Hz) kept per swing path point


def quaternion_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll), rerun's quaternion order."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def leg_strips(robot: RobotModel, joints: np.ndarray) -> np.ndarray:
    """(..., 6, 4, 3) polylines in ``base_link`` for joint angles (..., 18): coxa joint, femur
    joint, knee, foot of each leg (a whole flush's ticks at once costs what one does)."""
    q = np.asarray(joints, dtype=float)
    q = q.reshape(*q.shape[:-1], 6, 3)
    pos, rot = leg_frames(robot)
    c0, s0 = np.cos(q[..., 0]), np.sin(q[..., 0])
    a1, a12 = q[..., 1], q[..., 1] + q[..., 2]
    # radial reach and height of each point along the leg: (..., 6, 4)
    r = np.zeros((*q.shape[:-1], 4))
    z = np.zeros_like(r)
    r[..., 1] = robot.coxa
    r[..., 2] = robot.coxa + robot.femur * np.cos(a1)
    r[..., 3] = r[..., 2] + robot.tibia * np.sin(a12)
    z[..., 2] = robot.femur * np.sin(a1)
    z[..., 3] = z[..., 2] - robot.tibia * np.cos(a12)
    local = np.stack([r * c0[..., None], r * s0[..., None], z], axis=-1)  # (..., 6, 4, 3)
    return local @ rot.transpose(0, 2, 1) + pos[:, None, :]


def subsampled_cloud(frame: DepthFrame, camera_pose: np.ndarray,
                     stride: int = CLOUD_STRIDE) -> np.ndarray:
    """(N, 3) float32 points in ``base_footprint`` from every ``stride``-th pixel each way."""
    intr = frame.intrinsics
    depth = np.ascontiguousarray(frame.image()[::stride, ::stride])
    small = CameraIntrinsics(depth.shape[1], depth.shape[0], intr.fx / stride, intr.fy / stride,
                             intr.cx / stride, intr.cy / stride)
    return depth_to_points(DepthFrame(frame.stamp, depth, small), camera_pose)


def height_colours(points: np.ndarray, top: float = 0.25) -> np.ndarray:
    """(N, 3) uint8: the floor dark blue, ``top`` m and higher yellow."""
    a = np.clip(points[:, 2] / top, 0.0, 1.0)[:, None]
    low, high = np.array([40, 60, 160]), np.array([250, 220, 40])
    return (low * (1.0 - a) + high * a).astype(np.uint8)


@dataclass(frozen=True)
class Plan:
    """A motion's planned footholds (N, 3) and swing paths (list of (M, 3)), in the world."""

    footholds: np.ndarray
    swings: list[np.ndarray]


def motion_plan(motion: Motion, start: Pose2D) -> Plan:
    """Footholds (where a lifted foot comes down) and swing paths of ``motion``, its plan frame
    (base_footprint at its start) placed at the world pose ``start``."""
    feet = np.asarray(motion.feet, dtype=float)  # (N, 6, 3)
    contact = np.asarray(motion.contact, dtype=bool)  # (N, 6)
    world = feet.copy()
    world[..., :2] = start.apply(feet[..., :2].reshape(-1, 2)).reshape((*feet.shape[:-1], 2))
    holds, swings = [], []
    n = len(contact)
    for leg in range(contact.shape[1]):
        up = ~contact[:, leg]
        i = 0
        while i < n:
            if not up[i]:
                i += 1
                continue
            j = i
            while j < n and up[j]:
                j += 1
            first, last = max(i - 1, 0), min(j, n - 1)  # lift-off and touch-down samples
            idx = np.unique(np.r_[np.arange(first, last, SWING_STRIDE), last])
            swings.append(world[idx, leg])
            holds.append(world[last, leg])
            i = j
    footholds = np.array(holds, dtype=float).reshape(-1, 3)
    return Plan(footholds, swings)

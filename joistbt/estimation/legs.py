"""Leg odometry: the body's motion from the servos' reported joint positions and loads.

Feet in stance do not move in the world, so between two joint states the body moved by
the rigid transform that carries the stance feet back onto themselves. A foot is in stance
when its femur servo bears load (a swinging leg holds only its own weight, a standing one
a share of the body's) and it is low, near the lowest foot in the gravity-levelled body
frame. Quantised encoder counts make each foot jitter by a fraction of a millimetre; within
one support phase the jitter telescopes rather than accumulates, since each step's fit is
against the previous state of the same feet. A state pair across the change of support,
with fewer than three feet standing through it, keeps the motion of the period before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import feet_in_body
from joistbt.pose import Pose2D


def rigid_2d(src: np.ndarray, dst: np.ndarray) -> Pose2D:
    """The planar pose T minimising |T(src) - dst| over matched points (N, 2), N >= 2."""
    # Python floats (a handful of points: numpy's per-call cost outweighs the arithmetic),
    # summed in order as numpy's mean and sum do for so few
    a, b = np.asarray(src, dtype=float).tolist(), np.asarray(dst, dtype=float).tolist()
    n = len(a)
    csx, csy = _mean2(a, n)
    cdx, cdy = _mean2(b, n)
    cross = dot = 0.0
    for k, ((sx, sy), (dx, dy)) in enumerate(zip(a, b, strict=True)):
        ax, ay, bx, by = sx - csx, sy - csy, dx - cdx, dy - cdy
        if k == 0:
            cross, dot = ax * by - ay * bx, ax * bx + ay * by
        else:
            cross += ax * by - ay * bx
            dot += ax * bx + ay * by
    yaw = math.atan2(cross, dot)
    c, s = math.cos(yaw), math.sin(yaw)
    return Pose2D(cdx - (c * csx - s * csy), cdy - (s * csx + c * csy), yaw)


def _mean2(points: list[list[float]], n: int) -> tuple[float, float]:
    """Mean of 2-D points, summed first to last."""
    sx, sy = points[0]
    for x, y in points[1:]:
        sx += x
        sy += y
    return sx / n, sy / n


def tilt_from_support(feet: np.ndarray, support: np.ndarray) -> np.ndarray:
    """level <- body rotation (roll and pitch only) that makes the support feet's plane level;
    identity when fewer than three feet support."""
    pts = feet[support]
    if len(pts) < 3:
        return np.eye(3)
    centred = pts - pts.mean(axis=0)
    normal = np.linalg.svd(centred)[2][2]
    if normal[2] < 0:
        normal = -normal
    # rotate ``normal`` (body frame) onto +Z
    axis = np.cross(normal, [0.0, 0.0, 1.0])
    s, c = float(np.linalg.norm(axis)), float(normal[2])
    if s < 1e-9:
        return np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * (kx @ kx)


def on_plane(feet: np.ndarray, support: np.ndarray, tol: float) -> np.ndarray:
    """The feet (6,) within ``tol`` of the least-squares plane through the ``support`` feet
    (the lowest within ``tol`` when fewer than three support)."""
    pts = feet[support]
    if len(pts) < 3:
        return feet[:, 2] <= feet[:, 2].min() + tol
    centre = pts.mean(axis=0)
    normal = np.linalg.svd(pts - centre)[2][2]
    return np.abs((feet - centre) @ normal) <= tol


@dataclass(frozen=True)
class LegStep:
    """One state pair's result: the body's planar motion in the previous body frame, the
    stance feet used, and the body's height above them (m)."""

    motion: Pose2D
    stance: np.ndarray  # (6,) bool
    height: float


class LegOdometry:
    """Planar body motion from successive joint states and the body's tilt."""

    NEAR = 0.008  # m: feet this close to the floor plane may stand (a lifting foot is higher)
    LOW = 0.03  # m: the floor plane is fitted on feet this close to the lowest
    LOAD = 0.12  # N m: a femur bearing less than this holds only its own leg
    SHARE = 0.25  # and a standing femur bears at least this share of the busiest three

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.belly = -robot.body.thickness / 2.0 - 0.005  # m below base_link
        self._feet: np.ndarray | None = None
        self._stance: np.ndarray | None = None
        self._motion = Pose2D()
        self._load: np.ndarray | None = None
        self.steps = 0
        self.skipped = 0

    def feet(self, joints: np.ndarray, level_from_body: np.ndarray | None = None) -> np.ndarray:
        """Foot points (6, 3) in the levelled body frame (base_link rotated level)."""
        f = feet_in_body(self.robot, joints)
        return f if level_from_body is None else f @ np.asarray(level_from_body).T

    def stance(self, feet: np.ndarray, efforts: np.ndarray | None = None) -> np.ndarray:
        """The feet bearing the robot: loaded ones on the floor plane (the plane through the
        three most loaded low feet, so a body roll the levelling missed does not lift a
        side off it); without loads the three lowest and any within 3 mm of them."""
        z = feet[:, 2]
        if efforts is None or not np.all(np.isfinite(efforts)):
            return (z <= np.sort(z)[2] + 0.003) & (z < self.belly)
        femur = np.abs(np.asarray(efforts, dtype=float).reshape(6, 3)[:, 1])
        third, second, first = sorted(femur.tolist())[-3:]
        busy = (third + second + first) / 3  # the busiest three's mean
        loaded = femur >= max(self.LOAD, self.SHARE * busy)
        low = (z <= z.min() + self.LOW) & (z < self.belly)
        ranked = np.flatnonzero(low)[np.argsort(-femur[low])][:3]
        if len(ranked) < 3:
            return loaded & low
        (ax, ay, az), (bx, by, bz), (cx, cy, cz) = feet[ranked].tolist()
        ux, uy, uz, vx, vy, vz = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
        # (b - a) x (c - a) on floats: np.cross costs 30 times the arithmetic
        normal = np.array([uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx])
        length = np.linalg.norm(normal)
        if length < 1e-9:
            return loaded & (z <= z.min() + self.NEAR) & (z < self.belly)
        normal /= length
        a = feet[ranked[0]]
        off = np.abs((feet - a) @ normal)
        return loaded & (off <= self.NEAR) & (z < self.belly)

    def update(self, joints: np.ndarray, level_from_body: np.ndarray | None = None,
               efforts: np.ndarray | None = None,
               planned: np.ndarray | None = None) -> LegStep | None:
        """Fold in one joint state (angles, and the servos' loads when reported) and the feet
        the gait has down (``planned``, when known); the motion since the previous state
        (None for the first)."""
        feet = self.feet(joints, level_from_body)
        stance = self.stance(feet, efforts)
        plan = np.asarray(planned, dtype=bool) if planned is not None else None
        if plan is not None:
            # the gait's own schedule, where the feet agree (on the floor and, when loads
            # come, loaded)
            scheduled = plan & stance
            if scheduled.sum() >= 3:
                stance = scheduled
        load = (np.abs(np.asarray(efforts, dtype=float).reshape(6, 3)[:, 1])
                if efforts is not None else None)
        step = None
        if self._feet is not None and self._stance is not None:
            down = stance & self._stance
            if down.sum() < 3 and load is not None and self._load is not None:
                # across the change of support: the three feet that bore most through it
                low = ((feet[:, 2] <= feet[:, 2].min() + self.NEAR)
                       & (self._feet[:, 2] <= self._feet[:, 2].min() + self.NEAR))
                through = np.where(low, np.minimum(load, self._load), -1.0)
                down = np.zeros(6, dtype=bool)
                down[np.argsort(through)[-3:]] = True
                down &= low
            if down.sum() >= 3:
                motion = rigid_2d(feet[down, :2], self._feet[down, :2])
                self.steps += 1
            else:
                motion = self._motion  # no three feet stood through it: as before
                self.skipped += 1
            self._motion = motion
            height = float(-feet[stance, 2].mean()) if stance.any() else float("nan")
            step = LegStep(motion, stance, height)
        self._feet, self._stance, self._load = feet, stance, load
        return step

    def reset(self) -> None:
        """Forget the previous state: the next one starts afresh."""
        self._feet = self._stance = None
        self._motion = Pose2D()

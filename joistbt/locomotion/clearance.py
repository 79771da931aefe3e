"""Geometric clearance between the robot and a joist, checked on sampled trajectories.

The robot has aligned its heading with the joist's normal and the joist is longer
than the robot is wide (0.83 m against about 0.5 m), so the check is exact in the
side view: the joist is the rectangle [near, far] x [0, height] in the x-z plane of
the plan frame, and every leg segment, foot and the body box are projected on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from joistbt.locomotion.geometry import RobotModel


@dataclass(frozen=True)
class Box2D:
    """An axis-aligned rectangle in the side view (x forward, z up), m."""

    x0: float
    x1: float
    z0: float
    z1: float


def point_box_distance(box: Box2D, p: np.ndarray) -> np.ndarray:
    """Distance from points (..., 2) = (x, z) to the box (0 inside)."""
    dx = np.maximum(np.maximum(box.x0 - p[..., 0], p[..., 0] - box.x1), 0.0)
    dz = np.maximum(np.maximum(box.z0 - p[..., 1], p[..., 1] - box.z1), 0.0)
    return np.hypot(dx, dz)


def segment_box_distance(box: Box2D, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from segments a-b (..., 2) to the box: 0 when they touch or cross it."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ab = b - a
    # sample-free exact: min over the segment's end points and the box corners projected on it,
    # and 0 if the segment crosses the box (Liang-Barsky clip).
    d = np.minimum(point_box_distance(box, a), point_box_distance(box, b))
    cx = np.array([box.x0, box.x0, box.x1, box.x1])  # the four corners, against a trailing
    cz = np.array([box.z0, box.z1, box.z0, box.z1])  # axis of the segments
    ax, az, abx, abz = a[..., 0, None], a[..., 1, None], ab[..., 0, None], ab[..., 1, None]
    len2 = np.maximum(abx * abx + abz * abz, 1e-18)
    t = np.clip(((cx - ax) * abx + (cz - az) * abz) / len2, 0.0, 1.0)
    d = np.minimum(d, np.hypot(ax + t * abx - cx, az + t * abz - cz).min(axis=-1))
    return np.where(_clips(box, a, ab), 0.0, d)


def _clips(box: Box2D, a: np.ndarray, ab: np.ndarray) -> np.ndarray:
    """True where the segment a + t ab, t in [0, 1], meets the box (Liang-Barsky)."""
    lo, hi = np.array([box.x0, box.z0]), np.array([box.x1, box.z1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ta = (lo - a) / ab
        tb = (hi - a) / ab
    parallel = np.abs(ab) < 1e-15
    ok = np.all(~parallel | ((a >= lo) & (a <= hi)), axis=-1)
    t0 = np.where(parallel, -np.inf, np.minimum(ta, tb)).max(axis=-1)
    t1 = np.where(parallel, np.inf, np.maximum(ta, tb)).min(axis=-1)
    return ok & (np.maximum(t0, 0.0) <= np.minimum(t1, 1.0))


def body_box_distances(robot: RobotModel, box: Box2D, body: np.ndarray) -> np.ndarray:
    """Side-view distance (N,) from the body box at poses (N, 6) to the joist box."""
    if len(body) > 1 and np.all(body[1:] == body[0]):  # the body holds still (a step)
        return np.repeat(body_box_distances(robot, box, body[:1]), len(body))
    length, thick = robot.body.length, robot.body.thickness
    x, z, pitch = body[:, 0], body[:, 2], body[:, 4]
    c, s = np.cos(pitch), np.sin(pitch)
    hl, ht = length / 2.0, thick / 2.0
    local = np.array([[-hl, -ht], [hl, -ht], [hl, ht], [-hl, ht]])
    cx = x[:, None] + c[:, None] * local[:, 0] + s[:, None] * local[:, 1]
    cz = z[:, None] - s[:, None] * local[:, 0] + c[:, None] * local[:, 1]
    corners = np.stack([cx, cz], axis=-1)  # (N, 4, 2)
    d = segment_box_distance(box, corners, np.roll(corners, -1, axis=1)).min(axis=1)
    # the joist box wholly inside the body outline also counts as touching
    centre = np.array([(box.x0 + box.x1) / 2, (box.z0 + box.z1) / 2])
    edge = np.roll(corners, -1, axis=1) - corners
    rel = centre - corners
    inside = np.all(edge[..., 0] * rel[..., 1] - edge[..., 1] * rel[..., 0] >= 0, axis=1)
    return np.where(inside, 0.0, d)

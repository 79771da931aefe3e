"""Planar poses: where ``base_footprint`` is in ``world`` (or odom), and their algebra.

Used by perception (latency compensation), locomotion (dead reckoning) and
every backend (odometry), so the rigid 2-D transform is written once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(a: float) -> float:
    """The angle in (-pi, pi]."""
    w = math.remainder(a, 2.0 * math.pi)
    return math.pi if w == -math.pi else w


@dataclass(frozen=True)
class Pose2D:
    """A rigid planar transform: position (m) and heading (rad, CCW from +X)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def compose(self, other: Pose2D) -> Pose2D:
        """``self * other``: ``other`` expressed in this pose's frame, taken to the parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(self.x + c * other.x - s * other.y,
                      self.y + s * other.x + c * other.y,
                      wrap_angle(self.yaw + other.yaw))

    def inverse(self) -> Pose2D:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.yaw))

    def relative_to(self, reference: Pose2D) -> Pose2D:
        """This pose seen from ``reference``: ``reference^-1 * self``."""
        return reference.inverse().compose(self)

    def apply(self, xy: np.ndarray) -> np.ndarray:
        """Map points (N, 2) or (2,) from this pose's frame to the parent frame."""
        pts = np.asarray(xy, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rot = np.array([[c, -s], [s, c]])
        return pts @ rot.T + np.array([self.x, self.y])

    @property
    def yaw_deg(self) -> float:
        return math.degrees(self.yaw)


@dataclass(frozen=True)
class StampedPose:
    """An odometry sample: the pose of ``base_footprint`` in the odometry frame at ``stamp`` (s)."""

    stamp: float
    pose: Pose2D

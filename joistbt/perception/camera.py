"""The depth camera's model: pinhole intrinsics, its mount on the body, and a depth frame.

Frames (docs/design.md section 2): the optical frame is OpenCV's (x right, y down,
z along the view). ``pitch`` is 0 looking straight down and pi/2 looking ahead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# The L515's depth field of view and the report's mount (docs/design.md section 2).
L515_HFOV_DEG = 70.0
L515_VFOV_DEG = 55.0
L515_MIN_RANGE_M = 0.25
L515_MAX_RANGE_M = 9.0


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels for an image of ``width`` x ``height``."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fov(cls, width: int = 640, height: int = 480, hfov_deg: float = L515_HFOV_DEG,
                 vfov_deg: float = L515_VFOV_DEG) -> CameraIntrinsics:
        """Intrinsics of an ideal camera with the given field of view (the L515's by default)."""
        fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        fy = (height / 2.0) / math.tan(math.radians(vfov_deg) / 2.0)
        return cls(width, height, fx, fy, (width - 1) / 2.0, (height - 1) / 2.0)


@dataclass(frozen=True)
class CameraMount:
    """Where the camera sits on the robot, relative to ``base_footprint``.

    ``x`` is ahead of the body centre (0.25 m, the report's offset), ``height``
    above the floor (0.35 m), ``pitch`` in radians (75 deg by default).
    """

    x: float = 0.25
    y: float = 0.0
    height: float = 0.35
    pitch: float = math.radians(75.0)

    def rotation(self) -> np.ndarray:
        """3x3 rotation taking optical-frame vectors to ``base_footprint`` vectors."""
        s, c = math.sin(self.pitch), math.cos(self.pitch)
        x_axis = np.array([0.0, -1.0, 0.0])  # image right is the robot's right (-Y)
        z_axis = np.array([s, 0.0, -c])  # the view direction
        y_axis = np.cross(z_axis, x_axis)  # image down
        return np.column_stack([x_axis, y_axis, z_axis])

    def transform(self) -> np.ndarray:
        """4x4 pose of the optical frame in ``base_footprint``."""
        t = np.eye(4)
        t[:3, :3] = self.rotation()
        t[:3, 3] = (self.x, self.y, self.height)
        return t


@dataclass(frozen=True)
class DepthFrame:
    """One depth image as the camera delivers it.

    ``depth`` is metric range along the optical axis (m, float32, 0 or NaN where
    invalid); ``stamp`` the capture time on the backend's clock (s). The camera's pose
    is not part of the frame: the sensor does not know it. The state estimator gives it
    (``joistbt.estimation``), and ``depth_to_points`` takes it as an argument.
    """

    stamp: float
    depth: np.ndarray
    intrinsics: CameraIntrinsics

    def image(self) -> np.ndarray:
        """The depth image as an array, checked against the intrinsics' size."""
        depth = np.asarray(self.depth)
        intr = self.intrinsics
        if depth.shape != (intr.height, intr.width):
            raise ValueError(f"depth image of shape {depth.shape} does not match the "
                             f"intrinsics ({intr.height}, {intr.width})")
        return depth

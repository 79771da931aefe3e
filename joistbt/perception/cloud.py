"""Stage 1: a depth image to points in ``base_footprint`` (vectorised, no per-pixel Python).

Each pixel's ray (optical z = 1, so depth scales it directly) is cached per
intrinsics; invalid depth (0, NaN, inf, outside the sensor's range) is dropped
first, and only the valid pixels' rays are scaled and moved by the camera pose,
in one ``cv2.transform``. Nothing depends on the pose being the same from one
frame to the next: on a walking robot it never is.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from joistbt.perception.camera import (
    L515_MAX_RANGE_M,
    L515_MIN_RANGE_M,
    CameraIntrinsics,
    DepthFrame,
)


@lru_cache(maxsize=8)
def _rays(intr: CameraIntrinsics) -> np.ndarray:
    """(H*W, 3) float32 optical-frame rays with z = 1, row-major like the depth image."""
    u = (np.arange(intr.width, dtype=np.float64) - intr.cx) / intr.fx
    v = (np.arange(intr.height, dtype=np.float64) - intr.cy) / intr.fy
    rays = np.empty((intr.height, intr.width, 3), dtype=np.float32)
    rays[..., 0] = u[None, :]
    rays[..., 1] = v[:, None]
    rays[..., 2] = 1.0
    rays.flags.writeable = False
    return rays.reshape(-1, 3)


def depth_to_points(frame: DepthFrame, camera_pose: np.ndarray,
                    min_range: float = L515_MIN_RANGE_M,
                    max_range: float = L515_MAX_RANGE_M) -> np.ndarray:
    """(N, 3) float32 points in ``base_footprint`` from ``frame`` seen from ``camera_pose``
    (the 4x4 optical-frame pose in ``base_footprint`` at capture, as the estimator gives it)."""
    intr = frame.intrinsics
    depth = frame.image()
    pose = np.asarray(camera_pose, dtype=np.float64)
    if pose.shape != (4, 4):
        raise ValueError(f"camera_pose must be a 4x4 matrix, found shape {pose.shape}")
    d = depth.reshape(-1).astype(np.float32, copy=False)
    with np.errstate(invalid="ignore"):
        keep = np.flatnonzero((d >= min_range) & (d <= max_range))  # NaN compares False
    optical = np.take(_rays(intr), keep, axis=0)  # np.take: rows, 6 x faster than rays[keep]
    optical *= d.take(keep)[:, None]
    # cv2.transform works in double and rounds once: [R | t] of the pose on every point.
    return cv2.transform(optical.reshape(-1, 1, 3), pose[:3]).reshape(-1, 3)

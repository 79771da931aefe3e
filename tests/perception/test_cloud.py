"""Stage 1: depth image -> points in base_footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.perception import depth_to_points
from joistbt.perception.camera import CameraIntrinsics, CameraMount, DepthFrame


def _floor_depth(intr: CameraIntrinsics, mount: CameraMount) -> np.ndarray:
    """Exact depth (along the optical axis) of the floor z = 0 per pixel; 0 above the horizon."""
    pose = mount.transform()
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], -1)
    dz = rays @ pose[2, :3]
    with np.errstate(divide="ignore"):
        d = np.where(dz < 0, -mount.height / dz, 0.0)
    return d.astype(np.float32)


def test_floor_image_gives_points_on_the_floor():
    intr = CameraIntrinsics.from_fov(64, 48)
    mount = CameraMount()
    depth = _floor_depth(intr, mount)
    depth[depth > 9.0] = 0.0
    pts = depth_to_points(DepthFrame(0.0, depth, intr), mount.transform())
    assert len(pts) == int(((depth >= 0.25) & (depth <= 9.0)).sum())
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=2e-5)


def test_centre_pixel_lands_where_the_optical_axis_meets_the_floor():
    intr = CameraIntrinsics(3, 3, 1.0, 1.0, 1.0, 1.0)
    mount = CameraMount()
    depth = np.zeros((3, 3), np.float32)
    along = mount.height / math.cos(mount.pitch)  # optical axis to the floor
    depth[1, 1] = along
    pts = depth_to_points(DepthFrame(0.0, depth, intr), mount.transform())
    assert pts.shape == (1, 3)
    np.testing.assert_allclose(pts[0], [mount.x + mount.height * math.tan(mount.pitch), 0, 0],
                               atol=1e-5)


def test_invalid_depth_is_dropped():
    intr = CameraIntrinsics(4, 1, 2.0, 2.0, 1.5, 0.0)
    depth = np.array([[0.0, np.nan, np.inf, 1.0]], np.float32)
    pts = depth_to_points(DepthFrame(0.0, depth, intr), CameraMount().transform())
    assert pts.shape == (1, 3)
    depth = np.array([[0.1, 9.5, 2.0, -1.0]], np.float32)  # below min, beyond max, ok, negative
    assert depth_to_points(DepthFrame(0.0, depth, intr), CameraMount().transform()).shape == (1, 3)


def test_shape_mismatch_is_a_value_error():
    intr = CameraIntrinsics.from_fov(8, 6)
    with pytest.raises(ValueError, match="does not match the intrinsics"):
        depth_to_points(DepthFrame(0.0, np.zeros((5, 8), np.float32), intr), np.eye(4))


def test_a_new_camera_pose_every_frame_moves_the_points():
    # Rays (-1, 0, 1), (0, 0, 1), (1, 0, 1) scaled by depth: optical points known exactly.
    intr = CameraIntrinsics(3, 1, 1.0, 1.0, 1.0, 0.0)
    depth = np.array([[1.0, 2.0, 0.5]], np.float32)
    shifted = np.eye(4)
    shifted[:3, 3] = (1.0, 2.0, 3.0)
    turned = np.array([[0.0, -1.0, 0.0, 0.0],  # a quarter turn about z, 0.5 m up
                       [1.0, 0.0, 0.0, 0.0],
                       [0.0, 0.0, 1.0, 0.5],
                       [0.0, 0.0, 0.0, 1.0]])
    expect_shifted = np.array([[0.0, 2.0, 4.0], [1.0, 2.0, 5.0], [1.5, 2.0, 3.5]], np.float32)
    expect_turned = np.array([[0.0, -1.0, 1.5], [0.0, 0.0, 2.5], [0.0, 0.5, 1.0]], np.float32)
    for pose, expected in ((shifted, expect_shifted), (turned, expect_turned),
                           (shifted, expect_shifted)):
        pts = depth_to_points(DepthFrame(0.0, depth, intr), pose)
        assert pts.dtype == np.float32
        np.testing.assert_array_equal(pts, expected)


def test_no_valid_depth_gives_no_points():
    intr = CameraIntrinsics.from_fov(8, 6)
    pts = depth_to_points(DepthFrame(0.0, np.zeros((6, 8), np.float32), intr), np.eye(4))
    assert pts.shape == (0, 3) and pts.dtype == np.float32

"""The floor fit: the camera's true height and tilt above the floor from one depth frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.estimation.floor import FloorFit, fit_floor, level_rotation
from joistbt.perception import depth_to_points
from joistbt.perception.camera import CameraIntrinsics, CameraMount, DepthFrame
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth

INTR = CameraIntrinsics.from_fov(320, 240)
NOMINAL = CameraMount()


def _pose(pitch_error: float = 0.0, roll: float = 0.0, height: float = 0.35) -> np.ndarray:
    """The nominal mount turned by a pitch error and a roll about the optical axis."""
    c, s = math.cos(roll), math.sin(roll)
    pose = CameraMount(height=height, pitch=NOMINAL.pitch + pitch_error).transform()
    pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return pose


def _box_t(origin: np.ndarray, dirs: np.ndarray, box: Box) -> np.ndarray:
    """Ray parameter of each ray's entry into an upright box (slab method); inf if it misses."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])  # world -> box axes
    o = rot @ (origin - np.array([box.x, box.y, 0.0]))
    d = dirs @ rot.T
    lo = np.array([-box.width / 2.0, -box.length / 2.0, 0.0])
    hi = np.array([box.width / 2.0, box.length / 2.0, box.height])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((far >= near) & (near > 0.0), near, np.inf)


def _render(pose: np.ndarray, boxes: tuple[Box, ...] = (), sigma_per_m: float = 0.0,
            holes: float = 0.0, seed: int = 0, intr: CameraIntrinsics = INTR) -> DepthFrame:
    """Exact depth of the floor z = 0 (and boxes on it) from ``pose``; noise along the ray of
    ``sigma_per_m`` per metre of depth; a ``holes`` fraction of pixels NaN and as many 0."""
    rng = np.random.default_rng(seed)
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays = np.stack([(u.ravel() - intr.cx) / intr.fx, (v.ravel() - intr.cy) / intr.fy,
                     np.ones(u.size)], axis=1)
    dirs = rays @ pose[:3, :3].T
    origin = pose[:3, 3]
    with np.errstate(divide="ignore"):
        t = np.where(dirs[:, 2] < 0.0, -origin[2] / dirs[:, 2], np.inf)
    for b in boxes:
        t = np.minimum(t, _box_t(origin, dirs, b))
    t[~np.isfinite(t) | (t > 9.0)] = 0.0
    t = t + rng.standard_normal(t.size) * sigma_per_m * t
    lost = rng.random(t.size)
    t[lost < holes] = np.nan
    t[(lost >= holes) & (lost < 2.0 * holes)] = 0.0
    return DepthFrame(0.0, t.reshape(intr.height, intr.width).astype(np.float32), intr)


def _tilt_deg(fit: FloorFit, pose: np.ndarray) -> float:
    """Angle between the fitted floor normal and the true one, both in the optical frame."""
    return math.degrees(math.acos(min(1.0, float(fit.normal @ pose[2, :3]))))


def test_an_ideal_floor_gives_the_mount_back_exactly():
    fit = fit_floor(_render(NOMINAL.transform()), NOMINAL.transform())
    assert fit is not None
    assert fit.height == pytest.approx(0.35, abs=1e-6)
    assert math.degrees(fit.pitch) == pytest.approx(75.0, abs=1e-4)
    assert math.degrees(fit.roll) == pytest.approx(0.0, abs=1e-4)
    assert fit.rms < 1e-6 and fit.inliers == 120 * 160 - fit_floor_misses()
    np.testing.assert_allclose(fit.camera_pose(NOMINAL.x, NOMINAL.y), NOMINAL.transform(),
                               atol=1e-6)


def fit_floor_misses() -> int:
    """Pixels of the 160x120 subsample whose floor point is out of the L515's range."""
    d = _render(NOMINAL.transform()).depth[::2, ::2]
    return int(np.count_nonzero(~((d >= 0.25) & (d <= 9.0))))


@pytest.mark.parametrize("pitch_deg, roll_deg, height", [
    (2.0, 0.0, 0.35), (-2.0, 1.5, 0.33), (3.0, -2.0, 0.37)])
def test_a_mount_error_is_recovered_through_noise_and_holes(pitch_deg, roll_deg, height):
    true = _pose(math.radians(pitch_deg), math.radians(roll_deg), height)
    frame = _render(true, sigma_per_m=0.0025, holes=0.03, seed=7)
    fit = fit_floor(frame, NOMINAL.transform())  # the robot believes the nominal mount
    assert fit is not None
    assert abs(fit.height - height) < 1e-3
    assert _tilt_deg(fit, true) < 0.1
    assert math.degrees(fit.pitch) == pytest.approx(75.0 + pitch_deg, abs=0.1)
    assert math.degrees(fit.roll) == pytest.approx(roll_deg, abs=0.1)
    # Noise along the rays seen across the floor: 2.5 mm/m * range * (height / range).
    assert 0.0007 < fit.rms < 0.001
    np.testing.assert_allclose(fit.camera_pose(NOMINAL.x, NOMINAL.y), true, atol=2e-3)


def test_joists_and_clutter_do_not_lift_the_floor():
    true = _pose(math.radians(2.0), math.radians(-1.0))
    boxes = (Box(0.75, 0.0, math.radians(20.0), 0.20, 0.05), Box(1.1, 0.1, 0.0, 0.04, 0.04),
             Box(0.55, -0.25, 0.5, 0.06, 0.30, 0.30))  # tall joist, low joist, a crate
    frame = _render(true, boxes, sigma_per_m=0.0025, holes=0.02, seed=3)
    clear = fit_floor(_render(true, sigma_per_m=0.0025, holes=0.02, seed=3), NOMINAL.transform())
    fit = fit_floor(frame, NOMINAL.transform())
    assert fit is not None and clear is not None
    assert abs(fit.height - 0.35) < 1e-3 and _tilt_deg(fit, true) < 0.1
    assert fit.inliers < 0.85 * clear.inliers  # the boxes' pixels are not floor


def test_a_ray_cast_scene_with_a_2_deg_pitch_error_is_recovered():
    # The library's renderer: range-growing noise, dropout and mirror points below the floor.
    true = CameraMount(pitch=NOMINAL.pitch + math.radians(2.0))
    frame = render_depth(Scene([Box(0.9, 0.05, math.radians(25.0), 0.12, 0.045)]),
                         intrinsics=INTR, mount=true, noise=SensorNoise(), seed=5)
    fit = fit_floor(frame, NOMINAL.transform())
    assert fit is not None
    assert abs(fit.height - true.height) < 1e-3 and _tilt_deg(fit, true.transform()) < 0.1
    pose = fit.camera_pose(NOMINAL.x, NOMINAL.y)
    np.testing.assert_allclose(pose, true.transform(), atol=2e-3)
    pts = depth_to_points(frame, pose)
    floor = pts[np.hypot(pts[:, 0] - 0.9, pts[:, 1] - 0.05) > 0.6]
    assert abs(float(np.median(floor[:, 2]))) < 1e-3  # the floor lands on z = 0 again


def test_the_same_frame_gives_the_same_fit_and_seeds_agree_closely():
    frame = _render(_pose(0.03), sigma_per_m=0.0025, holes=0.02, seed=1)
    a = fit_floor(frame, NOMINAL.transform())
    b = fit_floor(frame, NOMINAL.transform())
    c = fit_floor(frame, NOMINAL.transform(), seed=11)
    assert a is not None and b is not None and c is not None
    assert a.height == b.height and np.array_equal(a.normal, b.normal)
    assert abs(a.height - c.height) < 2e-4 and float(a.normal @ c.normal) > math.cos(1e-3)


def test_camera_pose_keeps_up_along_the_normal_and_turns_the_view_by_yaw():
    fit = fit_floor(_render(_pose(0.02, -0.03)), NOMINAL.transform())
    assert fit is not None
    pose = fit.camera_pose(1.0, -0.5, yaw=0.7)
    rot = pose[:3, :3]
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot @ fit.normal, [0.0, 0.0, 1.0], atol=1e-12)
    view = rot[:, 2]
    assert math.atan2(view[1], view[0]) == pytest.approx(0.7, abs=1e-12)
    np.testing.assert_allclose(pose[:3, 3], [1.0, -0.5, fit.height])


def test_level_rotation_looking_straight_down_puts_the_image_top_ahead():
    rot = level_rotation(np.array([0.0, 0.0, -1.0]))
    np.testing.assert_allclose(rot, CameraMount(pitch=0.0).rotation(), atol=1e-12)


@pytest.mark.parametrize("fill", [0.0, np.nan, np.inf])
def test_a_frame_without_valid_depth_gives_none(fill):
    frame = DepthFrame(0.0, np.full((INTR.height, INTR.width), fill, np.float32), INTR)
    assert fit_floor(frame, NOMINAL.transform()) is None


def test_an_empty_image_gives_none():
    intr = CameraIntrinsics(0, 0, 1.0, 1.0, 0.0, 0.0)
    assert fit_floor(DepthFrame(0.0, np.zeros((0, 0), np.float32), intr), np.eye(4)) is None


def test_a_wall_filling_the_view_gives_none():
    # The camera faces a wall 0.5 m away along its view: no surface near the prior's level.
    wall = DepthFrame(0.0, np.full((INTR.height, INTR.width), 0.5, np.float32), INTR)
    assert fit_floor(wall, NOMINAL.transform()) is None


def test_a_floor_tilted_beyond_max_tilt_is_refused():
    frame = _render(_pose(math.radians(10.0)))
    assert fit_floor(frame, NOMINAL.transform(), max_tilt_rad=math.radians(5.0)) is None
    assert fit_floor(frame, NOMINAL.transform()) is not None  # within the default 15 deg


def test_too_few_floor_points_give_none():
    frame = _render(NOMINAL.transform(), intr=CameraIntrinsics.from_fov(40, 30))
    assert fit_floor(frame, NOMINAL.transform()) is None  # 300 pixels at stride 2
    assert fit_floor(frame, NOMINAL.transform(), stride=1, min_inliers=100) is not None


def test_a_depth_image_of_the_wrong_shape_is_a_value_error():
    with pytest.raises(ValueError, match="does not match the intrinsics"):
        fit_floor(DepthFrame(0.0, np.ones((5, 8), np.float32), INTR), NOMINAL.transform())

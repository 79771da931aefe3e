"""Stage 5 and end to end: JoistEstimate, compensation, the detector on ray-cast scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.perception import (
    DetectorConfig,
    ElevationMap,
    JoistDetector,
    JoistEstimate,
    compensate,
    depth_to_points,
)
from joistbt.perception.camera import CameraIntrinsics, CameraMount
from joistbt.perception.joist import EdgeLine
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth
from joistbt.pose import Pose2D

DET = JoistDetector()
MOUNT = CameraMount().transform()  # the pose render_depth sees from by default


def test_estimate_from_a_known_edge():
    e = JoistEstimate.from_edge(np.array([0.8, -0.3]), np.array([0.8, 0.3]), 0.1, None, 2.5)
    assert (e.distance, e.yaw, e.p0, e.p1, e.stamp) == (0.8, 0.0, (0.8, 0.3), (0.8, -0.3), 2.5)
    # Rotated CCW by 30 deg about (0.8, 0): yaw +30, distance 0.8 cos 30.
    a = math.radians(30.0)
    d = np.array([-math.sin(a), math.cos(a)]) * 0.3
    e = JoistEstimate.from_edge(np.array([0.8, 0.0]) + d, np.array([0.8, 0.0]) - d, 0.1, 0.04)
    assert e.yaw == pytest.approx(a) and e.yaw_deg == pytest.approx(30.0)
    assert e.distance == pytest.approx(0.8 * math.cos(a))
    assert e.p0[1] > e.p1[1]
    # Parallel to the heading: +90, never -90.
    e = JoistEstimate.from_edge(np.array([0.5, 0.2]), np.array([1.0, 0.2]), 0.1, None)
    assert e.yaw_deg == pytest.approx(90.0) and e.distance == pytest.approx(0.2)


def test_compensate_is_j_minus_o_and_handles_turning():
    e = JoistEstimate.from_edge(np.array([1.0, 0.3]), np.array([1.0, -0.3]), 0.1, 0.04, 7.0)
    moved = compensate(e, Pose2D(2.0, 1.0, 0.0), Pose2D(2.3, 1.0, 0.0))  # 0.3 m ahead
    assert moved.distance == pytest.approx(0.7) and moved.yaw == pytest.approx(0.0)
    assert (moved.height, moved.width, moved.stamp) == (0.1, 0.04, 7.0)
    turned = compensate(e, Pose2D(0.0, 0.0, 0.0), Pose2D(0.0, 0.0, math.radians(10.0)))
    assert turned.yaw_deg == pytest.approx(-10.0)  # the robot turned left: the joist turns right
    assert turned.distance == pytest.approx(1.0)
    same = compensate(e, Pose2D(1.0, 2.0, 0.5), Pose2D(1.0, 2.0, 0.5))
    assert same.distance == pytest.approx(e.distance) and same.yaw == pytest.approx(e.yaw)


@pytest.mark.parametrize("box", [
    Box(1.0, 0.0, math.radians(30.0), 0.10, 0.04),
    Box(0.9, 0.1, math.radians(-45.0), 0.18, 0.05),
    Box(1.1, -0.1, 0.0, 0.08, 0.06),
], ids=["yaw+30", "yaw-45-tall", "yaw0-low"])
def test_detects_a_joist_in_a_noisy_frame(box):
    frame = render_depth(Scene([box]), seed=3, stamp=12.5)
    e = DET.detect_frame(frame, MOUNT)
    assert e is not None and e.stamp == 12.5
    assert abs(e.yaw - box.yaw) < math.radians(2.0)  # signed: the sign is right
    assert abs(e.distance - box.near_edge_distance()) < 0.02
    assert abs(e.height - box.height) < 0.01
    assert e.width is not None and abs(e.width - box.width) < 0.01


def test_detects_at_the_simulator_resolution():
    box = Box(0.95, -0.05, math.radians(-35.0), 0.10, 0.04)
    intr = CameraIntrinsics.from_fov(320, 240)  # the PyBullet camera's default
    e = DET.detect_frame(render_depth(Scene([box]), intrinsics=intr, seed=4), MOUNT)
    assert e is not None
    assert abs(e.yaw - box.yaw) < math.radians(2.0)
    assert abs(e.distance - box.near_edge_distance()) < 0.02
    assert abs(e.height - box.height) < 0.01


def test_telea_fill_loses_the_width():
    box = Box(1.0, 0.0, math.radians(30.0), 0.10, 0.04)
    pts = depth_to_points(render_depth(Scene([box]), seed=3), MOUNT)
    res = JoistDetector(DetectorConfig(fill="telea")).analyse(pts)
    assert res.estimate is not None and abs(res.estimate.yaw - box.yaw) < math.radians(2.0)
    assert res.estimate.width is None  # the back edge is smeared away


def test_reflections_below_the_floor_make_no_phantom_edges():
    box = Box(1.0, 0.0, 0.0, 0.10, 0.04)
    noise = SensorNoise(reflection=1.0, reflection_reach=0.2)
    pts = depth_to_points(render_depth(Scene([box]), noise=noise, seed=1), MOUNT)
    assert (pts[:, 2] < -0.05).sum() > 500  # plenty of mirrored points below the floor
    res = DET.analyse(pts)
    assert res.estimate is not None
    assert abs(res.estimate.distance - box.near_edge_distance()) < 0.02
    for ln in res.lines:  # every kept line is one of the joist's two faces
        if ln.kept:
            assert min(abs(ln.offset - 0.98), abs(ln.offset - 1.02)) < 0.02


def test_clutter_lower_than_the_filter_is_ignored_and_the_closest_joist_wins():
    near, far = Box(0.85, 0.0, 0.0, 0.10, 0.04), Box(1.15, 0.0, 0.0, 0.18, 0.04)
    low = Box(0.6, 0.3, 0.4, 0.03, 0.15, 0.15)  # 3 cm high: not a joist
    pts = depth_to_points(render_depth(Scene([near, far], clutter=[low]), seed=2), MOUNT)
    e = DET.detect(pts)
    assert e is not None and abs(e.distance - near.near_edge_distance()) < 0.02


def test_detect_from_a_fused_map():
    box = Box(1.0, 0.0, math.radians(-20.0), 0.12, 0.04)
    m = ElevationMap()
    poses = [Pose2D(0.0, 0.0, 0.0), Pose2D(0.2, 0.0, 0.0), Pose2D(0.35, 0.02, 0.05)]
    for k, pose in enumerate(poses):
        m.integrate(depth_to_points(render_depth(Scene([box], robot=pose), seed=k), MOUNT), pose)
    e = DET.detect_map(m, poses[-1], stamp=3.0)
    assert e is not None and e.stamp == 3.0
    local = Box(*poses[-1].inverse().apply(np.array([box.x, box.y])),
                box.yaw - poses[-1].yaw, box.height, box.width)
    assert abs(e.distance - local.near_edge_distance()) < 0.02
    assert abs(e.yaw - local.yaw) < math.radians(2.0)


@pytest.mark.parametrize("points", [
    np.zeros((0, 3)),
    np.full((1000, 3), np.nan),
    np.full((10, 3), np.inf),
    np.array([[5.0, 5.0, 0.1], [-1.0, 0.0, 0.2]]),  # all out of the window
    np.array([[0.8, 0.0, 0.1]]),  # a single point
    np.column_stack([np.random.default_rng(0).uniform(0.25, 1.25, 50000),
                     np.random.default_rng(1).uniform(-0.6, 0.6, 50000),
                     np.random.default_rng(2).normal(0.0, 0.003, 50000)]),  # a flat floor
    np.array([[1, 0, 0], [0, 1, 0]], dtype=np.int64),  # integers are numbers too
], ids=["empty", "all-nan", "inf", "out-of-window", "single", "flat-floor", "ints"])
def test_bad_input_returns_none(points):
    assert DET.detect(points) is None


@pytest.mark.parametrize("bad", [np.zeros((5, 2)), np.zeros(3), np.zeros((2, 3, 1)), [[1, 2]]])
def test_wrong_shape_is_a_value_error_naming_the_shape(bad):
    with pytest.raises(ValueError, match=r"\(N, 3\) array"):
        DET.detect(bad)


def test_config_is_checked():
    with pytest.raises(ValueError, match="fill must be one of occlusion, telea"):
        DetectorConfig(fill="zero")
    with pytest.raises(ValueError, match="forward must be > 0"):
        DetectorConfig(forward=0.0)
    assert DetectorConfig().grid_spec().rows == 100


def test_far_tall_joist_height_with_the_long_crop():
    """2 m away few points reach the top and noise spreads the face over 3-4 cells."""
    det = JoistDetector(DetectorConfig(forward=3.0))  # the report's Test 7 crop
    box = Box(1.8, 0.0, math.radians(20.0), 0.18, 0.04)
    e = det.detect_frame(render_depth(Scene([box]), seed=1), MOUNT)
    assert e is not None
    assert abs(e.height - 0.18) < 0.01
    assert abs(e.distance - box.near_edge_distance()) < 0.02
    assert abs(e.yaw - box.yaw) < math.radians(2.0)


@pytest.mark.parametrize("x, height", [(2.0, 0.10), (2.5, 0.14), (2.0, 0.18)])
def test_far_joists_are_found_with_the_long_crop(x, height):
    """Past 2 m floor rows are 3 cm apart and the face is a ramp wider than the stripe."""
    det = JoistDetector(DetectorConfig(forward=3.0))
    box = Box(x, 0.0, 0.0, height, 0.04)
    e = det.detect_frame(render_depth(Scene([box]), seed=3), MOUNT)
    assert e is not None
    assert abs(e.height - height) < 0.01
    assert abs(e.distance - box.near_edge_distance()) < 0.02


def _front(p0: tuple[float, float], p1: tuple[float, float]) -> EdgeLine:
    a, b = np.array(p0), np.array(p1)
    d = (b - a) / np.hypot(*(b - a))
    n = np.array([-d[1], d[0]])
    off = float(n @ a)
    if off < 0:
        n, off = -n, -off
    return EdgeLine(p0, p1, 0.005, 0.09, 0.101, True, True, off, (float(n[0]), float(n[1])))


def test_a_joist_end_seen_obliquely_is_not_taken_for_its_near_face():
    # a 60 deg joist's near face (0.56 m long) and, meeting its end, the floor edge of the
    # joist's end face, 4 mm closer to the robot (the lines of a simulated frame)
    face = _front((1.235, -0.146), (0.681, 0.179))
    end = _front((0.671, 0.204), (0.792, 0.261))
    assert end.segment_distance() < face.segment_distance()
    est = DET._closest((face, end), 1.0)
    assert est.p0 == pytest.approx((0.681, 0.179)) and est.p1 == pytest.approx((1.235, -0.146))
    assert est.yaw_deg == pytest.approx(59.6, abs=0.1)
    # the same short piece with no longer line at its end is a joist of its own
    alone = DET._closest((end,), 1.0)
    assert alone.p0 == pytest.approx((0.792, 0.261))
    # a short piece continuing the face (within the chain angle) is no end: the two chain
    across = _front((0.681, 0.179), (0.60, 0.226))
    assert not DET._is_end_face(across, [face, across])

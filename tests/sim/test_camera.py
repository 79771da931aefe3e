"""The simulated L515: pinhole-exact floor depth from the true (mis)mounted camera, joists where
the world says, noise, flying pixels, latency. Frames carry no pose: the tests take the
camera's true pose at capture from the simulator (``true_camera_pose``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from joistbt_pybullet import PyBulletBackend
from joistbt_pybullet.noise import depth_edges

from joistbt.perception.camera import CameraMount
from joistbt.world import parse_world


def floor_depth_pinhole(frame, pose: np.ndarray) -> np.ndarray:
    """Axial depth of the plane z = 0 of base_footprint for each pixel, by the pinhole model,
    seen from ``pose`` (the optical frame in base_footprint)."""
    k = frame.intrinsics
    u, v = np.meshgrid(np.arange(k.width), np.arange(k.height))
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(u.shape)], -1)
    rot, origin = pose[:3, :3], pose[:3, 3]
    dz = rays @ rot[2]
    with np.errstate(divide="ignore"):
        return np.where(dz < 0, -origin[2] / dz, np.inf)


def points_in_footprint(frame, pose: np.ndarray) -> np.ndarray:
    """Valid pixels as (N, 3) points in base_footprint, seen from ``pose``."""
    k = frame.intrinsics
    v, u = np.nonzero(frame.depth > 0)
    z = frame.depth[v, u].astype(float)
    cam = np.stack([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z], -1)
    return cam @ pose[:3, :3].T + pose[:3, 3]


def latest(b: PyBulletBackend):
    """The latest frame and the camera's true pose when it was captured."""
    frame = b.depth_frame()
    pose = b.true_camera_pose(frame.stamp)
    assert pose is not None
    return frame, pose


@pytest.mark.parametrize("resolution", [(320, 240), (640, 480), (1024, 768)])
def test_flat_floor_matches_the_pinhole_model(resolution, quiet):
    w, h = resolution
    world = quiet(f"joists: []\ncamera: {{resolution: [{w}, {h}], rate_hz: 5}}")
    with PyBulletBackend(world, settle_s=0.3) as b:
        frame, pose = latest(b)
        assert frame.depth.shape == (h, w)
        assert frame.intrinsics.fx == pytest.approx((w / 2) / math.tan(math.radians(35)))
        expected = floor_depth_pinhole(frame, pose)
        valid = frame.depth > 0
        # the upper rows look past 9 m or above the horizon: no return, as on the L515
        assert not valid[0].any() and valid[-1].all()
        err = np.abs(frame.depth[valid] - expected[valid])
        assert err.max() < 0.002
        assert valid.sum() > 0.6 * w * h


def test_frames_carry_no_pose_and_are_seen_from_the_mount_on_the_true_body(quiet):
    # settled past the second frame (3 Hz): the first is taken as the robot is set down
    with PyBulletBackend(quiet(), settle_s=0.4) as b:
        frame, pose = latest(b)
        assert not hasattr(frame, "camera_pose")
        truth = b.ground_truth()
        # 0.25 m ahead of and 0.20 m above base_link, looking 75 deg up from straight down
        assert pose[0, 3] == pytest.approx(0.25, abs=0.002)
        assert pose[2, 3] == pytest.approx(truth.body_height + 0.20, abs=0.002)
        view = pose[:3, 2]
        assert math.degrees(math.acos(-view[2])) == pytest.approx(75.0, abs=0.3)
        assert pose[:3, 0] == pytest.approx([0, -1, 0], abs=0.01)  # image right = robot right


def test_the_mount_error_is_rendered_and_the_nominal_mount_no_longer_fits(quiet):
    world = quiet("joists: []\ncamera: {rate_hz: 5, mount_pitch_error_deg: 3, "
                  "mount_roll_error_deg: 2}")
    with PyBulletBackend(world, settle_s=0.4) as b:
        frame, pose = latest(b)
        truth = b.ground_truth()
    view = pose[:3, 2]
    assert math.degrees(math.acos(-view[2])) == pytest.approx(78.0, abs=0.3)
    # rolled 2 deg about the view: image right tilts out of the floor plane
    assert math.degrees(math.asin(pose[2, 0])) == pytest.approx(-2.0, abs=0.3)
    valid = frame.depth > 0
    err = np.abs(frame.depth - floor_depth_pinhole(frame, pose))[valid]
    assert err.max() < 0.002
    # what the robot believes, the nominal 75 deg mount at the true height, misses by far
    nominal = CameraMount(x=0.25, height=truth.body_height + 0.20).transform()
    believed = floor_depth_pinhole(frame, nominal)
    assert np.nanmax(np.abs(frame.depth - believed)[valid & np.isfinite(believed)]) > 0.1


def test_joist_is_where_the_world_file_says(quiet):
    world = quiet("joists:\n  - {x: 0.9, y: 0.1, yaw_deg: 30, height: 0.10, width: 0.04, "
                        "length: 0.83}")
    with PyBulletBackend(world, settle_s=0.3) as b:
        j = world.joists[0]
        (ax, ay), (lx, ly) = j.axes()
        inside, outside = [], []
        for along in (-0.4, 0.0, 0.4):
            for across, bucket in ((0.0, inside), (0.015, inside), (0.03, outside),
                                   (-0.03, outside)):
                x = j.x + across * ax + along * lx
                y = j.y + across * ay + along * ly
                bucket.append(([x, y, 1.0], [x, y, -0.1]))
        for bucket, height in ((inside, 0.10), (outside, 0.0)):
            hits = b.client.rayTestBatch([f for f, _ in bucket], [t for _, t in bucket])
            for hit in hits:
                assert hit[3][2] == pytest.approx(height, abs=1e-4)
        # and the camera sees its top: points 0.10 m high lie on the joist's footprint
        pts = points_in_footprint(*latest(b))
        top = pts[np.abs(pts[:, 2] - 0.10) < 0.004]
        assert len(top) > 50
        rel = top[:, :2] - (j.x, j.y)  # the robot stands at the origin with yaw 0
        assert np.abs(rel @ (ax, ay)).max() <= 0.02 + 0.005
        assert np.abs(rel @ (lx, ly)).max() <= 0.415 + 0.005


def _frame_with(noise: str, seed: int = 0, joist: bool = True):
    joists = ("joists:\n  - {x: 0.9, y: 0.0, height: 0.10, width: 0.04, length: 0.83}"
              if joist else "joists: []")
    world = parse_world(f"{joists}\nnoise: {noise}\n")
    with PyBulletBackend(world, settle_s=0.3, seed=seed) as b:
        return b.depth_frame()


def _frame_and_pose(noise: str):
    world = parse_world("joists:\n  - {x: 0.9, y: 0.0, height: 0.10, width: 0.04, length: 0.83}"
                        f"\nnoise: {noise}\n")
    with PyBulletBackend(world, settle_s=0.3) as b:
        return latest(b)


def test_noise_grows_with_range_and_is_seeded():
    clean = _frame_with("{depth_std_at_1m: 0.0}", joist=False)
    noisy = _frame_with("{depth_std_at_1m: 0.0025}", joist=False)
    again = _frame_with("{depth_std_at_1m: 0.0025}", joist=False)
    other = _frame_with("{depth_std_at_1m: 0.0025}", seed=1, joist=False)
    assert np.array_equal(noisy.depth, again.depth)
    assert not np.array_equal(noisy.depth, other.depth)
    both = (clean.depth > 0) & (noisy.depth > 0)
    d, e = clean.depth[both], noisy.depth[both] - clean.depth[both]
    near, far = (d > 0.8) & (d < 1.2), (d > 2.5) & (d < 3.5)
    assert np.std(e[near]) == pytest.approx(0.0025, rel=0.15)
    assert np.std(e[far]) == pytest.approx(0.0025 * 3.0, rel=0.15)


def test_dropout_and_bias():
    clean = _frame_with("{depth_std_at_1m: 0.0}", joist=False)
    dropped = _frame_with("{depth_std_at_1m: 0.0, dropout: 0.2, bias: 0.01}", joist=False)
    valid = clean.depth > 0
    lost = valid & (dropped.depth == 0)
    assert lost.sum() / valid.sum() == pytest.approx(0.2, abs=0.01)
    kept = valid & (dropped.depth > 0)
    assert np.median(dropped.depth[kept] - clean.depth[kept]) == pytest.approx(0.01, abs=3e-4)


def test_flying_pixels_only_at_depth_edges():
    clean, pose = _frame_and_pose("{depth_std_at_1m: 0.0}")
    flying, _ = _frame_and_pose("{depth_std_at_1m: 0.0, flying_pixels: 1.0}")
    changed = clean.depth != flying.depth
    edges = depth_edges(clean.depth)
    assert edges.sum() > 300  # the joist's top edge against the floor, and its sides
    near = edges.copy()  # within 2 px of an edge's pixels
    for _ in range(2):
        grown = near.copy()
        grown[1:] |= near[:-1]
        grown[:-1] |= near[1:]
        grown[:, 1:] |= near[:, :-1]
        grown[:, :-1] |= near[:, 1:]
        near = grown
    assert changed.sum() > 300 and not (changed & ~near).any()
    # a flying pixel lies between the two sides: between the floor and the joist's top, to
    # within the 1 cm the other side moves between a pixel's ray and its neighbour's
    pts = points_in_footprint(flying, pose)
    v, u = np.nonzero(flying.depth > 0)
    mixed = pts[changed[v, u]]
    assert (mixed[:, 2] > -0.01).all() and (mixed[:, 2] < 0.10 + 0.01).all()
    between = (mixed[:, 2] > 0.01) & (mixed[:, 0] > 0.9 + 0.02 + 0.01)  # in the air behind
    assert between.sum() > 50
    # with no joist there is no edge: nothing flies
    floor = _frame_with("{depth_std_at_1m: 0.0, flying_pixels: 1.0}", joist=False)
    assert np.array_equal(floor.depth, _frame_with("{depth_std_at_1m: 0.0}", joist=False).depth)


def test_reflections_put_points_below_the_floor_in_front_of_the_joist():
    clean = _frame_and_pose("{depth_std_at_1m: 0.0}")
    glossy = _frame_and_pose("{depth_std_at_1m: 0.0, reflections: 1.0}")
    assert (points_in_footprint(*clean)[:, 2] > -0.002).all()
    pts = points_in_footprint(*glossy)
    below = pts[pts[:, 2] < -0.005]
    assert len(below) > 100
    # the joist's mirror image: under its near face, no deeper than its height
    assert below[:, 2].min() >= -0.10 - 0.002
    near_face = 0.9 - 0.02
    assert np.all(np.abs(below[:, 0] - near_face) < 0.05)
    assert np.all(np.abs(below[:, 1]) <= 0.415 + 0.01)


def test_latency_delays_delivery_not_the_stamp(quiet):
    world = quiet("joists: []\nlatency_s: 0.5\ncamera: {rate_hz: 4}")
    with PyBulletBackend(world, settle_s=0.0) as b:
        b.advance(0.45)
        assert b.depth_frame() is None
        b.advance(0.1)
        frame = b.depth_frame()
        assert frame is not None and frame.stamp < 0.01  # the first capture, at the first step
        b.advance(1.0)  # now 1.55 s: the frame captured at 1.0 s arrived at 1.5 s
        assert b.depth_frame().stamp == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(("world", "distance", "yaw_deg", "height"), [
    ("paper-test-1", 1.0, 0.0, 0.10),
    ("paper-test-4", 1.0 * math.cos(math.radians(45)), 45.0, 0.10),  # perpendicular distance
    ("paper-test-3", 1.0, 0.0, 0.18),
])
def test_the_detector_measures_the_paper_joists_from_a_simulated_frame(world, distance, yaw_deg,
                                                                      height):
    from joistbt.perception import DetectorConfig, JoistDetector, depth_to_points

    with PyBulletBackend(world, settle_s=0.5) as b:  # the world's own noise and reflections
        b.advance(0.5)
        frame, pose = latest(b)
    est = JoistDetector(DetectorConfig()).detect(depth_to_points(frame, pose))
    assert est is not None
    assert est.distance == pytest.approx(distance, abs=0.02)
    assert est.yaw_deg == pytest.approx(yaw_deg, abs=2.0)
    assert est.height == pytest.approx(height, abs=0.015)

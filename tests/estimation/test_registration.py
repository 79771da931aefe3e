"""Scan registration: known motions recovered from ray-cast frames, degeneracy detected.

The frames are ray-cast (``joistbt.perception.scenes``) from the nominal mount at robot poses
chosen by the test, with seeded depth noise; the registration sees only the frames, the
camera pose and a prior that is off by a known amount.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.estimation.estimator import EstimatorConfig, StateEstimator
from joistbt.estimation.registration import RegistrationConfig, ScanRegistration
from joistbt.locomotion import load_robot
from joistbt.perception.camera import CameraIntrinsics, CameraMount
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth
from joistbt.pose import Pose2D, StampedPose

INTR = CameraIntrinsics.from_fov(320, 240)
MOUNT = CameraMount()
NOISE = SensorNoise(sigma0=0.001, sigma_per_m=0.0015, sigma_max=0.004, dropout=0.01,
                    reflection=0.0, reflection_reach=0.0)
JOIST = Box(x=1.2, y=0.0, yaw=0.0, height=0.10, width=0.04, length=0.83)
# a box turned 30 deg to the right of the path, a post and a joist along the path on the
# left: x, y and yaw fixed
CLUTTER = (Box(x=1.3, y=-0.35, yaw=math.radians(30), height=0.12, width=0.20, length=0.25),
           Box(x=1.6, y=0.40, yaw=0.0, height=0.15, width=0.08, length=0.08),
           Box(x=1.3, y=0.60, yaw=math.radians(90), height=0.10, width=0.04, length=1.0))
EVERY = RegistrationConfig(every=1)  # the tests hand over exactly the frames to register


def _frame(robot: Pose2D, joists=(), clutter=(), seed: int = 0, stamp: float = 0.0):
    scene = Scene(joists=joists, clutter=clutter, robot=robot)
    return render_depth(scene, intrinsics=INTR, mount=MOUNT, noise=NOISE, seed=seed,
                        stamp=stamp)


def _register(before: Pose2D, after: Pose2D, prior: Pose2D, joists=(), clutter=(),
              config: RegistrationConfig = EVERY):
    """Keyframe at ``before`` (its pose known), then the frame taken at ``after`` registered
    from ``prior``: the registration and the correction the filter makes."""
    scan = ScanRegistration(config)
    camera = MOUNT.transform()
    assert scan.update(_frame(before, joists, clutter, seed=1), camera, before) is None
    correction = scan.update(_frame(after, joists, clutter, seed=2, stamp=0.33), camera, prior)
    return scan, scan.last, correction


def test_a_known_shift_of_a_cluttered_scene_is_recovered() -> None:
    before = Pose2D(0.0, 0.0, 0.0)
    after = Pose2D(0.05, 0.01, math.radians(1.0))  # what the body really did
    prior = Pose2D(0.065, -0.005, math.radians(1.1))  # what the legs and the IMU say
    scan, reg, correction = _register(before, after, prior, (JOIST,), CLUTTER)
    assert reg is not None and reg.converged
    assert len(reg.observed) == 2 and reg.yaw_observed and not reg.degenerate
    found = prior.compose(reg.delta)  # the registration alone
    assert found.x == pytest.approx(after.x, abs=0.002)
    assert found.y == pytest.approx(after.y, abs=0.003)
    assert math.degrees(found.yaw) == pytest.approx(math.degrees(after.yaw), abs=0.15)
    # the filter takes most of it: the legs' error (1.5 cm) is far above the registration's;
    # the heading is the gyro's, and x, y are the registration's given that heading
    assert correction is not None
    fused = prior.compose(correction)
    assert abs(fused.x - after.x) < 0.004 and abs(fused.y - after.y) < 0.004
    assert scan.corrections == 1 and scan.refused == 0


def test_a_bare_floor_has_nothing_to_register() -> None:
    before, after = Pose2D(), Pose2D(0.05, 0.0, 0.0)
    scan, reg, correction = _register(before, after, Pose2D(0.07, 0.01, 0.01))
    assert reg is None and correction is None and scan.registrations == 0


def test_a_bare_floor_registered_anyway_is_degenerate_and_corrects_nothing() -> None:
    config = RegistrationConfig(every=1, min_structure=0)
    before, after, prior = Pose2D(), Pose2D(0.05, 0.0, 0.0), Pose2D(0.07, 0.01, 0.01)
    scan, reg, correction = _register(before, after, prior, config=config)
    assert reg is not None and scan.registrations == 1
    assert reg.degenerate and len(reg.observed) == 0 and not reg.yaw_observed
    assert correction is None and scan.corrections == 0


def test_a_joist_square_to_the_path_fixes_x_not_y() -> None:
    before = Pose2D()
    after = Pose2D(0.05, 0.0, 0.0)
    prior = Pose2D(0.065, 0.02, 0.0)  # 1.5 cm short in x, 2 cm off in y
    _, reg, correction = _register(before, after, prior, (JOIST,))
    assert reg is not None and reg.degenerate
    assert len(reg.observed) == 1 and abs(reg.observed[0][0]) > 0.99  # x only
    assert correction is not None
    fused = prior.compose(correction)
    assert fused.x == pytest.approx(after.x, abs=0.004)
    assert abs(correction.y) < 0.0005  # nothing along the joist: y stays the legs'


def test_the_estimator_corrects_its_pose_and_stream_from_the_capture_on() -> None:
    est = StateEstimator(load_robot(), MOUNT, EstimatorConfig())
    assert est.scan is not None
    est.scan = ScanRegistration(EVERY)
    truth = [Pose2D(0.0, 0.0, 0.0), Pose2D(0.05, 0.01, math.radians(1.0))]
    believed = [truth[0], Pose2D(0.065, -0.005, math.radians(1.05))]
    for i, (t, b) in enumerate(zip(truth, believed, strict=True)):
        est.history.append(StampedPose(i * 0.33, b))
        est.pose = b
        est._register(_frame(t, (JOIST,), CLUTTER, seed=i + 1, stamp=i * 0.33),
                      MOUNT.transform())
    assert est.scan.corrections == 1
    assert abs(est.pose.x - truth[1].x) < 0.004 and abs(est.pose.y - truth[1].y) < 0.004
    assert est.history[-1].pose == est.pose
    assert est.history[0].pose == truth[0]  # before the capture: untouched


def test_pose_at_interpolates_the_stream() -> None:
    est = StateEstimator(load_robot(), MOUNT, EstimatorConfig())
    assert est.pose_at(0.0) is None
    est.history.append(StampedPose(1.0, Pose2D(0.0, 0.0, 0.0)))
    est.history.append(StampedPose(2.0, Pose2D(0.1, -0.2, 0.2)))
    assert est.pose_at(0.5) is None
    mid = est.pose_at(1.25)
    assert mid is not None
    assert (mid.x, mid.y, mid.yaw) == pytest.approx((0.025, -0.05, 0.05))
    assert est.pose_at(3.0) == Pose2D(0.1, -0.2, 0.2)


def test_registration_is_deterministic() -> None:
    a = _register(Pose2D(), Pose2D(0.05, 0.01, 0.0), Pose2D(0.06, 0.0, 0.0), (JOIST,), CLUTTER)
    b = _register(Pose2D(), Pose2D(0.05, 0.01, 0.0), Pose2D(0.06, 0.0, 0.0), (JOIST,), CLUTTER)
    assert a[2] == b[2]
    assert np.array_equal(a[1].information, b[1].information)

"""Planar poses, the camera model and the robot file."""

import math

import numpy as np
import pytest

from joistbt.errors import SourceError
from joistbt.locomotion.geometry import JOINT_NAMES, load_robot
from joistbt.perception.camera import CameraIntrinsics, CameraMount
from joistbt.pose import Pose2D


def test_pose_compose_and_inverse_are_exact():
    a = Pose2D(1.0, 2.0, math.pi / 2)
    b = Pose2D(0.5, 0.0, 0.0)
    c = a.compose(b)
    assert (c.x, c.y) == pytest.approx((1.0, 2.5))
    ident = a.compose(a.inverse())
    assert (ident.x, ident.y, ident.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    r = c.relative_to(a)
    assert (r.x, r.y, r.yaw) == pytest.approx((b.x, b.y, b.yaw), abs=1e-12)
    np.testing.assert_allclose(a.apply(np.array([[0.5, 0.0]])), [[1.0, 2.5]])


def test_l515_intrinsics_match_the_field_of_view():
    k = CameraIntrinsics.from_fov(640, 480)
    assert k.fx == pytest.approx(320 / math.tan(math.radians(35)))
    assert k.fy == pytest.approx(240 / math.tan(math.radians(27.5)))


def test_camera_mount_looks_ahead_and_down():
    mount = CameraMount()
    r = mount.rotation()
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    view = r[:, 2]
    assert math.degrees(math.atan2(view[0], -view[2])) == pytest.approx(75.0)
    np.testing.assert_allclose(r[:, 0], [0.0, -1.0, 0.0])  # image right = robot right
    assert CameraMount(pitch=0.0).rotation()[:, 2] == pytest.approx([0.0, 0.0, -1.0])


def test_default_robot_file_loads_with_its_servo_map():
    robot = load_robot()
    assert (robot.coxa, robot.femur, robot.tibia) == (0.052, 0.082, 0.142)
    assert set(robot.servos) == set(JOINT_NAMES)
    assert sorted(c.id for c in robot.servos.values()) == list(range(1, 19))
    ch = robot.servos["left_front_femur"]
    assert ch.to_counts(0.0, robot.servo) == 512
    assert ch.from_counts(ch.to_counts(0.3, robot.servo), robot.servo) == pytest.approx(
        0.3, abs=robot.servo.rad_per_count)
    assert robot.servo.speed_to_units(0.0) == 1  # never 0, which means "no limit"


def test_robot_file_errors_are_located(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = (load_robot.__globals__["_robot_path"]("phantomx_ax18").read_text()
            .replace("coxa: 0.052", "coxa: -1").replace("tibia: 0.142}", "tibai: 0.142}"))
    bad.write_text(text)
    with pytest.raises(SourceError) as info:
        load_robot(bad)
    text_out = str(info.value)
    assert "segments.coxa: expected a positive number, found -1" in text_out
    assert "unknown key 'tibai'; did you mean 'tibia'?" in text_out

"""The hardware side without a bus: registers, faults, latency timer, odometry, firmware."""

from __future__ import annotations

import math

import numpy as np
import pytest
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.odometry import LegOdometry, rigid_2d
from joistbt_dynamixel.port import latency_timer_warning
from joistbt_dynamixel.virtual_bus import checksum, status_packet
from joistbt_dynamixel.virtual_servo import InjectedFault, VirtualServo

from joistbt.backend import JointState
from joistbt.locomotion import BodyPose, body_ik, load_robot
from joistbt.locomotion.stance import stand_feet
from joistbt.pose import Pose2D

ROBOT = load_robot()


def test_error_byte_and_signed_speed_decoding():
    assert ct.decode_error(0x21) == ["input_voltage", "overload"]
    assert ct.decode_error(0x7F) == ["input_voltage", "angle_limit", "overheating", "range",
                                     "checksum", "overload", "instruction"]
    assert ct.decode_speed(0x400 | 300) == -300 and ct.decode_speed(300) == 300
    assert ct.encode_speed(-300) == 0x400 | 300
    assert ct.GOAL_BLOCK == (30, 4) and ct.STATE_BLOCK == (36, 6) and ct.HEALTH_BLOCK == (42, 2)


def test_status_packet_bytes_match_the_protocol():
    # the e-manual's example: ID 1 answers a ping with no error
    assert status_packet(1, 0) == bytes([0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC])
    assert checksum([0x01, 0x04, 0x02, 0x2B, 0x01]) == 0xCC  # READ temperature of ID 1


def test_fault_specs_parse_and_refuse_nonsense():
    f = InjectedFault.parse("overload:7@1.5")
    assert (f.kind, f.servo_id, f.after, f.count) == ("overload", 7, 1.5, 1)
    assert InjectedFault.parse("corrupt:5x3").count == 3
    with pytest.raises(ValueError, match="KIND one of silent, overload"):
        InjectedFault.parse("melt:3")
    with pytest.raises(ValueError, match=r"e\.g\. overload:7@1\.5"):
        InjectedFault.parse("silent:seven")


def test_latency_timer_warning_names_the_fix(tmp_path):
    dev = tmp_path / "ttyUSB0"
    dev.mkdir()
    (dev / "latency_timer").write_text("16\n")
    msg = latency_timer_warning("/dev/ttyUSB0", sysfs=tmp_path)
    assert msg is not None and "is 16 ms (should be 1 ms)" in msg
    assert f"echo 1 | sudo tee {dev / 'latency_timer'}" in msg
    (dev / "latency_timer").write_text("1\n")
    assert latency_timer_warning("/dev/ttyUSB0", sysfs=tmp_path) is None
    assert latency_timer_warning("/dev/pts/3", sysfs=tmp_path) is None  # not a USB adapter


def test_virtual_servo_moves_at_moving_speed_and_alarm_stops_it():
    s = VirtualServo(1, position=500.0)
    s.write(ct.TORQUE_ENABLE.address, b"\x01")
    s.write(ct.GOAL_POSITION.address, (700).to_bytes(2, "little") + (100).to_bytes(2, "little"))
    s.update(0.0, None)
    s.update(0.5, None)
    rate = 100 * 0.111 * 6.0 * 1023 / 300.0  # counts/s at 100 units
    assert s.position == pytest.approx(500.0 + 0.5 * rate)
    assert s.read(ct.MOVING.address, 1) == (0, b"\x01")
    assert s.write(ct.GOAL_POSITION.address, (1024).to_bytes(2, "little")) == ct.ERROR_RANGE
    s.faults.append(InjectedFault("overload", 1, after=0.1))
    s.update(0.61, motion_start=0.5)
    held = s.position
    s.update(1.0, motion_start=0.5)
    assert s.position == held and s.get(ct.TORQUE_LIMIT) == 0
    assert s.read(ct.PRESENT_POSITION.address, 2)[0] == ct.ERROR_OVERLOAD
    assert s.action() == ct.ERROR_OVERLOAD | ct.ERROR_INSTRUCTION  # ACTION without REG_WRITE


def test_rigid_2d_recovers_a_pose():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0], [1.0, 1.0]])
    t = Pose2D(0.3, -0.2, 0.4)
    got = rigid_2d(pts, t.apply(pts))
    assert (got.x, got.y, got.yaw) == pytest.approx((0.3, -0.2, 0.4))


def test_leg_odometry_follows_a_body_shift_over_planted_feet():
    odo = LegOdometry(ROBOT)
    feet = stand_feet(ROBOT)  # planted, in the start base_footprint
    for k, (x, yaw) in enumerate([(0.0, 0.0), (0.01, 0.0), (0.02, 0.02), (0.03, 0.05)]):
        body = Pose2D(x, 0.005 * k, yaw)
        local = np.column_stack([body.inverse().apply(feet[:, :2]), feet[:, 2]])
        q = body_ik(ROBOT, local, BodyPose(height=ROBOT.stance.height))
        odo.update(JointState(float(k), q, np.zeros(18), np.zeros(18)))
    pose = odo.latest().pose
    assert (pose.x, pose.y, pose.yaw) == pytest.approx((0.03, 0.015, 0.05), abs=1e-9)
    assert math.isclose(odo.latest().stamp, 3.0)


def test_realsense_depth_is_metres_with_nan_holes_and_the_mount_pose():
    from joistbt_dynamixel.realsense import depth_frame_from

    from joistbt.perception.camera import CameraIntrinsics, CameraMount

    raw = np.array([[0, 1000], [4000, 250]], dtype=np.uint16)
    intr = CameraIntrinsics(2, 2, 1.0, 1.0, 0.5, 0.5)
    frame = depth_frame_from(raw, 0.00025, intr, 3.5, CameraMount())
    assert frame.depth.dtype == np.float32 and np.isnan(frame.depth[0, 0])
    assert frame.depth[0, 1] == pytest.approx(0.25) and frame.depth[1, 0] == pytest.approx(1.0)
    assert frame.stamp == 3.5 and np.allclose(frame.camera_pose, CameraMount().transform())


def test_realsense_missing_extra_or_camera_is_said_plainly():
    from joistbt_dynamixel.realsense import RealSenseCamera

    from joistbt.errors import JoistbtError

    with pytest.raises(JoistbtError) as err:
        RealSenseCamera(clock=lambda: 0.0).start()
    msg = str(err.value)
    # without pyrealsense2: how to install it; with it but no camera plugged in: that
    assert ("pip install 'joistbt[realsense]'" in msg) or msg.startswith(
        "no RealSense camera found")


@pytest.mark.parametrize("move, want", [
    ("walk", (0.20, 0.0, 0.0)), ("turn", (0.0, 0.0, 0.5)), ("sidestep", (0.0, 0.12, 0.0))])
def test_leg_odometry_reckons_the_gaits_at_the_control_rate(move, want):
    from joistbt.locomotion import sidestep, stand_pose, turn, walk

    make = {"walk": lambda: walk(ROBOT, 0.20, start=stand_pose(ROBOT)),
            "turn": lambda: turn(ROBOT, 0.5, start=stand_pose(ROBOT)),
            "sidestep": lambda: sidestep(ROBOT, 0.12, start=stand_pose(ROBOT))}
    motion = make[move]()
    odo = LegOdometry(ROBOT)
    for t in motion.sample_times(25.0):
        odo.update(JointState(float(t), motion.joints(t), np.zeros(18), np.zeros(18)))
    pose = odo.latest().pose
    assert (pose.x, pose.y, pose.yaw) == pytest.approx(want, abs=5e-4)
    assert odo.skipped == 0


def test_virtual_servo_overheating_shuts_down_and_low_voltage_does_not():
    hot = VirtualServo(2, position=500.0, faults=[InjectedFault("overheating", 2, after=0.2)])
    hot.write(ct.TORQUE_ENABLE.address, b"\x01")
    hot.write(ct.GOAL_POSITION.address, (700).to_bytes(2, "little") + (100).to_bytes(2, "little"))
    hot.update(0.0, motion_start=0.0)
    hot.update(0.1, motion_start=0.0)
    assert hot.get(ct.TORQUE_LIMIT) == 1023 and hot.read(ct.MOVING.address, 1) == (0, b"\x01")
    hot.update(0.25, motion_start=0.0)
    held = hot.position
    hot.update(0.5, motion_start=0.0)
    assert hot.position == held and hot.get(ct.TORQUE_LIMIT) == 0  # alarm shutdown
    assert hot.read(ct.PRESENT_TEMPERATURE.address, 1) == (ct.ERROR_OVERHEATING, bytes([80]))
    flat = VirtualServo(3, position=500.0, faults=[InjectedFault("low_voltage", 3)])
    flat.write(ct.TORQUE_ENABLE.address, b"\x01")
    flat.update(0.1, motion_start=None)
    # input voltage is not in the default Alarm Shutdown (36): reported, torque stays
    assert flat.read(ct.PRESENT_VOLTAGE.address, 1) == (ct.ERROR_INPUT_VOLTAGE, bytes([55]))
    assert flat.get(ct.TORQUE_LIMIT) == 1023


def test_leg_odometry_keeps_most_of_a_step_across_a_late_tick():
    from joistbt.locomotion import stand_pose, walk

    motion = walk(ROBOT, 0.20, start=stand_pose(ROBOT))
    odo = LegOdometry(ROBOT)
    for t in motion.sample_times(5.0):  # ticks 0.2 s apart span each change of support
        odo.update(JointState(float(t), motion.joints(t), np.zeros(18), np.zeros(18)))
    assert odo.latest().pose.x == pytest.approx(0.20, abs=0.01)  # 0.16 without the fallback
    assert odo.skipped == 0

"""The hardware side without a bus: registers, faults, latency timer, firmware, camera."""

from __future__ import annotations

import numpy as np
import pytest
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.port import latency_timer_warning
from joistbt_dynamixel.virtual_bus import checksum, status_packet
from joistbt_dynamixel.virtual_servo import InjectedFault, VirtualServo

from joistbt.locomotion import load_robot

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


def test_realsense_depth_is_metres_with_nan_holes():
    from joistbt_dynamixel.realsense import depth_frame_from

    from joistbt.perception.camera import CameraIntrinsics

    raw = np.array([[0, 1000], [4000, 250]], dtype=np.uint16)
    intr = CameraIntrinsics(2, 2, 1.0, 1.0, 0.5, 0.5)
    frame = depth_frame_from(raw, 0.00025, intr, 3.5)
    assert frame.depth.dtype == np.float32 and np.isnan(frame.depth[0, 0])
    assert frame.depth[0, 1] == pytest.approx(0.25) and frame.depth[1, 0] == pytest.approx(1.0)
    assert frame.stamp == 3.5 and frame.intrinsics == intr


def test_realsense_missing_extra_or_camera_is_said_plainly():
    from joistbt_dynamixel.realsense import RealSenseCamera

    from joistbt.errors import JoistbtError

    with pytest.raises(JoistbtError) as err:
        RealSenseCamera(clock=lambda: 0.0).start()
    msg = str(err.value)
    # without pyrealsense2: how to install it; with it but no camera plugged in: that
    assert ("pip install 'joistbt[realsense]'" in msg) or msg.startswith(
        "no RealSense camera found")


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

"""The L515's IMU and depth through the RealSense callback, with fake pyrealsense2 frames."""

from __future__ import annotations

import threading
from types import SimpleNamespace

import numpy as np
import pytest
from joistbt_dynamixel.realsense import (
    ImuPairing,
    MotionReading,
    RealSenseCamera,
    extrinsic_rotation,
)

from joistbt.errors import JoistbtError
from joistbt.perception.camera import CameraIntrinsics

# IMU axes to depth optical axes: 90 deg about the view axis (IMU x is image down)
R_DEPTH_FROM_IMU = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


class FakeRs:
    """The few pyrealsense2 names the camera code reads."""

    stream = SimpleNamespace(depth="depth", accel="accel", gyro="gyro")
    timestamp_domain = SimpleNamespace(hardware_clock="hw", global_time="global",
                                       system_time="system")


class MotionFrame:
    def __init__(self, stream: str, xyz: tuple[float, float, float], ms: float = 0.0,
                 domain: str = "hw") -> None:
        self.stream, self.xyz, self.ms, self.domain = stream, xyz, ms, domain

    def is_motion_frame(self) -> bool:
        return True

    def is_frameset(self) -> bool:
        return False

    def get_profile(self):
        return SimpleNamespace(stream_type=lambda: self.stream)

    def as_motion_frame(self):
        x, y, z = self.xyz
        return SimpleNamespace(get_motion_data=lambda: SimpleNamespace(x=x, y=y, z=z))

    def get_timestamp(self) -> float:
        return self.ms

    def get_frame_timestamp_domain(self) -> str:
        return self.domain


class DepthFrameSet(MotionFrame):
    def __init__(self, raw: np.ndarray) -> None:
        super().__init__("depth", (0.0, 0.0, 0.0))
        self.raw = raw

    def is_motion_frame(self) -> bool:
        return False

    def is_frameset(self) -> bool:
        return True

    def as_frameset(self):
        depth = SimpleNamespace(get_data=lambda: self.raw)
        return SimpleNamespace(get_depth_frame=lambda: depth)


def fake_profile():
    """A started pipeline's profile: depth scale, intrinsics, gyro-to-depth extrinsics."""
    extr = SimpleNamespace(rotation=R_DEPTH_FROM_IMU.flatten(order="F").tolist(),
                           translation=[0.005, -0.011, -0.006])
    intr = SimpleNamespace(width=4, height=2, fx=3.0, fy=3.0, ppx=1.5, ppy=0.5)
    depth = SimpleNamespace(as_video_stream_profile=lambda: SimpleNamespace(
        get_intrinsics=lambda: intr))
    gyro = SimpleNamespace(get_extrinsics_to=lambda to: extr if to is depth else None)
    sensor = SimpleNamespace(get_depth_scale=lambda: 0.00025)
    return SimpleNamespace(get_device=lambda: SimpleNamespace(first_depth_sensor=lambda: sensor),
                           get_stream=lambda s: {"depth": depth, "gyro": gyro}[s])


def started_camera(clock) -> RealSenseCamera:
    camera = RealSenseCamera(clock=clock)
    camera._rs = FakeRs
    camera.configure(fake_profile())
    return camera


def test_extrinsics_are_read_column_major():
    extr = SimpleNamespace(rotation=[0, 1, 0, -1, 0, 0, 0, 0, 1])  # columns of R
    assert np.array_equal(extrinsic_rotation(extr), R_DEPTH_FROM_IMU)
    with pytest.raises(JoistbtError, match="expected 9 rotation entries"):
        extrinsic_rotation(SimpleNamespace(rotation=[1, 0, 0]))


def test_motion_frames_become_imu_samples_in_the_depth_optical_frame():
    now = [10.0]
    camera = started_camera(lambda: now[0])
    assert np.array_equal(camera.pairing.to_depth, R_DEPTH_FROM_IMU)
    camera.on_frame(MotionFrame("gyro", (0.1, 0.0, 0.0)))  # no accel yet: nothing to pair
    # at rest the accelerometer reads the specific force, up: -y in the optical frame
    camera.on_frame(MotionFrame("accel", (-9.81, 0.0, 0.0)))
    now[0] = 10.005
    camera.on_frame(MotionFrame("gyro", (0.0, 0.2, 0.0)))
    now[0] = 10.010
    camera.on_frame(MotionFrame("gyro", (0.0, 0.0, -0.3)))
    samples = camera.imu_samples()
    assert [s.stamp for s in samples] == [10.005, 10.010]  # arrival: device clock domain
    assert samples[0].accel == pytest.approx([0.0, -9.81, 0.0])
    assert samples[0].gyro == pytest.approx([-0.2, 0.0, 0.0])  # IMU y is image left
    assert samples[1].gyro == pytest.approx([0.0, 0.0, -0.3])
    assert samples[1].accel == pytest.approx(samples[0].accel)  # the latest accel, again
    assert camera.imu_samples() == []  # drained
    assert camera.errors == 0


def test_host_time_stamps_are_moved_back_by_their_age(monkeypatch):
    camera = started_camera(lambda: 50.0)
    monkeypatch.setattr("joistbt_dynamixel.realsense.time.time", lambda: 1000.0)
    camera.on_frame(MotionFrame("accel", (0.0, 0.0, 9.81), ms=999_990.0, domain="global"))
    camera.on_frame(MotionFrame("gyro", (0.0, 0.0, 0.0), ms=999_980.0, domain="global"))
    (sample,) = camera.imu_samples()
    assert sample.stamp == pytest.approx(50.0 - 0.020)


def test_depth_framesets_come_through_the_same_callback():
    camera = started_camera(lambda: 7.0)
    raw = np.array([[0, 4000, 4000, 8000], [4000, 4000, 0, 4000]], dtype=np.uint16)
    camera.on_frame(DepthFrameSet(raw))
    frame = camera.latest()
    assert frame is not None and frame.stamp == 7.0 and camera.frames == 1
    assert frame.intrinsics == CameraIntrinsics(4, 2, 3.0, 3.0, 1.5, 0.5)
    assert np.isnan(frame.depth[0, 0]) and frame.depth[0, 3] == pytest.approx(2.0)


def test_a_broken_frame_is_counted_not_raised_into_the_sdk_thread():
    camera = started_camera(lambda: 0.0)
    camera.on_frame(MotionFrame("infrared", (0.0, 0.0, 0.0)))  # neither accel nor gyro
    assert camera.errors == 1 and camera.imu_samples() == []


def test_pairing_loses_nothing_while_drained_from_another_thread():
    pairing = ImuPairing(np.eye(3))
    pairing.add(MotionReading("accel", 0.0, np.array([0.0, -9.81, 0.0])))
    n = 3000

    def produce() -> None:
        for i in range(n):
            pairing.add(MotionReading("gyro", i * 0.005, np.array([0.0, 0.0, float(i)])))

    producer = threading.Thread(target=produce)
    producer.start()
    got = []
    while producer.is_alive():
        got.extend(pairing.drain())
    producer.join()
    got.extend(pairing.drain())
    assert [s.gyro[2] for s in got] == [float(i) for i in range(n)]  # all, in order
    assert pairing.dropped == 0


def test_rates_the_l515_does_not_offer_are_refused_before_streaming(monkeypatch):
    devices = [SimpleNamespace(get_info=lambda _what: "Intel RealSense L515")]
    rs = SimpleNamespace(context=lambda: SimpleNamespace(query_devices=lambda: devices),
                         camera_info=SimpleNamespace(name="name"))
    monkeypatch.setattr("joistbt_dynamixel.realsense.import_realsense", lambda: rs)
    with pytest.raises(JoistbtError, match=r"gyro 100 Hz not offered by the L515"):
        RealSenseCamera(gyro_hz=100).start(lambda: 0.0)

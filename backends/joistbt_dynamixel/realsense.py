"""The Intel RealSense L515 as the backend's depth camera (optional extra ``joistbt[realsense]``).

One pipeline streams depth (z16) and the motion module's accelerometer and gyro
(MOTION_XYZ32F) into a callback on librealsense's thread, so the control loop never
blocks: ``latest()`` gives the newest depth frame (metres, the stream's own
intrinsics, the capture time on the backend's clock) and ``imu_samples()`` drains
the IMU samples, rotated into the depth optical frame with the device's own
motion-to-depth extrinsics. The L515 was dropped from librealsense at 2.55, so the
extra pins 2.50-2.54.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.perception.camera import CameraIntrinsics, DepthFrame
from joistbt.sensors import ImuSample

INSTALL_HINT = ("pip install 'joistbt[realsense]' (pyrealsense2 2.50-2.54: the L515 was "
                "dropped at 2.55)")
L515_ACCEL_HZ = (100, 200, 400)  # the rates its motion module offers
L515_GYRO_HZ = (200, 400)
IMU_BUFFER = 4000  # samples kept undrained (10 s at 400 Hz); older ones are dropped


def import_realsense() -> Any:
    """pyrealsense2, or a JoistbtError saying how to get it."""
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        raise JoistbtError(f"the RealSense camera needs the optional extra: {INSTALL_HINT}; "
                           f"import failed: {exc}") from None
    return rs


def depth_frame_from(raw: np.ndarray, depth_scale: float, intrinsics: CameraIntrinsics,
                     stamp: float) -> DepthFrame:
    """A DepthFrame from a z16 image: metres as float32, NaN where the camera saw nothing."""
    depth = raw.astype(np.float32) * np.float32(depth_scale)
    depth[raw == 0] = np.nan
    return DepthFrame(stamp=stamp, depth=depth, intrinsics=intrinsics)


def extrinsic_rotation(extrinsics: Any) -> np.ndarray:
    """The 3x3 rotation of an ``rs.extrinsics`` (librealsense stores it column-major):
    it takes vectors in the "from" stream's axes to the "to" stream's axes."""
    r = np.asarray(list(extrinsics.rotation), dtype=float)
    if r.shape != (9,):
        raise JoistbtError(f"RealSense extrinsics: expected 9 rotation entries, found {r.size}")
    return r.reshape(3, 3, order="F")


@dataclass(frozen=True)
class MotionReading:
    """One accelerometer or gyro reading as the motion module gave it, stamped on the
    backend clock: ``kind`` "accel" (m/s^2) or "gyro" (rad/s), ``xyz`` in its own axes."""

    kind: str
    stamp: float
    xyz: np.ndarray


class ImuPairing:
    """Accel and gyro readings (different rates) turned into ImuSamples in the depth optical
    frame: one sample at each gyro reading, with the latest accel reading before it.

    The rotation ``to_depth`` is the device's motion-to-depth extrinsic; the translation is
    left out (the lever arm adds at most centripetal terms of a few mm/s^2 at the joist
    crawl's turn rates). Thread-safe: the SDK's thread adds, the control loop drains.
    """

    def __init__(self, to_depth: np.ndarray, maxlen: int = IMU_BUFFER) -> None:
        self.to_depth = np.asarray(to_depth, dtype=float)
        if self.to_depth.shape != (3, 3):
            raise JoistbtError(f"IMU extrinsics: expected a 3x3 rotation, found "
                               f"{self.to_depth.shape}")
        self._accel: np.ndarray | None = None
        self._samples: deque[ImuSample] = deque(maxlen=maxlen)
        self._lock = threading.Lock()
        self.dropped = 0  # samples lost because nobody drained them

    def add(self, reading: MotionReading) -> ImuSample | None:
        """Take one reading; returns the sample it completed (a gyro after an accel), if any."""
        vec = self.to_depth @ np.asarray(reading.xyz, dtype=float)
        if reading.kind == "accel":
            self._accel = vec
            return None
        if reading.kind != "gyro":
            raise JoistbtError(f"IMU: unknown motion stream '{reading.kind}' "
                               "(expected accel or gyro)")
        if self._accel is None:
            return None  # no accel yet: the first gyro readings have nothing to pair with
        sample = ImuSample(reading.stamp, self._accel.copy(), vec)
        with self._lock:
            if len(self._samples) == self._samples.maxlen:
                self.dropped += 1
            self._samples.append(sample)
        return sample

    def drain(self) -> list[ImuSample]:
        """The samples since the previous drain, oldest first."""
        with self._lock:
            out = list(self._samples)
            self._samples.clear()
        return out


def host_stamp(frame: Any, rs: Any, now: float, wall: float) -> float:
    """Capture time of an rs frame on the backend clock (``now`` read at arrival, ``wall``
    the host's time.time() then): the device stamp if it is in host time, else arrival."""
    domain = frame.get_frame_timestamp_domain()
    if domain in (rs.timestamp_domain.global_time, rs.timestamp_domain.system_time):
        age = wall - frame.get_timestamp() / 1000.0
        return now - max(0.0, age)
    return now


def motion_reading(frame: Any, rs: Any, stamp: float) -> MotionReading:
    """A MotionReading from an rs motion frame (accel or gyro stream, MOTION_XYZ32F)."""
    kind = frame.get_profile().stream_type()
    if kind == rs.stream.accel:
        name = "accel"
    elif kind == rs.stream.gyro:
        name = "gyro"
    else:
        raise JoistbtError(f"RealSense: motion frame from stream {kind}, expected accel or gyro")
    data = frame.as_motion_frame().get_motion_data()
    return MotionReading(name, stamp, np.array([data.x, data.y, data.z], dtype=float))


class RealSenseCamera:
    """Depth frames and IMU samples from the first RealSense found (an L515 expected)."""

    def __init__(self, clock: Callable[[], float] | None = None, width: int = 640,
                 height: int = 480, fps: int = 30, accel_hz: int = 200, gyro_hz: int = 200,
                 imu: bool = True, serial: str | None = None,
                 warn: Callable[[str], None] | None = None) -> None:
        self.clock = clock or time.monotonic
        self.size = (width, height)
        self.fps = fps
        self.accel_hz = accel_hz
        self.gyro_hz = gyro_hz
        self.imu = imu
        self.serial = serial
        self.warn = warn or (lambda _msg: None)
        self._rs: Any = None
        self._pipeline: Any = None
        self._scale = 0.00025  # the L515's depth unit, until the device says otherwise
        self.intrinsics: CameraIntrinsics | None = None
        self._latest: DepthFrame | None = None
        self.pairing = ImuPairing(np.eye(3))
        self.frames = 0
        self.errors = 0  # frames the callback could not convert
        self._device: Any = None
        self._context: Any = None  # kept: it carries the devices-changed callback
        self._lost: str | None = None

    def start(self, clock: Callable[[], float] | None = None) -> None:
        """Find the camera, enable depth (and accel + gyro), start streaming into the callback."""
        if clock is not None:
            self.clock = clock
        rs = self._rs = import_realsense()
        devices = list(rs.context().query_devices())
        if not devices:
            raise JoistbtError("no RealSense camera found: check the USB-C cable (a USB 3 port), "
                               "or run without --camera")
        names = [d.get_info(rs.camera_info.name) for d in devices]
        if not any("L515" in n for n in names):
            self.warn(f"camera is {', '.join(names)}, not the L515 the mission was tuned for")
        if self.imu and (self.accel_hz not in L515_ACCEL_HZ or self.gyro_hz not in L515_GYRO_HZ):
            raise JoistbtError(f"RealSense IMU: accel {self.accel_hz} Hz / gyro {self.gyro_hz} Hz "
                               f"not offered by the L515 (accel {L515_ACCEL_HZ}, gyro "
                               f"{L515_GYRO_HZ} Hz)")
        config = rs.config()
        if self.serial:
            config.enable_device(self.serial)
        config.enable_stream(rs.stream.depth, self.size[0], self.size[1], rs.format.z16,
                             self.fps)
        if self.imu:
            config.enable_stream(rs.stream.accel, rs.format.motion_xyz32f, self.accel_hz)
            config.enable_stream(rs.stream.gyro, rs.format.motion_xyz32f, self.gyro_hz)
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(config, self.on_frame)
        except RuntimeError as exc:
            what = f"depth {self.size[0]}x{self.size[1]} at {self.fps} fps"
            if self.imu:
                what += f", accel {self.accel_hz} Hz and gyro {self.gyro_hz} Hz"
            raise JoistbtError(f"RealSense streams ({what}) cannot start: {exc}") from None
        self.configure(profile)
        self._device = profile.get_device()
        self._context = rs.context()
        self._context.set_devices_changed_callback(self.on_devices_changed)

    def on_devices_changed(self, info: Any) -> None:
        """librealsense's hot-plug callback: our camera unplugged makes ``failure()`` say so."""
        try:
            if self._device is not None and info.was_removed(self._device):
                rs = self._rs
                name = self._device.get_info(rs.camera_info.name)
                serial = self._device.get_info(rs.camera_info.serial_number)
                self._lost = f"{name} (serial {serial}) disconnected"
        except Exception as exc:  # never into librealsense's thread
            self._lost = f"RealSense device check failed: {type(exc).__name__}: {exc}"

    def failure(self) -> str | None:
        """Why the camera is gone (unplugged), or None while it streams."""
        return self._lost

    def configure(self, profile: Any) -> None:
        """Depth scale, intrinsics and the motion-to-depth rotation from a started profile."""
        rs = self._rs
        sensor = profile.get_device().first_depth_sensor()
        self._scale = float(sensor.get_depth_scale())
        depth_stream = profile.get_stream(rs.stream.depth)
        intr = depth_stream.as_video_stream_profile().get_intrinsics()
        self.intrinsics = CameraIntrinsics(intr.width, intr.height, intr.fx, intr.fy,
                                           intr.ppx, intr.ppy)
        if self.imu:
            # accel and gyro share the BMI085's axes: one rotation for both
            extr = profile.get_stream(rs.stream.gyro).get_extrinsics_to(depth_stream)
            self.pairing.to_depth = extrinsic_rotation(extr)

    def on_frame(self, frame: Any) -> None:
        """librealsense's callback: a depth frameset or a single accel/gyro frame."""
        rs = self._rs
        try:
            stamp = host_stamp(frame, rs, self.clock(), time.time())
            if frame.is_motion_frame():
                self.pairing.add(motion_reading(frame, rs, stamp))
                return
            if frame.is_frameset():
                depth = frame.as_frameset().get_depth_frame()
            elif frame.is_depth_frame():
                depth = frame.as_depth_frame()
            else:
                return
            if depth and self.intrinsics is not None:
                raw = np.asanyarray(depth.get_data())
                self._latest = depth_frame_from(raw, self._scale, self.intrinsics, stamp)
                self.frames += 1
        except Exception:  # an exception escaping into librealsense's thread stops streaming
            self.errors += 1

    def latest(self) -> DepthFrame | None:
        return self._latest

    def imu_samples(self) -> list[ImuSample]:
        return self.pairing.drain()

    def stop(self) -> None:
        if self._pipeline is not None:
            with contextlib.suppress(RuntimeError):
                self._pipeline.stop()
            self._pipeline = None

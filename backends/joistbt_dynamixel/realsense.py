"""The Intel RealSense L515 as the backend's depth camera (optional extra ``joistbt[realsense]``).

A background thread waits for depth frames so the control loop never blocks;
``latest()`` gives the newest as a DepthFrame (metres, the stream's own
intrinsics, the capture time on the backend's clock, the camera's mount pose).
The L515 was dropped from librealsense at 2.55, so the extra pins 2.50-2.54.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.perception.camera import CameraIntrinsics, CameraMount, DepthFrame

INSTALL_HINT = ("pip install 'joistbt[realsense]' (pyrealsense2 2.50-2.54: the L515 was "
                "dropped at 2.55)")


def import_realsense() -> Any:
    """pyrealsense2, or a JoistbtError saying how to get it."""
    try:
        import pyrealsense2 as rs
    except ImportError as exc:
        raise JoistbtError(f"the RealSense camera needs the optional extra: {INSTALL_HINT}; "
                           f"import failed: {exc}") from None
    return rs


def depth_frame_from(raw: np.ndarray, depth_scale: float, intrinsics: CameraIntrinsics,
                     stamp: float, mount: CameraMount) -> DepthFrame:
    """A DepthFrame from a z16 image: metres as float32, NaN where the camera saw nothing."""
    depth = raw.astype(np.float32) * np.float32(depth_scale)
    depth[raw == 0] = np.nan
    return DepthFrame(stamp=stamp, depth=depth, intrinsics=intrinsics,
                      camera_pose=mount.transform())


class RealSenseCamera:
    """Depth frames from the first RealSense found (an L515 expected; others work too)."""

    def __init__(self, clock: Callable[[], float], mount: CameraMount | None = None,
                 width: int = 640, height: int = 480, fps: int = 30,
                 serial: str | None = None, warn: Callable[[str], None] | None = None) -> None:
        self.clock = clock
        self.mount = mount or CameraMount()
        self.size = (width, height)
        self.fps = fps
        self.serial = serial
        self.warn = warn or (lambda _msg: None)
        self._rs: Any = None
        self._pipeline: Any = None
        self._latest: DepthFrame | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames = 0

    def start(self) -> None:
        rs = self._rs = import_realsense()
        devices = list(rs.context().query_devices())
        if not devices:
            raise JoistbtError("no RealSense camera found: check the USB-C cable (a USB 3 port), "
                               "or run without --camera")
        names = [d.get_info(rs.camera_info.name) for d in devices]
        if not any("L515" in n for n in names):
            self.warn(f"camera is {', '.join(names)}, not the L515 the mission was tuned for")
        config = rs.config()
        if self.serial:
            config.enable_device(self.serial)
        config.enable_stream(rs.stream.depth, self.size[0], self.size[1], rs.format.z16,
                             self.fps)
        self._pipeline = rs.pipeline()
        try:
            profile = self._pipeline.start(config)
        except RuntimeError as exc:
            raise JoistbtError(f"RealSense depth stream {self.size[0]}x{self.size[1]} at "
                               f"{self.fps} fps cannot start: {exc}") from None
        sensor = profile.get_device().first_depth_sensor()
        self._scale = float(sensor.get_depth_scale())
        intr = profile.get_stream(rs.stream.depth).as_video_stream_profile().get_intrinsics()
        self.intrinsics = CameraIntrinsics(intr.width, intr.height, intr.fx, intr.fy,
                                           intr.ppx, intr.ppy)
        self._thread = threading.Thread(target=self._run, name="realsense", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        rs = self._rs
        while not self._stop.is_set():
            try:
                frames = self._pipeline.wait_for_frames(1000)
            except RuntimeError:
                continue  # a frame timeout: keep waiting; latest() stays stale, stamps say so
            depth = frames.get_depth_frame()
            if not depth:
                continue
            self._latest = depth_frame_from(np.asanyarray(depth.get_data()), self._scale,
                                            self.intrinsics, self._stamp(depth, rs), self.mount)
            self.frames += 1

    def _stamp(self, frame: Any, rs: Any) -> float:
        """Capture time on the backend clock: the device stamp if it is host time, else arrival."""
        now = self.clock()
        domain = frame.get_frame_timestamp_domain()
        if domain in (rs.timestamp_domain.global_time, rs.timestamp_domain.system_time):
            age = time.time() - frame.get_timestamp() / 1000.0
            return now - max(0.0, age)
        return now

    def latest(self) -> DepthFrame | None:
        return self._latest

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._pipeline is not None:
            with contextlib.suppress(RuntimeError):
                self._pipeline.stop()
            self._pipeline = None

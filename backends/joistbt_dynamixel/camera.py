"""What the Dynamixel backend needs of its depth camera: the RealSense L515, or a stand-in.

A camera source is started with the backend's clock and stamps everything on it;
``latest()`` gives the newest depth frame and ``imu_samples()`` drains the IMU
samples that came since the previous call. ``RealSenseCamera`` is the real one;
``joistbt_dynamixel.cosim.CoSimCamera`` delivers the physics simulation's L515.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

from joistbt.perception.camera import DepthFrame
from joistbt.sensors import ImuSample

Clock = Callable[[], float]


@runtime_checkable
class CameraSource(Protocol):
    """A depth camera with an IMU, as the backend drives it."""

    def start(self, clock: Clock) -> None:
        """Begin streaming; stamps are on ``clock`` (s). Raises JoistbtError if it cannot."""

    def stop(self) -> None:
        """Stop streaming; safe to call twice."""

    def latest(self) -> DepthFrame | None:
        """The newest depth frame, or None before the first."""

    def imu_samples(self) -> list[ImuSample]:
        """The IMU samples since the previous call, oldest first."""

"""What the Dynamixel backend needs of its depth camera: the RealSense L515, or a stand-in.

A camera source is started with the backend's clock and stamps everything on it;
``latest()`` gives the newest depth frame and ``imu_samples()`` drains the IMU
samples that came since the previous call. A source may also offer ``failure()``:
a message once the camera has gone away (unplugged, its process ended), else None;
the backend polls it every tick and makes it a ``camera_lost`` fault.
``RealSenseCamera`` is the real one; ``joistbt_dynamixel.cosim.CoSimCamera`` delivers the
physics simulation's L515.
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


def camera_failure(source: object) -> str | None:
    """What ``source.failure()`` says (a camera gone away), or None; a source without the
    method, or whose method itself fails, is judged by that alone."""
    failure = getattr(source, "failure", None)
    if not callable(failure):
        return None
    try:
        why = failure()
    except Exception as exc:
        return f"camera check failed: {type(exc).__name__}: {exc}"
    return str(why) if why else None

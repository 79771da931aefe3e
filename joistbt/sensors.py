"""What the robot's own sensors deliver, besides depth frames and joint states: IMU samples.

The L515 carries a Bosch BMI085 (accelerometer and gyro). Its samples are given in the
camera's optical frame (x right, y down, z along the view, as ``DepthFrame`` is): a
backend rotates the SDK's motion-module axes into it with the device's own extrinsics.
The accelerometer reads specific force (at rest it points up: about +9.81 m/s^2 along
the frame's "up" direction), the gyro the angular rate of the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRAVITY = 9.80665  # m/s^2


@dataclass(frozen=True)
class ImuSample:
    """One IMU reading at ``stamp`` (backend clock, s): specific force (m/s^2) and angular
    rate (rad/s), each (3,) in the camera's optical frame."""

    stamp: float
    accel: np.ndarray
    gyro: np.ndarray

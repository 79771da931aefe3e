"""Odometry from the simulator: the true motion of base_footprint, with drift, at its own rate.

Like the report's visual odometry (5 Hz), samples come out at ``rate_hz`` in an
odometry frame that starts at the robot's start pose. Drift accumulates from the
true increments: distance scaled by ``1 + scale_error``, heading drifting
``yaw_drift_per_m`` per metre travelled, plus white noise on each sample.
"""

from __future__ import annotations

import math

import numpy as np

from joistbt.pose import Pose2D, StampedPose
from joistbt.world import OdometrySettings


class SimOdometry:
    """Turns true footprint poses into drifting odometry samples."""

    def __init__(self, settings: OdometrySettings, start: Pose2D, seed: int = 0) -> None:
        self.settings = settings
        self.rng = np.random.default_rng(seed)
        self.period = 1.0 / settings.rate_hz
        self._last_true = start
        self._estimate = Pose2D()
        self._next = 0.0
        self.latest: StampedPose | None = None

    def due(self, stamp: float) -> bool:
        """Whether a sample is due at ``stamp``."""
        return stamp + 1e-9 >= self._next

    def update(self, stamp: float, true_pose: Pose2D) -> StampedPose | None:
        """Returns a new sample when one is due (None otherwise)."""
        if not self.due(stamp):
            return None
        self._next += self.period
        s = self.settings
        step = true_pose.relative_to(self._last_true)
        self._last_true = true_pose
        dist = math.hypot(step.x, step.y)
        drifted = Pose2D(step.x * (1.0 + s.scale_error), step.y * (1.0 + s.scale_error),
                         step.yaw + s.yaw_drift_per_m * dist)
        self._estimate = self._estimate.compose(drifted)
        e = self._estimate
        if s.position_noise > 0 or s.yaw_noise > 0:
            nx, ny, nyaw = self.rng.standard_normal(3)
            e = Pose2D(e.x + nx * s.position_noise, e.y + ny * s.position_noise,
                       e.yaw + nyaw * s.yaw_noise)
        self.latest = StampedPose(stamp, e)
        return self.latest

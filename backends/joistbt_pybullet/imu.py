"""The simulated camera IMU: the L515's Bosch BMI085, from the body's motion in the physics.

The IMU rides with the camera, so its axes are the camera's true optical frame (mount
error included) and it sits at the optical centre. Each sample is taken at a physics
step: the gyro reads the body's true angular rate, the accelerometer the specific force
``R_imu_from_world (a - g)``, where ``a`` is the IMU point's acceleration averaged over
the sample interval (the difference of its world velocity between samples, exact for
the simulator's semi-implicit Euler steps). On top of that, as in the datasheet: white
noise (density x sqrt(rate) per sample), a fixed per-run offset per axis, and a slowly
wandering bias (a random walk). The steps only record the body's state; the arithmetic
and the noise are done in numpy over every step since the last flush.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.sensors import ImuSample
from joistbt.world import ImuSettings

QUEUE_S = 10.0  # s of samples kept for a reader that does not drain them, as a device queue
FLUSH_EVERY = 200  # recorded steps before they are turned into samples without a reader


def rotations(quaternions: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) unit quaternions in PyBullet's (x, y, z, w)."""
    x, y, z, w = quaternions.T
    out = np.empty((len(quaternions), 3, 3))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return out


class SimulatedImu:
    """Turns recorded body states into BMI085 samples in the camera's true optical frame.

    ``imu_in_body`` is the 4x4 pose of the IMU (the true optical frame) in ``base_link``,
    whose origin is the body's centre of mass; ``gravity`` the world's (m/s^2).
    """

    def __init__(self, settings: ImuSettings, physics_hz: int, imu_in_body: np.ndarray,
                 seed: np.random.SeedSequence | int = 0,
                 gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)) -> None:
        self.settings = settings
        every = physics_hz / settings.rate_hz
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise JoistbtError(f"pybullet backend: imu.rate_hz {settings.rate_hz:g} must divide "
                               f"the physics rate {physics_hz} Hz")
        self.every = round(every)  # physics steps per sample
        self.period = self.every / physics_hz
        self.rotation = np.asarray(imu_in_body, float)[:3, :3]  # body from IMU
        self.lever = np.asarray(imu_in_body, float)[:3, 3]  # IMU point in base_link
        self.gravity = np.asarray(gravity, float)
        self.rng = np.random.default_rng(seed)
        s = settings
        root_rate = math.sqrt(settings.rate_hz)
        self._white = np.array([s.gyro_noise_density * root_rate] * 3
                               + [s.accel_noise_density * root_rate] * 3)
        root_period = math.sqrt(self.period)
        self._walk = np.array([s.gyro_bias_walk * root_period] * 3
                              + [s.accel_bias_walk * root_period] * 3)
        # the per-run offsets: gyro (rad/s) then accelerometer (m/s^2), per axis
        self.bias = self.rng.standard_normal(6) * np.array([s.gyro_bias] * 3 + [s.accel_bias] * 3)
        self._rows: list[tuple[float, tuple, tuple, tuple]] = []
        self._last_velocity: np.ndarray | None = None
        self._queue: deque[ImuSample] = deque(maxlen=max(1, round(QUEUE_S * settings.rate_hz)))

    def record(self, stamp: float, orientation: tuple, velocity: tuple,
               angular_velocity: tuple) -> None:
        """The base's state after a physics step: orientation (x, y, z, w), the centre of
        mass's linear and angular velocity in world. Call once per sample interval."""
        self._rows.append((stamp, orientation, velocity, angular_velocity))
        if len(self._rows) >= FLUSH_EVERY:
            self.flush()

    def start(self, orientation: tuple, velocity: tuple, angular_velocity: tuple) -> None:
        """The state the first sample's acceleration is measured from."""
        self._last_velocity = self._point_velocity(
            np.asarray([orientation], float), np.asarray([velocity], float),
            np.asarray([angular_velocity], float))[0]

    def _point_velocity(self, q: np.ndarray, v: np.ndarray, w: np.ndarray,
                        r_wb: np.ndarray | None = None) -> np.ndarray:
        """(N, 3) world velocity of the IMU point: v + w x (R lever)."""
        r_wb = rotations(q) if r_wb is None else r_wb
        return v + np.cross(w, r_wb @ self.lever)

    def flush(self) -> None:
        """Turns the recorded states into samples on the queue."""
        if not self._rows:
            return
        stamps = np.fromiter((r[0] for r in self._rows), float, len(self._rows))
        q = np.array([r[1] for r in self._rows], float)
        v = np.array([r[2] for r in self._rows], float)
        w = np.array([r[3] for r in self._rows], float)
        self._rows = []
        r_wb = rotations(q)
        point = self._point_velocity(q, v, w, r_wb)
        last = point[0] if self._last_velocity is None else self._last_velocity
        accel = np.diff(point, axis=0, prepend=last[None]) / self.period
        self._last_velocity = point[-1]
        # world vectors into the body (R^T x), then into the IMU (rotation^T x = x @ rotation)
        specific = np.einsum("nji,nj->ni", r_wb, accel - self.gravity) @ self.rotation
        rate = np.einsum("nji,nj->ni", r_wb, w) @ self.rotation
        n = len(stamps)
        # one row of draws per sample (bias steps, then white noise): the stream does not
        # depend on how often the queue is flushed
        draws = self.rng.standard_normal((n, 12))
        bias = self.bias + np.cumsum(draws[:, :6] * self._walk, axis=0)
        self.bias = bias[-1]
        reading = np.hstack([rate, specific]) + bias
        reading += draws[:, 6:] * self._white
        s = self.settings
        if s.nan_after is not None:
            reading[stamps > s.nan_after + 1e-9] = np.nan
        reading.flags.writeable = False
        keep = n if s.stall_after is None else int(np.searchsorted(stamps, s.stall_after + 1e-9))
        for t, row in zip(stamps[:keep].tolist(), reading[:keep], strict=True):
            self._queue.append(ImuSample(t, row[3:], row[:3]))

    def drain(self) -> list[ImuSample]:
        """Every sample since the previous drain, oldest first."""
        self.flush()
        out = list(self._queue)
        self._queue.clear()
        return out

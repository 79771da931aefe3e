"""The simulated camera IMU: the L515's Bosch BMI085, from the body's motion in the physics.

The IMU rides with the camera, so its axes are the camera's true optical frame (mount
error included) and it sits at the optical centre. Each sample is taken at a physics
step: the gyro reads the body's true angular rate, the accelerometer the specific force
``R_imu_from_world (a - g)``, where ``a`` is the IMU point's acceleration averaged over
the sample interval (the difference of its world velocity between samples, exact for
the simulator's semi-implicit Euler steps). On top of that, as in the datasheet: white
noise (density x sqrt(rate) per sample), a fixed per-run offset per axis, and a slowly
wandering bias (a random walk).

Cost: a sample is a few dozen float operations in plain Python (numpy's per-call
overhead is larger than the arithmetic on one 3-vector); the noise is drawn in blocks,
one row per sample in order, so the stream does not depend on when samples are read.
"""

from __future__ import annotations

import math

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.sensors import ImuSample
from joistbt.world import ImuSettings

QUEUE_S = 10.0  # s of samples kept for a reader that does not drain them, as a device queue
NOISE_BLOCK = 1000  # samples of noise drawn at once

Vec = tuple[float, float, float]


def _matrix(q: tuple[float, ...]) -> tuple[float, ...]:
    """Row-major 3x3 rotation of the unit quaternion ``q`` (x, y, z, w), PyBullet's order."""
    x, y, z, w = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return (1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy))


class SimulatedImu:
    """Turns the body's state at each sample into BMI085 readings in the camera's true
    optical frame.

    ``imu_in_body`` is the 4x4 pose of the IMU (the true optical frame) in ``base_link``,
    whose origin is the body's centre of mass; ``gravity`` the world's (m/s^2).
    """

    def __init__(self, settings: ImuSettings, physics_hz: int, imu_in_body: np.ndarray,
                 seed: np.random.SeedSequence | int = 0,
                 gravity: Vec = (0.0, 0.0, -9.81)) -> None:
        self.settings = settings
        every = physics_hz / settings.rate_hz
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise JoistbtError(f"pybullet backend: imu.rate_hz {settings.rate_hz:g} must divide "
                               f"the physics rate {physics_hz} Hz")
        self.every = round(every)  # physics steps per sample
        self.period = self.every / physics_hz
        mount = np.asarray(imu_in_body, float)
        self._body_from_imu = tuple(mount[:3, :3].ravel().tolist())
        self._lever = tuple(mount[:3, 3].tolist())  # the IMU point in base_link
        self._gravity = gravity
        self.rng = np.random.default_rng(seed)
        s = settings
        root_rate, root_period = math.sqrt(s.rate_hz), math.sqrt(self.period)
        self._white = np.array([s.gyro_noise_density * root_rate] * 3
                               + [s.accel_noise_density * root_rate] * 3)
        self._walk = np.array([s.gyro_bias_walk * root_period] * 3
                              + [s.accel_bias_walk * root_period] * 3)
        # the per-run offsets: gyro (rad/s) then accelerometer (m/s^2), per axis
        self.bias = self.rng.standard_normal(6) * np.array([s.gyro_bias] * 3 + [s.accel_bias] * 3)
        self._noise: list[list[float]] = []
        self._next_noise = 0
        self._last: Vec | None = None  # the IMU point's world velocity at the last sample
        self._queue: list[ImuSample] = []
        self._queue_max = max(1, round(QUEUE_S * s.rate_hz))

    def _draw_noise(self) -> None:
        """The next block of per-sample noise: the walked bias plus white noise, (N, 6)."""
        draws = self.rng.standard_normal((NOISE_BLOCK, 12))
        # summed from the carried bias one step at a time, as a sample-by-sample IMU would
        bias = np.cumsum(np.vstack([self.bias, draws[:, :6] * self._walk]), axis=0)[1:]
        self.bias = bias[-1]
        self._noise = (bias + draws[:, 6:] * self._white).tolist()
        self._next_noise = 0

    def _point_velocity(self, m: tuple[float, ...], v: Vec, w: Vec) -> Vec:
        """World velocity of the IMU point: v + w x (R lever)."""
        lx, ly, lz = self._lever
        rx = m[0] * lx + m[1] * ly + m[2] * lz
        ry = m[3] * lx + m[4] * ly + m[5] * lz
        rz = m[6] * lx + m[7] * ly + m[8] * lz
        return (v[0] + w[1] * rz - w[2] * ry, v[1] + w[2] * rx - w[0] * rz,
                v[2] + w[0] * ry - w[1] * rx)

    def start(self, orientation: tuple[float, ...], velocity: Vec, angular_velocity: Vec) -> None:
        """The state the first sample's acceleration is measured from."""
        self._last = self._point_velocity(_matrix(orientation), velocity, angular_velocity)

    def record(self, stamp: float, orientation: tuple[float, ...], velocity: Vec,
               angular_velocity: Vec) -> None:
        """One sample from the base's state after a physics step: orientation (x, y, z, w),
        the centre of mass's linear and angular velocity in world.

        ``_point_velocity`` and the rotations written out (this runs every physics step),
        term for term."""
        m0, m1, m2, m3, m4, m5, m6, m7, m8 = _matrix(orientation)
        vx, vy, vz = velocity
        wx, wy, wz = angular_velocity
        lx, ly, lz = self._lever
        rx = m0 * lx + m1 * ly + m2 * lz
        ry = m3 * lx + m4 * ly + m5 * lz
        rz = m6 * lx + m7 * ly + m8 * lz
        point = (vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx)
        last = point if self._last is None else self._last
        self._last = point
        g, k = self._gravity, 1.0 / self.period
        fx, fy, fz = ((point[0] - last[0]) * k - g[0], (point[1] - last[1]) * k - g[1],
                      (point[2] - last[2]) * k - g[2])
        # world vectors into the body (R_wb^T x), then into the IMU (R_bi^T x)
        bx = m0 * fx + m3 * fy + m6 * fz
        by = m1 * fx + m4 * fy + m7 * fz
        bz = m2 * fx + m5 * fy + m8 * fz
        cx = m0 * wx + m3 * wy + m6 * wz
        cy = m1 * wx + m4 * wy + m7 * wz
        cz = m2 * wx + m5 * wy + m8 * wz
        i0, i1, i2, i3, i4, i5, i6, i7, i8 = self._body_from_imu
        if self._next_noise >= len(self._noise):
            self._draw_noise()
        n = self._noise[self._next_noise]
        self._next_noise += 1
        s = self.settings
        if s.stall_after is not None and stamp > s.stall_after + 1e-9:
            return
        if s.nan_after is not None and stamp > s.nan_after + 1e-9:
            nan = np.full(3, np.nan)
            self._queue.append(ImuSample(stamp, nan, nan.copy()))
        else:
            self._queue.append(ImuSample(
                stamp,
                np.array((i0 * bx + i3 * by + i6 * bz + n[3], i1 * bx + i4 * by + i7 * bz + n[4],
                          i2 * bx + i5 * by + i8 * bz + n[5])),
                np.array((i0 * cx + i3 * cy + i6 * cz + n[0], i1 * cx + i4 * cy + i7 * cz + n[1],
                          i2 * cx + i5 * cy + i8 * cz + n[2]))))
        if len(self._queue) > 2 * self._queue_max:
            del self._queue[:-self._queue_max]

    def drain(self) -> list[ImuSample]:
        """Every sample since the previous drain (at most the last QUEUE_S), oldest first."""
        out = self._queue[-self._queue_max:]
        self._queue = []
        return out

"""The camera's attitude from its IMU: gyro integration, pulled toward gravity by the accelerometer.

A Mahony complementary filter on a unit quaternion (world <- optical frame). The gyro
carries the attitude between samples; the accelerometer's specific force, when its
magnitude is near g (no large acceleration), corrects roll and pitch with gain ``kp``.
Gravity says nothing of heading, so yaw is the integrated, bias-corrected gyro. The gyro
bias is learnt while the robot stands still (``still=True``), as a zero-velocity update.
Pure-Python floats: one sample costs a few microseconds, numpy's call overhead would
cost more than the arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from joistbt.sensors import GRAVITY, ImuSample

Quat = tuple[float, float, float, float]  # (w, x, y, z)
Vec3 = tuple[float, float, float]


def vector3(v: np.ndarray | Sequence[float]) -> Vec3:
    """A 3-vector reading as three Python floats."""
    x, y, z = np.asarray(v, dtype=float).tolist()
    return x, y, z


def quat_multiply(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_to_matrix(q: Quat) -> np.ndarray:
    """3x3 rotation of the unit quaternion ``q``."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def matrix_to_quat(r: np.ndarray) -> Quat:
    """The unit quaternion of the 3x3 rotation ``r`` (Shepperd's method), as Python floats
    (numpy scalars would make every later update's arithmetic several times slower)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(r, dtype=float).tolist()
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    n = math.sqrt(sum(c * c for c in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def level_rotation(accel: np.ndarray, heading: float = 0.0) -> np.ndarray:
    """world <- optical rotation whose 'up' is the measured specific force ``accel`` (optical
    frame) and whose view direction points along ``heading`` (rad) when projected on the floor."""
    up = np.asarray(accel, dtype=float)
    up = up / np.linalg.norm(up)
    view = np.array([0.0, 0.0, 1.0])
    fwd = view - up * float(view @ up)  # the view direction, levelled
    if np.linalg.norm(fwd) < 1e-6:  # looking straight down or up: image "up" is forward
        fwd = np.array([0.0, -1.0, 0.0]) - up * float(-up[1])
    fwd /= np.linalg.norm(fwd)
    left = np.cross(up, fwd)
    # rows: the world axes (forward, left, up) written in the optical frame
    level_from_optical = np.vstack([fwd, left, up])
    c, s = math.cos(heading), math.sin(heading)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ level_from_optical


@dataclass(frozen=True)
class AttitudeConfig:
    """Gains of the filter. ``kp`` (1/s) pulls toward gravity; the accelerometer is trusted
    only within ``accel_gate`` (fraction of g) of 1 g; the gyro bias follows the readings
    taken standing still: their running mean until ``bias_tau_s`` of them are in, then a
    moving average over that long (the bias drifts slowly; the noise averages out)."""

    accel_tau_s: float = 0.1  # the accelerometer is low-passed this long before use: a
    # standing or walking body vibrates (feet striking the floor, servos holding) well above
    # the rate roll and pitch change
    kp: float = 0.5
    kp_still: float = 5.0  # standing still, the accelerometer reads gravity alone: trust it
    accel_gate: float = 0.1
    reset_angle: float = math.radians(30.0)  # standing, a tilt error beyond this realigns
    bias_tau_s: float = 10.0
    max_gap_s: float = 0.05  # a longer gap between samples is not integrated (a stall)


class AttitudeFilter:
    """world <- optical attitude of the camera from its IMU samples."""

    def __init__(self, config: AttitudeConfig | None = None) -> None:
        self.config = config or AttitudeConfig()
        self.q: Quat = (1.0, 0.0, 0.0, 0.0)
        self.bias = [0.0, 0.0, 0.0]
        self.initialised = False
        self.stamp: float | None = None
        self.samples = 0
        self.still_samples = 0
        self._accel: Vec3 | None = None  # the low-passed specific force
        self._accel_weight = 0.0  # how much of the low-pass's memory is filled (0..1)

    def reset(self, accel: np.ndarray, heading: float = 0.0) -> None:
        """Start level with gravity along ``accel`` and the view along ``heading``."""
        self.q = matrix_to_quat(level_rotation(accel, heading))
        self.initialised = True

    def update(self, sample: ImuSample, still: bool = False) -> None:
        """Fold in one sample; ``still``: the robot is known to stand still (learn the bias)."""
        self.update_values(sample.stamp, vector3(sample.accel), vector3(sample.gyro), still)

    def update_values(self, stamp: float, accel: Vec3, gyro: Vec3, still: bool = False) -> None:
        """``update`` with the sample's readings as floats (the estimator has them so)."""
        gx, gy, gz = gyro
        cfg = self.config
        dt = stamp - (self.stamp if self.stamp is not None else stamp)
        ax, ay, az = self._low_pass(accel, dt)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        near_g = abs(norm - GRAVITY) < cfg.accel_gate * GRAVITY
        if not self.initialised:
            # the low-pass filled and near 1 g: not while the robot drops onto its feet
            if near_g and self._accel_weight > 0.95:
                self.reset(np.array([ax, ay, az]))
            self.stamp = stamp
            return
        self.stamp = stamp
        self.samples += 1
        if still:
            self.still_samples += 1
            k = max(1.0 / self.still_samples, min(1.0, dt / cfg.bias_tau_s))
            b = self.bias
            self.bias = [b[0] + k * (gx - b[0]), b[1] + k * (gy - b[1]), b[2] + k * (gz - b[2])]
        if dt <= 0 or dt > cfg.max_gap_s:
            return
        bx, by, bz = self.bias
        wx, wy, wz = gx - bx, gy - by, gz - bz
        if near_g:
            w, x, y, z = self.q
            # world up (0, 0, 1) seen in the optical frame: the third row of R(q)
            ux, uy, uz = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
            mx, my, mz = ax / norm, ay / norm, az / norm
            if still and ux * mx + uy * my + uz * mz < math.cos(cfg.reset_angle):
                self.reset(np.array([ax, ay, az]), self.heading())
                return
            # measured x predicted: the body rate that turns the predicted up onto the measured
            ex, ey, ez = my * uz - mz * uy, mz * ux - mx * uz, mx * uy - my * ux
            kp = cfg.kp_still if still else cfg.kp
            wx, wy, wz = wx + kp * ex, wy + kp * ey, wz + kp * ez
        half = 0.5 * dt
        w, x, y, z = quat_multiply(self.q, (1.0, wx * half, wy * half, wz * half))
        n = math.sqrt(w * w + x * x + y * y + z * z)
        self.q = (w / n, x / n, y / n, z / n)

    def _low_pass(self, accel: Vec3, dt: float) -> Vec3:
        """The specific force averaged over about ``accel_tau_s`` (a first-order low-pass;
        the first samples are averaged evenly until its memory fills)."""
        if self._accel is None or dt <= 0 or dt > self.config.max_gap_s:
            self._accel, self._accel_weight = accel, 0.0
            return accel
        a = min(1.0, dt / self.config.accel_tau_s)
        w = self._accel_weight
        self._accel_weight = w + a * (1.0 - w)
        k = a / self._accel_weight  # the running mean until the memory fills
        fx, fy, fz = self._accel
        self._accel = (fx + k * (accel[0] - fx), fy + k * (accel[1] - fy),
                       fz + k * (accel[2] - fz))
        return self._accel

    def matrix(self) -> np.ndarray:
        """world <- optical rotation (3x3)."""
        return quat_to_matrix(self.q)

    def heading(self) -> float:
        """Heading (rad) of the camera's view direction projected on the floor."""
        w, x, y, z = self.q
        # the third column of R(q): the optical z axis in world
        vx, vy = 2 * (x * z + w * y), 2 * (y * z - w * x)
        return math.atan2(vy, vx)

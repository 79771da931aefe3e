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
from dataclasses import dataclass

import numpy as np

from joistbt.sensors import GRAVITY, ImuSample

Quat = tuple[float, float, float, float]  # (w, x, y, z)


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
    """The unit quaternion of the 3x3 rotation ``r`` (Shepperd's method)."""
    m = np.asarray(r, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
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

    def reset(self, accel: np.ndarray, heading: float = 0.0) -> None:
        """Start level with gravity along ``accel`` and the view along ``heading``."""
        self.q = matrix_to_quat(level_rotation(accel, heading))
        self.initialised = True

    def update(self, sample: ImuSample, still: bool = False) -> None:
        """Fold in one sample; ``still``: the robot is known to stand still (learn the bias)."""
        ax, ay, az = (float(v) for v in sample.accel)
        gx, gy, gz = (float(v) for v in sample.gyro)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        near_g = abs(norm - GRAVITY) < self.config.accel_gate * GRAVITY
        if not self.initialised:
            if near_g:  # not while the robot drops onto its feet
                self.reset(np.array([ax, ay, az]))
            self.stamp = sample.stamp
            return
        dt = sample.stamp - (self.stamp if self.stamp is not None else sample.stamp)
        self.stamp = sample.stamp
        self.samples += 1
        cfg = self.config
        if still:
            self.still_samples += 1
            k = max(1.0 / self.still_samples, min(1.0, dt / cfg.bias_tau_s))
            b = self.bias
            self.bias = [b[0] + k * (gx - b[0]), b[1] + k * (gy - b[1]), b[2] + k * (gz - b[2])]
        if dt <= 0 or dt > cfg.max_gap_s:
            return
        wx, wy, wz = gx - self.bias[0], gy - self.bias[1], gz - self.bias[2]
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
        dq = (1.0, wx * half, wy * half, wz * half)
        w, x, y, z = quat_multiply(self.q, dq)
        n = math.sqrt(w * w + x * x + y * y + z * z)
        self.q = (w / n, x / n, y / n, z / n)

    def matrix(self) -> np.ndarray:
        """world <- optical rotation (3x3)."""
        return quat_to_matrix(self.q)

    def heading(self) -> float:
        """Heading (rad) of the camera's view direction projected on the floor."""
        w, x, y, z = self.q
        # the third column of R(q): the optical z axis in world
        vx, vy = 2 * (x * z + w * y), 2 * (y * z - w * x)
        return math.atan2(vy, vx)

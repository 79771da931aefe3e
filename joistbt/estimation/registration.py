"""Scan registration: the planar pose (x, y, yaw) from depth frames, against a keyframe.

Leg odometry sums every slip of the feet into the pose, and the gyro holds the heading but
not the position. What the camera sees of joists and clutter stays put, so registering a
frame's points against an earlier frame's tells how far the body really moved. The
registration is small_gicp's GICP (each point's local plane against the other cloud's),
started from the leg + IMU motion; the estimator hands it every frame with the floor fit's
camera pose and the estimated pose at capture, and applies the correction it returns.

- **Points.** Every ``every``-th frame; its every ``stride``-th pixel of every
  ``stride``-th row, moved into ``base_footprint`` with the floor fit's camera pose (the
  floor is z = 0), out to ``max_range_m``. Points more than ``floor_band_m`` above the floor
  (up to ``max_height_m``; the floor's reflections lie below it) are the *structure*,
  voxel-downsampled at ``voxel_m``; every ``floor_every``-th floor point is kept, enough to
  hold height, roll and pitch in the 6-DoF fit. Fewer than ``min_structure`` structure
  points: nothing to register against (a bare floor), and nothing more is done.
- **Target.** A keyframe: an earlier registered frame with its corrected pose. A frame with
  structure becomes the keyframe once the body has moved ``keyframe_m`` or turned
  ``keyframe_rad`` from it, so while the same things stay in view the error is that of one
  registration rather than a sum over frames.
- **Degeneracy.** A bare floor fixes none of x, y and yaw; a joist square to the path fixes
  x (and, long enough, yaw) but not y. GICP's Hessian, its information matrix, is reduced to
  x, y and yaw (the Schur complement over height, roll and pitch) and counted in points
  seen square to a direction. x and y given the heading are split into eigen-directions;
  those with at least ``min_information`` are observed. The heading with x and y free is
  observed when its information, as the motion of a point ``lever_m`` away, reaches it too.
  Nothing is corrected along a direction that is not observed.
- **Fusion.** Kalman updates of the leg + IMU pose's error since the keyframe. Its
  covariance grows with the motion between registrations (``drift_per_m`` of the distance
  and ``drift_floor_m`` for x and y: the feet slip; ``yaw_drift_per_m`` and
  ``yaw_floor_rad`` for the gyro's heading) and starts at zero with each keyframe. The
  registration's heading updates the heading; its x and y, given that heading (the
  conditional mean), update x and y along the observed directions only, with variance
  ``point_sigma_m``^2 / information + ``sigma_floor_m``^2 (calibrated on the bench's runs:
  the error along a direction seen by n points is about 5 mm / sqrt(n), never under 1 mm).
  An innovation beyond ``gate`` times the chi-square 99.9 % quantile is refused as a wrong
  match.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import small_gicp

from joistbt.perception.camera import L515_MIN_RANGE_M, CameraIntrinsics, DepthFrame
from joistbt.pose import Pose2D, wrap_angle

_ORDER = [3, 4, 2, 0, 1, 5]  # small_gicp's tangent (rx, ry, rz, tx, ty, tz) as x, y, yaw, ...
_TINY = np.eye(3) * 1e-9  # keeps a cloud without floor solvable
_CHI2_999 = (10.83, 13.82)  # chi-square 99.9 % quantiles for 1 and 2 degrees of freedom


@dataclass(frozen=True)
class RegistrationConfig:
    """Points, target, degeneracy test and filter of the scan registration."""

    every: int = 3  # register every 3rd frame (3 Hz frames: once a second, 7 cm walking)
    stride: int = 4  # every 4th pixel of every 4th row: 80 x 60 of a 320 x 240 frame
    max_range_m: float = 3.0  # horizontal distance from the body
    floor_band_m: float = 0.015  # points within this of the floor are floor
    max_height_m: float = 0.6
    voxel_m: float = 0.02  # structure
    floor_every: int = 64  # every 64th floor point (some 40)
    neighbours: int = 8  # for each point's covariance
    max_correspondence_m: float = 0.05
    max_iterations: int = 10
    min_structure: int = 20  # structure points (before the voxel grid) worth a registration
    keyframe_m: float = 0.10
    keyframe_rad: float = math.radians(5.0)
    min_information: float = 2.0  # per observed direction, in points seen square to it
    lever_m: float = 1.0  # yaw's information is counted as the motion of a point this far
    point_sigma_m: float = 0.005  # a point's error along its normal, as the filter weighs it
    sigma_floor_m: float = 0.001  # what no number of points takes away (the mount, the bob)
    sigma_floor_rad: float = 0.003
    drift_per_m: float = 0.5  # odometry's position error per metre moved (1 sigma; slips)
    drift_floor_m: float = 0.003  # per registered frame, standing or stepping in place
    yaw_drift_per_m: float = 0.01  # rad: the gyro's heading error per metre moved
    yaw_floor_rad: float = 0.001  # per registered frame
    turn_slip_m: float = 0.15  # a turn moves the feet this far per radian (their radius)
    gate: float = 1.0  # times the chi-square 99.9 % quantile


@dataclass(frozen=True)
class Registration:
    """One frame's registration against the keyframe, in the body frame at capture."""

    delta: Pose2D  # the registered pose relative to the prior (all three, observed or not)
    information: np.ndarray  # (3, 3) over (x, y, yaw) in points seen square (m, rad)
    observed: np.ndarray  # (k, 2) unit directions in x, y the scene fixes, the heading given
    yaw_observed: bool  # whether the scene fixes the heading
    yaw_information: float  # the heading's, x and y free (the Schur complement), points m^2
    structure: int  # structure points registered
    inliers: int
    converged: bool

    @property
    def degenerate(self) -> bool:
        """Whether some of x, y and yaw are not observed."""
        return len(self.observed) < 2 or not self.yaw_observed



@dataclass(frozen=True)
class _Keyframe:
    cloud: small_gicp.PointCloud
    tree: small_gicp.KdTree
    pose: Pose2D
    stamp: float


@lru_cache(maxsize=8)
def _rays(intr: CameraIntrinsics, stride: int) -> np.ndarray:
    """(3, N) optical rays (z = 1) of every ``stride``-th pixel of every ``stride``-th row,
    row-major like ``depth[::stride, ::stride].ravel()``."""
    u = (np.arange(0, intr.width, stride, dtype=np.float64) - intr.cx) / intr.fx
    v = (np.arange(0, intr.height, stride, dtype=np.float64) - intr.cy) / intr.fy
    rays = np.stack([np.broadcast_to(u[None, :], (v.size, u.size)).ravel(),
                     np.broadcast_to(v[:, None], (v.size, u.size)).ravel(),
                     np.ones(u.size * v.size)])
    rays.flags.writeable = False
    return rays


def _matrix(pose: Pose2D) -> np.ndarray:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    m = np.eye(4)
    m[:2, :2] = ((c, -s), (s, c))
    m[:2, 3] = (pose.x, pose.y)
    return m


def _planar(m: np.ndarray) -> Pose2D:
    return Pose2D(float(m[0, 3]), float(m[1, 3]), math.atan2(float(m[1, 0]), float(m[0, 0])))


class ScanRegistration:
    """Registers depth frames against a keyframe and filters the planar pose correction."""

    def __init__(self, config: RegistrationConfig | None = None) -> None:
        self.config = config or RegistrationConfig()
        self._keyframe: _Keyframe | None = None
        self._last: Pose2D | None = None  # the (corrected) pose at the last registered frame
        # the covariance of the pose's error since the keyframe: x, y and the heading
        self.covariance = np.zeros((2, 2))
        self.yaw_variance = 0.0
        self.last: Registration | None = None
        self.frames = 0
        self.registrations = 0
        self.corrections = 0
        self.refused = 0

    # -- points ----------------------------------------------------------------------------
    def points(self, frame: DepthFrame, camera_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(structure, floor) points (N, 3) in ``base_footprint`` of ``frame`` seen from
        ``camera_pose`` (the floor fit's, so that the floor is z = 0); the floor thinned to
        every ``floor_every``-th point. Both empty when there is too little structure."""
        cfg = self.config
        stride = max(1, int(cfg.stride))
        d = frame.image()[::stride, ::stride].ravel()
        rays = _rays(frame.intrinsics, stride)
        pose = np.asarray(camera_pose, dtype=np.float64)
        # each pixel's height: its ray's z in base_footprint scaled by its depth, plus the camera's
        with np.errstate(invalid="ignore"):
            z = (pose[2, :3] @ rays) * d + pose[2, 3]
            valid = (d >= L515_MIN_RANGE_M) & (d <= cfg.max_range_m * 1.5)
        up = np.flatnonzero(valid & (z > cfg.floor_band_m) & (z < cfg.max_height_m))
        if up.size < cfg.min_structure:  # a bare floor: nothing to register
            return np.empty((0, 3)), np.empty((0, 3))
        low = np.flatnonzero(valid & (np.abs(z) <= cfg.floor_band_m))[::cfg.floor_every]
        out = []
        for idx in (up, low):
            p = (pose[:3, :3] @ rays[:, idx] * d[idx]).T + pose[:3, 3]
            out.append(p[np.einsum("ij,ij->i", p[:, :2], p[:, :2]) <= cfg.max_range_m ** 2])
        return out[0], out[1]

    def cloud(self, structure: np.ndarray, floor: np.ndarray
              ) -> tuple[small_gicp.PointCloud, small_gicp.KdTree, int]:
        """The voxel-downsampled structure and the floor as one cloud with its points'
        covariances, its tree, and its structure count."""
        cfg = self.config
        s = small_gicp.voxelgrid_sampling(np.asarray(structure, dtype=np.float64), cfg.voxel_m)
        cloud = small_gicp.PointCloud(np.vstack([s.points()[:, :3], floor]))
        tree = small_gicp.KdTree(cloud)
        small_gicp.estimate_covariances(cloud, tree, cfg.neighbours)
        return cloud, tree, s.size()

    # -- one frame -------------------------------------------------------------------------
    def register(self, cloud: small_gicp.PointCloud, structure: int, prior: Pose2D
                 ) -> Registration | None:
        """``cloud`` (body frame at capture, with covariances) against the keyframe from
        ``prior`` (the pose at capture); None without a keyframe or with too little
        structure in view."""
        cfg = self.config
        kf = self._keyframe
        if kf is None or structure < cfg.min_structure:
            return None
        guess = prior.relative_to(kf.pose)
        res = small_gicp.align(kf.cloud, cloud, kf.tree, init_T_target_source=_matrix(guess),
                               registration_type="GICP",
                               max_correspondence_distance=cfg.max_correspondence_m,
                               max_iterations=cfg.max_iterations, num_threads=1)
        delta = _planar(res.T_target_source).relative_to(guess)
        # x, y, yaw first, then roll, pitch, z; one point square to a direction gives 500
        # there (small_gicp's plane covariances are 1e-3 across the plane, on both sides)
        h = res.H[_ORDER][:, _ORDER] / 500.0
        info = h[:3, :3] - h[:3, 3:] @ np.linalg.solve(h[3:, 3:] + _TINY, h[3:, :3])
        values, vectors = np.linalg.eigh(info[:2, :2])  # x and y, the heading given
        observed = vectors[:, values >= cfg.min_information].T
        # the heading with x and y free, from the eigen-directions of x and y
        along = vectors.T @ info[:2, 2]
        yaw_info = float(info[2, 2] - np.sum(along ** 2 / np.maximum(values, 1e-12)))
        self.registrations += 1
        return Registration(delta, info, observed,
                            yaw_info * cfg.lever_m ** 2 >= cfg.min_information, yaw_info,
                            structure, int(res.num_inliers), bool(res.converged))

    def due(self) -> bool:
        """Count a frame; whether it is one to register (every ``every``-th)."""
        self.frames += 1
        self.last = None
        return (self.frames - 1) % max(1, self.config.every) == 0

    def update(self, frame: DepthFrame, camera_pose: np.ndarray, prior: Pose2D) -> Pose2D | None:
        """Register ``frame`` (a due one, captured at ``prior``, the estimator's pose then, seen
        from ``camera_pose`` in ``base_footprint``) and return the correction of the pose at
        capture (body frame: the corrected pose is ``prior.compose(correction)``), or None."""
        cfg = self.config
        self._predict(prior)
        structure, floor = self.points(frame, camera_pose)
        if len(structure) < cfg.min_structure:
            self.last = None
            self._last = prior
            return None
        cloud, tree, n_structure = self.cloud(structure, floor)
        reg = self.register(cloud, n_structure, prior)
        self.last = reg
        correction = self._correct(reg) if reg is not None else None
        pose = prior.compose(correction) if correction is not None else prior
        self._last = pose
        kf = self._keyframe
        if n_structure >= cfg.min_structure and (kf is None or self._moved(kf.pose, pose)):
            # the error is kept relative to the keyframe: a new one starts it at zero
            self._keyframe = _Keyframe(cloud, tree, pose, frame.stamp)
            self.covariance = np.zeros((2, 2))
            self.yaw_variance = 0.0
        return correction

    def _moved(self, a: Pose2D, b: Pose2D) -> bool:
        d = b.relative_to(a)
        return (math.hypot(d.x, d.y) >= self.config.keyframe_m
                or abs(d.yaw) >= self.config.keyframe_rad)

    def _predict(self, prior: Pose2D) -> None:
        """Grow the error's covariance by the odometry's drift since the last registration."""
        cfg = self.config
        if self._last is None:
            return
        m = prior.relative_to(self._last)
        dist = math.hypot(m.x, m.y) + cfg.turn_slip_m * abs(m.yaw)
        c, s = math.cos(m.yaw), math.sin(m.yaw)
        rot = np.array([[c, s], [-s, c]])  # into the new body frame
        self.covariance = (rot @ self.covariance @ rot.T
                           + np.eye(2) * ((cfg.drift_per_m * dist) ** 2 + cfg.drift_floor_m ** 2))
        self.yaw_variance += (cfg.yaw_drift_per_m * dist) ** 2 + cfg.yaw_floor_rad ** 2

    def _correct(self, reg: Registration) -> Pose2D | None:
        """Kalman updates of the error since the keyframe: the heading from the registration's
        heading information, then x and y along the observed directions only, from the
        registration's x and y given that heading."""
        cfg = self.config
        if not reg.converged or not (len(reg.observed) or reg.yaw_observed):
            return None
        h = reg.information
        yaw = 0.0
        if reg.yaw_observed:
            noise = cfg.point_sigma_m ** 2 / reg.yaw_information + cfg.sigma_floor_rad ** 2
            total = self.yaw_variance + noise
            if reg.delta.yaw ** 2 / total > cfg.gate * _CHI2_999[0]:
                self.refused += 1
                return None
            k = self.yaw_variance / total
            yaw = k * reg.delta.yaw
            self.yaw_variance *= 1.0 - k
        xy = np.zeros(2)
        v = reg.observed  # (k, 2)
        if len(v):
            lam = np.einsum("ki,ij,kj->k", v, h[:2, :2], v)
            # the registration's x, y along v given the heading yaw: the conditional mean
            z = v @ np.array([reg.delta.x, reg.delta.y]) - (v @ h[:2, 2]) / lam * (
                yaw - reg.delta.yaw)
            r = np.diag(cfg.point_sigma_m ** 2 / lam) + np.eye(len(v)) * cfg.sigma_floor_m ** 2
            p = self.covariance
            prior = v @ p @ v.T
            inv = np.linalg.inv(prior + r)
            if float(z @ inv @ z) > cfg.gate * _CHI2_999[len(v) - 1]:
                self.refused += 1
                return None
            gain = v.T @ prior @ inv  # 2 x k: the correction lies along the observed v
            xy = gain @ z
            a = np.eye(2) - gain @ v
            self.covariance = a @ p @ a.T + gain @ r @ gain.T
        self.corrections += 1
        return Pose2D(float(xy[0]), float(xy[1]), wrap_angle(yaw))

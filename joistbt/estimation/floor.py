"""The floor plane in one depth frame: the camera's true height and tilt above the floor.

The camera's mount is known only to a few degrees and the body bobs on a walk, so the
pose the estimator predicts (IMU attitude on the nominal mount) is off by centimetres at
the joists. The floor fills most of the L515's view at 75 deg pitch, and fitting it gives
the camera-to-floor geometry directly: height, roll and pitch. The prior pose only picks
candidate floor points and bounds the tilt a fit may have; a small RANSAC on a few hundred
of them rejects joists, clutter and the floor's reflections, and trimmed least-squares
passes on up to 2048 of them give the plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from joistbt.perception.camera import (
    L515_MAX_RANGE_M,
    L515_MIN_RANGE_M,
    CameraIntrinsics,
    DepthFrame,
)

_RANSAC_POINTS = 400  # candidates scored per hypothesis
_RANSAC_HYPOTHESES = 24  # at 70 % floor among candidates, P(no all-floor triple) = 4e-5
_FIT_POINTS = 2048  # candidates in the least squares: 0.07 mm of height at 3 mm noise
_MAX_PASSES = 6  # trimmed least-squares passes at most
_MIN_TRIM_M = 0.004  # the trimmed passes never keep a band narrower than this (m)


@dataclass(frozen=True)
class FloorFit:
    """The floor plane as seen from the camera: ``normal . p + height = 0`` for floor points
    ``p`` in the optical frame, the camera on the side the normal points to."""

    height: float  # m, camera optical centre above the floor plane
    normal: np.ndarray  # (3,) unit floor normal (pointing up) in the optical frame
    inliers: int
    rms: float  # m, rms distance of inliers to the plane

    @property
    def pitch(self) -> float:
        """Angle of the view direction from straight down (rad): ``CameraMount.pitch``'s sense."""
        return math.acos(max(-1.0, min(1.0, -float(self.normal[2]))))

    @property
    def roll(self) -> float:
        """Rotation of the optical frame about its view direction away from level (rad,
        right-handed about the view): 0 when the image's x axis lies parallel to the floor."""
        return math.atan2(-float(self.normal[0]), -float(self.normal[1]))

    def camera_pose(self, x: float, y: float, yaw: float = 0.0) -> np.ndarray:
        """4x4 optical-frame pose in base_footprint: position (x, y, height), rotation whose
        'up' agrees with the fitted normal, yaw of the view direction about +Z = yaw."""
        pose = np.eye(4)
        pose[:3, :3] = level_rotation(self.normal, yaw)
        pose[:3, 3] = (x, y, self.height)
        return pose


def level_rotation(up: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    """3x3 rotation taking optical vectors to a frame whose +Z is ``up`` (given in the optical
    frame) and in which the view direction, projected on the floor, points along ``yaw``."""
    n = np.asarray(up, dtype=np.float64)
    n = n / np.linalg.norm(n)
    fwd = np.array([0.0, 0.0, 1.0]) - n * n[2]
    if np.linalg.norm(fwd) < 1e-6:  # looking straight down: the image's top is forward
        fwd = np.array([0.0, -1.0, 0.0]) + n * n[1]
    fwd /= np.linalg.norm(fwd)
    level_from_optical = np.vstack([fwd, np.cross(n, fwd), n])  # rows: forward, left, up
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ level_from_optical


@dataclass(frozen=True)
class _Grid:
    """Per-pixel constants of every ``stride``-th pixel of every ``stride``-th row."""

    u: np.ndarray  # (W',) optical ray x per column (z = 1, so depth scales the ray)
    v: np.ndarray  # (H',) optical ray y per row
    rx: np.ndarray  # (H' W',) ray x, row-major like depth[::s, ::s].ravel()
    ry: np.ndarray  # (H' W',) ray y
    reach: np.ndarray  # (H', W') float32: the candidate band's growth per metre of depth


@lru_cache(maxsize=16)
def _grid(intr: CameraIntrinsics, stride: int, slope: float) -> _Grid:
    """The rays of the subsampled image; ``reach`` is ``slope`` times each ray's length, so
    that ``reach * depth`` is what a tilt of atan(slope) moves a point's height."""
    u = (np.arange(0, intr.width, stride, dtype=np.float64) - intr.cx) / intr.fx
    v = (np.arange(0, intr.height, stride, dtype=np.float64) - intr.cy) / intr.fy
    rx = np.broadcast_to(u[None, :], (len(v), len(u))).ravel()
    ry = np.broadcast_to(v[:, None], (len(v), len(u))).ravel()
    reach = (slope * np.sqrt(u[None, :] ** 2 + v[:, None] ** 2 + 1.0)).astype(np.float32)
    for a in (u, v, rx, ry, reach):
        a.flags.writeable = False
    return _Grid(u, v, rx, ry, reach)


@lru_cache(maxsize=8)
def _triples(seed: int) -> np.ndarray:
    """(hypotheses, 3) uniform numbers in [0, 1): the RANSAC samples, scaled to any count."""
    table = np.random.default_rng(seed).random((_RANSAC_HYPOTHESES, 3))
    table.flags.writeable = False
    return table


def _plane(x: np.ndarray, y: np.ndarray, z: np.ndarray, guess: np.ndarray
           ) -> tuple[np.ndarray, float, float]:
    """Least-squares plane of the points (x, y, z): unit normal oriented so that the origin
    (the camera) is on its positive side, offset c with ``n . p + c = 0``, and rms residual.

    The normal is the scatter matrix's least eigenvector, found by two steps of inverse
    iteration from ``guess`` (a normal within a few degrees): on a floor patch the least
    eigenvalue is 1e-4 of the others, so two steps leave 1e-8 of the rest. Plain floats on
    a 3x3 are ten times cheaper than ``numpy.linalg.eigh``'s call.
    """
    k = len(x)
    mx, my, mz = float(x.sum()) / k, float(y.sum()) / k, float(z.sum()) / k
    a = float(x @ x) / k - mx * mx
    b = float(y @ y) / k - my * my
    c = float(z @ z) / k - mz * mz
    d = float(x @ y) / k - mx * my
    e = float(x @ z) / k - mx * mz
    f = float(y @ z) / k - my * mz
    # The adjugate of [[a, d, e], [d, b, f], [e, f, c]]: the inverse times the determinant.
    ia, ib, ic = b * c - f * f, a * c - e * e, a * b - d * d
    id_, ie, if_ = e * f - d * c, d * f - e * b, d * e - a * f
    nx, ny, nz = float(guess[0]), float(guess[1]), float(guess[2])
    for _ in range(2):
        nx, ny, nz = (ia * nx + id_ * ny + ie * nz, id_ * nx + ib * ny + if_ * nz,
                      ie * nx + if_ * ny + ic * nz)
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        if norm == 0.0:
            break
        nx, ny, nz = nx / norm, ny / norm, nz / norm
    off = -(nx * mx + ny * my + nz * mz)
    if off < 0.0:
        nx, ny, nz, off = -nx, -ny, -nz, -off
    var = (a * nx * nx + b * ny * ny + c * nz * nz
           + 2.0 * (d * nx * ny + e * nx * nz + f * ny * nz))
    return np.array([nx, ny, nz]), off, math.sqrt(max(var, 0.0))


def _ransac(x: np.ndarray, y: np.ndarray, z: np.ndarray, up: np.ndarray, cos_tilt: float,
            threshold: float, seed: int) -> tuple[np.ndarray, float] | None:
    """The plane through three of the points with the least truncated squared distance to all
    (MSAC: ``threshold`` caps an outlier's cost), among those whose normal is within
    acos(cos_tilt) of ``up``; None if no sample is."""
    pick = (_triples(seed) * len(x)).astype(np.intp)
    p0, p1, p2 = pick[:, 0], pick[:, 1], pick[:, 2]
    ax, ay, az = x[p0], y[p0], z[p0]
    ux, uy, uz = x[p1] - ax, y[p1] - ay, z[p1] - az
    wx, wy, wz = x[p2] - ax, y[p2] - ay, z[p2] - az
    normals = np.stack([uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx], axis=1)
    norms = np.sqrt(np.einsum("ij,ij->i", normals, normals))
    ok = norms > 1e-9
    normals[ok] /= norms[ok, None]
    offsets = -(normals[:, 0] * ax + normals[:, 1] * ay + normals[:, 2] * az)
    sign = np.where(offsets < 0.0, -1.0, 1.0)
    normals *= sign[:, None]
    offsets *= sign
    ok &= normals @ up >= cos_tilt
    if not ok.any():
        return None
    normals, offsets = normals[ok], offsets[ok]
    dist = normals @ np.stack([x, y, z])
    dist += offsets[:, None]
    np.square(dist, out=dist)
    np.minimum(dist, threshold * threshold, out=dist)  # MSAC: inliers by fit, outliers flat
    best = int(np.argmin(dist.sum(axis=1)))
    return normals[best], float(offsets[best])


def fit_floor(frame: DepthFrame, prior_pose: np.ndarray, *, max_tilt_rad: float = 0.26,
              band_m: float = 0.03, stride: int = 2, min_inliers: int = 500,
              seed: int = 0) -> FloorFit | None:
    """The floor plane in ``frame``, or None if fewer than ``min_inliers`` points support it.

    Every ``stride``-th pixel of every ``stride``-th row is a candidate if its height under
    ``prior_pose`` (4x4 optical-frame pose in base_footprint) is within ``band_m`` plus
    tan(``max_tilt_rad``) times its range of 0. The plane must be within ``max_tilt_rad`` of
    the prior's level. RANSAC caps a point's cost at ``band_m`` / 3 (joists stand 4 cm or more
    above the floor); the least squares keeps the points within that of the RANSAC plane, then
    within 3 rms of its own last fit. At most 2048 evenly spread candidates enter it, and
    ``inliers`` counts the last pass's, scaled to all candidates.
    ``seed`` fixes the RANSAC samples: the same frame always gives the same fit.
    """
    intr = frame.intrinsics
    if np.asarray(frame.depth).size == 0:
        return None
    depth = frame.image()
    prior = np.asarray(prior_pose, dtype=np.float64)
    if prior.shape != (4, 4):
        raise ValueError(f"prior_pose must be a 4x4 matrix, found shape {prior.shape}")
    stride = max(1, int(stride))
    g = _grid(intr, stride, math.tan(min(max(max_tilt_rad, 0.0), 1.5)))
    d = np.ascontiguousarray(depth[::stride, ::stride], dtype=np.float32)
    up = prior[2, :3]  # the prior's +Z in the optical frame
    # |prior height| of each pixel's point, |(ray . up) * depth + camera height|, on the grid.
    z_prior = np.add.outer((up[1] * g.v + up[2]).astype(np.float32),
                           (up[0] * g.u).astype(np.float32))
    with np.errstate(invalid="ignore"):
        z_prior *= d
        z_prior += np.float32(prior[2, 3])
        np.abs(z_prior, out=z_prior)
        cand = z_prior <= g.reach * d + np.float32(band_m)
        cand &= d >= L515_MIN_RANGE_M
        cand &= d <= L515_MAX_RANGE_M  # NaN compares False
    idx = np.flatnonzero(cand)
    if idx.size < min_inliers:
        return None
    candidates = idx.size
    idx = idx[::-(-candidates // _FIT_POINTS)]
    scale = candidates / idx.size  # candidates per point fitted
    z = d.ravel().take(idx).astype(np.float64)
    x, y = g.rx.take(idx) * z, g.ry.take(idx) * z

    cos_tilt = math.cos(max_tilt_rad)
    r = max(1, len(z) // _RANSAC_POINTS)
    found = _ransac(x[::r], y[::r], z[::r], up, cos_tilt, band_m / 3.0, seed)
    if found is None:
        return None
    n, off = found
    # Trimmed least squares: within band_m / 3 of the RANSAC plane, then within 3 rms of the
    # last fit until the plane moves less than 10 um (points of box faces just above the floor
    # pull it up while the band is wide).
    band, rms, keep = band_m / 3.0, 0.0, idx
    for _ in range(_MAX_PASSES):
        keep = np.flatnonzero(np.abs(n[0] * x + n[1] * y + n[2] * z + off) < band)
        if keep.size * scale < min_inliers or keep.size < 3:
            return None
        last = off
        n, off, rms = _plane(x.take(keep), y.take(keep), z.take(keep), n)
        band = min(band_m, max(3.0 * rms, _MIN_TRIM_M))
        if abs(off - last) < 1e-5:
            break
    if float(n @ up) < cos_tilt:
        return None
    n = n.copy()
    n.flags.writeable = False
    return FloorFit(height=off, normal=n, inliers=round(keep.size * scale), rms=rms)


def floor_camera_pose(frame: DepthFrame, prior_pose: np.ndarray) -> np.ndarray:
    """The camera pose of ``frame`` from its floor (position x, y from ``prior_pose``), or
    ``prior_pose`` itself when no floor is found: what a single frame says of its pose."""
    fit = fit_floor(frame, prior_pose)
    if fit is None:
        return np.asarray(prior_pose, dtype=float)
    return fit.camera_pose(float(prior_pose[0, 3]), float(prior_pose[1, 3]))

"""Ray-cast depth frames of a floor with joists (and clutter) through the L515 model, for tests.

Each pixel's ray is intersected with the floor (z = 0) and every box in one
vectorised pass, then depth noise that grows with range, random dropout and
the report's floor reflections (Figure 2.7: a shiny floor in front of a joist
mirrors it, so the sensor sees a point *below* the floor) are added, seeded.
The simulator produces the same ``DepthFrame`` type from PyBullet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from joistbt.perception.camera import (
    L515_MAX_RANGE_M,
    L515_MIN_RANGE_M,
    CameraIntrinsics,
    CameraMount,
    DepthFrame,
)
from joistbt.pose import Pose2D


class BoxLike(Protocol):
    """Anything shaped like a box on the floor (``world.Joist`` is one); read only."""

    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def yaw(self) -> float: ...
    @property
    def height(self) -> float: ...
    @property
    def width(self) -> float: ...
    @property
    def length(self) -> float: ...


@dataclass(frozen=True)
class Box:
    """A box on the floor: footprint centre (m), yaw (rad, 0 = long axis along +Y), size (m).

    ``width`` runs along (cos yaw, sin yaw), ``length`` along (-sin yaw, cos yaw),
    the convention of ``joistbt.world.Joist``.
    """

    x: float
    y: float
    yaw: float = 0.0
    height: float = 0.10
    width: float = 0.04
    length: float = 0.83

    def near_edge_distance(self) -> float:
        """Perpendicular distance from the origin to the face line nearer to it (m)."""
        s = abs(math.cos(self.yaw) * self.x + math.sin(self.yaw) * self.y)
        return s - self.width / 2.0


@dataclass(frozen=True)
class SensorNoise:
    """The depth sensor's imperfections; all zero gives an ideal sensor.

    ``sigma0 + sigma_per_m * depth`` is the depth noise (m), clipped to
    ``sigma_max``; ``dropout`` the fraction of pixels lost; ``reflection`` the
    chance that a floor pixel within ``reflection_reach`` in front of a joist
    sees the joist mirrored in the floor.
    """

    sigma0: float = 0.002
    sigma_per_m: float = 0.0015
    sigma_max: float = 0.005
    dropout: float = 0.02
    reflection: float = 0.3
    reflection_reach: float = 0.10

    @classmethod
    def ideal(cls) -> SensorNoise:
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Scene:
    """Joists and clutter boxes in ``world``; the robot (``base_footprint``) at ``robot``."""

    joists: Sequence[BoxLike]
    clutter: Sequence[BoxLike] = ()
    robot: Pose2D = field(default_factory=Pose2D)


def _box_hits(origin: np.ndarray, dirs: np.ndarray, box: BoxLike) -> np.ndarray:
    """Ray parameter of the first hit of each ray (origin + t dirs, t > 0) on a box; inf if none."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    # Into the box frame: u along the width axis, v along the long axis, z up.
    o = origin - np.array([box.x, box.y, 0.0])
    rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    o_l = rot @ o if o.ndim == 1 else o @ rot.T
    d_l = dirs @ rot.T
    lo = np.array([-box.width / 2.0, -box.length / 2.0, 0.0])
    hi = np.array([box.width / 2.0, box.length / 2.0, box.height])
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d_l
        t1 = (lo - o_l) * inv
        t2 = (hi - o_l) * inv
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tmax >= tmin) & (tmin > 1e-9)
    return np.where(hit, tmin, np.inf)


def _to_robot(box: BoxLike, robot: Pose2D) -> Box:
    """The box as seen from ``base_footprint`` at ``robot``."""
    xy = robot.inverse().apply(np.array([box.x, box.y]))
    return Box(float(xy[0]), float(xy[1]), box.yaw - robot.yaw, box.height, box.width, box.length)


def render_depth(scene: Scene, *, intrinsics: CameraIntrinsics | None = None,
                 mount: CameraMount | None = None, noise: SensorNoise | None = None,
                 seed: int = 0, stamp: float = 0.0) -> DepthFrame:
    """Ray-cast one depth frame of ``scene`` from the robot's camera (m along the optical axis)."""
    intr = intrinsics or CameraIntrinsics.from_fov(640, 480)
    mnt = mount or CameraMount()
    nz = noise if noise is not None else SensorNoise()
    rng = np.random.default_rng(seed)
    pose = mnt.transform()
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    rays_opt = np.stack([(u.ravel() - intr.cx) / intr.fx, (v.ravel() - intr.cy) / intr.fy,
                         np.ones(u.size)], axis=1)  # optical z = 1, so the ray parameter is depth
    dirs = rays_opt @ pose[:3, :3].T
    origin = pose[:3, 3]

    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(dirs[:, 2] < 0, -origin[2] / dirs[:, 2], np.inf)
    joists = [_to_robot(j, scene.robot) for j in scene.joists]
    boxes = joists + [_to_robot(b, scene.robot) for b in scene.clutter]
    t = t_floor.copy()
    for b in boxes:
        t = np.minimum(t, _box_hits(origin, dirs, b))

    if nz.reflection > 0 and joists:
        t = _add_reflections(t, t_floor, origin, dirs, joists, nz, rng)
    depth = t
    if nz.sigma_max > 0:
        sigma = np.clip(nz.sigma0 + nz.sigma_per_m * depth, 0.0, nz.sigma_max)
        sigma[~np.isfinite(sigma)] = 0.0
        depth = depth + rng.standard_normal(depth.size) * sigma
    if nz.dropout > 0:
        depth[rng.random(depth.size) < nz.dropout] = 0.0
    depth[~np.isfinite(depth) | (depth < L515_MIN_RANGE_M) | (depth > L515_MAX_RANGE_M)] = 0.0
    return DepthFrame(stamp, depth.reshape(intr.height, intr.width).astype(np.float32), intr)


def _add_reflections(t: np.ndarray, t_floor: np.ndarray, origin: np.ndarray,
                     dirs: np.ndarray, joists: Sequence[Box], nz: SensorNoise,
                     rng: np.random.Generator) -> np.ndarray:
    """Lengthen some floor rays in front of a joist by the mirrored path to it (below z = 0)."""
    on_floor = np.isfinite(t_floor) & (t == t_floor)
    idx = np.flatnonzero(on_floor & (rng.random(t.size) < nz.reflection))
    if idx.size == 0:
        return t
    f = origin + dirs[idx] * t_floor[idx, None]  # floor points
    mirrored = dirs[idx] * np.array([1.0, 1.0, -1.0])
    mirrored /= np.linalg.norm(mirrored, axis=1, keepdims=True)
    ray_len = np.linalg.norm(dirs[idx], axis=1)
    mirror_t = np.full(idx.size, np.inf)
    for j in joists:
        s = _box_hits(f, mirrored, j)
        ok = s <= nz.reflection_reach
        mirror_t[ok] = np.minimum(mirror_t[ok], t_floor[idx[ok]] + s[ok] / ray_len[ok])
    out = t.copy()
    hit = np.isfinite(mirror_t)
    out[idx[hit]] = mirror_t[hit]
    return out


def crossing_scene(rng: np.random.Generator, ahead: tuple[float, float] = (0.8, 1.3)) -> Box:
    """One joist of the accuracy sweep: crossing the path ``ahead`` m ahead, yaw -60..60 deg."""
    return Box(x=float(rng.uniform(*ahead)), y=float(rng.uniform(-0.15, 0.15)),
               yaw=math.radians(float(rng.uniform(-60.0, 60.0))),
               height=float(rng.uniform(0.08, 0.20)), width=float(rng.uniform(0.04, 0.06)),
               length=0.83)

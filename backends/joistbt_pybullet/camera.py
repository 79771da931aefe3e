"""The simulated RealSense L515: a depth image rendered from the camera's true pose.

Joists, clutter and the robot are rendered with PyBullet's tiny renderer through a
projection built from ``CameraIntrinsics`` (so the image obeys the pinhole model the
perception code uses, non-square pixels included). The floor is the plane z = 0, and
its depth is the exact ray-plane intersection: rasterising a floor that fills the
image costs the tiny renderer ~20 ms a frame for no information, so the floor's
visual is hidden while rendering and the nearer of the two depths is kept.

The world's mount errors live in the optical transform (``mount_in_body``), which both
the rendering and the IMU use; the URDF's camera link is the nominal mount's body.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from joistbt.perception.camera import (
    L515_MAX_RANGE_M,
    L515_MIN_RANGE_M,
    CameraIntrinsics,
    CameraMount,
    DepthFrame,
)
from joistbt.world import CameraSettings, Joist
from joistbt_pybullet.noise import DepthNoise, reflection_ranges

REFLECTION_REACH = 0.3  # m: floor this far around a joist's footprint may mirror it
NEAR = 0.02  # m: clip planes of the render (the L515 itself sees 0.25-9 m)
FAR = 12.0
GL_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])  # OpenGL camera axes from OpenCV's


def projection_matrix(k: CameraIntrinsics, near: float = NEAR, far: float = FAR) -> np.ndarray:
    """OpenGL projection reproducing pinhole ``k`` (pixel centres at integer coordinates)."""
    m = np.zeros((4, 4))
    m[0, 0] = 2.0 * k.fx / k.width
    m[1, 1] = 2.0 * k.fy / k.height
    m[0, 2] = 1.0 - (2.0 * k.cx + 1.0) / k.width
    m[1, 2] = (2.0 * k.cy + 1.0) / k.height - 1.0
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def mount_in_body(settings: CameraSettings) -> np.ndarray:
    """4x4 pose of the true optical frame in ``base_link``: the nominal mount turned by the
    mount errors (pitch added to the nominal pitch, roll about the optical axis)."""
    c, s = math.cos(settings.mount_roll_error), math.sin(settings.mount_roll_error)
    roll = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.eye(4)
    t[:3, :3] = CameraMount(pitch=settings.pitch + settings.mount_pitch_error).rotation() @ roll
    t[:3, 3] = (settings.forward, 0.0, settings.above_body)
    return t


class SimulatedL515:
    """Renders depth frames for one backend's client."""

    def __init__(self, client: object, settings: CameraSettings, noise: DepthNoise,
                 joists: tuple[Joist, ...], floor: int) -> None:
        self.client = client
        self.settings = settings
        self.noise = noise
        self.joists = joists
        self.floor = floor
        self.intrinsics = CameraIntrinsics.from_fov(settings.width, settings.height,
                                                    settings.hfov_deg, settings.vfov_deg)
        k = self.intrinsics
        self.mount = mount_in_body(settings)
        self._projection = projection_matrix(k).flatten(order="F").tolist()
        u, v = np.meshgrid(np.arange(k.width), np.arange(k.height))
        rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, float)], -1)
        self.rays = rays.astype(np.float32)
        self.ray_cos = (1.0 / np.linalg.norm(rays, axis=-1)).astype(np.float32)  # axial / range
        self.unit_rays = (rays * self.ray_cos[..., None]).reshape(-1, 3)
        # the pixels _reflections traces (every second one both ways), contiguous
        self._coarse_rays = self.unit_rays.reshape(k.height, k.width, 3)[::2, ::2].reshape(-1, 3)
        self._coarse_cos = self.ray_cos[::2, ::2].ravel()
        self._optical_from_world = np.eye(4)

    def render(self, world_from_optical: np.ndarray) -> np.ndarray:
        """Clean axial depth (m, inf where nothing within FAR) seen from ``world_from_optical``."""
        k = self.intrinsics
        self._optical_from_world = np.linalg.inv(world_from_optical)  # _reflection_window's too
        view = (GL_FROM_OPTICAL @ self._optical_from_world).flatten(order="F").tolist()
        c = self.client
        c.changeVisualShape(self.floor, -1, rgbaColor=[0.8, 0.75, 0.65, 0.0])  # type: ignore[attr-defined]
        try:
            img = c.getCameraImage(  # type: ignore[attr-defined]
                k.width, k.height, view, self._projection, renderer=p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK, shadow=0)
        finally:
            c.changeVisualShape(self.floor, -1, rgbaColor=[0.8, 0.75, 0.65, 1.0])  # type: ignore[attr-defined]
        # float32 throughout: the depth buffer itself is float32
        zbuf = np.asarray(img[3], dtype=np.float32).reshape(k.height, k.width)
        # in place: FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)
        depth = np.multiply(zbuf, np.float32(FAR - NEAR))
        np.subtract(np.float32(FAR), depth, out=depth)
        np.divide(np.float32(FAR * NEAR), depth, out=depth)
        depth[zbuf >= np.float32(1.0 - 1e-7)] = np.inf
        self._floor = self.floor_depth(world_from_optical)
        return np.minimum(depth, self._floor, out=depth)

    def floor_depth(self, world_from_optical: np.ndarray) -> np.ndarray:
        """Axial depth of the plane z = 0 for every pixel (inf where the ray misses it)."""
        rot, origin = world_from_optical[:3, :3], world_from_optical[:3, 3]
        dz = self.rays @ rot[2].astype(np.float32)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.float32(-origin[2]) / dz
        s[dz >= -1e-9] = np.inf
        return s

    def capture(self, stamp: float, world_from_body: np.ndarray) -> DepthFrame:
        """One noisy depth frame at ``stamp`` seen from the body's true pose; the frame itself
        carries no pose (the robot estimates it)."""
        world_from_optical = world_from_body @ self.mount
        clean = self.render(world_from_optical)
        extra = None
        if self.noise.settings.reflections > 0 and self.joists:
            extra = self._reflections(world_from_optical, clean)
        rng = clean / self.ray_cos
        valid = np.isfinite(clean) & (rng >= L515_MIN_RANGE_M) & (rng <= L515_MAX_RANGE_M)
        depth = self.noise.apply(np.where(valid, clean, 0.0), extra, self.ray_cos)
        return DepthFrame(stamp=stamp, depth=depth, intrinsics=self.intrinsics)

    def _reflections(self, world_from_optical: np.ndarray, clean: np.ndarray) -> np.ndarray:
        """Extra range of each floor pixel's mirror bounce into a joist (NaN: none).

        The bounce is traced for every second pixel in both directions and shared with
        the three neighbours (path lengths vary smoothly; this quarters the cost).
        """
        floor = self._floor
        on_floor = np.isfinite(floor) & (clean >= floor - 1e-6)
        on_floor &= self._reflection_window(self._optical_from_world)
        h, w = clean.shape
        coarse = on_floor[::2, ::2]
        if not coarse.any():
            return np.full(clean.shape, np.nan)
        traced = coarse.ravel()
        rot, origin = world_from_optical[:3, :3], world_from_optical[:3, 3]
        # compress: a boolean index of (N, 3) rows costs numpy ten times as much
        dirs = np.compress(traced, self._coarse_rays, axis=0) @ rot.T
        ranges = floor[::2, ::2].ravel()[traced] / self._coarse_cos[traced]
        sub = np.full(coarse.shape, np.nan)
        sub[coarse] = reflection_ranges(origin, dirs, ranges, self.joists)
        # columns first: repeating rows then copies whole rows
        extra = np.repeat(np.repeat(sub, 2, axis=1), 2, axis=0)[:h, :w]
        extra[~on_floor] = np.nan
        return extra

    def _reflection_window(self, optical_from_world: np.ndarray) -> np.ndarray:
        """Pixels whose floor point may lie within REFLECTION_REACH of a joist's footprint:
        the image bounding box of each grown footprint (everything if a corner is behind)."""
        k = self.intrinsics
        window = np.zeros((k.height, k.width), dtype=bool)
        for j in self.joists:
            (ax, ay), (lx, ly) = j.axes()
            hw, hl = j.width / 2 + REFLECTION_REACH, j.length / 2 + REFLECTION_REACH
            corners = np.array([[j.x + su * hw * ax + sv * hl * lx,
                                 j.y + su * hw * ay + sv * hl * ly, 0.0, 1.0]
                                for su in (-1, 1) for sv in (-1, 1)])
            cam = corners @ optical_from_world.T
            if np.any(cam[:, 2] <= 1e-3):
                return np.ones_like(window)
            u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
            v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
            u0, u1 = max(int(np.floor(u.min())), 0), min(int(np.ceil(u.max())) + 1, k.width)
            v0, v1 = max(int(np.floor(v.min())), 0), min(int(np.ceil(v.max())) + 1, k.height)
            if u0 < u1 and v0 < v1:
                window[v0:v1, u0:u1] = True
        return window

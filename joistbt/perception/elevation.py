"""Stage 2: the elevation grid (a top-down height image) and the fused, rolling ``ElevationMap``.

A grid's row 0 is the far edge and column 0 the left (+Y) edge, so the array
reads as a picture with the camera at the bottom middle, as in the report.
A cell's height is the *mean* of its points: depth noise averages out (a
per-cell max is biased up by about two sigmas, i.e. 5-10 mm here), and it
is one ``bincount``. Cells with no points are NaN; points below the floor by
more than ``floor_tolerance`` are the report's reflections (Figure 2.7), not
surfaces, and are dropped so they cannot become edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from joistbt.pose import Pose2D


@dataclass(frozen=True)
class GridSpec:
    """Where a grid lies in ``base_footprint``: near edge ``x_near`` (the camera's ground
    projection), ``forward`` x ``lateral`` (m) centred on y = 0, cells of ``resolution`` (m),
    heights kept in [-``floor_tolerance``, ``max_height``) (m)."""

    x_near: float = 0.25
    forward: float = 1.0
    lateral: float = 1.2
    max_height: float = 0.4
    resolution: float = 0.01
    floor_tolerance: float = 0.02

    @property
    def rows(self) -> int:
        return max(1, round(self.forward / self.resolution))

    @property
    def cols(self) -> int:
        return max(1, round(self.lateral / self.resolution))

    @property
    def x_far(self) -> float:
        return self.x_near + self.rows * self.resolution

    @property
    def y_left(self) -> float:
        return self.cols * self.resolution / 2.0

    def cell_to_xy(self, row: np.ndarray, col: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``base_footprint`` (x, y) of (fractional) cell coordinates; integers are centres."""
        r = np.asarray(row, dtype=float)
        c = np.asarray(col, dtype=float)
        return self.x_far - (r + 0.5) * self.resolution, self.y_left - (c + 0.5) * self.resolution

    def xy_to_cell(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fractional (row, col) of ``base_footprint`` points; the inverse of ``cell_to_xy``."""
        return ((self.x_far - np.asarray(x, dtype=float)) / self.resolution - 0.5,
                (self.y_left - np.asarray(y, dtype=float)) / self.resolution - 0.5)

    def camera_cell(self) -> tuple[float, float]:
        """Fractional (row, col) of the camera's ground projection (bottom middle)."""
        r, c = self.xy_to_cell(np.array(self.x_near), np.array(0.0))
        return float(r), float(c)


@dataclass(frozen=True)
class ElevationGrid:
    """Heights (m, float32, NaN = unknown) on the cells of ``spec``, ``(rows, cols)``."""

    spec: GridSpec
    heights: np.ndarray


_COUNT_UNIT = float(2**20)  # one bincount gives sum and count: each point weighs z + 2**20
_EXACT_FLOAT32 = 2**24  # bin numbers up to this are exact in float32


def grid_from_points(points: np.ndarray, spec: GridSpec) -> ElevationGrid:
    """Mean height per cell of the points inside the crop of ``spec``; NaN where none fell.

    ``points`` is (N, 3) in ``base_footprint``; NaN or inf rows are ignored. Row r
    holds x in (x_far - (r + 1) res, x_far - r res], column c likewise in y from
    ``y_left``, and a point counts when -``floor_tolerance`` <= z < ``max_height``.
    """
    pts = np.asarray(points)
    if pts.dtype != np.float32 and pts.dtype != np.float64:
        pts = pts.astype(np.float64)
    rows, cols = spec.rows, spec.cols
    if len(pts) == 0:
        return ElevationGrid(spec, np.full((rows, cols), np.nan, dtype=np.float32))
    layer = (rows + 2) * (cols + 2)
    if pts.dtype == np.float32 and 3 * layer > _EXACT_FLOAT32:
        pts = pts.astype(np.float64)
    # One bincount over a padded volume, 3 z-layers (below, inside, above) of the grid with a
    # one-cell border, so every point, NaN and inf included, has a bin and none needs a mask.
    # Its weights carry both the count (in units of 2**20) and the sum of heights (far below
    # 2**19 per cell).
    weights = np.add(pts[:, 2], _COUNT_UNIT, dtype=np.float64)
    acc = np.bincount(_bins(pts, spec), weights=weights, minlength=3 * layer)[layer:2 * layer]
    acc = acc.reshape(rows + 2, cols + 2)[1:-1, 1:-1]
    count = np.rint(acc / _COUNT_UNIT)
    with np.errstate(invalid="ignore", divide="ignore"):
        heights = ((acc - count * _COUNT_UNIT) / count).astype(np.float32)
    return ElevationGrid(spec, heights)


def _bins(pts: np.ndarray, spec: GridSpec) -> np.ndarray:
    """Each point's flat bin in the padded (3, rows + 2, cols + 2) volume of ``grid_from_points``.

    Whole-array passes over the interleaved (row + 1, col + 1, z-layer) of one affine
    ``cv2.transform``: truncated, NaN to 0, clamped per channel to [0, n + 1] (so anything
    outside the crop lands on the border or in a dropped z-layer), then one more transform
    folds the three into the flat bin, exact in floating point.
    """
    rows, cols = spec.rows, spec.cols
    inv = 1.0 / spec.resolution
    z_lo = -spec.floor_tolerance
    z_span = spec.max_height - z_lo
    m = np.array([[-inv, 0.0, 0.0, spec.x_far * inv + 1.0],
                  [0.0, -inv, 0.0, spec.y_left * inv + 1.0],
                  [0.0, 0.0, 1.0 / z_span, 1.0 - z_lo / z_span]], dtype=pts.dtype)
    q = cv2.transform(np.ascontiguousarray(pts).reshape(-1, 1, 3), m)
    np.trunc(q, out=q)
    np.fmax(q, 0.0, out=q)
    cv2.min(q, (rows + 1.0, cols + 1.0, 2.0, 0.0), dst=q)
    fold = np.array([[cols + 2.0, 1.0, (rows + 2.0) * (cols + 2.0)]], dtype=q.dtype)
    return cv2.transform(q, fold).reshape(-1).astype(np.int64)


class ElevationMap:
    """Successive frames fused in the world frame with their odometry poses, cropped on demand.

    What SSL-SLAM's global map gave the report: cells seen from afar stay known
    when the robot is close and the camera no longer sees them. Memory is
    fixed: a ``size`` x ``size`` m ring buffer that re-centres on the robot as
    it moves, clearing cells that scroll out, so it never grows with mission
    length. Each cell keeps a running mean whose weight is capped at
    ``max_weight`` points, so newer observations can overwrite older ones.
    """

    def __init__(self, size: float = 4.0, resolution: float = 0.01,
                 floor_tolerance: float = 0.02, max_height: float = 0.4,
                 max_weight: float = 200.0) -> None:
        if size <= 0 or resolution <= 0:
            raise ValueError(f"ElevationMap needs size > 0 and resolution > 0, found "
                             f"size={size}, resolution={resolution}")
        self.resolution = resolution
        self.n = max(2, round(size / resolution))
        self.floor_tolerance = floor_tolerance
        self.max_height = max_height
        self.max_weight = max_weight
        self._sum = np.zeros(self.n * self.n, dtype=np.float64)
        self._count = np.zeros(self.n * self.n, dtype=np.float64)
        self._origin: tuple[int, int] | None = None  # global index of the window's lower corner

    @property
    def nbytes(self) -> int:
        """Memory held by the map's layers (constant for its lifetime)."""
        return self._sum.nbytes + self._count.nbytes

    def _recentre(self, pose: Pose2D) -> None:
        half = self.n // 2
        new = (math.floor(pose.x / self.resolution) - half,
               math.floor(pose.y / self.resolution) - half)
        if self._origin is None:
            self._origin = new
            return
        s = self._sum.reshape(self.n, self.n)
        c = self._count.reshape(self.n, self.n)
        for axis in (0, 1):
            old_o, new_o = self._origin[axis], new[axis]
            if old_o == new_o:
                continue
            if abs(new_o - old_o) >= self.n:
                s[...] = 0.0
                c[...] = 0.0
                break
            lo, hi = (old_o, new_o) if new_o > old_o else (new_o + self.n, old_o + self.n)
            # the global indices leaving share their slots with those entering
            gone = np.arange(lo, hi) % self.n
            if axis == 0:
                s[gone, :] = 0.0
                c[gone, :] = 0.0
            else:
                s[:, gone] = 0.0
                c[:, gone] = 0.0
        self._origin = new

    def _window(self, pose: Pose2D) -> np.ndarray:
        """3x4 affine map from ``base_footprint`` at world ``pose`` to (row, col, z) of the
        window: fractional window indices (global cell minus the window's origin) and z."""
        assert self._origin is not None
        c, s = math.cos(pose.yaw) / self.resolution, math.sin(pose.yaw) / self.resolution
        return np.array([[c, -s, 0.0, pose.x / self.resolution - self._origin[0]],
                         [s, c, 0.0, pose.y / self.resolution - self._origin[1]],
                         [0.0, 0.0, 1.0, 0.0]])

    def _slots(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat ring-buffer slot of window points (N, 3) and whether each lies inside."""
        assert self._origin is not None
        n = self.n
        with np.errstate(invalid="ignore"):  # NaN compares False: outside
            di = np.floor(q[:, 0])
            dj = np.floor(q[:, 1])
            inside = (di >= 0) & (di < n) & (dj >= 0) & (dj < n)
        # window index -> ring slot: (index + origin) mod n, as a lookup of n entries
        ring_i = (np.arange(n) + self._origin[0]) % n * n
        ring_j = (np.arange(n) + self._origin[1]) % n
        return (ring_i.take(np.where(inside, di, 0).astype(np.intp))
                + ring_j.take(np.where(inside, dj, 0).astype(np.intp))), inside

    def integrate(self, points: np.ndarray, pose: Pose2D) -> None:
        """Add one cloud (N, 3, ``base_footprint`` at capture) taken at world ``pose``.

        One ``cv2.transform`` (in double) takes the points into window cells, and the
        sums and counts grow only at the cells hit (``np.add.at``), never over the
        whole map, so a frame costs its points, not the map's size.
        """
        # float64: a float32 window index (up to n = 400) would move points 0.3 um from
        # a cell edge into the next cell
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"points must be an (N, 3) array, found shape {pts.shape}")
        self._recentre(pose)
        q = cv2.transform(np.ascontiguousarray(pts).reshape(-1, 1, 3),
                          self._window(pose)).reshape(-1, 3)
        slot, inside = self._slots(q)
        z = q[:, 2]
        with np.errstate(invalid="ignore"):
            inside &= (z >= -self.floor_tolerance) & (z <= self.max_height)
        slot, z = slot[inside], z[inside]
        np.add.at(self._sum, slot, z)  # z is float64: the points were
        np.add.at(self._count, slot, 1.0)
        over = slot[self._count.take(slot) > self.max_weight]  # repeats are harmless
        if len(over):
            self._sum[over] *= self.max_weight / self._count[over]
            self._count[over] = self.max_weight

    def crop(self, pose: Pose2D, spec: GridSpec) -> ElevationGrid:
        """The map seen from ``base_footprint`` at world ``pose``, on the cells of ``spec``."""
        rows, cols = spec.rows, spec.cols
        if self._origin is None:
            return ElevationGrid(spec, np.full((rows, cols), np.nan, dtype=np.float32))
        q = cv2.transform(_cell_centres(spec), self._window(pose)).reshape(-1, 3)
        slot, inside = self._slots(q)
        cnt = np.where(inside, self._count.take(slot), 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            h = np.where(cnt > 0, self._sum.take(slot) / cnt, np.nan)
        return ElevationGrid(spec, h.astype(np.float32).reshape(rows, cols))


@lru_cache(maxsize=8)
def _cell_centres(spec: GridSpec) -> np.ndarray:
    """(rows * cols, 1, 3) ``base_footprint`` centres (x, y, 0) of the cells, row-major."""
    r, c = np.meshgrid(np.arange(spec.rows), np.arange(spec.cols), indexing="ij")
    x, y = spec.cell_to_xy(r.ravel(), c.ravel())
    out = np.column_stack([x, y, np.zeros_like(x)]).reshape(-1, 1, 3)
    out.flags.writeable = False
    return out

"""Stage 3: filling the grid's unknown (NaN) cells, two ways, measured against each other.

``fill_telea`` is the report's: OpenCV's fast-marching inpainting (Telea 2004).
It diffuses the joist's top into the occlusion shadow behind it, which is why
the report's Table 2.3 reads a 4 cm joist as 8-13 cm wide. ``fill_occlusion``
knows where the camera is: it walks each unknown run along the ray from the
camera's ground projection and fills it from the *lower* side (a min-fill, as
ANYbotics' perceptive-locomotion filters do): the lower of the two known cells
that bound the run, or, when nothing beyond it is known, the lowest cell seen
on the way from the camera. A shadow behind a raised edge so takes the floor,
not the joist's top, and the back edge stays where it is, even when the shadow
runs off the grid; a hole in the joist's top takes the top. Neither
ever assumes that unknown means floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from joistbt.perception.elevation import ElevationGrid, GridSpec

FILL_METHODS = ("occlusion", "telea")
_TELEA_UNITS_PER_M = 1e6  # heights enter cv2.inpaint in micrometres


def fill_telea(grid: ElevationGrid, radius_cells: float = 3.0) -> np.ndarray:
    """Telea inpainting of the NaN cells; heights in, heights out (m, float32)."""
    return _telea(grid.heights, radius_cells)


def _telea(heights: np.ndarray, radius_cells: float) -> np.ndarray:
    h = np.asarray(heights, dtype=np.float32)
    unknown = np.isnan(h)
    if not unknown.any():
        return h.copy()
    if unknown.all():
        return np.zeros_like(h)
    # OpenCV's float Telea adds a rounding term of about one pixel-value unit (measured: a
    # 0.1234 m plane comes back 1.28 m off in metres, 1.4 mm off in millimetres), so heights go
    # in as micrometres (1.4 um off; float32 still resolves 0.03 um at 0.4 m). A one-cell
    # replicated border takes the wrong fill that the image's own border cells would get.
    um = np.where(unknown, 0.0, h * _TELEA_UNITS_PER_M).astype(np.float32)
    um_bordered = cv2.copyMakeBorder(um, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    mask = cv2.copyMakeBorder(unknown.astype(np.uint8), 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    out = cv2.inpaint(um_bordered, mask, float(radius_cells), cv2.INPAINT_TELEA)
    return (out[1:-1, 1:-1] / _TELEA_UNITS_PER_M).astype(np.float32)


@dataclass(frozen=True)
class _Bundle:
    """Rays of about the same length, resampled from the camera's ground projection.

    ``sample_cell`` (R, A) is the flat cell under step r of ray a (``rows * cols`` off the
    grid), steps first so the scans go along axis 0 over whole rows of rays. ``rise``
    (R, 1) is r + 1 and ``fall`` R - r: a sample's step counted from either end of its ray,
    0 being left for "none", the NaN row padded before or beyond the ray. ``offset`` is
    where its (R, A) samples start in the flat buffers of all bundles, ``padded_offset``
    where its (R + 2, A) padded samples do.
    """

    sample_cell: np.ndarray
    rise: np.ndarray
    fall: np.ndarray
    offset: int
    padded_offset: int


@dataclass(frozen=True)
class _Rays:
    """The grid along rays from the camera's ground projection (nearest cell), in bundles
    cut to their rays' length (a sideways ray leaves a long grid early: one rectangle of
    all rays would scan 2.4x the samples on the 3 m crop). Each cell reads its fill from
    the flat sample ``cell_sample`` of all bundles; its padded samples start at
    ``cell_padded`` and step by ``cell_stride``, ``cell_steps`` long."""

    bundles: tuple[_Bundle, ...]
    cell_sample: np.ndarray
    cell_padded: np.ndarray
    cell_stride: np.ndarray
    cell_steps: np.ndarray
    padded: int


BUNDLES = 4  # rays sorted by length, cut into this many bundles of equal count
# (when that scans at most 2/3 of the samples one rectangle of all rays would)


@lru_cache(maxsize=8)
def _rays(spec: GridSpec) -> _Rays:
    rows, cols = spec.rows, spec.cols
    rc, cc = spec.camera_cell()
    reach = math.hypot(max(rc + 0.5, rows - rc), max(cc + 0.5, cols - cc))
    n_steps = math.ceil(reach) + 1
    n_rays = max(8, math.ceil(math.pi * reach))  # about 1 cell apart at the far corners
    ang = np.linspace(0.0, math.pi, n_rays)  # from the robot's right (+col) to its left
    rad = np.arange(n_steps, dtype=float)
    r = np.rint(rc - rad[:, None] * np.sin(ang)[None, :]).astype(np.int64)
    c = np.rint(cc + rad[:, None] * np.cos(ang)[None, :]).astype(np.int64)
    ok = (r >= 0) & (r < rows) & (c >= 0) & (c < cols)
    sample_cell = np.where(ok, r * cols + c, rows * cols)
    gr, gc = np.meshgrid(np.arange(rows, dtype=float), np.arange(cols, dtype=float),
                         indexing="ij")
    a = np.rint(np.arctan2(rc - gr, gc - cc) / math.pi * (n_rays - 1)).astype(np.int64)
    k = np.rint(np.hypot(rc - gr, gc - cc)).astype(np.int64)
    cell_ray = np.clip(a, 0, n_rays - 1).ravel()
    cell_step = np.clip(k, 0, n_steps - 1).ravel()
    # a ray's length: past its last sample on the grid and the farthest step a cell reads
    # (beyond both every sample is off the grid, so cutting it there changes no fill)
    length = np.where(ok.any(axis=0), n_steps - np.argmax(ok[::-1], axis=0), 1)
    np.maximum.at(length, cell_ray, cell_step + 1)
    order = np.argsort(length, kind="stable")
    split = np.array_split(order, min(BUNDLES, n_rays))
    if sum(int(length[ids].max()) * len(ids) for ids in split) * 1.5 > n_steps * n_rays:
        split = [np.arange(n_rays)]  # not worth the bundles' overhead (a short, wide grid)
    bundles, column = [], np.empty(n_rays, np.int64)
    bundle_of = np.empty(n_rays, np.int64)
    samples = padded = 0
    for b, ids in enumerate(split):
        steps = int(length[ids].max())
        column[ids] = np.arange(len(ids))
        bundle_of[ids] = b
        step_type = np.int16 if steps < np.iinfo(np.int16).max else np.int32
        rise = np.arange(1, steps + 1, dtype=step_type)[:, None]
        bundles.append(_Bundle(np.ascontiguousarray(sample_cell[:steps, ids]), rise,
                               rise[::-1].copy(), samples, padded))
        samples += steps * len(ids)
        padded += (steps + 2) * len(ids)
    width = np.array([b.sample_cell.shape[1] for b in bundles], np.int64)[bundle_of]
    steps_of = np.array([b.sample_cell.shape[0] for b in bundles], np.int64)[bundle_of]
    first = np.array([b.offset for b in bundles], np.int64)[bundle_of]
    first_padded = np.array([b.padded_offset for b in bundles], np.int64)[bundle_of]
    stride, col = width[cell_ray], column[cell_ray]
    out = _Rays(tuple(bundles), first[cell_ray] + cell_step * stride + col,
                first_padded[cell_ray] + col, stride, steps_of[cell_ray], padded)
    for arr in (out.cell_sample, out.cell_padded, out.cell_stride, out.cell_steps,
                *(x for b in bundles for x in (b.sample_cell, b.rise, b.fall))):
        arr.flags.writeable = False
    return out


def _scan(op: np.ufunc, x: np.ndarray, reverse: bool = False) -> np.ndarray:
    """Running ``op`` (an associative, idempotent ufunc: min, max, fmin) along axis 0.

    Hillis-Steele doubling: log2(len) whole-array passes, each SIMD over all columns,
    2-3 x faster here than ``op.accumulate(axis=0)``, whose inner loop is scalar.
    ``reverse`` runs it from the end.
    """
    a = np.array(x, copy=True)
    b = np.empty_like(a)
    n, s = len(a), 1
    while s < n:
        if reverse:
            b[n - s:] = a[n - s:]
            op(a[:n - s], a[s:], out=b[:n - s])
        else:
            b[:s] = a[:s]
            op(a[s:], a[:n - s], out=b[s:])
        a, b = b, a
        s *= 2
    return a


def fill_occlusion(grid: ElevationGrid) -> np.ndarray:
    """Occlusion-aware min-fill along camera rays (m, float32); see the module docstring.

    Along each ray (one column of the resampled grid) a running minimum from the
    camera gives the lowest cell seen so far, and running maxima of the known
    samples' steps, counted from either end, the last known cell before and the
    first beyond; the three are read only at the step each cell takes its fill from.
    Cells no ray bounds (beside the camera, outside the field of view) take the
    first known cell straight ahead; Telea only if whole columns are unknown.
    """
    h = np.asarray(grid.heights, dtype=np.float32)
    unknown = np.isnan(h)
    if not unknown.any():
        return h.copy()
    if unknown.all():
        return np.zeros_like(h)
    rays = _rays(grid.spec)
    cells = np.append(h.ravel(), np.float32(np.nan))
    padded = np.full(rays.padded, np.nan, np.float32)  # a NaN row at each end of each bundle
    lower_parts: list[NDArray[np.float32]] = []
    before_parts: list[NDArray[np.signedinteger]] = []  # int16 or int32 steps
    beyond_parts: list[NDArray[np.signedinteger]] = []
    for b in rays.bundles:
        n, m = b.sample_cell.shape
        v = padded[b.padded_offset:b.padded_offset + (n + 2) * m].reshape(n + 2, m)[1:-1]
        np.take(cells, b.sample_cell, out=v)
        known = ~np.isnan(v)
        lower_parts.append(_scan(np.fmin, v).ravel())  # NaN until the first known sample
        # the padded row of the last known sample, 0 if none; and n + 1 - the padded row
        # of the first known beyond
        before_parts.append(_scan(np.maximum, known * b.rise).ravel())
        beyond_parts.append(_scan(np.maximum, known * b.fall, reverse=True).ravel())
    lower, before, beyond = (x[0] if len(x) == 1 else np.concatenate(x)
                             for x in (lower_parts, before_parts, beyond_parts))
    at = rays.cell_sample
    row_before = before.take(at).astype(np.int64)
    row_beyond = rays.cell_steps + 1 - beyond.take(at).astype(np.int64)
    near = padded.take(rays.cell_padded + row_before * rays.cell_stride)
    far = padded.take(rays.cell_padded + row_beyond * rays.cell_stride)
    # Bounded on both sides: the lower bound (a shadow takes the floor beyond it, a hole
    # in a joist's top the top). Open beyond: the lowest cell seen on the way out.
    fill = np.where(np.isnan(far), lower.take(at), np.fmin(near, far))
    out = np.where(unknown.ravel(), fill, h.ravel()).reshape(h.shape)
    left = np.isnan(out)
    if left.any():
        out = np.where(left, _ahead(h, unknown), out)
    if np.isnan(out).any():  # whole columns unknown: nothing but diffusion is left
        out = _telea(out, 3.0)
    return out


def _ahead(h: np.ndarray, unknown: np.ndarray) -> np.ndarray:
    """Per cell, the first known cell straight ahead (same column, at or above); NaN if none."""
    rows, cols = h.shape
    padded = np.vstack([np.full((1, cols), np.nan, np.float32), h])  # row 0: "none"
    flat = np.arange(cols, (rows + 1) * cols, dtype=np.int32).reshape(rows, cols)
    last = _scan(np.maximum, np.where(unknown, np.arange(cols, dtype=np.int32), flat))
    return padded.ravel().take(last)


def fill_nan(grid: ElevationGrid, method: str = "occlusion") -> np.ndarray:
    """The grid's heights with every NaN filled by ``method`` (one of ``FILL_METHODS``)."""
    if method == "occlusion":
        return fill_occlusion(grid)
    if method == "telea":
        return fill_telea(grid)
    raise ValueError(f"unknown fill method {method!r}; expected one of {', '.join(FILL_METHODS)}")

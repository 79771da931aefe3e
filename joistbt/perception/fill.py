"""Stage 3: filling the grid's unknown (NaN) cells, two ways, measured against each other.

``fill_telea`` is the report's: OpenCV's fast-marching inpainting (Telea 2004).
It diffuses the joist's top into the occlusion shadow behind it, which is why
the report's Table 2.3 reads a 4 cm joist as 8-13 cm wide. ``fill_occlusion``
knows where the camera is: it walks each unknown run along the ray from the
camera's ground projection and fills it from the *lower* side (a min-fill, as
ANYbotics' perceptive-locomotion filters do): the lower of the first known
cell beyond the run and the lowest cell seen on the way from the camera. A
shadow behind a raised edge so takes the floor, not the joist's top, and the
back edge stays where it is, even when the shadow runs off the grid. Neither
ever assumes that unknown means floor.
"""

from __future__ import annotations

import math
from functools import lru_cache

import cv2
import numpy as np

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
    um = cv2.copyMakeBorder(um, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    mask = cv2.copyMakeBorder(unknown.astype(np.uint8), 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    out = cv2.inpaint(um, mask, float(radius_cells), cv2.INPAINT_TELEA)
    return (out[1:-1, 1:-1] / _TELEA_UNITS_PER_M).astype(np.float32)


@lru_cache(maxsize=8)
def _ray_steps(spec: GridSpec) -> tuple[np.ndarray, np.ndarray, int]:
    """For each cell, the next cell outward and inward along its ray from the camera.

    Returned as flat indices with ``rows * cols`` as the "off the grid" sentinel,
    plus the number of pointer-doubling rounds that cover the longest ray.
    """
    rows, cols = spec.rows, spec.cols
    rc, cc = spec.camera_cell()
    r, c = np.meshgrid(np.arange(rows, dtype=float), np.arange(cols, dtype=float), indexing="ij")
    dr, dc = r - rc, c - cc
    norm = np.hypot(dr, dc)
    norm[norm == 0] = 1.0
    ur, uc = dr / norm, dc / norm
    sentinel = rows * cols

    def step(sign: float) -> np.ndarray:
        nr = np.rint(r + sign * ur).astype(np.int64)
        nc = np.rint(c + sign * uc).astype(np.int64)
        ok = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
        nxt = np.where(ok, nr * cols + nc, sentinel).ravel()
        return np.append(nxt, sentinel)

    rounds = max(1, math.ceil(math.log2(rows + cols + 2)))
    out_, in_ = step(1.0), step(-1.0)
    out_.flags.writeable = False
    in_.flags.writeable = False
    return out_, in_, rounds


@lru_cache(maxsize=8)
def _column_steps(spec: GridSpec) -> np.ndarray:
    """For each cell, the cell one row farther from the camera (sentinel past the far edge)."""
    rows, cols = spec.rows, spec.cols
    idx = np.arange(rows * cols).reshape(rows, cols)
    nxt = np.where(idx >= cols, idx - cols, rows * cols).ravel()
    out = np.append(nxt, rows * cols)
    out.flags.writeable = False
    return out


def _first_known(known_idx: np.ndarray, nxt: np.ndarray, rounds: int) -> np.ndarray:
    """Per cell, the first known cell met following ``nxt`` (itself if known); -1 if none.

    Pointer doubling: after round k, ``f`` looks 2**k steps ahead, so the whole
    grid is done in log2(ray length) vectorised gathers.
    """
    f = known_idx
    p = nxt
    for _ in range(rounds):
        f = np.where(f >= 0, f, f[p])
        p = p[p]
    return f


def _path_min(values: np.ndarray, nxt: np.ndarray, rounds: int) -> np.ndarray:
    """Per cell, the minimum of ``values`` over the cell and every cell ``nxt`` leads to."""
    m = values
    p = nxt
    for _ in range(rounds):
        m = np.minimum(m, m[p])
        p = p[p]
    return m


def fill_occlusion(grid: ElevationGrid) -> np.ndarray:
    """Occlusion-aware min-fill along camera rays (m, float32); Telea for cells no ray bounds."""
    h = np.asarray(grid.heights, dtype=np.float32)
    unknown = np.isnan(h)
    if not unknown.any():
        return h.copy()
    if unknown.all():
        return np.zeros_like(h)
    outward, inward, rounds = _ray_steps(grid.spec)
    flat = h.ravel()
    n = flat.size
    known_idx = np.append(np.where(unknown.ravel(), -1, np.arange(n)), -1)
    far = _first_known(known_idx, outward, rounds)[:n]
    vals = np.append(flat, np.nan)
    far_v = vals[far]  # index -1 reads the NaN sentinel
    # The lower side of whatever raised edge casts the shadow: the lowest cell seen on the
    # way from the camera (the floor in front of a joist), not the joist's top.
    lower = _path_min(np.where(np.isnan(vals), np.inf, vals), inward, rounds)[:n]
    lower = np.where(np.isinf(lower), np.nan, lower)
    with np.errstate(invalid="ignore"):
        filled = np.fmin(far_v, lower)  # NaN only where neither side is known
    out = np.where(unknown.ravel(), filled, flat)
    left = np.isnan(out)
    if left.any():
        # Cells whose ray leaves the grid before meeting a known cell (outside the field of
        # view, beside the camera): take the first known cell straight ahead of them.
        ahead = _first_known(known_idx, _column_steps(grid.spec), rounds)[:n]
        out[left] = vals[ahead[left]]
    out = out.reshape(h.shape).astype(np.float32)
    if np.isnan(out).any():  # whole columns unknown: nothing but diffusion is left
        out = _telea(out, 3.0)
    return out


def fill_nan(grid: ElevationGrid, method: str = "occlusion") -> np.ndarray:
    """The grid's heights with every NaN filled by ``method`` (one of ``FILL_METHODS``)."""
    if method == "occlusion":
        return fill_occlusion(grid)
    if method == "telea":
        return fill_telea(grid)
    raise ValueError(f"unknown fill method {method!r}; expected one of {', '.join(FILL_METHODS)}")

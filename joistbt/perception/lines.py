"""Stage 4: Edge Drawing lines on the filled grid, guarded, merged, measured across.

The grid becomes an 8-bit image scaled by the crop's fixed height (not the
frame's min/max, which one outlier would stretch), Edge Drawing finds line
segments (``cv2.ximgproc.createEdgeDrawing``), near-duplicates (ED often
returns two lines for one step) are merged, and each line is measured across
its length: the height profile over a stripe along the line (not the report's
bounding box, which pulls floor cells into the mean of a slanted line), from
which the edge is placed to a fraction of a cell and the heights of its two
sides are read.

``detectLines`` can overflow a scratch buffer of ``8 * (width + height)``
points when one edge segment is longer than that (opencv_contrib #3429) and
kill the process; ``EdgeDrawingLines`` checks the segments first and fits
such images itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike

_OFFSETS = np.arange(-8.0, 8.01, 0.5)  # cells across the line where the profile is sampled
_TOP_REACH = 8.0  # cells behind an edge searched for the top (width + the face's noise ramp)
_TOP_BAND = 0.008  # m below the top's high level where its plateau's cells are taken


@dataclass(frozen=True)
class EdgeDrawingSettings:
    """Edge Drawing parameters (OpenCV's names), tuned for 1 cm height images."""

    gradient_threshold: int = 20
    anchor_threshold: int = 0
    sigma: float = 1.0
    min_path_length: int = 10
    min_line_length: int = 10  # cells
    line_fit_error: float = 1.0  # cells


class EdgeDrawingLines:
    """Edge Drawing line detection that never lets ``detectLines`` overflow its buffer.

    ``detect`` returns (K, 4) segments ``(col0, row0, col1, row1)`` in pixels.
    When an edge segment is at least ``8 * (width + height)`` points long the
    guard trips (``guard_trips`` counts it) and the lines are fitted here from
    the segments instead (split where they bend, least squares per piece).
    """

    def __init__(self, settings: EdgeDrawingSettings | None = None) -> None:
        self.settings = settings or EdgeDrawingSettings()
        self._ed = cv2.ximgproc.createEdgeDrawing()
        p = cv2.ximgproc.EdgeDrawing.Params()
        s = self.settings
        p.GradientThresholdValue = s.gradient_threshold
        p.AnchorThresholdValue = s.anchor_threshold
        p.Sigma = s.sigma
        p.MinPathLength = s.min_path_length
        p.MinLineLength = s.min_line_length
        p.LineFitErrorThreshold = s.line_fit_error
        self._ed.setParams(p)
        self.guard_trips = 0

    @staticmethod
    def buffer_points(image: np.ndarray) -> int:
        """Points ``detectLines`` has room for: ``8 * (width + height)`` (opencv_contrib #3429)."""
        return 8 * (image.shape[0] + image.shape[1])

    def detect(self, image: np.ndarray) -> np.ndarray:
        img = np.ascontiguousarray(image, dtype=np.uint8)
        if img.ndim != 2 or min(img.shape) < 3:
            return np.zeros((0, 4))
        self._ed.detectEdges(img)
        segments = self._ed.getSegments()
        limit = self.buffer_points(img)
        if any(len(seg) >= limit for seg in segments):
            self.guard_trips += 1
            return fit_segments(segments, self.settings)
        lines = self._ed.detectLines()
        return np.zeros((0, 4)) if lines is None else lines.reshape(-1, 4).astype(float)


def fit_segments(segments: Sequence[ArrayLike], settings: EdgeDrawingSettings) -> np.ndarray:
    """Line segments fitted to edge chains: split where a chain bends, least squares per piece."""
    out = []
    for seg in segments:
        chain = np.asarray(seg, dtype=np.float64).reshape(-1, 2)
        if len(chain) < settings.min_line_length:
            continue
        for a, b in _split(chain, settings.line_fit_error):
            if b - a + 1 < settings.min_line_length:
                continue
            piece = chain[a:b + 1].astype(np.float32)
            vx, vy, x0, y0 = cv2.fitLine(piece, cv2.DIST_L2, 0, 0.01, 0.01).ravel()
            t = (piece[:, 0] - x0) * vx + (piece[:, 1] - y0) * vy
            out.append([x0 + vx * t.min(), y0 + vy * t.min(), x0 + vx * t.max(), y0 + vy * t.max()])
    return np.array(out, dtype=float).reshape(-1, 4)


def _split(chain: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """Douglas-Peucker on a chain: index ranges whose points lie within ``tol`` of their chord."""
    pieces, stack = [], [(0, len(chain) - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            pieces.append((a, b))
            continue
        p, q = chain[a], chain[b]
        d = q - p
        norm = float(np.hypot(*d))
        rel = chain[a + 1:b] - p
        dist = np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / norm if norm > 0 \
            else np.hypot(rel[:, 0], rel[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tol:
            stack += [(a + 1 + k, b), (a, a + 1 + k)]
        else:
            pieces.append((a, b))
    return sorted(pieces)


def height_image(heights: np.ndarray, max_height: float) -> np.ndarray:
    """8-bit image of heights (m) scaled by the crop's fixed ``max_height``; below floor is 0."""
    scale = 255.0 / max_height
    img = np.nan_to_num(heights, nan=0.0) * scale
    return np.clip(img, 0.0, 255.0).astype(np.uint8)


def merge_duplicates(segs: np.ndarray, max_angle_deg: float = 5.0, max_offset: float = 2.0,
                     max_gap: float = 3.0) -> np.ndarray:
    """Merge segments (K, 4) that are one edge: nearly parallel, close, overlapping or near.

    Units are pixels; the longest segment of a group sets the direction, the
    group's extent is the union of their projections, its offset the
    length-weighted mean.
    """
    if len(segs) < 2:
        return np.asarray(segs, dtype=float).reshape(-1, 4)
    segs = np.asarray(segs, dtype=float)
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    order = np.argsort(-lengths, kind="stable")
    cos_max = math.cos(math.radians(max_angle_deg))
    # each segment's ends and unit direction, and each group's leader's normal and extent,
    # computed once (the same arithmetic the comparisons below used to repeat per pair)
    starts, ends = list(segs[:, :2]), list(segs[:, 2:])
    dirs = list((segs[:, 2:] - segs[:, :2]) / np.maximum(lengths, 1e-9)[:, None])
    groups: list[list[int]] = []
    leaders: list[tuple[np.ndarray, np.ndarray, np.ndarray, list[float]]] = []
    for i in order:
        b0, b1, db = starts[i], ends[i], dirs[i]
        for g, (a0, d, n, ta) in zip(groups, leaders, strict=True):
            if abs(d @ db) < cos_max:
                continue
            u, w = b0 - a0, b1 - a0
            if max(abs(u @ n), abs(w @ n)) > max_offset:
                continue
            tb = sorted([u @ d, w @ d])
            if tb[0] > ta[1] + max_gap or tb[1] < ta[0] - max_gap:
                continue
            g.append(int(i))
            break
        else:
            groups.append([int(i)])
            leaders.append((b0, db, np.array([-db[1], db[0]]), sorted([0.0, lengths[i]])))
    out = []
    for g, (a0, d, n, _) in zip(groups, leaders, strict=True):
        ts, offs, ws = [], [], []
        for i in g:
            b0, b1 = starts[i], ends[i]
            ts += [(b0 - a0) @ d, (b1 - a0) @ d]
            offs.append(((b0 + b1) / 2 - a0) @ n)
            ws.append(lengths[i])
        w = np.asarray(ws)
        off = float((np.asarray(offs) * w).sum() / w.sum())  # np.average's sum, without its checks
        p0 = a0 + d * min(ts) + n * off
        p1 = a0 + d * max(ts) + n * off
        out.append([p0[0], p0[1], p1[0], p1[1]])
    return np.array(out, dtype=float)


@dataclass(frozen=True)
class CrossProfile:
    """What the grid says across one line (pixels, heights in m).

    ``shift`` moves the line along its normal (``normal``, pixels (col, row))
    onto the half-height crossing; ``minus``/``plus`` are the mean heights of
    the stripe of 2 cells on each side of the shifted line; ``plus_near`` the
    height of the top 0.5-8 cells on the plus side (just behind an edge, clear
    of the cells the face's points fall in: depth noise along a grazing ray
    spreads a vertical face over 3-4 cells; see ``_near_top``),
    ``minus_near`` the same on the minus side (observed cells only, when there
    are any); ``*_seen`` the fraction of that side's stripe that was observed
    rather than filled.
    """

    shift: float
    normal: tuple[float, float]
    minus: float
    plus: float
    minus_near: float
    plus_near: float
    minus_seen: float = 1.0
    plus_seen: float = 1.0


_ALONG = 24  # samples along every line, whatever its length
_FRAC = np.linspace(0.0, 1.0, _ALONG)


def cross_profiles(heights: np.ndarray, segs: np.ndarray, stripe: int = 2,
                   raw: np.ndarray | None = None) -> list[CrossProfile]:
    """Sample the filled ``heights`` (and the ``raw`` grid, NaN = unseen) across segments (K, 4).

    Every line gets the same grid of samples (``_ALONG`` along it, ``_OFFSETS``
    across), so all lines are measured together in array operations.
    """
    segs = np.asarray(segs, dtype=float).reshape(-1, 4)
    k = len(segs)
    if k == 0:
        return []
    p0, p1 = segs[:, :2], segs[:, 2:]
    length = np.hypot(*(p1 - p0).T)
    d = (p1 - p0) / np.maximum(length, 1e-9)[:, None]
    n = np.column_stack([-d[:, 1], d[:, 0]])
    t = 1.0 + _FRAC[None, :] * np.maximum(length - 2.0, 0.0)[:, None]  # 1 cell in from each end
    pts = (p0[:, None, None, :] + t[:, :, None, None] * d[:, None, None, :]
           + _OFFSETS[None, None, :, None] * n[:, None, None, :])  # (K, along, offsets, 2)
    # remap wants maps under SHRT_MAX on a side: fold the samples into rows of 1024.
    flat = pts.reshape(-1, 2).astype(np.float32)
    width = 1024
    pad = -len(flat) % width
    flat = np.vstack([flat, np.zeros((pad, 2), np.float32)])
    mx = np.ascontiguousarray(flat[:, 0].reshape(-1, width))
    my = np.ascontiguousarray(flat[:, 1].reshape(-1, width))
    h = np.ascontiguousarray(heights, dtype=np.float32)
    shape = (k, _ALONG, len(_OFFSETS))
    v = cv2.remap(h, mx, my, cv2.INTER_LINEAR,
                  borderMode=cv2.BORDER_REPLICATE).ravel()[:flat.shape[0] - pad].reshape(shape)
    if raw is None:
        rv = v
    else:
        rv = cv2.remap(np.asarray(raw, dtype=np.float32), mx, my, cv2.INTER_NEAREST,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=float("nan"))
        rv = rv.ravel()[:flat.shape[0] - pad].reshape(shape)
    sv = (~np.isnan(rv)).mean(axis=1)
    prof = v.mean(axis=1)  # (K, offsets)
    ends = _interp_rows(prof, np.tile([-2.0, 2.0], (k, 1)))
    shift = _crossings(prof, (ends[:, 0] + ends[:, 1]) / 2.0)
    at = shift[:, None] + np.arange(1, stripe + 1, dtype=float)[None, :]
    sides = _interp_rows(prof, np.hstack([at, shift[:, None] - (at - shift[:, None])]))
    plus, minus = sides[:, :stripe].mean(axis=1), sides[:, stripe:].mean(axis=1)
    rel = _OFFSETS[None, :] - shift[:, None]  # (K, offsets)
    # both sides' tops in one call: lines 0..K-1 the plus side, K..2K-1 the minus side
    near = _near_top(np.concatenate([v, v]), np.concatenate([rv, rv]),
                     np.concatenate([(rel >= 0.5) & (rel <= _TOP_REACH),
                                     (rel <= -0.5) & (rel >= -_TOP_REACH)]))
    plus_near, minus_near = near[:k], near[k:]
    side = (np.abs(rel) >= 1.0) & (np.abs(rel) <= stripe + 0.5)
    plus_seen = _masked_mean(sv, side & (rel > 0))
    minus_seen = _masked_mean(sv, side & (rel < 0))
    return [CrossProfile(float(shift[i]), (float(n[i, 0]), float(n[i, 1])), float(minus[i]),
                         float(plus[i]), float(minus_near[i]), float(plus_near[i]),
                         float(minus_seen[i]), float(plus_seen[i])) for i in range(k)]


def _interp_rows(prof: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Each row's profile (K, offsets) read at fractional offsets ``x`` (K, m), clamped."""
    step = _OFFSETS[1] - _OFFSETS[0]
    pos = np.clip((x - _OFFSETS[0]) / step, 0.0, len(_OFFSETS) - 1.0)
    i = np.minimum(pos.astype(int), len(_OFFSETS) - 2)
    w = pos - i
    rows = np.arange(len(prof))[:, None]
    return prof[rows, i] * (1.0 - w) + prof[rows, i + 1] * w


def _crossings(prof: np.ndarray, level: np.ndarray) -> np.ndarray:
    """Per row, the offset nearest 0 where the profile crosses ``level`` (else 0), in +/-2."""
    a, b = prof[:, :-1], prof[:, 1:]
    lv = level[:, None]
    flip = (a >= lv) != (b >= lv)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(b != a, (lv - a) / (b - a), 0.0)
    o = _OFFSETS[None, :-1] + f * (_OFFSETS[1] - _OFFSETS[0])
    cand = np.where(flip, o, np.inf)
    best = cand[np.arange(len(prof)), np.argmin(np.abs(cand), axis=1)]
    return np.clip(np.where(np.isfinite(best), best, 0.0), -2.0, 2.0)


def _near_top(v: np.ndarray, rv: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """The top in ``mask`` (K, offsets) of each line: the median of its observed cells at most
    ``_TOP_BAND`` below the 95th percentile, along the line, of its highest observed cell.

    The percentile finds the top's level where few positions catch a point on it (far
    away); the median of the plateau under that level reads the height without the
    upward bias of taking maxima of noisy cells (1-3 mm at 320x240). Observed cells only:
    where few points reach a joist's top (far away, low resolution) the fill would put the
    front face's cell, whose mean is about half the height, into the top's holes. Lines
    with nothing observed there use the filled samples ``v``.
    """
    m = mask[:, None, :]
    with np.errstate(invalid="ignore"):
        top_raw = np.where(m & ~np.isnan(rv), rv, -np.inf).max(axis=2)  # (K, along)
    top_filled = np.median(np.where(m, v, -np.inf).max(axis=2), axis=1)
    # Far away only some positions along the line catch a point on the top; the others see
    # only the face's ramp: a high percentile (nearest rank) of the observed ones is the top.
    srt = np.sort(top_raw, axis=1)  # -inf (nothing observed) first
    n = np.isfinite(srt).sum(axis=1)
    rank = srt.shape[1] - n + np.rint(0.95 * np.maximum(n - 1, 0)).astype(int)
    level = srt[np.arange(len(srt)), np.minimum(rank, srt.shape[1] - 1)]
    # a high quantile of maxima of noisy cells lies a few sigma above the top: take the
    # plateau under it, without the face's ramp
    with np.errstate(invalid="ignore"):
        plateau = m & (rv >= (level - _TOP_BAND)[:, None, None])
    # the median by sorting (np.nanmedian loops over the lines in Python): +inf marks the
    # cells off the plateau, and every line with a level has its level's own cell on it
    cells = np.sort(np.where(plateau, rv, np.inf).reshape(len(rv), -1), axis=1)
    on = np.maximum(np.isfinite(cells).sum(axis=1), 1)
    rows = np.arange(len(cells))
    top = 0.5 * (cells[rows, (on - 1) // 2] + cells[rows, on // 2])
    return np.where(n > 0, top, top_filled)


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    return (values * mask).sum(axis=1) / np.maximum(mask.sum(axis=1), 1)

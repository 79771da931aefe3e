"""Fuzz the guarded Edge Drawing: random and adversarial grids, run in a child process.

Run by ``test_lines.py`` as a subprocess, so a crash inside OpenCV (opencv_contrib
#3429) fails that test instead of killing pytest. Prints one JSON line of counts.
"""

from __future__ import annotations

import json
import sys

import numpy as np


def spiral(n: int, pitch: float) -> np.ndarray:
    """A two-armed spiral: one edge segment far longer than ``8 * (w + h)`` points."""
    yy, xx = np.mgrid[:n, :n] - (n - 1) / 2.0
    phase = (np.hypot(yy, xx) / pitch - np.arctan2(yy, xx) / (2 * np.pi)) % 1.0
    return np.where(phase < 0.5, 255, 0).astype(np.uint8)


def serpentine(h: int, w: int, pitch: int) -> np.ndarray:
    img = np.zeros((h, w), np.uint8)
    for k, r in enumerate(range(1, h - 1, pitch)):
        img[r:r + 2, 1:w - 1] = 255
        c = w - 3 if k % 2 == 0 else 1
        img[r:r + pitch + 2, c:c + 2] = 255
    return img


def grid_case(rng: np.random.Generator, i: int) -> np.ndarray:
    if i % 50 == 7:
        # adversarial: spirals whose one segment overflows detectLines' buffer
        return spiral(int(rng.integers(96, 113)), float(rng.uniform(5.0, 7.0)))
    kind = i % 10
    h, w = int(rng.integers(3, 48)), int(rng.integers(3, 48))
    if kind == 0:
        return rng.integers(0, 256, (h, w), dtype=np.uint8)  # white noise
    if kind == 1:
        img = np.zeros((h, w), np.uint8)  # random boxes
        for _ in range(int(rng.integers(1, 6))):
            r0, c0 = int(rng.integers(0, h)), int(rng.integers(0, w))
            img[r0:r0 + int(rng.integers(1, h + 1)), c0:c0 + int(rng.integers(1, w + 1))] = \
                int(rng.integers(0, 256))
        return img
    if kind == 2:
        return np.full((h, w), int(rng.integers(0, 256)), np.uint8)  # flat
    if kind == 3:
        yy, xx = np.mgrid[:h, :w]
        return ((yy // max(1, int(rng.integers(1, 4))) + xx // max(1, int(rng.integers(1, 4))))
                % 2 * 255).astype(np.uint8)  # checkerboards
    if kind == 4:
        img = np.zeros((h, w), np.uint8)
        img[int(rng.integers(0, h)), int(rng.integers(0, w))] = 255  # a single pixel
        return img
    if kind == 5:
        a = rng.uniform(0, np.pi)
        yy, xx = np.mgrid[:h, :w]
        return np.where((yy - h / 2) * np.cos(a) + (xx - w / 2) * np.sin(a) > 0, 200, 20) \
            .astype(np.uint8)  # one slanted step
    if kind == 6:
        return serpentine(max(h, 8), max(w, 8), int(rng.integers(2, 6)))
    if kind == 7:  # long smooth edges, below the limit
        return spiral(int(rng.integers(8, 48)), float(rng.uniform(3.0, 8.0)))
    if kind == 8:
        return (rng.random((h, w)) < rng.uniform(0.05, 0.95)).astype(np.uint8) * 255
    img = np.clip(rng.normal(60, 30, (h, w)), 0, 255).astype(np.uint8)  # smooth-ish noise
    return np.ascontiguousarray(np.cumsum(img, axis=1, dtype=np.uint32) % 256, dtype=np.uint8)


def main(count: int, seed: int) -> int:
    from joistbt.perception.elevation import ElevationGrid
    from joistbt.perception.joist import JoistDetector
    from joistbt.perception.lines import EdgeDrawingLines

    rng = np.random.default_rng(seed)
    edges = EdgeDrawingLines()
    lines = 0
    overlong = 0
    for i in range(count):
        img = grid_case(rng, i)
        segs = edges._ed  # the same detector the guard wraps
        segs.detectEdges(img)
        if any(len(s) >= edges.buffer_points(img) for s in segs.getSegments()):
            overlong += 1
        lines += len(edges.detect(img))
    # And the whole detector on random height grids with NaN holes (one per hundred).
    det = JoistDetector()
    spec = det.spec
    full = 0
    for _ in range(count // 100):
        h = rng.uniform(-0.05, 0.5, (spec.rows, spec.cols)).astype(np.float32)
        h[rng.random(h.shape) < rng.uniform(0, 1)] = np.nan
        det.analyse_grid(ElevationGrid(spec, h))
        full += 1
    print(json.dumps({"grids": count, "overlong": overlong, "guard_trips": edges.guard_trips,
                      "lines": lines, "detector_grids": full}))
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000,
                  int(sys.argv[2]) if len(sys.argv) > 2 else 0))

"""Stage 4: 8-bit image, guarded Edge Drawing, merging, measuring across a line."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from joistbt.perception.lines import (
    EdgeDrawingLines,
    cross_profiles,
    height_image,
    merge_duplicates,
)

HERE = Path(__file__).parent


def test_height_image_uses_the_fixed_crop_height():
    h = np.array([[0.0, 0.1, 0.2, 0.4]], np.float32)
    np.testing.assert_array_equal(height_image(h, 0.4), [[0, 63, 127, 255]])
    # One outlier (or a reflection below the floor) changes nothing else.
    h2 = np.array([[0.0, 0.1, 0.2, 3.0, -0.5, np.nan]], np.float32)
    np.testing.assert_array_equal(height_image(h2, 0.4), [[0, 63, 127, 255, 0, 0]])


def _step(rows: int = 100, cols: int = 120, edge_row: int = 50) -> np.ndarray:
    img = np.zeros((rows, cols), np.uint8)
    img[:edge_row] = 64  # higher far side: rows 0..49
    return img


def test_a_horizontal_step_gives_one_horizontal_line_at_the_step():
    segs = merge_duplicates(EdgeDrawingLines().detect(_step()))
    assert len(segs) == 1
    (c0, r0, c1, r1), = segs
    assert abs(r0 - r1) < 0.5 and 49.0 <= r0 <= 50.0
    assert abs(c1 - c0) > 100


def test_a_slanted_step_gives_its_angle():
    a = math.radians(25.0)
    yy, xx = np.mgrid[:100, :120]
    img = np.where((yy - 50) * math.cos(a) - (xx - 60) * math.sin(a) < 0, 64, 0).astype(np.uint8)
    segs = merge_duplicates(EdgeDrawingLines().detect(img))
    assert len(segs) == 1
    c0, r0, c1, r1 = segs[0]
    angle = math.degrees(math.atan2(r1 - r0, c1 - c0))
    angle = (angle + 90.0) % 180.0 - 90.0
    assert abs(angle - 25.0) < 1.0


def test_merge_joins_duplicates_but_not_the_two_faces_of_a_joist():
    dup = np.array([[0, 10.0, 100, 10.0], [5, 11.5, 90, 11.4], [101, 10.2, 119, 10.1]])
    merged = merge_duplicates(dup)
    assert len(merged) == 1
    assert merged[0][0] == 0.0 and merged[0][2] == 119.0
    faces = np.array([[0, 10.0, 100, 10.0], [0, 14.0, 100, 14.0]])  # 4 cells apart
    assert len(merge_duplicates(faces)) == 2
    crossing = np.array([[0, 10.0, 100, 10.0], [50, 0.0, 50, 50.0]])
    assert len(merge_duplicates(crossing)) == 2


def test_cross_profile_places_the_edge_and_reads_both_sides():
    h = np.zeros((100, 120), np.float32)
    h[:50] = 0.10  # the step between rows 49 and 50: at row 49.5
    seg = np.array([[10.0, 49.0, 110.0, 49.0]])  # ED's pixel-accurate line, half a cell off
    (p,) = cross_profiles(h, seg)
    # Normal of a left-to-right line in (col, row) is (0, 1): plus side = larger rows = floor.
    assert p.normal == (-0.0, 1.0) or p.normal == (0.0, 1.0)
    assert abs((49.0 + p.shift) - 49.5) < 1e-6
    assert abs(p.minus - 0.10) < 1e-6 and abs(p.plus) < 1e-6
    assert abs(p.minus_near - 0.10) < 1e-6
    assert p.minus_seen == 1.0


def test_the_top_is_read_without_the_bias_of_noisy_maxima():
    # a 5 cm wide top at 0.138 m (2 mm of cell noise) behind a face whose points the
    # depth noise spread over 3 cells in front of it, then the floor
    rng = np.random.default_rng(7)
    h = np.zeros((100, 120), np.float32)
    h[40:45] = 0.138 + rng.normal(0.0, 0.002, (5, 120))
    h[45:48] = np.array([0.10, 0.06, 0.03])[:, None]  # the face's ramp
    seg = np.array([[10.0, 47.0, 110.0, 47.0]])
    (p,) = cross_profiles(h, seg, raw=h)
    # the highest cell per position is 0.137-0.143 m, their 95th percentile 0.1419 m (4 mm
    # high)
    highest = h[40:45, 11:110].max(axis=0)
    assert np.percentile(highest, 95) > 0.1415
    assert abs(p.minus_near - 0.138) < 0.0005
    # far away: a tenth of the positions catch the top, the rest only the ramp
    sparse = np.full_like(h, np.nan)
    sparse[45:48] = h[45:48]
    sparse[:, ::10] = h[:, ::10]
    (far,) = cross_profiles(h, seg, raw=sparse)
    assert abs(far.minus_near - 0.138) < 0.002


def test_guard_trips_on_a_segment_longer_than_the_buffer():
    sys.path.insert(0, str(HERE))
    try:
        from fuzz_lines import spiral
    finally:
        sys.path.pop(0)
    img = spiral(96, 5.0)
    ed = EdgeDrawingLines()
    ed._ed.detectEdges(img)
    assert max(len(s) for s in ed._ed.getSegments()) >= ed.buffer_points(img)  # 8 * (96 + 96)
    lines = ed.detect(img)  # unguarded, detectLines corrupts the heap on this image
    assert ed.guard_trips == 1
    assert len(lines) > 0 and np.isfinite(lines).all()
    assert len(ed.detect(_step())) == 1 and ed.guard_trips == 1  # normal images go through


def test_fuzz_10000_grids_never_crash():
    """10,000 random and adversarial grids in a child process: a crash fails, not kills."""
    proc = subprocess.run([sys.executable, str(HERE / "fuzz_lines.py"), "10000", "0"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"fuzz child died ({proc.returncode}): {proc.stderr[-2000:]}"
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    assert counts["grids"] == 10000
    assert counts["overlong"] >= 150  # the adversarial spirals really do overflow
    assert counts["guard_trips"] == counts["overlong"]
    assert counts["detector_grids"] == 100

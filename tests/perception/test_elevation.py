"""Stage 2: points -> elevation grid, and the fused rolling ElevationMap."""

from __future__ import annotations

import numpy as np
import pytest

from joistbt.perception import ElevationMap, GridSpec, depth_to_points, grid_from_points
from joistbt.perception.camera import CameraMount
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth
from joistbt.pose import Pose2D

SPEC = GridSpec()  # 1.0 x 1.2 m from x = 0.25, 1 cm cells: 100 rows x 120 cols
MOUNT = CameraMount().transform()  # the pose render_depth sees from by default


def test_spec_geometry():
    assert (SPEC.rows, SPEC.cols) == (100, 120)
    x, y = SPEC.cell_to_xy(np.array(0), np.array(0))
    assert (float(x), float(y)) == (1.245, 0.595)  # row 0 far, column 0 left
    r, c = SPEC.xy_to_cell(np.array(0.255), np.array(-0.595))
    assert (round(float(r), 9), round(float(c), 9)) == (99.0, 119.0)
    assert SPEC.camera_cell() == (99.5, 59.5)


def test_known_points_give_known_cells():
    pts = np.array([
        [1.2449, 0.5951 - 0.001, 0.10],  # row 0, col 0
        [1.241, 0.591, 0.20],  # same cell: mean 0.15
        [0.251, -0.599, 0.05],  # row 99, col 119
        [0.80, 0.0, -0.019],  # row 44, col 60: inside the floor tolerance
        [0.80, 0.1, -0.05],  # a reflection below the floor: dropped
        [0.80, 0.1, 0.45],  # above the crop: dropped
        [1.30, 0.0, 0.1],  # beyond the crop
        [0.20, 0.0, 0.1],  # behind the camera's ground projection
        [0.5, 0.7, 0.1],  # beside the crop
        [np.nan, 0.0, 0.1],
        [np.inf, 0.0, 0.1],
        [0.5, 0.0, np.nan],
    ])
    h = grid_from_points(pts, SPEC).heights
    assert h.dtype == np.float32 and h.shape == (100, 120)
    known = np.argwhere(~np.isnan(h))
    assert sorted(map(tuple, known.tolist())) == [(0, 0), (44, 60), (99, 119)]
    assert abs(h[0, 0] - 0.15) < 1e-6
    assert abs(h[99, 119] - 0.05) < 1e-6
    assert abs(h[44, 60] + 0.019) < 1e-6


# Quarter-metre cells: every bound and every cell edge below is exact in binary floating point.
COARSE = GridSpec(x_near=0.0, forward=1.0, lateral=1.0, max_height=0.75, resolution=0.25,
                  floor_tolerance=0.25)  # 4 x 4 cells, x in [0, 1], y in [-0.5, 0.5]


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_points_on_the_crop_border_and_cell_edges(dtype):
    pts = np.array([
        [1.0, 0.5, 0.1],  # the far left corner: row 0, col 0
        [0.75, 0.25, 0.3],  # a cell's far-left corner belongs to the cell: row 1, col 1
        [0.5, 0.0, -0.25],  # z on the floor tolerance: kept, row 2, col 2
        [0.5, 0.0, 0.5],  # the same cell: mean 0.125
        [0.25, 0.0, 0.74],  # just under max_height: row 3, col 2
        [0.0, 0.0, 0.1],  # x_near is outside (it is the next row's far edge)
        [0.5, -0.5, 0.1],  # so is the right edge y = -0.5
        [1.0 + 2**-20, 0.0, 0.1],  # just beyond the far edge
        [0.5, 0.5 + 2**-20, 0.1],  # just beyond the left edge
        [0.5, 0.0, 0.75],  # z == max_height: above the crop (else row 2, col 2's mean moves)
        [0.5, 0.0, -0.25 - 2**-20],  # just below the floor tolerance
    ], dtype=dtype)
    h = grid_from_points(pts, COARSE).heights
    assert h.shape == (4, 4) and h.dtype == np.float32
    expected = np.full((4, 4), np.nan, np.float32)
    expected[0, 0], expected[1, 1], expected[2, 2], expected[3, 2] = 0.1, 0.3, 0.125, 0.74
    np.testing.assert_array_equal(h, expected)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_nan_inf_and_far_rows_are_ignored_whichever_coordinate(dtype):
    good = [0.625, 0.125, 0.2]  # row 1, col 1
    rows = [good]
    for k in range(3):
        for bad in (np.nan, np.inf, -np.inf, 1e30, -1e30):
            p = list(good)
            p[k] = bad
            rows.append(p)
    pts = np.array(rows, dtype=dtype)
    h = grid_from_points(pts, COARSE).heights
    expected = np.full((4, 4), np.nan, np.float32)
    expected[1, 1] = dtype(0.2)
    np.testing.assert_array_equal(h, expected)
    assert np.isnan(grid_from_points(pts[1:], COARSE).heights).all()


def test_a_box_gives_its_height_inside_and_floor_outside():
    box = Box(0.8, 0.0, 0.0, 0.10, 0.06, 0.6)  # faces at x = 0.77 and 0.83, y in +/-0.3
    frame = render_depth(Scene([box]), noise=SensorNoise.ideal())
    h = grid_from_points(depth_to_points(frame, MOUNT), SPEC).heights
    # Rows 42..46 hold x in [0.78, 0.83): all top; row 47 ([0.77, 0.78)) also gets the front
    # face's points, so its mean is lower. Cols 31..88 hold |y| < 0.29.
    top = h[42:47, 31:89]
    assert 0.02 < float(np.nanmedian(h[47, 31:89])) < 0.09
    assert np.nanmax(np.abs(top - 0.10)) < 1e-4
    assert np.isnan(top).mean() < 0.02
    floor_in_front = h[49:60, 31:89]  # x 0.65 .. 0.76, seen
    assert np.nanmax(np.abs(floor_in_front)) < 1e-4
    assert np.isnan(floor_in_front).mean() < 0.02
    shadow = h[20:40, 40:80]  # x 0.85 .. 1.04: behind the box, hidden
    assert np.isnan(shadow).mean() > 0.9


def test_map_keeps_cells_seen_from_afar_and_memory_is_fixed():
    box = Box(1.0, 0.0, 0.0, 0.10, 0.04, 0.83)
    m = ElevationMap(size=4.0)
    nbytes = m.nbytes
    far = Pose2D(0.0, 0.0, 0.0)
    near = Pose2D(0.45, 0.0, 0.0)
    for k, pose in enumerate((far, near)):
        frame = render_depth(Scene([box], robot=pose), noise=SensorNoise.ideal(), seed=k)
        m.integrate(depth_to_points(frame, MOUNT), pose)
    crop = m.crop(near, SPEC).heights
    # From 0.45 m on, the box is 0.53-0.57 m ahead; the camera alone now misses x < 0.63
    # (0.38 m ahead of it), but the map saw those cells from the start pose.
    single = grid_from_points(depth_to_points(render_depth(
        Scene([box], robot=near), noise=SensorNoise.ideal()), MOUNT), SPEC).heights
    rows_near = slice(75, 95)  # x 0.305 .. 0.495 in the near robot's frame
    assert np.isnan(single[rows_near, 50:70]).all()
    assert not np.isnan(crop[rows_near, 50:70]).any()
    assert np.nanmax(np.abs(crop[rows_near, 50:70])) < 1e-3
    # The box top is still at 0.10 in the fused crop (rows 68-70: x 0.54 .. 0.57).
    assert np.nanmax(np.abs(crop[68:71, 40:80] - 0.10)) < 1e-3
    # Walk 100 m: memory never grows, and what was seen at the start has scrolled out.
    for i in range(1, 101):
        m.integrate(np.array([[0.5, 0.0, 0.0]]), Pose2D(float(i), 0.0, 0.0))
    assert m.nbytes == nbytes
    assert np.isnan(m.crop(near, SPEC).heights).all()


def test_map_crop_turns_with_the_robot():
    m = ElevationMap(size=3.0)
    pts = np.array([[0.9, 0.0, 0.1]])  # 0.9 m ahead of a robot facing +Y
    m.integrate(pts, Pose2D(0.0, 0.0, np.pi / 2))
    h = m.crop(Pose2D(0.0, 0.0, np.pi / 2), SPEC).heights
    r, c = SPEC.xy_to_cell(np.array(0.9), np.array(0.0))
    assert abs(h[round(float(r)), round(float(c))] - 0.1) < 1e-6
    h0 = m.crop(Pose2D(0.0, 0.0, 0.0), SPEC).heights  # facing +X it is beside, not ahead
    assert np.isnan(h0).all()


def test_map_drops_bad_rows_and_caps_the_weight():
    m = ElevationMap(size=2.0, resolution=0.25, floor_tolerance=0.25, max_height=0.75,
                     max_weight=4.0)
    spec = COARSE  # crop cell (1, 1) has its centre at (0.625, 0.125): global cell (2, 0)
    junk = [[np.nan, 0.1, 0.1], [0.6, np.inf, 0.1], [0.6, 0.1, np.nan], [0.6, 0.1, 0.8],
            [0.6, 0.1, -0.26], [5.0, 0.1, 0.1]]  # NaN, inf, above, below, outside the map
    m.integrate(np.array([[0.6, 0.1, 0.5]] * 6 + junk), Pose2D(0.0, 0.0, 0.0))
    expected = np.full((4, 4), np.nan, np.float32)
    expected[1, 1] = 0.5  # 6 points capped to a weight of 4: the mean is kept
    np.testing.assert_array_equal(m.crop(Pose2D(0.0, 0.0, 0.0), spec).heights, expected)
    m.integrate(np.array([[0.6, 0.1, 0.0]] * 4, np.float32), Pose2D(0.0, 0.0, 0.0))
    expected[1, 1] = 0.25  # weight 4 at 0.5 and 4 new points at 0: capped to 4 at 0.25
    np.testing.assert_array_equal(m.crop(Pose2D(0.0, 0.0, 0.0), spec).heights, expected)

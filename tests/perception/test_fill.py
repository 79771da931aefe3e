"""Stage 3: NaN fill, Telea (the report's) and the occlusion-aware min-fill."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from joistbt.perception import ElevationGrid, GridSpec, fill_nan, fill_occlusion, fill_telea

SPEC = GridSpec()  # 100 x 120, camera below the middle of the bottom row


def _joist_grid() -> np.ndarray:
    """Floor 0, a 4-cell joist top 0.10 on rows 40-43, its shadow (NaN) on rows 25-39."""
    h = np.zeros((SPEC.rows, SPEC.cols), np.float32)
    h[40:44, :] = 0.10
    h[25:40, :] = np.nan
    return h


def test_occlusion_fill_puts_the_floor_in_the_shadow():
    out = fill_occlusion(ElevationGrid(SPEC, _joist_grid()))
    assert not np.isnan(out).any()
    np.testing.assert_array_equal(out[25:40, 30:90], 0.0)
    np.testing.assert_array_equal(out[40:44], np.float32(0.10))


def test_occlusion_fill_with_the_shadow_running_off_the_grid():
    h = _joist_grid()
    h[:40, :] = np.nan  # nothing seen beyond the joist
    out = fill_occlusion(ElevationGrid(SPEC, h))
    np.testing.assert_array_equal(out[:40, 20:100], 0.0)  # the floor in front, not the top


def test_occlusion_fill_of_reflection_holes_in_front_of_a_joist():
    h = _joist_grid()
    h[44:47, 50:70] = np.nan  # the points below the floor were dropped
    out = fill_occlusion(ElevationGrid(SPEC, h))
    np.testing.assert_array_equal(out[44:47, 50:70], 0.0)


def test_telea_smears_the_top_into_the_shadow():
    out = fill_telea(ElevationGrid(SPEC, _joist_grid()))
    assert not np.isnan(out).any()
    # Diffusion from the top (below) and the floor (above): the shadow's near rows are high.
    assert float(out[37:40, 30:90].mean()) > 0.05
    np.testing.assert_array_equal(out[40:44], np.float32(0.10))


def test_telea_keeps_sub_millimetre_values_and_fills_border_cells():
    h = np.full((SPEC.rows, SPEC.cols), 0.1234, np.float32)
    h[0:3, 0:5] = np.nan  # a corner hole: border cells
    h[50:53, 60:63] = np.nan
    out = fill_telea(ElevationGrid(SPEC, h))
    np.testing.assert_allclose(out, 0.1234, atol=1e-5)
    # The trap it avoids: OpenCV's float Telea fed metres is off by about one unit (a metre).
    raw = cv2.inpaint(np.nan_to_num(h), np.isnan(h).astype(np.uint8), 3.0, cv2.INPAINT_TELEA)
    assert np.abs(raw - 0.1234).max() > 0.5


def test_all_nan_and_no_nan():
    nan = np.full((SPEC.rows, SPEC.cols), np.nan, np.float32)
    for method in ("occlusion", "telea"):
        np.testing.assert_array_equal(fill_nan(ElevationGrid(SPEC, nan), method), 0.0)
    flat = np.full((SPEC.rows, SPEC.cols), 0.05, np.float32)
    np.testing.assert_array_equal(fill_nan(ElevationGrid(SPEC, flat)), flat)
    with pytest.raises(ValueError, match="unknown fill method 'paint'"):
        fill_nan(ElevationGrid(SPEC, flat), "paint")


def test_cells_beside_the_camera_take_the_first_known_cell_ahead():
    h = np.full((SPEC.rows, SPEC.cols), np.nan, np.float32)
    h[:60, 40:80] = 0.0  # seen: a band ahead of the camera
    h[:60, 0] = 0.02  # and one column at the far left
    out = fill_occlusion(ElevationGrid(SPEC, h))
    assert not np.isnan(out).any()
    assert out[95, 0] == np.float32(0.02)


def test_occlusion_fill_of_a_hole_in_the_top_takes_the_top():
    h = _joist_grid()
    h[41:43, 50:55] = np.nan  # sparse rows: no points fell in these top cells
    out = fill_occlusion(ElevationGrid(SPEC, h))
    np.testing.assert_array_equal(out[41:43, 50:55], np.float32(0.10))


@pytest.mark.parametrize("n", [1, 2, 3, 5, 64, 118])
def test_scan_is_the_running_min_or_max_either_way(n):
    from joistbt.perception.fill import _scan

    rng = np.random.default_rng(n)
    x = rng.integers(-50, 50, (n, 7)).astype(np.float32)
    x[rng.random(x.shape) < 0.3] = np.nan
    np.testing.assert_array_equal(_scan(np.fmin, x), np.fmin.accumulate(x, axis=0))
    np.testing.assert_array_equal(_scan(np.fmin, x, reverse=True),
                                  np.fmin.accumulate(x[::-1], axis=0)[::-1])
    k = rng.integers(0, 1000, (n, 7)).astype(np.int16)
    np.testing.assert_array_equal(_scan(np.maximum, k), np.maximum.accumulate(k, axis=0))
    np.testing.assert_array_equal(_scan(np.maximum, k, reverse=True),
                                  np.maximum.accumulate(k[::-1], axis=0)[::-1])
    before = k.copy()
    _scan(np.maximum, k, reverse=True)
    np.testing.assert_array_equal(k, before)  # the input is left alone


def test_occlusion_fill_of_a_shadow_on_a_3_m_crop():
    # Rays are cached per spec: a 300-row crop has its own (longer) rays.
    spec = GridSpec(forward=3.0)
    h = np.zeros((spec.rows, spec.cols), np.float32)
    h[200:204, :] = 0.10
    h[150:200, :] = np.nan  # the shadow
    h[:150, :] = 0.0
    out = fill_occlusion(ElevationGrid(spec, h))
    np.testing.assert_array_equal(out[150:200, 30:90], 0.0)
    np.testing.assert_array_equal(out[200:204], np.float32(0.10))


def test_bundled_rays_fill_exactly_as_one_rectangle_of_all_rays(monkeypatch):
    """The 3 m crop's rays are cut into bundles by length; the fill must not change."""
    from joistbt.perception import DetectorConfig
    from joistbt.perception import fill as fill_module

    spec = DetectorConfig(forward=3.0).grid_spec()
    rng = np.random.default_rng(7)
    grids = []
    for frac in (0.1, 0.5, 0.95):
        h = rng.uniform(0.0, 0.2, (spec.rows, spec.cols)).astype(np.float32)
        h[rng.random(h.shape) < frac] = np.nan
        grids.append(ElevationGrid(spec, h))
    fill_module._rays.cache_clear()
    assert len(fill_module._rays(spec).bundles) == fill_module.BUNDLES
    bundled = [fill_occlusion(g) for g in grids]
    monkeypatch.setattr(fill_module, "BUNDLES", 1)
    fill_module._rays.cache_clear()
    assert len(fill_module._rays(spec).bundles) == 1
    for g, out in zip(grids, bundled, strict=True):
        np.testing.assert_array_equal(out, fill_occlusion(g))
    fill_module._rays.cache_clear()

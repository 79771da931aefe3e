"""Experiments 1-3 at their --quick sizes: the headline numbers against stated thresholds.

Thresholds: the report's own numbers where the geometry must reproduce them
(nearest visible floor, the shadow shrinking with pitch, Telea widening the
joist) and the accuracy the report claims (yaw within 3-8 deg, height within
1-2 cm) where ours must be at least as good.
"""

from __future__ import annotations

import math

import pytest

from joistbt.experiments import Context, run_experiment
from joistbt.experiments.camera_view import pinhole_floor_band
from joistbt.experiments.shadow import run_pitch


@pytest.fixture(scope="module")
def ctx(tmp_path_factory):
    return Context(out_dir=tmp_path_factory.mktemp("exp"), quick=True, workers=1, progress=False)


def test_camera_view_matches_the_report_nearest_and_sees_far(ctx):
    s = run_experiment("camera-view", ctx)
    assert not s.skipped
    h = s.headline
    # Table 2.2 nearest floor 0.7 / 0.4 / 0.25 m: within 5 cm, from the geometry alone.
    assert abs(h["near_90_m"] - 0.7) < 0.05
    assert abs(h["near_75_m"] - 0.4) < 0.05
    assert abs(h["near_60_m"] - 0.25) < 0.05
    # Beyond the report's 4 m tape at 90 and 75 deg (the L515's 9 m range ends the floor).
    assert h["far_90_m"] > 4.0 and h["far_75_m"] > 4.0
    assert 7.0 < h["far_60_m"] < 9.0  # the view's upper edge, not the report's 1.5 m
    assert (ctx.img_dir / "camera_view.png").stat().st_size > 1000


def test_pinhole_band_exact_values():
    near, far = pinhole_floor_band(math.radians(45.0))
    # Lower edge at 45 - 27.5 deg from straight down, upper edge at 72.5 deg.
    assert near == pytest.approx(0.35 * math.tan(math.radians(17.5)), abs=2e-3)
    assert far == pytest.approx(0.35 * math.tan(math.radians(72.5)), abs=5e-3)


def test_shadow_shrinks_with_pitch_and_telea_widens():
    res = {p: run_pitch(p, seed=0, quick=True)[0] for p in (90.0, 75.0, 60.0)}
    # The NaN run behind the joist: about the report's 0.20 m at 90 deg, shrinking as it tilts.
    assert 0.14 <= res[90.0].nan_width <= 0.24
    assert res[90.0].nan_width > res[75.0].nan_width > res[60.0].nan_width
    for r in res.values():
        # Telea diffuses the top into the shadow; the occlusion fill stays within 2 cells.
        assert r.width_telea >= r.width_occlusion
        assert abs(r.width_occlusion - 0.04) <= 0.025
        assert abs(r.width_nan_floor - 0.04) <= 0.025
    assert res[90.0].width_telea >= 0.10  # the report: 0.13 m


def test_line_accuracy_at_least_as_good_as_the_report(ctx):
    s = run_experiment("line-accuracy", ctx)
    assert not s.skipped
    h = s.headline
    assert h["table_detected"] == 1.0
    assert h["table_max_yaw_err_deg"] <= 3.0  # the report: within about 3-8 deg
    assert h["table_max_height_err_m"] <= 0.01  # the report: within about 1-2 cm
    assert h["sweep_detect_rate"] >= 0.8
    assert h["sweep_p90_yaw_err_deg"] <= 3.0
    assert h["sweep_p90_distance_err_m"] <= 0.05
    rows = s.tables[0].rows
    assert [r[:2] for r in rows] == [["60", "0.10"], ["45", "0.10"], ["30", "0.10"],
                                     ["60", "0.18"], ["45", "0.18"], ["30", "0.18"]]
    assert rows[0][2] == "55" and rows[0][6] == "0.083"  # the report's numbers beside ours


def test_detectors_compared_on_the_same_maps(ctx):
    s = run_experiment("detectors", ctx)
    assert not s.skipped
    h = s.headline
    names = ("edge_drawing", "houghlinesp", "lsd", "fastlinedetector")
    for n in names:
        assert f"near_{n}_matched" in h and f"far_{n}_matched" in h
    # Edge Drawing, joistbt's default, finds every near joist within the report's yaw tolerance.
    assert h["near_edge_drawing_matched"] == 1.0
    assert h["near_edge_drawing_yaw_p90_deg"] <= 3.0
    assert [r[0] for r in s.tables[0].rows] == ["Edge Drawing", "HoughLinesP", "LSD",
                                                "FastLineDetector"]

"""Experiment 4 at its --quick size: real simulated missions (Test 1, a climb; Test 7, a
sidestep with the distance series), judged by the simulator's ground truth.

Thresholds: every quick test does what its setup asks (the report: all seven did), and
Test 7's distance error stays inside the report's own range (-0.07..+0.16 m) with the
compensation doing better on average than the distance at capture.
"""

from __future__ import annotations

import pytest

from joistbt.experiments import Context, run_experiment


@pytest.fixture(scope="module")
def integrated(tmp_path_factory):
    ctx = Context(out_dir=tmp_path_factory.mktemp("exp"), quick=True, workers=2, progress=False)
    return run_experiment("integrated", ctx)


def test_quick_missions_ran_and_were_judged(integrated):
    assert not integrated.skipped, integrated.skipped
    assert integrated.headline["tests_run"] == 2
    rows = integrated.tables[0].rows
    assert [r[0] for r in rows] == ["1", "7"]
    assert rows[0][3] == "climbed; detected at 0.65 m"  # the report's beside ours


def test_test7_distance_series_within_the_report_range(integrated):
    h = integrated.headline
    assert h["t7_fast_max_abs_err_comp_m"] <= 0.16
    assert abs(h["t7_fast_mean_err_comp_m"]) < abs(h["t7_fast_mean_err_uncomp_m"])
    t26 = integrated.tables[1]
    assert [r[1] for r in t26.rows] == ["2.30", "2.02", "1.83", "1.61", "1.27", "0.94"]


def test_quick_missions_succeed(integrated):
    # The headline: the mission's success rate on the report's setups (stated threshold: all).
    assert integrated.headline["tests_passed"] == integrated.headline["tests_run"], \
        [r[-1] for r in integrated.tables[0].rows]

"""Experiment 4 at its --quick size: real simulated missions (Test 1, a climb; Test 7, a
sidestep with the distance series, also with faults), judged by the simulator's ground truth,
and their part of the results page.

Thresholds: every quick run does what its setup asks (the report: all seven did); the
estimates' mean absolute yaw and height errors are no worse than the report's accuracy
(3 deg, 1 cm, the good end of its 3-8 deg and 1-2 cm); Test 7's distance error stays inside
the report's own range (-0.07..+0.16 m) with the compensation doing better on average than
the distance at capture.
"""

from __future__ import annotations

import pytest

from joistbt.experiments import Context, run_experiment
from joistbt.experiments.integrated import COLUMNS
from joistbt.experiments.report import render


@pytest.fixture(scope="module")
def quick(tmp_path_factory, shared_run_cache):
    # the runs come from the suite's run cache when the paper tests or the wheel's quick
    # experiment made them already; one process, so reading them starts no pool of workers
    ctx = Context(out_dir=tmp_path_factory.mktemp("exp"), quick=True, workers=1, progress=False,
                  run_cache=shared_run_cache)
    return ctx, run_experiment("integrated", ctx)


@pytest.fixture(scope="module")
def integrated(quick):
    return quick[1]


def test_quick_missions_ran_and_were_judged(integrated):
    assert not integrated.skipped, integrated.skipped
    h = integrated.headline
    assert (h["tests_run"], h["plain_run"], h["faults_run"]) == (3, 2, 1)
    rows = integrated.tables[0].rows
    assert [r[0] for r in rows] == ["1", "7", "7, faults"]
    assert rows[0][1:4] == ["1 m, 0 deg, 10 cm", "climb", "climbed; detected at 0.65 m"]
    assert rows[2][3] == "—"  # the report ran no fault runs
    assert all(len(r) == len(COLUMNS) for r in rows)


def test_quick_missions_succeed(integrated):
    # The headline: the mission's success rate on the report's setups (stated threshold: all).
    assert integrated.headline["tests_passed"] == integrated.headline["tests_run"], \
        [r[-1] for r in integrated.tables[0].rows]


def test_estimate_errors_at_least_as_good_as_the_report(integrated):
    h = integrated.headline
    assert h["max_yaw_mae_deg"] <= 3.0
    assert h["max_height_mae_m"] <= 0.01
    assert h["max_distance_mae_m"] <= 0.05


def test_test7_distance_series_within_the_report_range(integrated):
    h = integrated.headline
    assert h["t7_fast_max_abs_err_comp_m"] <= 0.16
    assert abs(h["t7_fast_mean_err_comp_m"]) < abs(h["t7_fast_mean_err_uncomp_m"])
    t26 = integrated.tables[1]
    assert [r[1] for r in t26.rows] == ["2.30", "2.02", "1.83", "1.61", "1.27", "0.94"]


def test_figures_one_per_test_and_the_series(quick):
    ctx, integrated = quick
    assert [f.path for f in integrated.figures] == [
        "img/results/test7_series.png", "img/results/paper-test-1.png",
        "img/results/paper-test-7.png"]
    for f in integrated.figures:
        assert (ctx.out_dir / f.path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_page_section(quick):
    ctx, integrated = quick
    page = render([integrated], ctx, ["integrated", "--quick"], 1.0)
    assert "## Experiment 4: the integrated tests (Table 2.5), with and without faults" in page
    assert "| " + " | ".join(COLUMNS) + " |" in page
    assert "\n| 7, faults | 2.7 m, 0 deg, 18 cm | sidestep | — | SUCCESS / sidestepped | " in page
    assert "![Test 7 (2.7 m, 0 deg, 18 cm, should sidestep): without, then with faults]" \
           "(img/results/paper-test-7.png)" in page
    assert "- **Experiment 4**: 2 of 2 of the report's tests did what they should" in page

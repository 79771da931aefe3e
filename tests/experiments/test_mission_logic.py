"""The mission experiments' own logic, without running a mission: random worlds, the paper
tests and their fault variant, judging and summing up results by ground truth, and putting
each failure down to one cause."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.experiments.integrated import judge, series
from joistbt.experiments.missions import CLIMB_LIMIT_M, mission_path
from joistbt.experiments.paper_tests import TESTS, detector_for, faulty_world
from joistbt.experiments.parallel import TaskError
from joistbt.experiments.robustness import Draw, _cost_table, cause, worlds
from joistbt.experiments.run_summary import error_words, first_words, summarize, truth_words
from joistbt.mission.loader import load_mission
from joistbt.pose import Pose2D
from joistbt.record import true_near_face
from joistbt.world import load_world


def _result(**kw):
    base = {"status": "SUCCESS", "outcome": "climbed", "reason": "", "fell": False,
            "faults": [], "joists": [{"index": 0, "crossed": True, "touched_by_body": False,
                                      "shin_contacts": 0}],
            "estimates": [{"distance": 0.7, "height": 0.10, "distance_at_capture": 0.72,
                           "truth": {"distance": 0.69}}]}
    base.update(kw)
    return base


def _draw(height: float) -> Draw:
    return Draw(0, 1.0, 0.0, 0.0, height, 0.04, 0, 0.0025, 0.0, 0.0, 0.35, 0.0, 0.0)


def test_random_worlds_are_seeded_and_place_the_near_face_on_the_heading():
    a, b = worlds(30, seed=7), worlds(30, seed=7)
    assert [w for _, w in a] == [w for _, w in b]
    assert [w for _, w in worlds(30, seed=8)] != [w for _, w in a]
    heights = np.array([d.height for d, _ in a])
    assert heights.min() >= 0.06 and heights.max() <= 0.20
    assert np.mean(np.abs(heights - CLIMB_LIMIT_M) <= 0.02) >= 0.4  # half near the threshold
    for d, w in a:
        (face,) = true_near_face(w, Pose2D())
        # Perpendicular distance to the near face line through (ahead, lateral-shifted) point.
        j = w.joists[0]
        n = np.array([math.cos(j.yaw), math.sin(j.yaw)])
        expect = abs(np.dot([d.ahead, 0.0], n) + np.dot([0.0, d.lateral], n))
        assert face["distance"] == pytest.approx(expect, abs=1e-9)
        assert w.goal_x > j.x and 0.2 <= w.latency_s <= 2.0
        for c in w.clutter:
            assert abs(c.y) >= 0.45  # beside the path, never on it


def test_judge_uses_ground_truth_not_belief():
    assert judge(_result(), "climb") == (True, "")
    ok, why = judge(_result(joists=[{"index": 0, "crossed": False, "touched_by_body": False,
                                     "shin_contacts": 0}]), "climb")
    assert not ok and "short of the far face" in why
    assert judge(_result(fell=True), "climb") == (False, "fell")
    ok, why = judge(_result(outcome="climbed"), "sidestep")
    assert not ok and why == "climbed instead of sidestepped"
    ok, why = judge(_result(status="FAILURE", reason="servo 3 overload", outcome="stopped"),
                    "climb")
    assert not ok and why == "FAILURE: servo 3 overload"


def test_failure_causes():
    assert cause(_draw(0.10), _result()) == ""
    assert cause(_draw(0.10), TaskError("RuntimeError", "boom")) == "run raised RuntimeError"
    assert cause(_draw(0.10), _result(fell=True)) == "fell"
    assert cause(_draw(0.10), _result(estimates=[])) == "joist never detected"
    misread = _result(outcome="sidestepped",
                      estimates=[{"distance": 0.7, "height": 0.15}])
    assert cause(_draw(0.13), misread) == "height misread across the 0.14 m threshold"
    assert cause(_draw(0.16), _result(outcome="climbed",
                                      estimates=[{"distance": 0.7, "height": 0.16}])) \
        == "climbed instead of sidestepped"
    fault = "servo 3 (right_front_femur): overload (1.78 N m >= 90% of stall for 0.5 s)"
    assert cause(_draw(0.10), _result(faults=[fault])) == "servo fault: overload, right_front_femur"


def test_series_pairs_estimates_with_truth():
    r = _result(estimates=[{"distance": 2.0, "distance_at_capture": 2.03,
                            "truth": {"distance": 1.99}},
                           {"distance": 1.5, "distance_at_capture": 1.52}])
    assert series(r) == [(1.99, 2.0, 2.03)]


def test_fault_variant_keeps_the_world_and_adds_the_faults():
    plain = load_world("paper-test-3")
    w = faulty_world("paper-test-3")
    assert w.name == plain.name and w.joists == plain.joists  # ground truth and figures match
    assert (w.camera.drop_rate, w.latency_s) == (0.3, 2.0)
    assert math.degrees(w.camera.mount_pitch_error) == pytest.approx(2.0)
    assert math.degrees(w.imu.gyro_bias) == pytest.approx(0.5)
    assert plain.camera.mount_pitch_error == 0.0 and w.imu.accel_bias == plain.imu.accel_bias
    assert [t.world for t in TESTS] == [f"paper-test-{n}" for n in range(1, 8)]
    assert detector_for("paper-test-7") == {"forward": 3.0}
    assert detector_for("paper-test-1") == {} and detector_for("attic-1") == {}


def test_run_summary_against_ground_truth():
    r = _result(estimates=[
        {"t": 0.6, "distance": 1.00, "yaw_deg": 1.0, "height": 0.102,
         "truth": {"distance": 0.99, "yaw_deg": 0.0, "height": 0.10}},
        {"t": 1.0, "distance": 0.80, "yaw_deg": -2.0, "height": 0.096,
         "truth": {"distance": 0.83, "yaw_deg": 0.0, "height": 0.10}},
        {"t": 1.4, "distance": 0.70, "yaw_deg": 9.0, "height": 0.5}],  # no truth: not counted
        joists=[{"index": 0, "crossed": False, "touched_by_body": True, "shin_contacts": 2}],
        final_pose={"x": 0.3, "y": 0.52, "yaw_deg": 0.0})
    s = summarize(r)
    assert s.estimates == 3 and s.shin_contacts == 2
    assert s.distance_mae == pytest.approx(0.02)
    assert s.yaw_mae_deg == pytest.approx(1.5)
    assert s.height_mae == pytest.approx(0.003)
    assert first_words(s) == "1.00 m, +1.0 deg, 0.102 m (t 0.6 s)"
    assert error_words(s) == "2.0 cm / 1.5 deg / 0.3 cm"
    assert truth_words(r) == "not crossed, body touched, y +0.52 m"
    assert truth_words(_result(fell=True)) == "crossed, body clear, FELL"
    empty = summarize(_result(estimates=[], joists=[]))
    assert (first_words(empty), error_words(empty), truth_words(_result(joists=[]))) == \
        ("none", "—", "—")


def test_cost_per_world_by_how_it_ended():
    draws = [_draw(0.10), _draw(0.10), _draw(0.18), _draw(0.10)]
    results = [{"sim_time_s": 110.0, "cpu_time_s": 20.0, "wall_time_s": 22.0},
               {"sim_time_s": 100.0, "cpu_time_s": 18.0, "wall_time_s": 30.0},
               {"sim_time_s": 30.0, "cpu_time_s": 4.0, "wall_time_s": 5.0},
               TaskError("RuntimeError", "boom")]
    headline: dict[str, float] = {}
    table = _cost_table(draws, results, [True, False, True, False], headline)
    assert table.rows == [
        ["climbed", "1", "110.0", "110.0", "20.0", "20.0", "22.0", "22.0"],
        ["sidestepped", "1", "30.0", "30.0", "4.0", "4.0", "5.0", "5.0"],
        ["failed", "2", "100.0", "100.0", "18.0", "18.0", "30.0", "30.0"]]  # raised: no times
    assert headline["cost_cpu_s"] == pytest.approx(14.0)
    assert headline["cost_failed_wall_s"] == 30.0
    assert "these 4 worlds are 0.9 CPU-minutes" in table.note


def test_climb_limit_is_the_missions_own():
    mission = load_mission(mission_path(), {})
    assert mission.parameters["max_climb_height"] == CLIMB_LIMIT_M

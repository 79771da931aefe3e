"""The mission experiments' own logic, without running a mission: random worlds, judging
results by ground truth, and putting each failure down to one cause."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.experiments.integrated import judge, series
from joistbt.experiments.parallel import TaskError
from joistbt.experiments.robustness import CLIMB_LIMIT_M, Draw, cause, worlds
from joistbt.pose import Pose2D
from joistbt.record import true_near_face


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

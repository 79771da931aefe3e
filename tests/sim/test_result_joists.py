"""The result's per-joist ground truth and the metres of attic per minute (docs/design.md
section 5), and the run summary's lines for them; built from hand-made values."""

from __future__ import annotations

import math

from py_trees.common import Status

from joistbt.backend import GroundTruth, JoistTruth
from joistbt.commands.run import summary
from joistbt.locomotion.geometry import JOINT_NAMES
from joistbt.pose import Pose2D
from joistbt.record import (
    attic_distance,
    attic_speed,
    joist_line,
    result_json,
    torque_peaks_json,
)
from joistbt.runtime.execution import RunReport

REPORT = RunReport(status=Status.SUCCESS, outcome="reached_goal", reason="", sim_time_s=96.0,
                   wall_time_s=50.0, ticks=2400, tick_wall_s=1.0, perception_wall_s=0.5)
TRUTH = GroundTruth(stamp=96.0, pose=Pose2D(3.5, 0.1, 0.0), roll=0.0, pitch=0.0,
                    body_height=0.15, fell=False, joists=[
                        JoistTruth(0, crossed=True, touched_by_body=False, shin_contacts=8,
                                   time_s=31.437),
                        JoistTruth(1, crossed=False, touched_by_body=True, shin_contacts=0,
                                   gone_around=True, time_s=12.0),
                        JoistTruth(2, crossed=False, touched_by_body=False, shin_contacts=1)])


START = Pose2D(0.0, 0.0, 0.0)


def _result(final: Pose2D, goal_x: float | None, start: Pose2D | None = START):
    return result_json(mission="traverse_attic", world="attic-600-four", backend="pybullet",
                       report=REPORT, detections=[], truth=TRUTH, final_pose=final,
                       start=start, goal_x=goal_x)


def test_every_joist_lists_how_the_robot_got_past_it_and_how_long_it_took():
    r = _result(Pose2D(3.5, 0.1, 0.0), 3.44)
    assert r["joists"] == [
        {"index": 0, "crossed": True, "touched_by_body": False, "shin_contacts": 8,
         "gone_around": False, "time_s": 31.44},
        {"index": 1, "crossed": False, "touched_by_body": True, "shin_contacts": 0,
         "gone_around": True, "time_s": 12.0},
        {"index": 2, "crossed": False, "touched_by_body": False, "shin_contacts": 1,
         "gone_around": False, "time_s": None}]
    keys = list(r)
    assert keys[:11] == ["mission", "world", "backend", "status", "outcome", "sim_time_s",
                         "wall_time_s", "estimates", "joists", "fell", "final_pose"]
    assert keys[11:] == ["reason", "attic_m", "attic_m_per_min"]


def test_the_attic_covered_stops_at_the_goal_line_and_gives_the_speed():
    # past the 3.44 m goal: 3.44 m of attic in 96 s is 2.15 m a minute
    r = _result(Pose2D(3.5, 0.1, 0.0), 3.44)
    assert (r["attic_m"], r["attic_m_per_min"]) == (3.44, 2.15)
    # short of it: as far as the final pose
    r = _result(Pose2D(1.2, -0.7, 0.3), 3.44)
    assert (r["attic_m"], r["attic_m_per_min"]) == (1.2, 0.75)


def test_without_a_goal_the_attic_runs_along_the_start_heading():
    start = Pose2D(1.0, 1.0, math.radians(90.0))
    assert attic_distance(start, Pose2D(1.3, 2.5, 0.0), None) == 1.5
    assert attic_distance(None, Pose2D(1.0, 0.0, 0.0), 2.0) is None
    assert attic_speed(1.5, 45.0) == 2.0
    assert attic_speed(1.5, 0.0) is None and attic_speed(None, 10.0) is None
    assert _result(Pose2D(1.0, 0.0, 0.0), None, start=None)["attic_m_per_min"] is None


def test_the_summary_prints_each_joist_and_the_speed():
    r = {**_result(Pose2D(3.5, 0.1, 0.0), 3.44), "estimator": {}}
    lines = summary(r)
    assert lines[-5:-1] == [
        "joist 0: crossed, body never touched it, 8 shin contacts, 31.4 s with it",
        "joist 1: gone around, body TOUCHED it, 0 shin contacts, 12.0 s with it",
        "joist 2: not crossed, body never touched it, 1 shin contacts",
        "attic: 3.44 m along the path in 96.0 s, 2.15 m per minute"]
    assert lines[-1].startswith("fell: no; final pose")


def test_an_older_result_without_the_new_keys_still_reads():
    assert joist_line({"index": 0, "crossed": True, "touched_by_body": False,
                       "shin_contacts": 0}) == "joist 0: crossed, body never touched it, " \
        "0 shin contacts"


def test_torque_peaks_are_the_largest_of_each_joint_kind():
    peaks = [0.1 * (k + 1) if name.endswith("_femur") else 0.01 * k
             for k, name in enumerate(JOINT_NAMES)]
    # the femurs are joints 1, 4, ..., 16: the last one's 1.7 N m; coxae 0, 3, ..., 15: 0.15;
    # tibiae 2, 5, ..., 17: 0.17
    assert torque_peaks_json(peaks) == {"coxa": 0.15, "femur": 1.7, "tibia": 0.17}
    assert torque_peaks_json(None) is None
    assert torque_peaks_json([1.0] * 17) is None  # not one per joint: nothing is made up
    # in the result after the contract's keys, only when the truth measured them
    truth = GroundTruth(stamp=1.0, pose=Pose2D(), roll=0.0, pitch=0.0, body_height=0.15,
                        fell=False, torque_peaks=tuple(peaks))
    r = result_json(mission="cross_joist", world="paper-test-1", backend="pybullet",
                    report=REPORT, detections=[], truth=truth, final_pose=None)
    assert list(r)[-1] == "torque_peaks_nm" and r["torque_peaks_nm"]["femur"] == 1.7
    assert "torque_peaks_nm" not in _result(Pose2D(3.5, 0.1, 0.0), 3.44)


def test_the_summary_gives_each_climbs_stage_times_and_the_torque_peaks():
    from joistbt.commands.run import climb_lines
    from joistbt.locomotion.runner import Played
    from joistbt.record import motions_json

    played = [Played("walk +0.400 m", 1.0, 4.0, 5.0, "done"),
              Played("climb_front", 40.2, 10.9, 51.1, "done"),
              Played("climb_middle", 51.1, 13.5, 64.6, "done"),
              Played("climb_back", 64.6, 27.3, 91.9, "done"),
              Played("climb_front", 120.0, 11.0, 125.5, "halted"),
              Played("climb_middle", 126.0, 12.0)]
    motions = motions_json(played)
    assert motions[0] == {"name": "walk +0.400 m", "start_s": 1.0, "end_s": 5.0,
                          "planned_s": 4.0, "played_s": 4.0, "how": "done"}
    assert motions[-1]["end_s"] is None and motions[-1]["how"] == "playing"
    assert climb_lines(motions) == [
        "climb from t 40.2 s: front 10.9 s, middle 13.5 s, back 27.3 s, 51.7 s in all",
        "climb from t 120.0 s: front 5.5 s (halted), 5.5 s in all"]
    r = {**_result(Pose2D(3.5, 0.1, 0.0), 3.44), "motions": motions,
         "torque_peaks_nm": {"coxa": 0.87, "femur": 1.561, "tibia": 1.45}}
    lines = summary(r)
    assert lines[lines.index(climb_lines(motions)[0]) + 2] == (
        "torque peaks: coxa 0.87, femur 1.56, tibia 1.45 N m (the AX-18A stalls at 1.8 N m)")

"""Attic traverses (the shipped traverse_attic) and the safety behaviour of a real run:
a servo fault halts the tree, Ctrl-C ends INVALID with log and result, bad input exits 2."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
from mission_helpers import ATTICS, CROSS_JOIST, ROOT, TRAVERSE, cases, describe, run
from run_files import strict_json

from joistbt.runtime.session import RunSettings, run_mission
from joistbt.servo import OverloadRule
from joistbt.world import load_world

JOISTBT = [sys.executable, "-m", "joistbt"]


@pytest.mark.parametrize("world", cases("attic", sorted(ATTICS)))
def test_attic_traverse_reaches_the_goal(world):
    r = run(world, mission=TRAVERSE)
    why = describe(r)
    assert r["status"] == "SUCCESS" and r["outcome"] == "reached_goal", why
    assert r["fell"] is False, why
    # the goal line reached within 0.1 m (the robot stops the stride it crosses it in)
    assert abs(r["final_pose"]["x"] - load_world(world).goal_x) <= 0.1, why
    joists = load_world(world).joists
    for plan, joist, truth in zip(ATTICS[world], joists, r["joists"], strict=True):
        assert not truth["touched_by_body"], why
        # crossed: the body went over it within its length (the judge follows the path)
        assert truth["crossed"] == (plan == "climb"), why
        passed_at = where_path_passes(joist, r["trajectory"])
        if plan == "climb":
            assert abs(passed_at) < joist.length / 2, why
        else:  # a high joist is never climbed: the body passed beyond its end, feet clear
            assert abs(passed_at) > joist.length / 2 + 0.15, why
            assert truth["shin_contacts"] == 0, why
    assert r["outcomes"].count("climbed") == ATTICS[world].count("climb"), why
    # going around may take more than one SidestepUntilClear: closer up, the joist's end is
    # seen better and the robot steps on until it is clear; every high joist needs one
    assert r["outcomes"].count("sidestepped") >= ATTICS[world].count("around"), why


def test_joists_04_m_on_centre_are_refused_before_any_climbing_move():
    # 0.36 m between two joists, shorter than the robot's 0.42 m of feet: it cannot stand
    # between them. The next joist is known (the tracks) before the first climb starts.
    r = run("attic-400", mission=TRAVERSE)
    why = describe(r)
    assert r["status"] == "FAILURE" and r["outcome"] == "refused", why
    assert r["outcomes"] == ["refused"], why
    assert r["reason"].startswith("RoomBeyondJoist: joist "), why
    gap = float(r["reason"].split(" lies ")[1].split(" m ")[0])
    assert abs(gap - 0.36) <= 0.03, why
    assert "less than the 0.50 m the robot needs to stand between: not climbing" in r["reason"]
    assert r["fell"] is False, why
    # no climbing move: no foot touched a joist, the body never came over one
    assert all(not j["crossed"] and not j["touched_by_body"] and j["shin_contacts"] == 0
               for j in r["joists"]), why
    assert max(row[1] for row in r["trajectory"] if row[1] is not None) < 1.0 - 0.2, why


def where_path_passes(joist, trajectory) -> float:
    """Where along the joist's long axis (m from its centre) the true path crossed its line."""
    n = (math.cos(joist.yaw), math.sin(joist.yaw))
    t = (-n[1], n[0])
    rows = [r for r in trajectory if r[1] is not None]
    side = [(r[1] - joist.x) * n[0] + (r[2] - joist.y) * n[1] for r in rows]
    for k in range(1, len(rows)):
        if side[k - 1] < 0.0 <= side[k]:
            a = -side[k - 1] / (side[k] - side[k - 1])
            x = rows[k - 1][1] + a * (rows[k][1] - rows[k - 1][1])
            y = rows[k - 1][2] + a * (rows[k][2] - rows[k - 1][2])
            return (x - joist.x) * t[0] + (y - joist.y) * t[1]
    raise AssertionError("the path never crossed the joist's line")


def test_servo_fault_halts_the_tree_and_says_why():
    # A strict overload rule (25 % of stall for 0.2 s): standing (<= 0.2 N m, six compliant
    # legs sharing) does not trip it, the tripod walk (three legs carrying) does, once the
    # robot is under way.
    settings = RunSettings(mission=CROSS_JOIST, world="paper-test-2", record_gif=False,
                           backend_options={"overload": OverloadRule(fraction=0.25, hold_s=0.2)})
    r = run_mission(settings).result
    why = describe(r)
    assert r["status"] == "FAILURE" and r["outcome"] == "stopped", why
    assert r["reason"].startswith("backend fault: servo "), why
    assert "overload" in r["reason"] and r["faults"], why
    assert r["fell"] is False and not r["joists"][0]["touched_by_body"], why
    assert 0.02 < r["final_pose"]["x"] < 1.2, why  # it was walking, and stopped short of the joist
    walking = [row for row in r["trajectory"] if row[1] is not None and row[1] > 0.02]
    assert walking, why


def test_stale_perception_stops_the_walk():
    # The camera is off: no frame ever arrives, so the walk never starts and the tree fails.
    settings = RunSettings(mission=CROSS_JOIST, world="paper-test-1", record_gif=False,
                           backend_options={"camera": False})
    r = run_mission(settings).result
    why = describe(r)
    assert r["status"] == "FAILURE", why
    assert "perception stale" in r["reason"], why
    assert abs(r["final_pose"]["x"]) < 0.02, why  # it never walked blind


def _sensor_fault(imu: dict | None = None, joints: dict | None = None) -> dict:
    w = load_world("paper-test-2")
    w = dataclasses.replace(w, imu=dataclasses.replace(w.imu, **(imu or {})),
                            joints=dataclasses.replace(w.joints, **(joints or {})))
    settings = RunSettings(mission=CROSS_JOIST, world=w, record_gif=False)
    return run_mission(settings).result


@pytest.mark.parametrize("imu, joints, message", [
    ({"enabled": False}, None,
     "sensor lost: imu: no samples since the estimator started (does the backend deliver "
     "the camera's IMU?)"),
    ({"nan_after": 5.0}, None, "sensor lost: imu: sample at t=5.00 s is not finite"),
    ({"stall_after": 5.0}, None, "sensor lost: imu: no samples for 0.5"),
    (None, {"stop_updating_after": 5.0}, "sensor lost: joints: no new state for 1.0"),
], ids=["no-imu", "imu-nan", "imu-stalls", "joints-freeze"])
def test_a_lost_sensor_stops_the_robot_and_names_the_sensor(imu, joints, message):
    r = _sensor_fault(imu, joints)
    why = describe(r)
    assert r["status"] == "FAILURE" and r["outcome"] == "stopped", why
    assert r["reason"].startswith(message), why
    assert r["sensor_problems"] and r["fell"] is False, why
    assert r["final_pose"]["x"] < 0.5 and r["sim_time_s"] < 8.0, why  # it did not walk on


def _wait_for(path, predicate, timeout_s=120.0):
    """The log's complete lines once ``predicate`` holds for them (polled every 0.05 s)."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if path.exists():
            text = path.read_text()
            lines = text.splitlines()
            if lines and not text.endswith("\n"):
                lines.pop()  # a line still being written
            if predicate(lines):
                return lines
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting on {path}")


def _sim_time(line: str) -> float:
    """Sim time of a tick log line: a tick's "t" or a frame's "stamp"."""
    entry = json.loads(line)
    return float(entry.get("t", entry.get("stamp", 0.0)))


def test_ctrl_c_stops_the_robot_and_writes_an_invalid_result(tmp_path):
    rec, res = tmp_path / "rec", tmp_path / "result.json"
    proc = subprocess.Popen([*JOISTBT, "run", "--world", "paper-test-2", "--record", str(rec),
                             "--result", str(res)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        # interrupt once the robot is walking (past 3 s of sim time). Frame lines carry the
        # time too: waiting for a tick's status change among the last lines missed the
        # moment when a fast run wrote frames in between, and the run finished uninterrupted.
        _wait_for(rec / "ticks.jsonl", lambda ls: any(_sim_time(x) > 3.0 for x in ls[-3:]))
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, (out, err)
    assert err.startswith("SIGINT: stopping safely") and "Traceback" not in err, err
    result = strict_json(res.read_text())  # valid JSON: no NaN or Infinity
    assert result["status"] == "INVALID" and result["signal"] == "SIGINT"
    assert result["reason"] == "interrupted (Ctrl-C): robot stopped and held"
    assert result["fell"] is False
    assert "outcome: stopped (INVALID)" in out
    log = [json.loads(x) for x in (rec / "ticks.jsonl").read_text().splitlines()]
    assert log[0]["event"] == "start" and log[-1]["event"] == "end"
    assert log[-1]["status"] == "INVALID"
    assert (rec / "result.json").exists() and (rec / "tree.png").exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--world", "paper-test-9"], "paper-test-9"),
    (["--backend", "pybulet"], "did you mean 'pybullet'"),
    (["--set", "approach_distance=far"], "approach_distance"),
    (["no/such/mission.yaml"], "no mission file 'no/such/mission.yaml'"),
])
def test_bad_input_exits_2_with_a_message_and_no_traceback(args, message):
    proc = subprocess.run([*JOISTBT, "run", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_record_writes_log_frames_tree_and_gif(tmp_path):
    settings = RunSettings(mission=CROSS_JOIST, world="paper-test-3", time_limit_s=3.0,
                           record_dir=tmp_path)
    r = run_mission(settings).result
    assert r["status"] == "FAILURE" and r["reason"] == "time limit 3 s reached"
    log = [json.loads(x) for x in (tmp_path / "ticks.jsonl").read_text().splitlines()]
    assert log[0]["event"] == "start" and log[-1]["event"] == "end"
    ticks = [x for x in log if "t" in x]
    assert len(ticks) >= 3.0 * 25 - 2  # one line per control period (25 Hz)
    assert any("command" in x and len(x["command"]) == 18 for x in ticks)
    assert any(x.get("changes", {}).get("WalkStraight") == "RUNNING" for x in ticks)
    frames = [x for x in log if x.get("event") == "frame"]
    assert frames and sorted((tmp_path / "frames").glob("frame_*_panel.png"))
    assert json.loads((tmp_path / "result.json").read_text()) == json.loads(json.dumps(r))
    assert (tmp_path / "tree.png").stat().st_size > 1000
    assert (tmp_path / "run.gif").stat().st_size > 1000

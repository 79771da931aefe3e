"""Stop signals on the real robot's code path (the virtual AX-18A bus): each stop signal
sits the robot down and turns its torque off as the bus sees it, writes a strict result
JSON naming the signal and exits 128 + it; a second Ctrl-C skips the sitting but still
ends held, torque off, result written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from joistbt_dynamixel import control_table as ct
from run_files import WALK_MISSION, strict_json

from joistbt import signals
from joistbt.cli import main
from joistbt.commands.pose import scaled_pose_params
from joistbt.locomotion import load_robot, sit_pose, stand_pose
from joistbt.runtime.session import RunSettings, run_mission

ROBOT = load_robot()
SYNC = ct.INST_SYNC_WRITE


def _sit_counts() -> dict[int, int]:
    q = sit_pose(ROBOT)
    return {ROBOT.servos[n].id: ROBOT.servos[n].to_counts(q[i], ROBOT.servo)
            for i, n in enumerate(ROBOT.joint_names)}


def _goal_writes(bus) -> list[dict]:
    return [e for e in bus.events("rx") if e["inst"] == SYNC and e["params"][:2] == [30, 4]]


def _wait_for_motion(bus, after_s: float, timeout: float = 30.0) -> None:
    """Until the stand-up has been under way ``after_s`` (the horns began to move: the
    torque ramp before it holds them where they are)."""
    end = time.monotonic() + timeout
    while not bus.events("motion"):
        assert time.monotonic() < end, "the robot never started to move"
        time.sleep(0.02)
    time.sleep(after_s)


def _assert_torque_off_last(bus) -> None:
    """The last write the bus received turned Torque Enable off on all 18, and the servos'
    own registers say so: torque came on for all 18 during the run and is off at the end,
    after the last motion began."""
    last = [e for e in bus.events("rx") if e["inst"] == SYNC][-1]["params"]
    assert last[:2] == [24, 1] and last[3::2] == [0] * 18, last  # Torque Enable 0, all 18
    torque = bus.events("torque")
    assert any(e["on"] == list(range(1, 19)) for e in torque), torque  # it was on
    assert torque[-1]["on"] == [], torque[-1]  # and is off, as the servos hold it
    assert torque[-1]["t"] >= bus.events("motion")[-1]["t"]


def _run_argv(bus, tmp_path: Path) -> list[str]:
    (tmp_path / "walk.yaml").write_text(WALK_MISSION)
    return ["run", str(tmp_path / "walk.yaml"), "--backend", "dynamixel", "--port", bus.port,
            "--speed-scale", "4", "--result", str(tmp_path / "r.json"), "--time-limit", "30"]


def test_sigterm_sits_the_robot_down_turns_torque_off_and_writes_the_result(virtual_bus,
                                                                            tmp_path):
    bus = virtual_bus()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt", *_run_argv(bus, tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        _wait_for_motion(bus, 0.3)
        proc.send_signal(signal.SIGTERM)  # what systemd, docker and a supervisor send
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143, err
    assert err.startswith("SIGTERM: stopping safely") and "Traceback" not in err
    assert "sitting down slowly, then torque off" in err
    assert err.rstrip().endswith("joistbt run: interrupted (SIGTERM)")
    result = strict_json((tmp_path / "r.json").read_text())
    assert result["status"] == "INVALID" and result["signal"] == "SIGTERM"
    assert result["reason"].startswith("interrupted (SIGTERM)")
    assert bus.settled() == _sit_counts()  # seated, exactly
    _assert_torque_off_last(bus)


def _main_thread_only() -> None:
    """A signal sent to this process reaches its handler in the main thread only."""
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("the tests run outside the main thread: a signal would stop them")


def _in_process(argv: list[str], bus, sends: list[tuple[int, float]]) -> tuple[int, str]:
    """``joistbt ARGV`` in this process; ``sends`` are (signal, seconds after the previous,
    the first after the stand-up began), delivered to this process by a real kill."""
    import contextlib
    import io

    _main_thread_only()

    err = io.StringIO()
    done = threading.Event()

    def send() -> None:
        _wait_for_motion(bus, sends[0][1])
        for i, (signum, wait) in enumerate(sends):
            if i:
                time.sleep(wait)
            if not done.is_set():
                os.kill(os.getpid(), signum)

    with signals.handled():  # kept until the sender is done, whatever main does
        sender = threading.Thread(target=send, daemon=True)
        sender.start()
        try:
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main(argv)
        finally:
            done.set()
            sender.join(timeout=30)
    return code, err.getvalue()


@pytest.mark.parametrize(("signum", "name", "label"), [
    (signal.SIGINT, "SIGINT", "Ctrl-C"), (signal.SIGHUP, "SIGHUP", "SIGHUP")])
def test_sigint_and_sighup_do_the_same(virtual_bus, tmp_path, signum, name, label):
    bus = virtual_bus()
    code, err = _in_process(_run_argv(bus, tmp_path), bus, [(signum, 0.3)])
    assert code == 128 + signum, err
    assert "Traceback" not in err and f"interrupted ({label})" in err
    result = strict_json((tmp_path / "r.json").read_text())
    assert result["status"] == "INVALID" and result["signal"] == name
    assert bus.settled() == _sit_counts()
    _assert_torque_off_last(bus)


def test_a_second_ctrl_c_skips_the_sitting_but_ends_held_torque_off_result_written(
        virtual_bus, tmp_path):
    bus = virtual_bus()
    code, err = _in_process(_run_argv(bus, tmp_path), bus,
                            [(signal.SIGINT, 0.3), (signal.SIGINT, 0.5)])
    assert code == 130, err
    assert "SIGINT again: still stopping safely" in err and "Traceback" not in err
    result = strict_json((tmp_path / "r.json").read_text())
    assert result["status"] == "INVALID" and result["signal"] == "SIGINT"
    got, sit = bus.settled(), _sit_counts()
    assert max(abs(got[i] - sit[i]) for i in sit) > 20  # it did not finish sitting
    _assert_torque_off_last(bus)
    moves = bus.events("motion")
    stills = bus.events("still")
    assert stills[-1]["t"] > moves[-1]["t"]  # and it is still


def test_a_signal_during_the_mission_sits_the_robot_down_from_the_tick_loop(virtual_bus,
                                                                            tmp_path):
    """The signal lands in the executor (its calibration, the first second of ticking):
    the loop holds, then the runtime sits the robot down and turns its torque off."""
    _main_thread_only()
    q = stand_pose(ROBOT)  # the horns start standing: the stand-up is short
    stand = ",".join(f"{ROBOT.servos[n].id}:{ROBOT.servos[n].to_counts(q[i], ROBOT.servo)}"
                     for i, n in enumerate(ROBOT.joint_names))
    bus = virtual_bus("--start", stand)
    (tmp_path / "walk.yaml").write_text(WALK_MISSION)
    calls = [0]

    def tap(_reading) -> None:
        calls[0] += 1
        if calls[0] == 10:
            os.kill(os.getpid(), signal.SIGTERM)

    settings = RunSettings(mission=tmp_path / "walk.yaml", backend="dynamixel",
                           backend_options={"port": bus.port},
                           pose_params=scaled_pose_params(4),
                           result_path=tmp_path / "r.json", estimator_tap=tap)
    with signals.handled(), pytest.raises(signals.Interrupted) as stopped:
        run_mission(settings)  # raised on once the robot sat and the result was written
    run = stopped.value.run
    assert stopped.value.exit_code == 143 and run.report.signal == signal.SIGTERM
    assert run.result["reason"] == ("interrupted (SIGTERM): robot stopped and sat down, "
                                    "torque off")
    assert strict_json((tmp_path / "r.json").read_text())["reason"] == run.result["reason"]
    assert bus.settled() == _sit_counts()
    _assert_torque_off_last(bus)

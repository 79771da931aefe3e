"""Stop signals on the simulator, as a supervisor, a closed terminal and an impatient user
send them to ``joistbt run``: SIGTERM, SIGHUP, and Ctrl-C twice. Each run ends with the
robot held and standing, the summary printed, the result written as strict JSON naming the
signal, and the exit code 128 + the signal. (One Ctrl-C: tests/mission_runs.)"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from run_files import WALK_MISSION, strict_json

ROOT = Path(__file__).resolve().parents[2]


def _run_and_signal(tmp_path: Path, signals: list[int]) -> tuple[int, str, str, dict]:
    """Start ``joistbt run`` on paper-test-1; once the robot walks, send ``signals``, each
    after the run has said it took the one before (so the second lands in the shutdown)."""
    (tmp_path / "walk.yaml").write_text(WALK_MISSION)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "PYTHONWARNINGS": "ignore"}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt", "run", "walk.yaml", "--world",
                             "paper-test-1", "--result", "r.json", "--time-limit", "30"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()  # the first status line: the tree ticks, the robot walks
        assert "WalkStraight" in line, line
        time.sleep(0.5)
        assert proc.stderr is not None
        said = ""
        for i, signum in enumerate(signals):
            if i:
                said += proc.stderr.readline()
            proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
        err = said + err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, line + out, err, strict_json((tmp_path / "r.json").read_text())


@pytest.mark.parametrize(("signum", "name"), [(signal.SIGTERM, "SIGTERM"),
                                              (signal.SIGHUP, "SIGHUP")])
def test_sigterm_and_sighup_stop_the_run_like_ctrl_c(tmp_path, signum, name):
    code, out, err, result = _run_and_signal(tmp_path, [signum])
    assert code == 128 + signum, (out, err)
    assert err.startswith(f"{name}: stopping safely") and "Traceback" not in err
    assert result["status"] == "INVALID" and result["signal"] == name
    assert result["reason"] == f"interrupted ({name}): robot stopped and held"
    assert result["fell"] is False and result["sim_time_s"] > 1.0
    assert "outcome: stopped (INVALID)" in out and "result: r.json" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json", "walk.yaml"]


def test_a_second_ctrl_c_waits_for_the_result(tmp_path):
    code, out, err, result = _run_and_signal(tmp_path, [signal.SIGINT, signal.SIGINT])
    assert code == 130, (out, err)
    assert err.splitlines()[:2] == [
        "SIGINT: stopping safely; the result is written before exit",
        "SIGINT again: still stopping safely; the result is written before exit"], err
    assert "Traceback" not in err
    assert result["status"] == "INVALID" and result["signal"] == "SIGINT"
    assert result["reason"] == "interrupted (Ctrl-C): robot stopped and held"
    assert result["fell"] is False
    assert "outcome: stopped (INVALID)" in out  # the summary too

"""A recorded run stopped from outside: SIGKILL leaves a recording rerun reads up to the last
second before the kill (no footer, no result); SIGINT ends it cleanly (result, footer)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

from rerun.chunk import RrdReader

from joistbt.errors import JoistbtError
from joistbt.recording import entities as E
from joistbt.recording import read_recording, summary_lines

ROOT = Path(__file__).resolve().parents[2]
WALKING_S = 3.0  # sim time by which the robot walks towards the joist


def _start(path: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "joistbt", "run", "--world", "paper-test-1",
                             "--record", str(path)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _wait_until_recorded(path: Path, proc: subprocess.Popen, sim_s: float) -> None:
    """Read the growing file until its ticks reach ``sim_s`` (as a viewer would)."""
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if path.exists() and path.stat().st_size > 0:
            try:
                ticks = read_recording(path).get(E.TREE_GRAPH).times
            except JoistbtError:
                ticks = []
            if ticks and max(ticks) >= sim_s:
                return
        time.sleep(0.2)
    proc.kill()
    raise AssertionError(f"{path} never reached t {sim_s} s")


def _has_footer(path: Path) -> bool:
    """rerun's LazyStore reads only a complete file (one with its footer and manifest)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            RrdReader(path).store()
        except Exception:  # rerun says the file has no footer
            return False
    return True


def test_sigkill_leaves_a_recording_up_to_the_last_second(tmp_path):
    path = tmp_path / "killed.rrd"
    proc = _start(path)
    try:
        _wait_until_recorded(path, proc, WALKING_S)
        time.sleep(1.5)  # it walks on
        killed_at = time.time()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    rec = read_recording(path)
    logged = [w for e in rec.entities.values() for w in e.log_times if w is not None]
    assert max(logged) >= killed_at - 1.0  # rows logged in the last second are in the file
    ticks = rec.get(E.TREE_GRAPH)
    assert max(ticks.times) > WALKING_S
    assert ticks.ticks == list(range(1, ticks.count + 1))  # none missing up to the cut
    path_end = max(rec.get(E.PATH_EST).times)
    assert max(ticks.times) >= path_end - 2.0  # tick rows, sent as columns, keep up
    assert rec.get(E.RESULT).count == 0
    assert not _has_footer(path)
    assert any("without a result" in line for line in summary_lines(rec))


def test_sigint_closes_the_recording_cleanly(tmp_path):
    path = tmp_path / "stopped.rrd"
    proc = _start(path)
    try:
        _wait_until_recorded(path, proc, WALKING_S)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, (out, err)
    assert f"recording: {path}" in out
    rec = read_recording(path)
    result = json.loads(rec.get(E.RESULT).column("TextDocument:text")[0][0])
    assert result["status"] == "INVALID" and result["reason"].startswith("interrupted")
    assert rec.get(E.TREE_GRAPH).count == result["ticks"]
    texts = [t[0] for t in rec.get(E.EVENTS).column("TextLog:text")]
    assert texts[-1].startswith("outcome stopped (INVALID)")
    assert _has_footer(path)


def test_a_truncated_file_reads_up_to_its_last_whole_message(tmp_path):
    """Cut a clean recording anywhere: the reader keeps what came before, never raises."""
    import rerun as rr

    path = tmp_path / "whole.rrd"
    stream = rr.RecordingStream(E.APP_ID)
    stream.save(str(path))
    for i in range(200):
        stream.set_time(E.SIM_TIME, duration=i * 0.04)
        stream.log(E.TORQUE, rr.Scalars([float(i)] * 18))
        if i % 20 == 19:
            stream.flush()  # a message (chunk) every 20 rows, as a run's periodic sends are
    stream.disconnect()
    data = path.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: len(data) * 2 // 3])
    rows = read_recording(cut).get(E.TORQUE)
    assert 0 < rows.count < 200 and rows.count % 20 == 0  # whole messages only
    assert rows.column("Scalars:scalars")[-1] == [float(rows.count - 1)] * 18

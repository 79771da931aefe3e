"""A recorded run stopped from outside: SIGKILL mid-climb leaves a recording rerun reads up to
the last second before the kill (no footer, no result); SIGINT ends it cleanly (result,
footer)."""

from __future__ import annotations

import itertools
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
from joistbt.world import load_world

ROOT = Path(__file__).resolve().parents[2]
WALKING_S = 3.0  # sim time by which the robot walks towards the joist
CLIMB_STAGES = ("ClimbFront", "ClimbMiddle", "ClimbBack")  # paper-test-1: from about 23 s
# what a kill must not lose: every tick's rows and every depth frame's up to a second before it
TICK_ENTITIES = (E.TREE_GRAPH, E.TREE_TEXT, E.BLACKBOARD, E.EST, E.TRUE, E.TRUE_LEGS, E.TORQUE,
                 E.EST_JOIST)
FRAME_ENTITIES = (E.DEPTH, E.CAMERA, E.CLOUD)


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


def _events(path: Path) -> list[str]:
    """The growing file's event texts, converting only their chunks (a whole read of a file of
    depth frames costs seconds, and the run shares the machine)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            reader = RrdReader(path)
            stores = reader.recordings()
            chunks = [c for c in reader.stream(store=stores[0])
                      if c.entity_path == "/" + E.EVENTS] if stores else []
        except Exception:  # not a whole message in it yet
            return []
    return [t[0] for c in chunks for t in c.to_record_batch().column("TextLog:text").to_pylist()]


def _wait_until_climbing(path: Path, proc: subprocess.Popen) -> None:
    """Read the growing file's events until a climb stage has started (as a viewer would)."""
    deadline = time.monotonic() + 300.0
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if path.exists() and any(t.startswith(CLIMB_STAGES) for t in _events(path)):
            return
        time.sleep(1.0)  # each look reads the whole file
    proc.kill()
    raise AssertionError(f"{path}: the climb never started")


def _has_footer(path: Path) -> bool:
    """rerun's LazyStore reads only a complete file (one with its footer and manifest)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            RrdReader(path).store()
        except Exception:  # rerun says the file has no footer
            return False
    return True


def test_sigkill_mid_climb_leaves_a_recording_up_to_the_last_second(tmp_path):
    path = tmp_path / "killed.rrd"
    proc = _start(path)
    try:
        _wait_until_climbing(path, proc)
        time.sleep(1.5)  # it climbs on
        killed_at = time.time()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    rec = read_recording(path)  # rerun's reader, up to the last whole message
    last_tree = rec.get(E.TREE_TEXT).column("TextDocument:text")[-1][0]
    assert any(f"> {stage} [RUNNING]" in last_tree for stage in CLIMB_STAGES), last_tree
    for entity in TICK_ENTITIES:  # every tick's rows, up to one made within the last second
        rows = rec.get(entity)
        assert rows.ticks == list(range(1, rows.count + 1)), entity  # none missing
        assert None not in rows.log_times, entity
        assert killed_at - 1.0 <= max(rows.log_times) <= killed_at, \
            (entity, killed_at - max(rows.log_times))
    # every frame captured before the ticks of the last second: a frame reaches the tree
    # latency_s after its capture and is logged at the next tick
    ticks = rec.get(E.TREE_GRAPH)
    second_before = max(t for t, w in zip(ticks.times, ticks.log_times, strict=True)
                        if w <= killed_at - 1.0)
    world = load_world("paper-test-1")
    period = 1.0 / world.camera.rate_hz
    for entity in FRAME_ENTITIES:
        stamps = rec.get(entity).times
        assert max(stamps) >= second_before - world.latency_s - period - 0.08, entity
        assert all(0.5 * period < b - a < 1.5 * period  # none missing
                   for a, b in itertools.pairwise(stamps)), entity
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

"""The recording commands and options through ``joistbt.cli.main``: bad input is one line and
exit 2; ``--view`` picks spawn, serve or connect; a live run streams to a running viewer."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from joistbt.cli import main
from joistbt.locomotion import load_robot
from joistbt.recording import entities as E
from joistbt.recording import read_recording
from joistbt.recording.recorder import servo_temperatures
from joistbt.recording.stream import LiveView, live_view
from joistbt.runtime.session import RunSettings, run_mission

ROOT = Path(__file__).resolve().parents[2]
MISSION = ROOT / "joistbt" / "missions" / "cross_joist.yaml"


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse's own errors exit from inside main
        code = int(exc.code)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize(("argv", "message"), [
    (["record", "summary", "no/such.rrd"], "no/such.rrd: no such recording"),
    (["replay", "no/such.rrd"], "no/such.rrd: no such recording"),
    (["run", str(MISSION), "--gif"], "--gif: needs --record FILE.rrd or --record DIR"),
    (["run", str(MISSION), "--frames", "3"], "--frames: needs --record"),
    (["run", str(MISSION), "--frames", "0", "--record", "x.rrd"], "expected a whole number"),
    (["run", str(MISSION), "--view", "http://host:9876"], "--view: expected a viewer URL"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, _, err = run_cli(capsys, *argv)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_not_a_recording_and_an_existing_recording(capsys, tmp_path):
    junk = tmp_path / "junk.rrd"
    junk.write_bytes(b"not a recording at all" * 10)
    code, _, err = run_cli(capsys, "record", "summary", str(junk))
    assert code == 2 and "expected a rerun recording (.rrd)" in err
    code, _, err = run_cli(capsys, "run", str(MISSION), "--record", str(junk))
    assert code == 2 and "exists; give another name, or --force" in err


def test_replay_without_a_display_says_what_to_do(capsys, monkeypatch, tmp_path):
    import rerun as rr

    path = tmp_path / "small.rrd"
    stream = rr.RecordingStream(E.APP_ID)
    stream.save(str(path))
    stream.set_time(E.SIM_TIME, duration=1.0)
    stream.log(E.TORQUE, rr.Scalars([0.1] * 18))
    stream.flush()
    stream.disconnect()
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, _, err = run_cli(capsys, "replay", str(path))
    assert code == 2
    assert "no display" in err and "--web" in err and "joistbt record summary" in err


def test_view_spawns_with_a_display_serves_without_and_connects_to_a_url():
    port = _free_port()
    local = f"rerun+http://127.0.0.1:{port}/proxy"
    assert live_view(None) is None
    assert live_view("", {"DISPLAY": ":0"}, port) == LiveView("spawn", local)
    assert live_view("", {}, port) == LiveView("serve", local)
    url = "rerun+http://laptop:9876/proxy"
    assert live_view(url, {}) == LiveView("connect", url)
    with socket.socket() as s:  # a viewer already listening: --view streams to it
        s.bind(("127.0.0.1", port))
        s.listen()
        assert live_view("", {}, port) == LiveView("connect", local)


def test_temperatures_come_from_a_backend_that_reads_them():
    robot = load_robot()
    readings = {ch.id: SimpleNamespace(temperature_c=40 + ch.id, health_stamp=1.0)
                for ch in robot.servos.values()}
    temps = servo_temperatures(SimpleNamespace(readings=readings), robot)
    assert temps == [40.0 + robot.servos[j].id for j in robot.joint_names]
    assert servo_temperatures(SimpleNamespace(), robot) is None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_live_run_streams_to_a_running_viewer(tmp_path):
    """rerun's own server stands in for a viewer (no window): it saves what it receives."""
    port, saved = _free_port(), tmp_path / "received.rrd"
    exe = Path(sys.executable).with_name("rerun")
    # its own process group: the `rerun` script runs the viewer binary as a child, which
    # must end with it
    server = subprocess.Popen([str(exe), "--port", str(port), "--bind", "127.0.0.1",
                               "--save", str(saved)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:  # until it listens
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        r = run_mission(RunSettings(mission=MISSION, world="paper-test-1", time_limit_s=2.0,
                                    record_gif=False,
                                    view=f"rerun+http://127.0.0.1:{port}/proxy")).result
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline:
            if saved.exists() and E.RESULT in read_recording(saved):
                break
            time.sleep(0.2)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    rec = read_recording(saved)
    assert rec.get(E.TREE_GRAPH).count == r["ticks"] > 40
    assert rec.get(E.DEPTH).count == r["perception"]["frames"]

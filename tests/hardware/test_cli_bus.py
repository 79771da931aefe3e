"""The contract commands through the CLI on the virtual AX-18A bus (real dynamixel_sdk)."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time

from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import DynamixelBus

from joistbt.cli import main
from joistbt.locomotion import load_robot, sit_pose, stand_pose

FAST = ["--speed-scale", "4"]
ROBOT = load_robot()
SYNC = ct.INST_SYNC_WRITE


def goal_writes(bus):
    """(t, {id: (goal, speed)}) of every goal-block sync write the bus received."""
    out = []
    for e in bus.events("rx"):
        if e["id"] == ct.BROADCAST_ID and e["inst"] == SYNC and e["params"][:2] == [30, 4]:
            p = e["params"][2:]
            out.append((e["t"], {p[i]: (p[i + 1] | p[i + 2] << 8, p[i + 3] | p[i + 4] << 8)
                                 for i in range(0, len(p), 5)}))
    return out


def final_positions(bus):
    return bus.settled()


def expected_counts(q):
    return {ROBOT.servos[n].id: ROBOT.servos[n].to_counts(q[i], ROBOT.servo)
            for i, n in enumerate(ROBOT.joint_names)}


def test_servo_table_lists_all_18_id_first(virtual_bus, capsys):
    bus = virtual_bus()
    assert main(["servos", "--port", bus.port]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:3] == ["ID", "joint", "model"]
    rows = [line.split() for line in lines[1:19]]
    assert [int(r[0]) for r in rows] == list(range(1, 19))
    assert rows[6][1] == "right_back_coxa" and all(r[2] == "AX-18A" for r in rows)
    assert all(r[4] == "12.0" and r[5] == "32" and r[6] == "-" for r in rows)
    assert "18/18 servos answered" in lines[19]
    # positions in degrees are the servo counts through the robot file's calibration
    pings = [e for e in bus.events("tx") if len(e["params"]) == 6]
    counts = {e["id"]: e["params"][0] | e["params"][1] << 8 for e in pings}
    for r in rows:
        ch = ROBOT.channel_by_id(int(r[0]))
        assert float(r[3]) == round(math.degrees(ch.from_counts(counts[ch.id], ROBOT.servo)), 1)


def test_servo_table_names_missing_and_faulty_ids(virtual_bus, capsys):
    bus = virtual_bus("--missing", "7,12", "--fault", "low_voltage:9", "--fault", "overload:3",
                      "--fault", "overheating:16")
    assert main(["servos", "--port", bus.port]) == 1
    out = capsys.readouterr().out
    assert re.search(r"^ 7  right_back_coxa .* no answer \(timeout\)$", out, re.M)
    assert re.search(r"^ 9  right_back_femur .* 5\.5 .* input_voltage$", out, re.M)
    assert re.search(r"^ 3  right_front_femur .* overload$", out, re.M)
    assert re.search(r"^16  left_middle_femur .* 12\.0      80  overheating$", out, re.M)
    assert ("faulty or missing: 3 (right_front_femur): overload; 7 (right_back_coxa): missing; "
            "9 (right_back_femur): input_voltage; 12 (left_back_tibia): missing; "
            "16 (left_middle_femur): overheating") in out


def test_wrong_baud_hears_nothing(virtual_bus, capsys):
    bus = virtual_bus()
    assert main(["servos", "--port", bus.port, "--baud", "57600"]) == 1
    out = capsys.readouterr().out
    assert "0/18 servos answered on" in out and "no servo answered: check the servo power" in out
    assert bus.events("garbage")[0]["client_baud"] == 57600


def test_wrong_port_is_named(capsys):
    assert main(["servos", "--port", "/dev/ttyUSB97"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("joistbt servos: error: port /dev/ttyUSB97 does not exist")
    assert "Traceback" not in err


def test_a_port_that_is_no_serial_port_is_named(capsys):
    assert main(["pose", "stand", "--port", "/dev/null"]) == 2
    assert "port /dev/null cannot be opened" in capsys.readouterr().err


def test_the_virtual_bus_command_serves_the_servos_command(tmp_path, capsys):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt", "virtual-bus", "--missing", "3",
                             "--link", str(tmp_path / "ttyDXL")], stdout=subprocess.PIPE,
                            text=True, env=env)
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("/dev/pts/")
        assert main(["servos", "--port", str(tmp_path / "ttyDXL")]) == 1
        assert "faulty or missing: 3 (right_front_femur): missing" in capsys.readouterr().out
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=5) == 0
    assert not (tmp_path / "ttyDXL").exists()


def test_busy_port_is_named(virtual_bus, capsys):
    bus = virtual_bus()
    holder = DynamixelBus(bus.port)
    holder.open()
    try:
        assert main(["pose", "stand", "--port", bus.port]) == 2
    finally:
        holder.close()
    assert f"port {bus.port} is busy" in capsys.readouterr().err


def test_corrupt_status_packet_is_retried(virtual_bus, capsys):
    bus = virtual_bus("--fault", "corrupt:5")
    assert main(["servos", "--port", bus.port]) == 0
    retried = re.search(r"; (\d+) retried transaction\(s\)", capsys.readouterr().out)
    assert retried and int(retried[1]) >= 1  # more only if the loaded machine drops one
    events = [e for e in bus.events() if e.get("id") == 5 and e["ev"] in ("rx", "tx")]
    bad = next(i for i, e in enumerate(events) if e["ev"] == "tx" and e["corrupt"])
    # the instruction that drew the corrupt answer is sent again, byte for byte
    assert events[bad + 1]["ev"] == "rx"
    assert events[bad + 1]["params"] == events[bad - 1]["params"]
    assert events[bad + 1]["inst"] == events[bad - 1]["inst"] == ct.INST_PING
    assert events[bad + 2] == {**events[bad + 2], "ev": "tx", "corrupt": False}


def test_late_replies_are_not_taken_for_the_next_instruction(virtual_bus, capsys):
    # each late status packet comes after the SDK gave up on it, while its retry waits
    bus = virtual_bus("--fault", "late:3")
    assert main(["servos", "--port", bus.port]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines()[1:19]]
    assert [int(r[0]) for r in rows] == list(range(1, 19))
    assert all(r[2] == "AX-18A" and r[6] == "-" for r in rows)
    assert len([e for e in bus.events("tx") if e["late"]]) == 1


def test_stand_then_sit(virtual_bus, capsys):
    bus = virtual_bus()
    assert main(["pose", "stand", "--backend", "dynamixel", "--port", bus.port, *FAST]) == 0
    assert "stand: reached" in capsys.readouterr().out
    want = expected_counts(stand_pose(ROBOT))
    got = final_positions(bus)
    assert all(abs(got[i] - want[i]) <= 2 for i in want), (got, want)
    # start-up: ping all 18, bulk read probed (AX firmware is silent), return delay 0,
    # torque ramped on from Torque Limit 0 with goals at the present positions
    rx = bus.events("rx")
    assert sorted({e["id"] for e in rx if e["inst"] == ct.INST_PING}) == list(range(1, 19))
    assert [e["inst"] for e in bus.events("silent")] == [ct.INST_BULK_READ]
    delay_writes = {e["id"] for e in rx if e["inst"] == ct.INST_WRITE and e["params"] == [5, 0]}
    assert delay_writes == set(range(1, 19))
    syncs = [e["params"][:2] for e in rx if e["inst"] == SYNC]
    assert syncs[:4] == [[34, 2], [30, 4], [24, 1], [34, 2]]
    first_limit = next(e for e in rx if e["inst"] == SYNC)["params"]
    assert sorted(first_limit[2::3]) == list(range(1, 19))
    assert first_limit[3::3] == first_limit[4::3] == [0] * 18  # Torque Limit 0 before torque on
    writes = goal_writes(bus)
    assert len(writes) > 20 and all(len(w) == 18 for _, w in writes)
    assert all(speed > 0 for _, w in writes for _, speed in w.values())  # 0 = "no limit"

    assert main(["pose", "sit", "--backend", "dynamixel", "--port", bus.port, *FAST]) == 0
    want = expected_counts(sit_pose(ROBOT))
    got = final_positions(bus)
    assert all(abs(got[i] - want[i]) <= 2 for i in want), (got, want)
    last = [e for e in bus.events("rx") if e["inst"] == SYNC][-1]["params"]
    assert last[:2] == [24, 1] and last[3::2] == [0] * 18  # torque off on all after sitting
    # Return Delay Time is EEPROM: written once, not again by the second start-up
    delay_writes = [e for e in bus.events("rx")
                    if e["inst"] == ct.INST_WRITE and e["params"] == [5, 0]]
    assert len(delay_writes) == 18


def test_missing_servo_is_refused_by_name(virtual_bus, capsys):
    bus = virtual_bus("--missing", "7,12")
    assert main(["pose", "stand", "--port", bus.port]) == 1
    err = capsys.readouterr().err
    assert "servo 7 (right_back_coxa): missing" in err
    assert "servo 12 (left_back_tibia): missing" in err
    assert "Traceback" not in err
    assert not [e for e in bus.events("rx") if e["inst"] in (ct.INST_WRITE, SYNC)]  # untouched


def test_a_servo_of_another_model_is_refused(virtual_bus, capsys):
    bus = virtual_bus("--model", "3:12")
    assert main(["pose", "stand", "--port", bus.port]) == 1
    assert ("servo 3 (right_front_femur): wrong_model (model number 12, expected 18 (AX-18A))"
            in capsys.readouterr().err)
    assert main(["servos", "--port", bus.port]) == 1
    assert re.search(r"^ 3  right_front_femur\s+model 12 .* wrong model \(expected 18\)$",
                     capsys.readouterr().out, re.M)


def test_overload_mid_move_stops_everything(virtual_bus, capsys):
    bus = virtual_bus("--fault", "overload:7@1.0")
    assert main(["pose", "stand", "--port", bus.port, *FAST]) == 1
    err = capsys.readouterr().err
    assert "joistbt pose: error: servo 7 (right_back_coxa): overload" in err
    final_positions(bus)
    first = next(e for e in bus.events("tx") if e["error"] & ct.ERROR_OVERLOAD)
    assert first["id"] == 7
    still = [e for e in bus.events("still") if e["t"] >= first["t"]]
    assert still and still[0]["at"] - first["t"] <= 0.100
    assert not [e for e in bus.events("motion") if e["t"] > still[0]["t"]]
    # it was a move under way, and servo 7 got torque off
    assert [e for e in bus.events("motion") if e["t"] < first["t"]]
    assert any(e["inst"] == ct.INST_WRITE and e["id"] == 7 and e["params"] == [24, 0]
               for e in bus.events("rx"))


def test_watchdog_stops_motion_when_ticks_stop(virtual_bus, capsys):
    bus = virtual_bus()
    assert main(["pose", "stand", "--port", bus.port, "--drill-hang", "0.5", *FAST]) == 1
    err = capsys.readouterr().err
    assert "robot: watchdog (no control tick for" in err
    final_positions(bus)
    rx = bus.events("rx")
    motion = bus.events("motion")
    still = [e for e in bus.events("still") if e["t"] > motion[0]["t"]]
    hold_t = still[0]["at"]
    # the last tick before the hang: the last packet the control loop sent before the hold
    last_tick = max(e["t"] for e in rx if e["t"] < hold_t - 0.1)
    assert 0.3 < hold_t - last_tick <= 0.5
    assert not [e for e in motion if e["t"] > still[0]["t"]]
    # stopped short of the far goal it was sent
    goal = goal_writes(bus)[1][1]
    got = final_positions(bus)
    assert max(abs(got[i] - goal[i][0]) for i in goal) > 20


def test_ctrl_c_stops_sits_and_turns_torque_off(virtual_bus):
    bus = virtual_bus()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt", "pose", "stand", "--port",
                             bus.port, *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    assert proc.stdout is not None
    assert proc.stdout.readline().startswith("stand:")
    time.sleep(0.8)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "sitting down slowly, then torque off" in err and "Traceback" not in err
    want = expected_counts(sit_pose(ROBOT))
    got = final_positions(bus)
    assert got == want, (got, want)  # exactly the sitting pose, wherever the stand was stopped
    last = [e for e in bus.events("rx") if e["inst"] == SYNC][-1]["params"]
    assert last[:2] == [24, 1] and last[3::2] == [0] * 18


def test_calibrate_prints_offsets_that_zero_the_present_pose(virtual_bus, capsys):
    bus = virtual_bus("--seed", "9")
    assert main(["calibrate", "--port", bus.port]) == 0
    out = capsys.readouterr().out
    block = out[out.index("servos:"):].splitlines()[1:]
    assert len(block) == 18
    rows = {int(r.split()[0]): int(r.split()[2]) for r in out.splitlines()[1:19]}
    for line in block:
        m = re.match(r"\s+(\w+):\s+\{id: (\d+), direction: (-?1), offset_deg: (-?[\d.]+)\}", line)
        assert m, line
        name, sid, direction, offset = m[1], int(m[2]), int(m[3]), float(m[4])
        ch = ROBOT.servos[name]
        assert (ch.id, ch.direction) == (sid, direction)
        zeroed = type(ch)(name, sid, direction, math.radians(offset))
        assert zeroed.to_counts(0.0, ROBOT.servo) == rows[sid]  # this pose is joint zero


def test_camera_requested_but_absent_stops_before_the_bus(virtual_bus, capsys):
    bus = virtual_bus()
    assert main(["servos", "--port", bus.port]) == 0  # the bus itself is fine
    capsys.readouterr()
    from joistbt_dynamixel import DynamixelBackend

    from joistbt.errors import JoistbtError

    before = len(bus.events("rx"))
    backend = DynamixelBackend(port=bus.port, camera="realsense")
    try:
        backend.open()
        raise AssertionError("open() went on without a camera")
    except JoistbtError as exc:
        assert "RealSense" in str(exc) or "realsense" in str(exc)
    assert len(bus.events("rx")) == before  # nothing was sent to the servos


def test_a_servo_going_silent_mid_move_is_a_timeout_fault(virtual_bus, capsys):
    bus = virtual_bus("--fault", "silent:12@1.2")
    assert main(["pose", "stand", "--port", bus.port, *FAST]) == 1
    err = capsys.readouterr().err
    assert ("servo 12 (left_back_tibia): timeout (no valid status packet after 3 tries)"
            in err)
    reads_12 = [e for e in bus.events("rx") if e["id"] == 12 and e["inst"] == ct.INST_READ]
    assert reads_12[-3]["params"] == reads_12[-2]["params"] == reads_12[-1]["params"]
    bus.settled()
    last_read = reads_12[-1]["t"]
    assert [e for e in bus.events("motion") if e["t"] < reads_12[-3]["t"]]  # mid-move
    assert not [e for e in bus.events("motion") if e["t"] > last_read]


def test_a_second_ctrl_c_skips_the_sitting_and_turns_torque_off(virtual_bus):
    bus = virtual_bus()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt", "pose", "stand", "--port",
                             bus.port, *FAST], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env)
    assert proc.stdout is not None and proc.stderr is not None
    assert proc.stdout.readline().startswith("stand:")
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    assert proc.stderr.readline().startswith("SIGINT: stopping safely")
    assert "sitting down slowly" in proc.stderr.readline()
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "Traceback" not in err
    syncs = [e for e in bus.events("rx") if e["inst"] == SYNC]
    assert syncs[-1]["params"][:2] == [24, 1] and syncs[-1]["params"][3::2] == [0] * 18
    want = expected_counts(sit_pose(ROBOT))
    got = final_positions(bus)
    assert max(abs(got[i] - want[i]) for i in want) > 20  # it did not finish sitting

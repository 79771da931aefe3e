"""Devices that go away: a serial bus closed mid-move (the adapter pulled out) is a bus
fault naming the port and the servos last heard, exit 1, result written; a camera that
disappears is a camera_lost fault that stops the robot."""

from __future__ import annotations

from pathlib import Path

from joistbt_dynamixel import DynamixelBackend
from joistbt_dynamixel.bus import heard_summary, id_ranges
from joistbt_dynamixel.realsense import RealSenseCamera
from run_files import WALK_MISSION, strict_json

from joistbt.cli import main


def _run_argv(bus, tmp_path: Path) -> list[str]:
    (tmp_path / "walk.yaml").write_text(WALK_MISSION)
    return ["run", str(tmp_path / "walk.yaml"), "--backend", "dynamixel", "--port", bus.port,
            "--speed-scale", "4", "--result", str(tmp_path / "r.json"), "--time-limit", "30"]


def test_a_bus_closed_mid_move_is_a_bus_fault_naming_port_and_servos(virtual_bus, tmp_path,
                                                                     capsys):
    bus = virtual_bus("--close-after", "1.0")  # the adapter pulled out 1 s into the stand-up
    assert main(["pose", "stand", "--port", bus.port, "--speed-scale", "4"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert err[0].startswith(f"joistbt pose: error: robot: bus_fault (port {bus.port} failed "
                             "while "), err
    assert "servos last heard: 1-18, " in err[0] and err[0].endswith(" s before)")
    unplugged = bus.events("unplugged")[0]["t"]
    assert [e for e in bus.events("motion") if e["t"] < unplugged]  # it was mid-move


def test_a_bus_lost_during_a_run_ends_it_with_a_result(virtual_bus, tmp_path, capsys):
    bus = virtual_bus("--close-after", "0.5")
    assert main(_run_argv(bus, tmp_path)) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"joistbt run: error: bus fault: port {bus.port} failed while" in err
    result = strict_json((tmp_path / "r.json").read_text())
    assert result["status"] == "FAILURE"
    assert result["reason"].startswith(f"error before the mission ran: bus fault: port "
                                       f"{bus.port} failed while ")


def test_who_was_heard_last_reads_as_ranges():
    assert id_ranges([3, 1, 2, 7, 9, 8, 18]) == "1-3, 7-9, 18"
    assert heard_summary({1: 9.98, 2: 9.97, 7: 8.0}, 10.0) == (
        "servos last heard: 1-2, 0.02-0.03 s before; 7 2.00 s before")
    assert heard_summary({}, 1.0) == "no servo had answered yet"


class GoneCamera:
    """A camera source that streams, then reports itself unplugged, or then fails to read."""

    def __init__(self, how: str) -> None:
        self.how = how
        self.gone = False
        self.stopped = 0

    def start(self, clock):
        self.clock = clock

    def stop(self):
        self.stopped += 1

    def latest(self):
        if self.gone and self.how == "raises":
            raise RuntimeError("Frame didn't arrive within 5000")
        return None

    def imu_samples(self):
        return []

    def failure(self):
        return "L515 (serial f0000001) disconnected" if self.gone and self.how == "says" else None


def test_a_camera_that_goes_away_is_a_fault_that_stops_the_robot(virtual_bus):
    bus = virtual_bus()
    for how, detail in (("says", "L515 (serial f0000001) disconnected"),
                        ("raises", "reading a depth frame: RuntimeError: Frame didn't arrive "
                                   "within 5000")):
        camera = GoneCamera(how)
        with DynamixelBackend(port=bus.port, camera=camera,
                              torque_ramp_s=0.1) as backend:
            backend.advance(0.04)
            assert backend.faults() == []
            camera.gone = True
            backend.depth_frame()
            backend.advance(0.04)
            faults = [str(f) for f in backend.faults()]
            assert faults == [f"robot: camera_lost ({detail})"], faults
            assert backend.halted_at is not None  # every servo held
            assert backend.depth_frame() is None and backend.imu_samples() == []
        assert camera.stopped == 1


class _Device:
    def __init__(self, serial: str) -> None:
        self.serial = serial

    def get_info(self, what):
        return "Intel RealSense L515" if what == "name" else self.serial


class _Removal:
    def __init__(self, *removed: _Device) -> None:
        self.removed = removed

    def was_removed(self, device) -> bool:
        return device in self.removed


def test_realsense_unplugged_says_which_camera():
    class Info:
        name, serial_number = "name", "serial"

    camera = RealSenseCamera(clock=lambda: 0.0)
    camera._rs = type("rs", (), {"camera_info": Info})
    camera._device = _Device("f0000001")
    camera.on_devices_changed(_Removal(_Device("other")))  # another device: not ours
    assert camera.failure() is None
    camera.on_devices_changed(_Removal(camera._device))
    assert camera.failure() == "Intel RealSense L515 (serial f0000001) disconnected"

"""Hostile world files: every number of a world, one at a time, made NaN, infinite, huge, a
word, a list or a mapping; then hand-written layouts (overlaps, the robot's start inside an
obstacle), oversized lists and files that are no world file at all."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hostile_harness import MISSION, assert_refused, run_cli

# (message label, YAML line): one key a line, so each case knows the line it breaks.
BASE = [
    ("", "name: hostile"),
    ("", "robot:"),
    ("robot.x", "  x: 0.0"),
    ("robot.y", "  y: 0.0"),
    ("robot.yaw_deg", "  yaw_deg: 0.0"),
    ("", "joists:"),
    ("joists[0].x", "  - x: 1.02"),
    ("joists[0].y", "    y: 0.0"),
    ("joists[0].yaw_deg", "    yaw_deg: 0.0"),
    ("joists[0].height", "    height: 0.10"),
    ("joists[0].width", "    width: 0.04"),
    ("joists[0].length", "    length: 0.83"),
    ("", "clutter:"),
    ("", "  - shape: box"),
    ("clutter[0].x", "    x: 3.0"),
    ("clutter[0].y", "    y: 1.0"),
    ("clutter[0].yaw_deg", "    yaw_deg: 0.0"),
    ("clutter[0].size", "    size: [0.2, 0.2, 0.2]"),
    ("", "  - shape: cylinder"),
    ("clutter[1].x", "    x: 3.0"),
    ("clutter[1].y", "    y: -1.0"),
    ("clutter[1].radius", "    radius: 0.05"),
    ("clutter[1].height", "    height: 0.08"),
    ("", "goal:"),
    ("goal.x", "  x: 1.72"),
    ("", "camera:"),
    ("camera.forward", "  forward: 0.25"),
    ("camera.above_body", "  above_body: 0.20"),
    ("camera.pitch_deg", "  pitch_deg: 75"),
    ("camera.rate_hz", "  rate_hz: 3"),
    ("camera.hfov_deg", "  hfov_deg: 70"),
    ("camera.vfov_deg", "  vfov_deg: 55"),
    ("camera.drop_rate", "  drop_rate: 0.0"),
    ("camera.mount_pitch_error_deg", "  mount_pitch_error_deg: 0.0"),
    ("camera.mount_roll_error_deg", "  mount_roll_error_deg: 0.0"),
    ("", "noise:"),
    ("noise.depth_std_at_1m", "  depth_std_at_1m: 0.0025"),
    ("noise.dropout", "  dropout: 0.005"),
    ("noise.reflections", "  reflections: 0.2"),
    ("noise.bias", "  bias: 0.0"),
    ("noise.flying_pixels", "  flying_pixels: 0.3"),
    ("world.latency_s", "latency_s: 0.35"),
    ("", "imu:"),
    ("imu.rate_hz", "  rate_hz: 200"),
    ("imu.gyro_noise_density_dps", "  gyro_noise_density_dps: 0.014"),
    ("imu.gyro_bias_dps", "  gyro_bias_dps: 0.1"),
    ("imu.gyro_bias_walk_dps", "  gyro_bias_walk_dps: 0.001"),
    ("imu.accel_noise_density_ug", "  accel_noise_density_ug: 160"),
    ("imu.accel_bias_mg", "  accel_bias_mg: 20"),
    ("imu.accel_bias_walk_mg", "  accel_bias_walk_mg: 0.3"),
    ("imu.stall_after_s", "  stall_after_s: 100"),
    ("imu.nan_after_s", "  nan_after_s: 100"),
    ("", "joints:"),
    ("joints.stop_updating_after_s", "  stop_updating_after_s: 100"),
    ("", "friction:"),
    ("friction.floor", "  floor: 1.0"),
    ("friction.joist", "  joist: 1.0"),
    ("friction.foot", "  foot: 0.9"),
]
FIELDS = [(i, label) for i, (label, _) in enumerate(BASE) if label]
BAD = {".nan": "NaN", ".inf": "infinity", "-.inf": "minus infinity", "1.0e+300": "1e300",
       "-1.0e+300": "-1e300", "1" + "0" * 400: "a 401-digit integer", "far": "a word",
       "true": "a boolean", "[1, 2]": "a list", "{a: 1}": "a mapping"}
SIZE_BAD = {".inf": "infinity", ".nan": "NaN", "0": "zero", "-0.2": "negative",
            "1.0e+300": "1e300", "6.0": "above 5 m", "wide": "a word"}


def world_text(lines: list[str]) -> str:
    return "\n".join(lines) + "\n"


def test_the_base_world_is_valid(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text(world_text([text for _, text in BASE]))
    o = run_cli(["worlds", str(path)], tmp_path)
    assert o.code == 0 and o.out.startswith(f"{path}: ok"), o.err


# Each number gets three of the bad values, in turn, so every kind meets every section.
NUMBER_CASES = [(index, label, value) for n, (index, label) in enumerate(FIELDS)
                if not label.endswith(".size")
                for value in (list(BAD)[n % 10], list(BAD)[(n + 3) % 10], list(BAD)[(n + 7) % 10])]


@pytest.mark.parametrize(("index", "label", "value"), NUMBER_CASES,
                         ids=[f"{label}={BAD[value]}" for _, label, value in NUMBER_CASES])
def test_every_number_is_finite_and_in_range(tmp_path, index, label, value):
    lines = [text for _, text in BASE]
    key, _, _ = lines[index].partition(":")
    lines[index] = f"{key}: {value}"
    path = tmp_path / "w.yaml"
    path.write_text(world_text(lines))
    o = run_cli(["worlds", "w.yaml"], tmp_path)
    line = assert_refused(o, 2, label)
    assert line.startswith(f"w.yaml:{index + 1}:"), line


@pytest.mark.parametrize("value", list(SIZE_BAD), ids=list(SIZE_BAD.values()))
@pytest.mark.parametrize("slot", [0, 1, 2])
def test_clutter_size_entries(tmp_path, slot, value):
    index = next(i for i, (label, _) in enumerate(BASE) if label == "clutter[0].size")
    size = ["0.2", "0.2", "0.2"]
    size[slot] = value
    lines = [text for _, text in BASE]
    lines[index] = f"    size: [{', '.join(size)}]"
    (tmp_path / "w.yaml").write_text(world_text(lines))
    line = assert_refused(run_cli(["worlds", "w.yaml"], tmp_path), 2, "clutter[0].size",
                          "<= 5.0")
    assert line.startswith(f"w.yaml:{index + 1}:"), line


CLEAR = "or farther from it"
LAYOUTS = {
    "overlapping joists": (
        "joists:\n  - {x: 1.0, height: 0.1}\n  - {x: 1.03, height: 0.1, yaw_deg: 20}\n",
        "w.yaml:3:5: joists[1]: expected a footprint clear of joists[0] (line 2), found the two "
        f"overlapping by 0.151 m; move joists[1] to x 1.181, y 0.000 {CLEAR}"),
    "crossing joists": (
        "joists:\n  - {x: 1.0, height: 0.1}\n  - {x: 1.0, height: 0.1, yaw_deg: 90}\n",
        "w.yaml:3:5: joists[1]: expected a footprint clear of joists[0] (line 2), found the two "
        f"overlapping by 0.435 m; move joists[1] to x 1.000, y -0.435 {CLEAR}"),
    "a box on a joist": (
        "joists:\n  - {x: 1.0, height: 0.1}\n"
        "clutter:\n  - {shape: box, x: 1.05, y: 0.2, size: [0.1, 0.1, 0.1]}\n",
        "w.yaml:4:5: clutter[0]: expected a footprint clear of joists[0] (line 2), found the two "
        f"overlapping by 0.020 m; move clutter[0] to x 1.070, y 0.200 {CLEAR}"),
    "two cylinders in one another": (
        "joists: []\nclutter:\n  - {shape: cylinder, x: 2, radius: 0.1, height: 0.1}\n"
        "  - {shape: cylinder, x: 2.15, radius: 0.1, height: 0.3}\n",
        "w.yaml:4:5: clutter[1]: expected a footprint clear of clutter[0] (line 3), found the two "
        f"overlapping by 0.050 m; move clutter[1] to x 2.200, y 0.000 {CLEAR}"),
    "a joist through the torso": (
        "robot: {x: 2.0, y: 0.5}\njoists:\n  - {x: 2.0, y: 0.5, height: 0.14, width: 0.08}\n",
        "w.yaml:1:8: robot: expected a start pose whose standing robot (torso and feet, 0.271 m "
        "about its centre) is clear of every obstacle, found it overlapping joists[0] (line 3) "
        f"by 0.311 m; start the robot at x 2.311, y 0.500 {CLEAR}"),
    "a joist under a foot at the default start": (
        "joists:\n  - {x: 0.212, y: 0.152, height: 0.02, width: 0.04, length: 0.1}\n",
        "w.yaml:2:5: joists[0]: expected a footprint clear of the standing robot at the default "
        "start pose (x 0.000, y 0.000; torso and feet, 0.271 m about its centre), found the two "
        f"overlapping by 0.053 m; move joists[0] to x 0.260, y 0.177 {CLEAR}, or give the "
        "robot a start pose (robot: {x, y, yaw_deg})"),
    "a box the robot starts in, turned": (
        "robot: {x: 1.0, y: 1.0, yaw_deg: 90}\njoists: []\n"
        "clutter:\n  - {shape: box, x: 1.0, y: 1.12, size: [0.1, 0.1, 0.5]}\n",
        "w.yaml:1:8: robot: expected a start pose whose standing robot (torso and feet, 0.271 m "
        "about its centre) is clear of every obstacle, found it overlapping clutter[0] (line 4) "
        f"by 0.201 m; start the robot at x 1.000, y 0.799 {CLEAR}"),
}


@pytest.mark.parametrize("case", list(LAYOUTS))
def test_layouts_are_refused_naming_both_lines(tmp_path, case):
    text, expected = LAYOUTS[case]
    (tmp_path / "w.yaml").write_text(text)
    line = assert_refused(run_cli(["worlds", "w.yaml"], tmp_path), 2)
    assert line == expected


def test_a_layout_that_only_touches_is_accepted(tmp_path):
    # two joists face to face, a box against the second, the robot clear in front
    (tmp_path / "w.yaml").write_text(
        "joists:\n  - {x: 1.0, height: 0.1, width: 0.04}\n  - {x: 1.04, height: 0.1, width: 0.04}\n"
        "clutter:\n  - {shape: box, x: 1.11, size: [0.1, 0.1, 0.1]}\n")
    o = run_cli(["worlds", "w.yaml"], tmp_path)
    assert o.code == 0, o.err


def _clutter(n: int) -> str:
    rows = [f"  - {{shape: box, x: {3 + (i % 40) * 0.1:.1f}, y: {-5 + (i // 40) * 0.1:.1f}, "
            "size: [0.05, 0.05, 0.05]}" for i in range(n)]
    return "joists: []\nclutter:\n" + "\n".join(rows) + "\n"


def test_ten_thousand_clutter_objects_are_refused_as_clutter(tmp_path):
    (tmp_path / "w.yaml").write_text(_clutter(10_000))
    line = assert_refused(run_cli(["worlds", "w.yaml"], tmp_path), 2, "w.yaml:1:1",
                          "500 clutter objects")
    assert "include" not in line


def test_more_clutter_than_the_limit_is_refused_by_count(tmp_path):
    (tmp_path / "w.yaml").write_text(_clutter(501))
    assert_refused(run_cli(["worlds", "w.yaml"], tmp_path), 2, "w.yaml:3:3",
                   "clutter: expected at most 500 objects, found 501")


def test_more_joists_than_the_limit_are_refused_by_count(tmp_path):
    rows = "\n".join(f"  - {{x: {1 + 0.1 * i:.1f}, height: 0.1}}" for i in range(101))
    (tmp_path / "w.yaml").write_text(f"joists:\n{rows}\n")
    assert_refused(run_cli(["worlds", "w.yaml"], tmp_path), 2,
                   "joists: expected at most 100 objects, found 101")


def _special(tmp_path: Path, kind: str) -> str:
    if kind == "folder":
        (tmp_path / "d.yaml").mkdir()
        return "d.yaml"
    if kind == "fifo":
        os.mkfifo(tmp_path / "f.yaml")
        return "f.yaml"
    if kind == "missing":
        return "nope.yaml"
    if kind == "binary":
        (tmp_path / "b.yaml").write_bytes(b"\x00\x01\xff" * 100)
        return "b.yaml"
    if kind == "empty":
        (tmp_path / "e.yaml").write_text("")
        return "e.yaml"
    if kind == "a list":
        (tmp_path / "l.yaml").write_text("- 1\n- 2\n")
        return "l.yaml"
    return "/dev/zero.yaml" if kind == "device" else kind


@pytest.mark.parametrize("kind", ["folder", "fifo", "missing", "binary", "empty", "a list"])
def test_files_that_are_no_world_file(tmp_path, kind):
    name = _special(tmp_path, kind)
    made = set(os.listdir(tmp_path))
    o = run_cli(["worlds", name], tmp_path)
    o.created = sorted(set(o.created) - made)
    assert_refused(o, 2, name)


@pytest.mark.parametrize("case", ["overlapping joists", "a joist through the torso"])
def test_run_refuses_a_bad_world_before_the_backend_starts(tmp_path, case):
    (tmp_path / "walk.yaml").write_text(MISSION)
    (tmp_path / "w.yaml").write_text(LAYOUTS[case][0])
    o = run_cli(["run", "walk.yaml", "--world", "w.yaml", "--result", "r.json",
                 "--record", "rec"], tmp_path)
    o.created = [c for c in o.created if c != "walk.yaml" and c != "w.yaml"]
    line = assert_refused(o, 2)
    assert line == LAYOUTS[case][1]


@pytest.mark.parametrize("value", [".nan", "1.0e+300", "-.inf"])
def test_run_refuses_a_world_number_before_the_backend_starts(hostile, tmp_path, value):
    (tmp_path / "w.yaml").write_text(f"joists:\n  - {{x: {value}, height: 0.1}}\n")
    o = hostile("run", "walk.yaml", "--world", "w.yaml", "--result", "r.json")
    assert_refused(o, 2, "w.yaml:2:9: joists[0].x")


def _laughs() -> str:
    rows = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    rows += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 6)]
    return "\n".join(rows) + "\njoists: []\n"


# name -> (make w.yaml in the folder, what the one line says)
WORLD_FILES: dict[str, tuple[object, str]] = {
    "nesting 3000 deep": ("joists: " + "[" * 3000 + "]" * 3000 + "\n",
                          "w.yaml:1:209: expected at most 200 levels of nesting"),
    "block nesting 300 deep": ("joists:\n" + "".join("  " * i + "- \n" for i in range(300)),
                                 "levels of nesting"),
    "over 128 KiB": ("joists:\n" + "  - {x: 1.0, height: 0.1}  # " + "x" * 140_000 + "\n",
                     "w.yaml:1:1: expected a world file under 128 KiB"),
    "an alias bomb": (_laughs(), "values, found more (an alias bomb"),
    "a python tag": ("joists: !!python/object/apply:os.system [id]\n", "tags are not allowed"),
    "a duplicate key": ("joists: []\nrobot: {x: 1.0}\nrobot: {x: 2.0}\n",
                        "w.yaml:3:1: duplicate key 'robot'"),
    "an unknown key": ("joists: []\nbogus: 1\n", "w.yaml:2:1: world: unknown key 'bogus'"),
    "UTF-16": ("joists: []\n".encode("utf-16"), "binary data"),
    "a 5000-digit number": ("joists:\n  - {x: " + "9" * 5000 + ", height: 0.1}\n",
                            "w.yaml:2:9: expected a plain value, found an integer of 5000 "
                            "digits"),
    "a link to /dev/zero": ("/dev/zero", "world file 'w.yaml' is not a regular file"),
    "a link to /etc/passwd": ("/etc/passwd", "w.yaml:1:1: world: expected a mapping"),
}


@pytest.mark.parametrize("case", list(WORLD_FILES))
def test_world_files_that_attack_the_reader(tmp_path, case):
    content, says = WORLD_FILES[case]
    path = tmp_path / "w.yaml"
    if isinstance(content, str) and content.startswith("/"):
        path.symlink_to(content)
    elif isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(str(content))
    o = run_cli(["worlds", "w.yaml"], tmp_path)
    line = assert_refused(o, 2, says)
    assert "root:" not in line and "9" * 60 not in line  # nothing quoted at length

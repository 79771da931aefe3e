"""World files: the built-ins load as Table 2.5 says, bad files fail with file:line:col."""

from __future__ import annotations

import math

import pytest

from joistbt.errors import JoistbtError, SourceError
from joistbt.world import builtin_worlds, load_world, parse_world

TABLE_2_5 = {  # test: (distance to near face m, yaw deg, height m)
    1: (1.0, 0, 0.10), 2: (1.5, 0, 0.10), 3: (1.0, 0, 0.18), 4: (1.0, 45, 0.10),
    5: (1.0, 60, 0.10), 6: (1.0, 75, 0.10), 7: (2.7, 0, 0.18),
}


def test_builtins_are_table_2_5():
    papers = [n for n in builtin_worlds() if n.startswith("paper-test-")]
    assert papers == [f"paper-test-{n}" for n in range(1, 8)]
    for n, (distance, yaw_deg, height) in TABLE_2_5.items():
        w = load_world(f"paper-test-{n}")
        assert w.name == f"paper-test-{n}"
        (j,) = w.joists
        assert (j.height, j.width, j.length) == (height, 0.04, 0.83)
        assert math.degrees(j.yaw) == pytest.approx(yaw_deg)
        # the near face crosses the robot's heading line `distance` ahead of the start
        near = j.x - (j.width / 2) / math.cos(j.yaw)
        assert near == pytest.approx(distance, abs=1e-4)
        assert w.robot.x == 0.0 and w.robot.yaw == 0.0


def test_full_file_reads_every_section():
    w = parse_world("""
name: full
robot: {x: 0.5, y: -0.2, yaw_deg: 90}
joists:
  - {x: 1.0, y: 0.0, yaw_deg: 45, height: 0.10, width: 0.04, length: 0.83}
clutter:
  - {shape: box, x: 0.6, y: -0.6, yaw_deg: 30, size: [0.2, 0.1, 0.05]}
  - {shape: cylinder, x: 1.8, y: 0.55, radius: 0.05, height: 0.08}
goal: {x: 3.0}
camera: {pitch_deg: 60, resolution: [640, 480], rate_hz: 2, drop_rate: 0.3}
noise: {depth_std_at_1m: 0.005, dropout: 0.1, reflections: 0.5, bias: 0.01}
latency_s: 1.8
odometry: {rate_hz: 10, scale_error: 0.05, yaw_drift_deg_per_m: 2}
friction: {floor: 0.8, joist: 0.6, foot: 1.0}
""")
    assert w.robot.yaw == pytest.approx(math.pi / 2)
    assert w.clutter[0].size == (0.2, 0.1, 0.05) and w.clutter[1].radius == 0.05
    assert w.goal_x == 3.0 and w.latency_s == 1.8
    assert (w.camera.width, w.camera.height, w.camera.rate_hz) == (640, 480, 2.0)
    assert w.camera.pitch == pytest.approx(math.radians(60)) and w.camera.drop_rate == 0.3
    assert w.noise.reflections == 0.5 and w.odometry.scale_error == 0.05
    assert w.odometry.yaw_drift_per_m == pytest.approx(math.radians(2))
    assert w.friction.joist == 0.6


def _problems(text: str) -> list[str]:
    with pytest.raises(SourceError) as err:
        parse_world(text, "bad.yaml")
    return [str(p) for p in err.value.problems]


def test_unknown_key_is_located_with_a_suggestion():
    problems = _problems("joists:\n  - {x: 1.0, height: 0.1, widht: 0.04}\n")
    assert problems == ["bad.yaml:2:27: joists[0]: unknown key 'widht'; did you mean 'width'? "
                        "(expected one of: x, y, yaw_deg, height, width, length)"]


def test_every_problem_is_reported_at_once():
    problems = _problems("""name: w
camera: {pitch_degs: 70, resolution: [100, 100]}
joists:
  - {x: one, height: -0.1, yaw_deg: 120}
clutter:
  - {shape: sphere, x: 0}
nosie: {}
""")
    assert problems == [
        "bad.yaml:2:10: camera: unknown key 'pitch_degs'; did you mean 'pitch_deg'? "
        "(expected one of: forward, above_body, pitch_deg, resolution, rate_hz, hfov_deg, "
        "vfov_deg, enabled, drop_rate)",
        "bad.yaml:2:38: camera.resolution: expected one of [320, 240], [640, 480], [1024, 768],"
        " found [100, 100]",
        "bad.yaml:4:9: joists[0].x: expected a number, found the string 'one'",
        "bad.yaml:4:22: joists[0].height: expected a number > 0.0, found -0.1",
        "bad.yaml:4:37: joists[0].yaw_deg: expected an angle in (-90, 90], found 120",
        "bad.yaml:6:13: clutter[0].shape: expected box or cylinder, found the string 'sphere'",
        "bad.yaml:7:1: world: unknown key 'nosie'; did you mean 'noise'? (expected one of: name,"
        " description, robot, joists, clutter, goal, camera, noise, latency_s, odometry, friction)",
    ]


def test_missing_joists_and_wrong_shapes():
    assert _problems("name: w\n") == ["bad.yaml:1:1: world: missing key 'joists'"]
    assert _problems("joists: {x: 1}\n") == [
        "bad.yaml:1:9: joists: expected a list, found a mapping"]
    assert _problems("- 1\n") == ["bad.yaml:1:1: world: expected a mapping, found a list"]


def test_unknown_builtin_and_missing_file(tmp_path):
    with pytest.raises(JoistbtError, match="no built-in world 'paper-tset-1'; did you mean "
                                           "'paper-test-1'"):
        load_world("paper-tset-1")
    with pytest.raises(JoistbtError, match="no world file"):
        load_world(tmp_path / "nope.yaml")
    bad = tmp_path / "w.yaml"
    bad.write_text("joists: [ {x: 1, height: 0.1}\n")
    with pytest.raises(SourceError, match=r"w\.yaml:2:1: YAML syntax error"):
        load_world(bad)

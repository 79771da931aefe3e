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
camera: {pitch_deg: 60, resolution: [640, 480], rate_hz: 2, drop_rate: 0.3,
         mount_pitch_error_deg: 2, mount_roll_error_deg: -1}
noise: {depth_std_at_1m: 0.005, dropout: 0.1, reflections: 0.5, bias: 0.01, flying_pixels: 0.4}
latency_s: 1.8
imu: {enabled: true, rate_hz: 100, gyro_noise_density_dps: 0.02, gyro_bias_dps: 0.5,
      gyro_bias_walk_dps: 0.003, accel_noise_density_ug: 200, accel_bias_mg: 10,
      accel_bias_walk_mg: 0.5, stall_after_s: 12, nan_after_s: null}
joints: {stop_updating_after_s: 20}
friction: {floor: 0.8, joist: 0.6, foot: 1.0}
""")
    assert w.robot.yaw == pytest.approx(math.pi / 2)
    assert w.clutter[0].size == (0.2, 0.1, 0.05) and w.clutter[1].radius == 0.05
    assert w.goal_x == 3.0 and w.latency_s == 1.8
    assert (w.camera.width, w.camera.height, w.camera.rate_hz) == (640, 480, 2.0)
    assert w.camera.pitch == pytest.approx(math.radians(60)) and w.camera.drop_rate == 0.3
    assert w.camera.mount_pitch_error == pytest.approx(math.radians(2))
    assert w.camera.mount_roll_error == pytest.approx(math.radians(-1))
    assert w.noise.reflections == 0.5 and w.noise.flying_pixels == 0.4
    imu = w.imu
    assert imu.enabled and imu.rate_hz == 100.0
    assert imu.gyro_noise_density == pytest.approx(math.radians(0.02))
    assert imu.gyro_bias == pytest.approx(math.radians(0.5))
    assert imu.gyro_bias_walk == pytest.approx(math.radians(0.003))
    assert imu.accel_noise_density == pytest.approx(200e-6 * 9.80665)
    assert imu.accel_bias == pytest.approx(0.010 * 9.80665)
    assert imu.accel_bias_walk == pytest.approx(0.0005 * 9.80665)
    assert (imu.stall_after, imu.nan_after) == (12.0, None)
    assert w.joints.stop_updating_after == 20.0
    assert w.friction.joist == 0.6


def test_sensor_defaults_are_the_bmi085_datasheet_and_a_perfect_mount():
    w = parse_world("joists: []")
    assert (w.camera.mount_pitch_error, w.camera.mount_roll_error) == (0.0, 0.0)
    assert w.noise.flying_pixels == 0.0 and w.joints.stop_updating_after is None
    imu = w.imu
    assert imu.enabled and imu.rate_hz == 200.0
    assert math.degrees(imu.gyro_noise_density) == pytest.approx(0.014)
    assert imu.accel_noise_density == pytest.approx(160e-6 * 9.80665)
    assert math.degrees(imu.gyro_bias) == pytest.approx(0.1)
    assert imu.accel_bias == pytest.approx(0.020 * 9.80665)
    assert (imu.stall_after, imu.nan_after) == (None, None)
    for name in builtin_worlds():  # the built-ins give the datasheet's IMU
        assert load_world(name).imu == imu


def test_odometry_is_refused_with_what_replaced_it():
    assert _problems("name: w\njoists: []\nodometry: {rate_hz: 5, scale_error: 0.02}\n") == [
        "bad.yaml:3:1: 'odometry' is no longer a world setting: the robot estimates its own "
        "motion from its sensors (joistbt.estimation); set sensor imperfections under 'imu:', "
        "'joints:', 'camera:' (mount_pitch_error_deg) and 'noise:' instead"]


def test_sensor_settings_are_checked():
    assert _problems("""joists: []
imu: {rate_hz: 0, gyro_bias_dps: -1, accel_noise_density_ug: fast, stall_after_s: -2,
      gyro_drift: 1}
joints: {stop_updating_after: 3}
camera: {mount_pitch_error_deg: 45}
noise: {flying_pixels: 1.5}
""") == [
        "bad.yaml:2:16: imu.rate_hz: expected a number > 0.0, found 0",
        "bad.yaml:2:34: imu.gyro_bias_dps: expected a number >= 0.0, found -1",
        "bad.yaml:2:62: imu.accel_noise_density_ug: expected a number, found the string 'fast'",
        "bad.yaml:2:83: imu.stall_after_s: expected a number >= 0.0, found -2",
        "bad.yaml:3:7: imu: unknown key 'gyro_drift' (expected one of: enabled, rate_hz, "
        "gyro_noise_density_dps, gyro_bias_dps, gyro_bias_walk_dps, accel_noise_density_ug, "
        "accel_bias_mg, accel_bias_walk_mg, stall_after_s, nan_after_s)",
        "bad.yaml:4:10: joints: unknown key 'stop_updating_after'; did you mean "
        "'stop_updating_after_s'? (expected one of: stop_updating_after_s)",
        "bad.yaml:5:33: camera.mount_pitch_error_deg: expected a number <= 30.0, found 45",
        "bad.yaml:6:24: noise.flying_pixels: expected a number <= 1.0, found 1.5",
    ]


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
        "vfov_deg, enabled, drop_rate, mount_pitch_error_deg, mount_roll_error_deg)",
        "bad.yaml:2:38: camera.resolution: expected one of [320, 240], [640, 480], [1024, 768],"
        " found [100, 100]",
        "bad.yaml:4:9: joists[0].x: expected a number, found the string 'one'",
        "bad.yaml:4:22: joists[0].height: expected a number > 0.0, found -0.1",
        "bad.yaml:4:37: joists[0].yaw_deg: expected an angle in (-90, 90], found 120",
        "bad.yaml:6:13: clutter[0].shape: expected box or cylinder, found the string 'sphere'",
        "bad.yaml:7:1: world: unknown key 'nosie'; did you mean 'noise'? (expected one of: name,"
        " description, robot, joists, clutter, goal, camera, noise, latency_s, imu, joints, "
        "friction)",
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

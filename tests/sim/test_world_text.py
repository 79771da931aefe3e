"""A World written out as a world file reads back as the same World: every section, only
what differs from the defaults, numbers as the built-in files write them."""

from __future__ import annotations

import dataclasses
import math

from joistbt.world import World, parse_world
from joistbt.world_text import number, world_text

FULL = """\
name: full
description: "every section set: a test"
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
"""


def test_every_section_writes_back_as_itself():
    w = parse_world(FULL, "full.yaml")
    text = world_text(w, header=["A world with every section.", ""])
    assert text.splitlines()[:3] == ["# A world with every section.", "#", "name: full"]
    assert parse_world(text, "full.yaml") == w
    assert "camera: {resolution: [640, 480], pitch_deg: 60.0, rate_hz: 2.0, drop_rate: 0.3, " \
        "mount_pitch_error_deg: 2.0, mount_roll_error_deg: -1.0}" in text
    assert "imu: {rate_hz: 100.0, gyro_noise_density_dps: 0.02, gyro_bias_dps: 0.5, " \
        "gyro_bias_walk_dps: 0.003, accel_noise_density_ug: 200.0, accel_bias_mg: 10.0, " \
        "accel_bias_walk_mg: 0.5, stall_after_s: 12.0}" in text


def test_a_world_of_defaults_is_a_few_lines():
    assert world_text(World("bare", ())) == (
        "name: bare\nrobot: {x: 0.0, y: 0.0, yaw_deg: 0.0}\njoists: []\n")


def test_names_and_numbers_are_written_plainly_and_exactly():
    assert [number(v) for v in (1.02, 1.0, -0.0, 1e-5, 160.00000000000003, 12.3456789012)] \
        == ["1.02", "1.0", "0.0", "0.00001", "160.0", "12.3456789"]
    w = dataclasses.replace(World("a world: odd", ()), robot=dataclasses.replace(
        World("x", ()).robot, yaw=math.radians(-12.5)))
    text = world_text(w)
    assert text.startswith('name: "a world: odd"\nrobot: {x: 0.0, y: 0.0, yaw_deg: -12.5}')
    assert parse_world(text, "odd.yaml") == dataclasses.replace(w, source="odd.yaml")

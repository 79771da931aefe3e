"""The simulated camera IMU (BMI085): gravity and rotation from the physics, in the camera's
true optical frame, with the datasheet's noise, seeded; and its fault settings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest
from joistbt_pybullet import PyBulletBackend
from joistbt_pybullet.camera import mount_in_body
from joistbt_pybullet.imu import SimulatedImu

from joistbt.errors import JoistbtError
from joistbt.locomotion import MotionRunner, turn
from joistbt.world import ImuSettings

NOISELESS = ("imu: {gyro_noise_density_dps: 0, gyro_bias_dps: 0, gyro_bias_walk_dps: 0, "
             "accel_noise_density_ug: 0, accel_bias_mg: 0, accel_bias_walk_mg: 0}")
G = 9.81


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    c = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def _up_in_imu(b: PyBulletBackend) -> np.ndarray:
    """World "up" (specific force at rest, m/s^2) in the IMU's frame, from the true pose."""
    world_from_body = np.reshape(p.getMatrixFromQuaternion(b.true_pose()[1]), (3, 3))
    body_from_imu = mount_in_body(b.world.camera)[:3, :3]
    return (world_from_body @ body_from_imu).T @ np.array([0.0, 0.0, G])


def _mean_accel_at_rest(b: PyBulletBackend, seconds: float = 2.0) -> np.ndarray:
    b.imu_samples()
    b.advance(seconds)
    return np.mean([s.accel for s in b.imu_samples()], axis=0)


def test_at_rest_the_accelerometer_reads_gravity_up_in_the_optical_frame(quiet):
    # the camera pitched 75 deg from straight down: "up" is -y (image up) and -z (back)
    with PyBulletBackend(quiet(f"joists: []\n{NOISELESS}"), camera=False) as b:
        mean = _mean_accel_at_rest(b)
        nominal = G * np.array([0.0, -math.sin(math.radians(75)), -math.cos(math.radians(75))])
        assert _angle_deg(mean, nominal) < 0.3  # the body stands within 0.3 deg of level
        assert _angle_deg(mean, _up_in_imu(b)) < 0.05
        # the standing body bounces by about half a millimetre: 2 s average within 1 %
        assert np.linalg.norm(mean) == pytest.approx(G, rel=0.01)
    with PyBulletBackend(quiet("joists: []"), camera=False, seed=4) as b:  # datasheet noise
        s = b.world.imu
        mean = _mean_accel_at_rest(b)
        # off by at most the drawn zero-g offset (here under 3 std) and the bounce
        assert np.abs(mean - _up_in_imu(b)).max() < 3 * s.accel_bias + 0.1
        assert _angle_deg(mean, _up_in_imu(b)) < 4.0


def test_the_mount_error_turns_the_gravity_read_by_that_angle(quiet):
    means = {}
    for error in (0.0, 2.0):
        world = quiet(f"joists: []\ncamera: {{mount_pitch_error_deg: {error}}}\n{NOISELESS}")
        with PyBulletBackend(world, camera=False) as b:
            means[error] = _mean_accel_at_rest(b)
    # pitch turns about the optical x axis, square to gravity: the full 2 deg shows
    assert _angle_deg(means[0.0], means[2.0]) == pytest.approx(2.0, abs=0.02)
    # looking 2 deg nearer level (77 deg): less of "up" lies behind the view (-z)
    assert means[2.0][2] == pytest.approx(-G * math.cos(math.radians(77)), abs=0.02)


def test_the_imu_rides_in_the_frame_the_depth_is_rendered_in(quiet):
    # with pitch and roll errors, the rendered frame's true pose turns gravity read to "up"
    world = quiet("joists: []\ncamera: {rate_hz: 5, mount_pitch_error_deg: -3, "
                  f"mount_roll_error_deg: 4}}\n{NOISELESS}")
    with PyBulletBackend(world, settle_s=1.0) as b:
        b.imu_samples()
        b.advance(1.0)
        mean = np.mean([s.accel for s in b.imu_samples()], axis=0)
        pose = b.true_camera_pose(b.depth_frame().stamp)  # a frame captured just now
    up = pose[:3, :3] @ mean
    assert _angle_deg(up, np.array([0.0, 0.0, 1.0])) < 0.3  # the body's own tilt


def test_the_gyro_integrates_a_yaw_turn(quiet):
    with PyBulletBackend(quiet(f"joists: []\n{NOISELESS}"), camera=False) as b:
        body_from_imu = mount_in_body(b.world.camera)[:3, :3]
        start = b.ground_truth().pose.yaw
        b.imu_samples()
        runner = MotionRunner(b, b.robot, rate_hz=50)
        runner.submit(turn(b.robot, math.radians(30)))
        yaw = 0.0
        while runner.busy:
            runner.step()
            b.advance(0.02)
            for s in b.imu_samples():  # yaw rate: the gyro's body z component
                yaw += (body_from_imu @ s.gyro)[2] / b.world.imu.rate_hz
        b.advance(0.3)
        yaw += sum((body_from_imu @ s.gyro)[2] for s in b.imu_samples()) / b.world.imu.rate_hz
        true_turn = b.ground_truth().pose.yaw - start
        assert math.degrees(true_turn) == pytest.approx(30.0, abs=6.0)  # the feet slip
        assert math.degrees(yaw) == pytest.approx(math.degrees(true_turn), abs=0.2)


def _still_imu(settings: ImuSettings, seconds: float, seed: int = 0) -> np.ndarray:
    """(N, 6) gyro and accelerometer readings of an IMU at rest, level, axes = world."""
    imu = SimulatedImu(settings, 200, np.eye(4), seed)
    rest = ((0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    imu.start(*rest)
    out = []
    for k in range(1, round(seconds * 200) + 1):
        imu.record(k / 200, *rest)
        if k % 1000 == 0:  # the queue keeps 10 s
            out += imu.drain()
    out += imu.drain()
    return np.array([np.concatenate([s.gyro, s.accel]) for s in out])


def test_white_noise_is_density_times_root_rate():
    white = dataclasses.replace(ImuSettings(), gyro_bias=0.0, gyro_bias_walk=0.0,
                                accel_bias=0.0, accel_bias_walk=0.0)
    r = _still_imu(white, 50.0)
    assert len(r) == 10_000
    gyro_std = math.radians(0.014) * math.sqrt(200)  # 0.198 deg/s a sample
    accel_std = 160e-6 * 9.80665 * math.sqrt(200)  # 0.0222 m/s^2 a sample
    assert r[:, :3].std(axis=0) == pytest.approx([gyro_std] * 3, rel=0.03)
    assert r[:, 3:].std(axis=0) == pytest.approx([accel_std] * 3, rel=0.03)
    assert r[:, 3:].mean(axis=0) == pytest.approx([0.0, 0.0, 9.81], abs=0.001)
    assert np.abs(r[:, :3].mean(axis=0)).max() < 4 * gyro_std / math.sqrt(len(r))


def test_offsets_are_drawn_per_run_and_the_bias_walks():
    offsets = dataclasses.replace(ImuSettings(), gyro_noise_density=0.0, gyro_bias_walk=0.0,
                                  accel_noise_density=0.0, accel_bias_walk=0.0)
    first = np.array([_still_imu(offsets, 0.05, seed)[0] for seed in range(300)])
    assert np.ptp(_still_imu(offsets, 1.0, 3), axis=0).max() == 0.0  # fixed within a run
    gyro = first[:, :3].ravel()
    accel = (first[:, 3:] - [0.0, 0.0, 9.81]).ravel()
    assert gyro.std() == pytest.approx(math.radians(0.1), rel=0.1)
    assert accel.std() == pytest.approx(0.020 * 9.80665, rel=0.1)
    walk = dataclasses.replace(offsets, gyro_bias=0.0, accel_bias=0.0,
                               gyro_bias_walk=math.radians(0.01))
    ends = np.array([_still_imu(walk, 4.0, seed)[-1, :3] for seed in range(100)])
    # a random walk: std grows as walk x sqrt(t)
    assert ends.std() == pytest.approx(math.radians(0.01) * 2.0, rel=0.15)


def test_same_seed_same_samples_however_they_are_drained(quiet):
    world = quiet("joists: []")

    def samples(seed: int, every: float) -> np.ndarray:
        with PyBulletBackend(world, camera=False, seed=seed, settle_s=0.0) as b:
            out = []
            for _ in range(round(1.0 / every)):
                b.advance(every)
                out += b.imu_samples()
            return np.array([[s.stamp, *s.gyro, *s.accel] for s in out])

    a, b = samples(5, 0.02), samples(5, 0.5)
    assert a.shape == (200, 7) and np.array_equal(a, b)
    assert a[:, 0] == pytest.approx(np.arange(1, 201) / 200)
    assert not np.array_equal(a, samples(6, 0.02))


def test_rate_decimates_the_physics_and_must_divide_it(quiet):
    with PyBulletBackend(quiet("joists: []\nimu: {rate_hz: 100}"), camera=False,
                         settle_s=0.0) as b:
        b.advance(0.5)
        stamps = [s.stamp for s in b.imu_samples()]
        assert stamps == pytest.approx(np.arange(1, 51) / 100)
    with pytest.raises(JoistbtError, match=r"imu\.rate_hz 150 must divide the physics rate 200"):
        PyBulletBackend(quiet("joists: []\nimu: {rate_hz: 150}"), camera=False).open()


def test_no_imu_stall_and_nan_faults(quiet):
    with PyBulletBackend(quiet("joists: []\nimu: {enabled: false}"), camera=False) as b:
        b.advance(1.0)
        assert b.imu_samples() == [] and b.imu is None
    world = quiet("joists: []\nimu: {stall_after_s: 0.7, nan_after_s: 0.3}")
    with PyBulletBackend(world, camera=False, settle_s=0.0) as b:
        b.advance(0.5)
        first = b.imu_samples()
        b.advance(0.5)
        second = b.imu_samples()
        b.advance(0.5)
        assert b.imu_samples() == []  # stalled
    stamps = np.array([s.stamp for s in first + second])
    assert stamps[-1] == pytest.approx(0.7) and len(stamps) == 140
    bad = np.array([np.isnan(s.accel).all() and np.isnan(s.gyro).all() for s in first + second])
    assert np.array_equal(bad, stamps > 0.3 + 1e-9)

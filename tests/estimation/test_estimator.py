"""The state estimator on scripted sensors: attitude from gravity and gyro, heading from the
gyro with its bias learnt standing still, leg odometry from feet that stand, and the sensor
problems that stop the robot (no IMU, a stalled or NaN IMU, joints that stop updating)."""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from joistbt.backend import JointState, RobotPort
from joistbt.estimation import AttitudeFilter, EstimatorConfig, LegOdometry, StateEstimator
from joistbt.locomotion import load_robot, walk
from joistbt.locomotion.stance import stand_pose
from joistbt.perception.camera import CameraMount
from joistbt.sensors import GRAVITY, ImuSample

ROBOT = load_robot()
MOUNT = CameraMount()


def optical(v_footprint: np.ndarray) -> np.ndarray:
    """A footprint-frame vector in the nominal camera's optical frame."""
    return MOUNT.rotation().T @ np.asarray(v_footprint, dtype=float)


def rest_sample(t: float, yaw_rate: float = 0.0, bias: float = 0.0) -> ImuSample:
    return ImuSample(t, optical([0.0, 0.0, GRAVITY]), optical([0.0, 0.0, yaw_rate + bias]))


def test_attitude_at_rest_is_the_mount_pitch():
    f = AttitudeFilter()
    for k in range(200):
        f.update(rest_sample(k * 0.005))
    view = f.matrix()[:, 2]  # the optical axis in world
    pitch_from_down = math.degrees(math.acos(-view[2]))
    assert pitch_from_down == pytest.approx(75.0, abs=1e-6)


def test_gyro_bias_is_learnt_standing_still_and_a_turn_integrates_to_its_angle():
    f = AttitudeFilter()
    bias = math.radians(0.3)
    for k in range(400):  # 2 s still
        f.update(rest_sample(k * 0.005, bias=bias), still=True)
    assert f.bias[1] != 0.0
    h0 = f.heading()
    rate = math.radians(45.0)
    for k in range(400, 800):  # 2 s turning at 45 deg/s
        f.update(rest_sample(k * 0.005, yaw_rate=rate, bias=bias))
    turned = math.degrees(math.remainder(f.heading() - h0, 2 * math.pi))
    assert turned == pytest.approx(90.0, abs=0.2)


def test_a_short_still_spell_learns_the_whole_bias_and_then_averages_its_noise():
    # 0.7 s still (a mission's calibration less the settling): the running mean has all of
    # the bias, where a 1 s moving average from zero would hold half of it
    f = AttitudeFilter()
    bias = math.radians(0.1)
    f.update(rest_sample(0.0))  # initialises
    for k in range(1, 141):
        f.update(rest_sample(k * 0.005, bias=bias), still=True)
    up_in_optical = optical([0.0, 0.0, 1.0])
    assert float(np.dot(f.bias, up_in_optical)) == pytest.approx(bias, rel=1e-9)
    # past bias_tau_s of still samples, one reading moves the bias by dt / tau only
    for k in range(141, 141 + 2000):
        f.update(rest_sample(k * 0.005, bias=bias), still=True)
    before = float(np.dot(f.bias, up_in_optical))
    f.update(rest_sample(2141 * 0.005, bias=bias + 1.0), still=True)
    after = float(np.dot(f.bias, up_in_optical))
    assert after - before == pytest.approx(1.0 * 0.005 / f.config.bias_tau_s, rel=1e-6)


def test_an_uninitialised_filter_waits_for_a_low_passed_reading_near_one_g():
    f = AttitudeFilter()
    f.update(ImuSample(0.0, np.array([0.0, 0.1, 0.0]), np.zeros(3)))  # dropping: ~0 g
    assert not f.initialised
    # the low-pass's memory (accel_tau_s = 0.1 s, 0.005 s samples: 1 - 0.95^n > 0.95) fills
    # after 59 readings at rest
    for k in range(1, 59):
        f.update(rest_sample(k * 0.005))
    assert not f.initialised
    f.update(rest_sample(59 * 0.005))
    assert f.initialised
    view = f.matrix()[:, 2]
    assert math.degrees(math.acos(-view[2])) == pytest.approx(75.0, abs=1e-9)


def test_the_accelerometer_is_low_passed_before_it_corrects_the_tilt():
    # a standing body vibrating at 50 Hz, +-0.6 g forward and +-0.18 g up together: each
    # reading is tilted up to 30 deg, their mean is gravity; unfiltered, the gate keeps a
    # biased share of them and the view ends 12 deg off
    f = AttitudeFilter()
    for k in range(2000):
        wobble = 0.6 * GRAVITY * math.sin(2 * math.pi * 50.0 * k * 0.005 + 0.3)
        f.update(ImuSample(k * 0.005, optical([wobble, 0.0, GRAVITY + 0.3 * wobble]),
                           np.zeros(3)), still=True)
    view = f.matrix()[:, 2]
    assert math.degrees(math.acos(-view[2])) == pytest.approx(75.0, abs=0.05)


def test_leg_odometry_follows_a_walk_played_on_the_kinematics():
    legs = LegOdometry(ROBOT)
    motion = walk(ROBOT, 0.3)
    x = 0.0
    for t in np.arange(0.0, motion.duration + 0.04, 0.04):
        step = legs.update(motion.joints(min(t, motion.duration)))
        if step is not None:
            x += step.motion.x
    # without loads the three lowest feet stand; the commanded walk moves the body 0.3 m
    assert x == pytest.approx(0.3, abs=0.015)


@dataclass
class Script:
    """Sensors by hand: the standing robot's joints, and an IMU at rest."""

    t: float = 0.0
    imu_on: bool = True
    imu_nan_after: float = math.inf
    joints_frozen_after: float = math.inf
    pending: list = field(default_factory=list)

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        n = round(dt / 0.005)
        for _ in range(n):
            self.t += 0.005
            if self.imu_on:
                s = rest_sample(self.t)
                if self.t > self.imu_nan_after:
                    s = ImuSample(self.t, np.full(3, np.nan), s.gyro)
                self.pending.append(s)

    def imu_samples(self) -> list[ImuSample]:
        out, self.pending = self.pending, []
        return out

    def joint_state(self) -> JointState:
        q = stand_pose(ROBOT).copy()
        stamp = self.t
        if self.t < self.joints_frozen_after:
            q[1] += 0.01 * math.sin(self.t)  # a servo that moves: fresh counts
        else:
            stamp = self.joints_frozen_after
        return JointState(stamp, q, np.zeros(18), np.zeros(18))


def test_standing_on_a_flat_floor_learns_the_mount_error_of_the_imu():
    # the camera (and its IMU) pitched 2 deg and rolled 1 deg off the nominal mount; the
    # legs stand level with every femur loaded
    p, r = math.radians(2.0), math.radians(1.0)
    error = (np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
             @ np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]]))
    body_from_optical = error @ MOUNT.rotation()

    class Tilted(Script):
        def advance(self, dt: float) -> None:
            for _ in range(round(dt / 0.005)):
                self.t += 0.005
                self.pending.append(ImuSample(self.t, body_from_optical.T @ [0.0, 0.0, GRAVITY],
                                              np.zeros(3)))

        def joint_state(self) -> JointState:
            efforts = np.tile([0.0, 0.5, 0.2], 6)
            return JointState(self.t, stand_pose(ROBOT), np.zeros(18), efforts)

    script = Tilted()
    est = StateEstimator(ROBOT, MOUNT, EstimatorConfig())
    while script.t < 12.0:
        est.update(script, moving=False)
        script.advance(0.04)

    def angle(r: np.ndarray) -> float:
        return math.degrees(math.acos(min(1.0, (np.trace(r) - 1) / 2)))

    assert angle(est._imu_level_from_body()) == pytest.approx(math.hypot(2.0, 1.0), abs=0.05)
    assert angle(est.body_tilt()) < 0.05


def run(script: Script, seconds: float, moving: bool = True) -> StateEstimator:
    est = StateEstimator(ROBOT, MOUNT, EstimatorConfig())
    while script.t < seconds:
        est.update(script, moving=moving)
        if est.problems():
            break
        script.advance(0.04)
    return est


def test_healthy_sensors_raise_no_problem():
    assert run(Script(), 3.0).problems() == []


@pytest.mark.parametrize("script, expected", [
    (Script(imu_on=False), "imu: no samples since the estimator started (does the backend "
                           "deliver the camera's IMU?)"),
    (Script(imu_nan_after=1.0), "imu: sample at t=1.00 s is not finite"),
    (Script(joints_frozen_after=1.0), "joints: no new state for 1.0"),
])
def test_a_lost_or_broken_sensor_is_named(script, expected):
    problems = [str(p) for p in run(script, 4.0).problems()]
    assert len(problems) == 1 and problems[0].startswith(expected)


def test_an_imu_that_stalls_is_named_with_how_long():
    script = Script()
    est = StateEstimator(ROBOT, MOUNT)
    while script.t < 3.0:
        script.imu_on = script.t < 1.0
        est.update(script)
        script.advance(0.04)
    assert [p.sensor for p in est.problems()] == ["imu"]
    assert "stalled" in str(est.problems()[0])


def test_the_port_offers_the_robot_and_no_ground_truth():
    class Sim:
        name = "sim"

        def ground_truth(self):
            raise AssertionError("robot-side code reached the truth")

    port = RobotPort(Sim())  # type: ignore[arg-type]
    assert not hasattr(port, "ground_truth") and not hasattr(port, "backend")
    assert {n for n in dir(port) if not n.startswith("_")} == {
        "name", "now", "command", "joint_state", "depth_frame", "imu_samples", "faults", "hold"}


ROBOT_SIDE = ("perception", "estimation", "behaviours", "locomotion")


def test_robot_side_code_never_names_ground_truth():
    root = Path(__file__).resolve().parents[2] / "joistbt"
    offenders = []
    for package in ROBOT_SIDE:
        for path in sorted((root / package).rglob("*.py")):
            tree = ast.parse(path.read_text())
            for node in ast.walk(tree):
                name = (node.attr if isinstance(node, ast.Attribute)
                        else node.id if isinstance(node, ast.Name)
                        else node.name if isinstance(node, ast.alias) else None)
                if name in ("ground_truth", "ground_truth_of", "GroundTruth", "TruthSource",
                            "true_pose", "feet_positions"):
                    offenders.append(f"{path.relative_to(root)}:{node.lineno}: {name}")
    assert offenders == []

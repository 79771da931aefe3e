"""The servo model: 0.29 deg counts, Moving Speed limits, 1.8 N m torque, overload after a hold."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from joistbt_pybullet.servo import SimServos
from joistbt_pybullet.urdf import robot_urdf
from pybullet_utils import bullet_client

from joistbt.locomotion.geometry import JOINT_NAMES, load_robot
from joistbt.servo import OverloadMonitor, OverloadRule, ServoModel

ROBOT = load_robot()


def test_goal_quantised_to_counts_and_back():
    m = ServoModel(ROBOT)
    step = math.radians(300) / 1023
    q = np.full(18, 0.3)
    counts = m.to_counts(q)
    # left femurs and tibias run the other way (direction -1 in the servo map)
    left_femur = JOINT_NAMES.index("left_front_femur")
    assert counts[0] == 512 + round(0.3 / step) and counts[left_femur] == 512 - round(0.3 / step)
    assert np.max(np.abs(m.quantise(q) - q)) <= step / 2 + 1e-12
    assert m.quantise(np.full(18, 10.0))[0] == pytest.approx(511 * step)  # clamped to 1023


def test_speed_limits_in_moving_speed_units():
    m = ServoModel(ROBOT)
    unit = 0.111 * 2 * math.pi / 60
    assert m.speed_limit(np.full(18, 1.0))[0] == pytest.approx(round(1.0 / unit) * unit)
    assert m.speed_limit(np.full(18, 50.0))[0] == pytest.approx(97 * 2 * math.pi / 60)
    assert m.speed_limit(np.full(18, 1e-6))[0] == pytest.approx(unit)  # never 0 = "no limit"
    assert m.speed_limit(None)[0] == pytest.approx(97 * 2 * math.pi / 60)
    assert m.torque_limit(np.zeros(18))[0] == 1.8
    assert m.torque_limit(np.full(18, m.max_speed / 2))[0] == pytest.approx(0.9)


def test_overload_needs_the_torque_held_long_enough():
    m = ServoModel(ROBOT)
    mon = OverloadMonitor(m, OverloadRule(fraction=0.9, hold_s=0.5))
    tau = np.zeros(18)
    tau[4] = 1.7
    assert mon.update(0.0, tau) == []
    assert mon.update(0.49, tau) == []
    assert mon.update(0.5, tau) == [4]
    assert mon.update(0.6, tau) == []  # reported once
    tau[7] = -1.7
    assert mon.update(0.7, tau) == []
    tau[7] = 0.0
    assert mon.update(1.0, tau) == []  # the hold broke
    tau[7] = -1.7
    assert mon.update(1.1, tau) == [] and mon.update(1.6, tau) == [7]


class Rig:
    """The robot bolted in the air (a test stand), its servos driven by SimServos."""

    def __init__(self, obstacle_under: str | None = None) -> None:
        self.c = bullet_client.BulletClient(p.DIRECT)
        self.c.setGravity(0, 0, -9.81)
        self.c.setTimeStep(1 / 240)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "r.urdf"
            path.write_text(robot_urdf(ROBOT))
            self.body = self.c.loadURDF(str(path), [0, 0, 0.5], useFixedBase=True)
        names = {self.c.getJointInfo(self.body, i)[1].decode(): i
                 for i in range(self.c.getNumJoints(self.body))}
        self.joints = [names[n] for n in JOINT_NAMES]
        for j in self.joints:
            self.c.setJointMotorControl2(self.body, j, p.VELOCITY_CONTROL, force=0)
        self.model = ServoModel(ROBOT)
        self.servos = SimServos(self.c, self.body, self.joints, self.model, np.zeros(18))
        if obstacle_under:  # a block just below the foot of that leg with the femur level
            leg = ROBOT.leg(obstacle_under)
            r = ROBOT.coxa + ROBOT.femur
            x, y = leg.x + r * math.cos(leg.yaw), leg.y + r * math.sin(leg.yaw)
            self.c.createMultiBody(0, self.c.createCollisionShape(
                p.GEOM_BOX, halfExtents=[0.03, 0.03, 0.02]), -1,
                [x, y, 0.5 - ROBOT.tibia - 0.02])

    def run(self, seconds: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        out = []
        pos, vel = self.servos.setpoint.copy(), np.zeros(18)
        for k in range(round(seconds * 240)):
            self.servos.step(1 / 240, vel, pos)
            self.c.stepSimulation()
            s = self.c.getJointStates(self.body, self.joints)
            pos, vel, tau = (np.array([x[i] for x in s]) for i in (0, 1, 3))
            out.append((pos, vel, tau))
            self.servos.watch((k + 1) / 240, tau)
        return out


def test_compliance_is_punch_then_the_slope_up_to_stall():
    m = ServoModel(ROBOT)
    count = math.radians(300) / 1023
    punch = 1.8 * 32 / 1023  # the factory Punch, 32 of 1023 torque units
    slope = 1.8 / (32 * count)  # full torque 32 counts (the factory slope) past the margin
    err = np.array([0.0, 0.5 * count, 1.0 * count, 17.0 * count, -17.0 * count, 40.0 * count])
    assert m.compliance_torque(err) == pytest.approx(
        [punch, punch, punch, punch + 16 * count * slope, punch + 16 * count * slope, 1.8])


def test_a_blocked_joint_pushes_as_hard_as_its_position_error_says():
    rig = Rig(obstacle_under="left_middle")
    i = JOINT_NAMES.index("left_middle_femur")
    trace = rig.run(0.5)
    contact = trace[-1][0][i]  # the foot rests on the block
    goal = trace[-1][0].copy()
    goal[i] = contact - 0.05  # 0.05 rad (10 counts) further down, into the block
    rig.servos.set_goal(goal, None)
    trace = rig.run(1.0)
    pos, _, tau = trace[-1]
    expected = rig.model.compliance_torque(rig.servos.setpoint - pos)[i]
    assert 0.3 < abs(tau[i]) == pytest.approx(expected, rel=0.05)  # a P-controller, not a lock
    assert abs(tau[i]) < 0.9  # far from the 1.8 N m stall a rigid lock would reach


def test_joint_moves_at_the_commanded_speed():
    rig = Rig()
    goal = np.zeros(18)
    i = JOINT_NAMES.index("right_middle_coxa")
    goal[i] = 1.0
    speeds = np.full(18, 1.0)
    rig.servos.set_goal(goal, speeds)
    trace = rig.run(1.5)
    vel = np.array([v[i] for _, v, _ in trace])
    pos = np.array([q[i] for q, _, _ in trace])
    limit = rig.model.speed_limit(speeds)[i]
    assert np.max(np.abs(vel)) <= limit * 1.05
    t_half = np.argmax(pos >= 0.5) / 240
    assert t_half == pytest.approx(0.5 / limit, abs=0.05)
    assert pos[-1] == pytest.approx(rig.model.quantise(goal)[i], abs=0.01)


def test_blocked_joint_is_torque_limited_and_overloads():
    rig = Rig(obstacle_under="left_middle")
    goal = np.zeros(18)
    i = JOINT_NAMES.index("left_middle_femur")
    goal[i] = -0.6  # press the foot down into the block
    rig.servos.set_goal(goal, None)
    trace = rig.run(1.2)
    tau = np.array([t[i] for _, _, t in trace])
    assert np.max(np.abs(tau)) <= 1.8 + 1e-6
    assert np.max(np.abs(tau)) >= 1.7  # it really pushed as hard as it can
    assert trace[-1][0][i] > -0.2  # and could not get there
    assert not rig.servos.torque_on[i] and rig.servos.torque_on.sum() == 17

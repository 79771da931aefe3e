"""Leg and whole-body kinematics: FK(IK(p)) == p over the workspace, limits refused by name."""

import math

import numpy as np
import pytest

from joistbt.locomotion import BodyPose, KinematicsError, body_fk, body_ik, leg_fk, leg_ik
from joistbt.locomotion.geometry import LEG_NAMES


def _joint_samples(robot, n, rng):
    lo = np.array([robot.limits[k][0] for k in ("coxa", "femur", "tibia")])
    hi = np.array([robot.limits[k][1] for k in ("coxa", "femur", "tibia")])
    return lo + (hi - lo) * rng.random((n, 3))


def test_fk_of_ik_is_identity_across_the_workspace(robot):
    rng = np.random.default_rng(3)
    q = _joint_samples(robot, 4000, rng)
    feet = leg_fk(robot, q)
    # keep targets the IK's knee-up branch can reach within limits (the workspace it serves)
    ok = []
    for p in feet:
        try:
            leg_ik(robot, p)
            ok.append(p)
        except KinematicsError:
            pass
    ok = np.array(ok)
    assert len(ok) > 1500
    back = leg_fk(robot, leg_ik(robot, ok))
    assert np.max(np.abs(back - ok)) < 1e-9


def test_ik_of_fk_recovers_knee_up_joints(robot):
    q = np.array([[0.3, -0.2, 0.1], [-0.5, 0.4, -0.6], [0.0, 0.0, 0.0], [1.2, -1.0, 1.5]])
    assert np.allclose(leg_ik(robot, leg_fk(robot, q)), q, atol=1e-9)


def test_known_pose_femur_horizontal_tibia_down(robot):
    p = leg_fk(robot, np.zeros(3))
    assert p == pytest.approx([robot.coxa + robot.femur, 0.0, -robot.tibia])


def test_out_of_reach_names_leg_and_joint(robot):
    with pytest.raises(KinematicsError) as err:
        leg_ik(robot, np.array([0.40, 0.0, -0.05]), "left_front")
    assert err.value.leg == "left_front" and err.value.joint == "tibia"
    assert "out of reach" in str(err.value) and "left_front" in str(err.value)


def test_coxa_limit_refused_not_clamped(robot):
    # 80 deg of coxa yaw is past the +/-75 deg limit
    a = math.radians(80.0)
    with pytest.raises(KinematicsError) as err:
        leg_ik(robot, np.array([0.15 * math.cos(a), 0.15 * math.sin(a), -0.12]), "right_back")
    assert err.value.joint == "coxa" and "limit [-75, 75]" in str(err.value)


def test_femur_limit_refused(robot):
    # a foot high above the coxa joint needs the femur near 180 deg, past +100
    with pytest.raises(KinematicsError) as err:
        leg_ik(robot, np.array([robot.coxa + 0.005, 0.0, 0.112]), "left_middle")
    assert err.value.leg == "left_middle" and err.value.joint == "femur"
    assert "past its limit [-100, 100] deg" in str(err.value)


def test_body_ik_round_trip_with_tilted_shifted_body(robot):
    from joistbt.locomotion import stand_pose
    from joistbt.locomotion.stance import stand_feet

    feet = stand_feet(robot)
    pose = BodyPose(height=0.13, roll=0.08, pitch=-0.1, yaw=0.15, shift_x=0.02, shift_y=-0.015)
    q = body_ik(robot, feet, pose)
    assert q.shape == (18,)
    assert np.allclose(body_fk(robot, q, pose), feet, atol=1e-9)
    level = body_ik(robot, feet, BodyPose(height=robot.stance.height))
    assert np.allclose(level, stand_pose(robot))


def test_body_ik_refuses_whole_command_when_one_leg_fails(robot):
    from joistbt.locomotion.stance import stand_feet

    feet = stand_feet(robot)
    feet[LEG_NAMES.index("right_middle")] += [0.0, -0.2, 0.0]
    with pytest.raises(KinematicsError) as err:
        body_ik(robot, feet, BodyPose(height=0.15))
    assert err.value.leg == "right_middle"

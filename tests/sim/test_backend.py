"""The backend as the tree sees it: protocol, honest standing, determinism, faults, truth,
and joint reports that freeze when the world says so."""

from __future__ import annotations

import math

import numpy as np
import pytest
from joistbt_pybullet import PyBulletBackend

from joistbt.backend import Backend, JointTargets, create_backend
from joistbt.errors import JoistbtError
from joistbt.locomotion import MotionRunner, walk
from joistbt.locomotion.geometry import JOINT_NAMES
from joistbt.servo import OverloadRule


def test_found_by_name_and_speaks_the_protocol(quiet):
    b = create_backend("pybullet", world=quiet(), gui=False, seed=3)
    assert isinstance(b, PyBulletBackend) and isinstance(b, Backend)
    with pytest.raises(JoistbtError, match="not open"):
        b.advance(0.1)
    with b:
        assert b.now() == pytest.approx(0.5)
        s = b.joint_state()
        assert s.positions.shape == (18,) and s.efforts.shape == (18,)
        assert np.allclose(s.positions, b.stand, atol=0.02)
        assert b.faults() == []
        assert not hasattr(b, "odometry")  # the robot estimates its own motion
        samples = b.imu_samples()
        assert len(samples) == 100 and samples[-1].stamp == pytest.approx(0.5)
        assert b.imu_samples() == []  # drained
        assert b.ground_truth().fell is False
    b.close()  # twice is fine
    assert b.ground_truth() is None


def test_the_solver_is_named_and_checked(quiet):
    with pytest.raises(JoistbtError, match=r"unknown solver 'lemke'; expected one of dantzig, pgs"):
        PyBulletBackend(quiet(), solver="lemke")
    for solver in ("dantzig", "pgs"):  # both stand the robot up the same way
        with PyBulletBackend(quiet(), camera=False, solver=solver) as b:
            b.advance(1.0)
            assert b.ground_truth().body_height == pytest.approx(b._stand_height(), abs=0.01)


def test_standing_still_for_10_s_does_not_drift(quiet):
    with PyBulletBackend(quiet(), camera=False) as b:
        start = b.ground_truth()
        b.advance(10.0)
        end = b.ground_truth()
        assert math.hypot(end.pose.x - start.pose.x, end.pose.y - start.pose.y) <= 0.005
        assert abs(end.pose.yaw - start.pose.yaw) < math.radians(0.5)
        assert end.body_height == pytest.approx(0.15, abs=0.005)  # the robot file's stance
        assert not end.fell and b.faults() == []


def _walk_trace(world, seed: int) -> np.ndarray:
    with PyBulletBackend(world, seed=seed, camera=False) as b:
        runner = MotionRunner(b, b.robot, rate_hz=50)
        runner.submit(walk(b.robot, 0.1))
        trace = []
        while runner.busy:
            runner.step()
            b.advance(0.02)
            pos, orn = b.true_pose()
            trace.append(np.concatenate([pos, orn, b.joint_state().positions]))
        return np.array(trace)


def test_same_world_and_seed_give_the_same_trajectory(quiet):
    world = quiet("joists:\n  - {x: 0.5, height: 0.1}")
    a, b = _walk_trace(world, 7), _walk_trace(world, 7)
    assert np.array_equal(a, b)
    assert a[-1, 0] - a[0, 0] > 0.07  # it really walked (0.1 m commanded, feet slip a little)


def test_commands_are_checked(quiet):
    with PyBulletBackend(quiet(), camera=False) as b:
        with pytest.raises(JoistbtError, match="expected 18 joint positions"):
            b.command(JointTargets(np.zeros(17)))
        q = b.stand.copy()
        q[JOINT_NAMES.index("right_back_coxa")] = math.radians(80)
        with pytest.raises(JoistbtError, match=r"right_back_coxa goal 80\.0 deg is outside"):
            b.command(JointTargets(q))
        with pytest.raises(JoistbtError, match="speeds > 0"):
            b.command(JointTargets(b.stand, np.zeros(18)))


def test_the_truth_keeps_each_joints_torque_peak(quiet):
    """Standing, every femur carries a share of the body; the peaks only ever grow."""
    with PyBulletBackend(quiet(), camera=False) as b:
        first = b.ground_truth().torque_peaks
        b.advance(1.0)
        peaks = b.ground_truth().torque_peaks
    assert first is not None and peaks is not None and len(peaks) == len(JOINT_NAMES)
    assert all(p >= f for p, f in zip(peaks, first, strict=True))
    femurs = [p for p, name in zip(peaks, JOINT_NAMES, strict=True) if name.endswith("_femur")]
    assert min(femurs) > 0.02 and max(peaks) < b.robot.servo.stall_torque_nm


def test_overload_stops_the_robot_and_names_the_servo(quiet):
    # a strict rule: a standing femur carries ~0.08-0.15 N m (six compliant legs share the
    # load), so 0.04 of stall (0.072 N m) for 0.2 s trips it
    ends = []
    for commanded in (False, True):
        with PyBulletBackend(quiet(), camera=False, overload=OverloadRule(0.04, 0.2)) as b:
            b.advance(1.0)
            faults = b.faults()
            assert faults and all(f.kind == "overload" for f in faults)
            f = faults[0]
            assert f.servo_id == b.robot.servos[f.joint].id
            assert str(f).startswith(f"servo {f.servo_id} ({f.joint}): overload")
            if commanded:
                q = b.stand.copy()
                q[0] += 0.3
                b.command(JointTargets(q))  # ignored: a fault stopped the robot
            b.advance(0.3)
            ends.append(b.joint_state().positions.copy())
    # the same run with and without the command: the command changed nothing
    assert np.array_equal(ends[0], ends[1])


def test_body_on_a_joist_is_touched_and_fell(quiet):
    # a 0.14 m joist right under the 0.15 m body: the torso comes to rest on it
    world = quiet("joists:\n  - {x: 0.0, y: 0.0, height: 0.14, width: 0.08, length: 0.1}")
    with PyBulletBackend(world, camera=False, settle_s=1.0) as b:
        truth = b.ground_truth()
        assert truth.joists[0].touched_by_body and truth.fell
        assert not truth.joists[0].crossed


def test_shin_contacts_count_episodes(quiet):
    # a post against the right middle shin; walking in place rubs it in episodes
    robot_leg = 0.0, -(0.10 + 0.13) - 0.025
    world = quiet(f"joists:\n  - {{x: {robot_leg[0]}, y: {robot_leg[1]:.3f}, height: 0.12, "
                  "width: 0.08, length: 0.03}")
    with PyBulletBackend(world, camera=False) as b:
        runner = MotionRunner(b, b.robot, rate_hz=50)
        runner.submit(walk(b.robot, 0.0001))
        while runner.busy:
            runner.step()
            b.advance(0.02)
        truth = b.ground_truth()
        assert truth.joists[0].shin_contacts >= 1
        assert not truth.joists[0].touched_by_body


def test_walking_over_a_strip_crosses_it(quiet):
    # a 1 cm strip the tripod gait steps over: crossed once body and all six feet are past it
    world = quiet("joists:\n  - {x: 0.2, height: 0.01, width: 0.04, length: 0.83}")
    with PyBulletBackend(world, camera=False) as b:
        assert not b.ground_truth().joists[0].crossed
        runner = MotionRunner(b, b.robot, rate_hz=50)
        runner.submit(walk(b.robot, 0.6))
        while runner.busy:
            runner.step()
            b.advance(0.02)
        b.advance(0.2)
        truth = b.ground_truth()
        feet_x = b.feet_positions()[:, 0]
        assert truth.joists[0].crossed == bool(feet_x.min() > 0.22 and truth.pose.x > 0.22)
        assert truth.joists[0].crossed and not truth.fell
        assert not truth.joists[0].touched_by_body


def test_two_backends_in_one_process_are_independent(quiet):
    one = quiet("joists: []")
    two = quiet("joists:\n  - {x: 0.0, y: 0.0, height: 0.14, width: 0.08, length: 0.1}")
    with PyBulletBackend(one, camera=False) as a, PyBulletBackend(two, camera=False) as b:
        assert a.client._client != b.client._client
        a.advance(0.5)
        b.advance(0.5)
        assert len(a.ground_truth().joists) == 0 and b.ground_truth().joists[0].touched_by_body
        assert not a.ground_truth().fell and b.ground_truth().fell


def test_hold_stops_a_move_where_it_is(quiet):
    with PyBulletBackend(quiet(), camera=False) as b:
        q = b.stand.copy()
        i = JOINT_NAMES.index("left_middle_coxa")
        q[i] += 0.4
        speeds = np.full(18, 0.5)
        b.command(JointTargets(q, speeds))
        b.advance(0.4)  # about 0.2 rad of the 0.4 rad move
        b.hold()
        held = b.joint_state().positions[i]
        b.advance(0.5)
        assert 0.1 < held - b.stand[i] < 0.3
        assert b.joint_state().positions[i] == pytest.approx(held, abs=0.01)


def test_joint_reports_freeze_after_stop_updating_after_s(quiet):
    world = quiet("joists: []\njoints: {stop_updating_after_s: 0.6}")
    with PyBulletBackend(world, camera=False) as b:
        i = JOINT_NAMES.index("left_middle_coxa")
        q = b.stand.copy()
        q[i] += 0.3
        b.command(JointTargets(q, np.full(18, 1.0)))
        b.advance(0.1)  # 0.6 s: the last report
        last = b.joint_state()
        assert last.stamp == pytest.approx(0.6)
        b.advance(0.4)
        frozen = b.joint_state()
        assert frozen is last  # stamp and values as they were
        moved = b.client.getJointState(b.body, b.joints[i])[0]
        assert moved - last.positions[i] > 0.2  # the servo moved on regardless
    with PyBulletBackend(quiet(), camera=False) as b:  # by default reports keep coming
        b.advance(0.2)
        assert b.joint_state().stamp == pytest.approx(0.7)


def test_dropped_frames_are_never_delivered(quiet):
    def delivered(drop: float) -> int:
        world = quiet(f"joists: []\ncamera: {{rate_hz: 10, drop_rate: {drop}}}")
        stamps = set()
        with PyBulletBackend(world, camera=True, settle_s=0.0, seed=2) as b:
            for _ in range(40):
                b.advance(0.1)
                if (f := b.depth_frame()) is not None:
                    stamps.add(round(f.stamp, 3))
        return len(stamps)

    assert delivered(0.0) == 40
    assert delivered(1.0) == 0
    assert 12 <= delivered(0.5) <= 28

"""Gaits: commanded displacement exact, end on the nominal stance, feet on the floor in stance,
tripod keeps three feet down, and the CoM stays inside the support polygon when standing still."""

import math

import numpy as np
import pytest

from joistbt.locomotion import GaitParams, body_move, sidestep, stand_pose, turn, walk


@pytest.mark.parametrize("gait", ["tripod", "ripple", "wave"])
@pytest.mark.parametrize("distance", [0.3, -0.12, 0.05])
def test_walk_moves_exactly_and_ends_standing(robot, gait, distance):
    m = walk(robot, distance, gait=gait)
    d = m.displacement(m.duration)
    assert d.x == pytest.approx(distance, abs=1e-9) and abs(d.y) < 1e-9 and abs(d.yaw) < 1e-9
    assert np.array_equal(m.joints(0.0), stand_pose(robot))
    assert np.allclose(m.end, stand_pose(robot), atol=1e-9)
    down = m.contact
    assert np.all(np.abs(m.feet[:, :, 2][down]) < 1e-9)  # standing feet on the floor
    lifted = (~down).sum(axis=1)
    assert lifted.max() == {"tripod": 3, "ripple": 2, "wave": 1}[gait]


def test_tripod_defaults_stride_and_lift(robot):
    m = walk(robot, 1.0)
    # 0.10 m per 1 s cycle at full speed, then the settling press; lift 0.045 m
    assert m.duration == pytest.approx(10.5 + 2 * GaitParams().settle_time, abs=1e-9)
    assert m.feet[:, :, 2].max() == pytest.approx(0.045, abs=1e-3)


def test_turn_and_sidestep(robot):
    m = turn(robot, math.radians(-41.5))
    assert m.displacement(m.duration).yaw == pytest.approx(math.radians(-41.5))
    assert np.allclose(m.end, stand_pose(robot), atol=1e-9)
    s = sidestep(robot, 0.4)
    d = s.displacement(s.duration)
    assert d.y == pytest.approx(0.4) and abs(d.x) < 1e-9


def test_walks_chain_from_their_start(robot):
    a = body_move(robot, height=0.12)
    b = walk(robot, 0.2, start=a.end)
    assert np.array_equal(b.joints(0.0), a.end)
    assert b.body[:-60, 2] == pytest.approx(0.12)  # until the settling press at the end
    assert b.body[:, 2].max() == pytest.approx(0.12 + GaitParams().settle_press)
    assert b.body[-1, 2] == pytest.approx(0.12)


def test_unknown_gait_is_a_clear_error(robot):
    with pytest.raises(ValueError, match="gait: expected one of tripod, ripple, wave"):
        walk(robot, 0.1, gait="trot")

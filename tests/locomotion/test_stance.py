"""Stand and sit: exact nominal poses, motions that start at `start` and end where promised."""

import numpy as np
import pytest

from joistbt.locomotion import sit_down, sit_pose, stand_pose, stand_up
from joistbt.locomotion.ik import feet_in_body
from joistbt.locomotion.stance import infer_stance, stand_feet


def test_stand_pose_puts_feet_on_the_nominal_footprint(robot):
    q = stand_pose(robot)
    feet = feet_in_body(robot, q)
    expect = stand_feet(robot) - [0.0, 0.0, robot.stance.height]
    assert np.allclose(feet, expect, atol=1e-12)
    low = feet_in_body(robot, stand_pose(robot, 0.10))
    assert np.allclose(low[:, 2], -0.10)


def test_infer_stance_reads_height_and_tilt(robot):
    from joistbt.locomotion import BodyPose, body_ik

    q = body_ik(robot, stand_feet(robot), BodyPose(height=0.12, roll=0.05, pitch=-0.07))
    body, feet, flat = infer_stance(robot, q)
    assert flat
    assert body[2] == pytest.approx(0.12, abs=1e-9)
    assert body[3] == pytest.approx(0.05, abs=1e-9) and body[4] == pytest.approx(-0.07, abs=1e-9)
    assert np.allclose(feet[:, 2], 0.0)


@pytest.mark.parametrize("start", ["sit", "stand", "zeros", "bent"])
def test_stand_up_from_any_start(robot, start):
    q0 = {"sit": sit_pose(robot), "stand": stand_pose(robot), "zeros": np.zeros(18),
          "bent": np.tile([0.2, 0.6, -0.4], 6)}[start]
    m = stand_up(robot, q0)
    assert np.array_equal(m.joints(0.0), q0)
    assert np.allclose(m.end, stand_pose(robot), atol=1e-9)
    assert m.duration > 0.2
    # slow: no joint faster than 1.5 rad/s anywhere
    speed = np.abs(np.diff(m.positions, axis=0)) / np.diff(m.times)[:, None]
    assert speed.max() < 1.5


def test_sit_down_then_stand_up_round_trip(robot):
    down = sit_down(robot)
    assert np.allclose(down.end, sit_pose(robot), atol=1e-9)
    assert down.body[-1, 2] == pytest.approx(robot.stance.sit_height)
    up = stand_up(robot, down.end)
    assert np.allclose(up.end, stand_pose(robot), atol=1e-9)
    # feet never pushed through the floor while the body moves
    assert down.feet[:, :, 2].min() > -1e-9

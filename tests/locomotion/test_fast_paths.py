"""The planner's fast paths give bit for bit what the plain per-leg, per-sample code gives:
whole-body IK against leg_ik leg by leg, stacked foot forces against one lstsq per sample,
a climb stage with remembered trials against one that tries every move afresh."""

import numpy as np
import pytest

from joistbt.locomotion import JoistGeometry, KinematicsError, climb_front, leg_ik, stand_pose
from joistbt.locomotion.climb import Crawl
from joistbt.locomotion.geometry import LEG_NAMES
from joistbt.locomotion.ik import feet_in_body, joints_for_feet_in_body, leg_frames
from joistbt.locomotion.statics import foot_forces


def _per_leg(robot, feet_link):
    pos, rot = leg_frames(robot)
    local = np.matmul(rot.transpose(0, 2, 1), (feet_link - pos)[..., None])[..., 0]
    out = np.empty((*feet_link.shape[:-2], 6, 3))
    for k, name in enumerate(LEG_NAMES):
        out[..., k, :] = leg_ik(robot, local[..., k, :], name)
    return out.reshape(*feet_link.shape[:-2], 18)


def _error(fn):
    try:
        fn()
    except KinematicsError as exc:
        return exc.leg, exc.joint, str(exc), exc.sample
    return None


def test_whole_body_ik_matches_leg_by_leg_including_its_errors(robot):
    rng = np.random.default_rng(7)
    lo = np.array([robot.limits[k][0] for k in ("coxa", "femur", "tibia")])
    hi = np.array([robot.limits[k][1] for k in ("coxa", "femur", "tibia")])
    stand = stand_pose(robot).reshape(6, 3)
    errors = set()
    for _ in range(100):  # near the stand pose, a few legs anywhere up to 15 % past the limits
        q = stand + rng.normal(0.0, 0.05, (8, 6, 3))
        wild = rng.random(6) < 0.25
        q[:, wild] = 1.15 * (lo + (hi - lo) * rng.random((8, int(wild.sum()), 3)))
        feet = feet_in_body(robot, q.reshape(8, 18))
        want = _error(lambda f=feet: _per_leg(robot, f))
        assert _error(lambda f=feet: joints_for_feet_in_body(robot, f)) == want
        if want is None:
            assert np.array_equal(joints_for_feet_in_body(robot, feet), _per_leg(robot, feet))
        else:
            errors.add(want[:2])
    assert len(errors) > 6  # several legs and joints were refused


def _forces_per_sample(feet_xy, contact, com_xy, weight):
    out = np.zeros((len(com_xy), 6))
    for i in range(len(com_xy)):
        active = contact[i].copy()
        for _ in range(6):
            idx = np.flatnonzero(active)
            if len(idx) == 0:
                break
            rel = feet_xy[i, idx] - com_xy[i]
            a = np.vstack([np.ones(len(idx)), rel[:, 0], rel[:, 1]])
            f = np.linalg.lstsq(a, np.array([weight, 0.0, 0.0]), rcond=None)[0]
            if np.all(f >= -1e-9) or len(idx) <= 1:
                out[i, idx] = np.maximum(f, 0.0)
                break
            active[idx[int(np.argmin(f))]] = False
    return out


def test_stacked_foot_forces_match_one_lstsq_per_sample():
    rng = np.random.default_rng(11)
    feet = rng.normal(0.0, 0.15, (300, 6, 2))
    contact = rng.random((300, 6)) < 0.8
    com = rng.normal(0.0, 0.08, (300, 2))  # often outside the feet: negatives to clip
    assert np.array_equal(foot_forces(feet, contact, com, 25.0),
                          _forces_per_sample(feet, contact, com, 25.0))


@pytest.mark.parametrize("height, width", [(0.10, 0.04), (0.13, 0.08)])
def test_remembered_trials_change_nothing(robot, monkeypatch, height, width):
    joist = JoistGeometry(0.28, height, width)
    fast = climb_front(robot, joist)
    monkeypatch.setattr(Crawl, "_trial_key", lambda self, duration, move: object())  # no hits
    slow = climb_front(robot, joist)
    for name in ("times", "positions", "body", "feet", "contact", "swing_start"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name

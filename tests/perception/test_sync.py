"""Pairing a grid map with the nearest odometry sample (refused beyond 0.2 s)."""

from __future__ import annotations

import pytest

from joistbt.perception import pair_with_odometry
from joistbt.pose import Pose2D, StampedPose

ODOM = [StampedPose(t, Pose2D(t, 0.0, 0.0)) for t in (0.0, 0.2, 0.4, 0.6)]  # 5 Hz


def test_nearest_sample():
    assert pair_with_odometry(0.27, ODOM).stamp == 0.2
    assert pair_with_odometry(0.33, ODOM).stamp == 0.4
    assert pair_with_odometry(0.6, ODOM).stamp == 0.6


def test_refuses_pairs_more_than_max_gap_apart():
    assert pair_with_odometry(0.85, ODOM) is None
    assert pair_with_odometry(0.79, ODOM).stamp == 0.6
    assert pair_with_odometry(-0.3, ODOM) is None
    assert pair_with_odometry(0.1, ODOM, max_gap=0.05) is None
    assert pair_with_odometry(1.0, []) is None
    with pytest.raises(ValueError, match="max_gap"):
        pair_with_odometry(0.0, ODOM, max_gap=-1.0)

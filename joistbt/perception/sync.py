"""Pairing a grid map (or frame) with the odometry sample nearest its stamp, as the report's
ROS message filter did, refusing pairs further apart than ``max_gap`` (0.2 s in the report)."""

from __future__ import annotations

from collections.abc import Sequence

from joistbt.pose import StampedPose


def pair_with_odometry(stamp: float, odometry_samples: Sequence[StampedPose],
                       max_gap: float = 0.2) -> StampedPose | None:
    """The sample nearest ``stamp`` (s), or None when none lies within ``max_gap`` (s)."""
    if max_gap < 0:
        raise ValueError(f"max_gap must be >= 0 s, found {max_gap}")
    best: StampedPose | None = None
    for sample in odometry_samples:
        gap = abs(sample.stamp - stamp)
        if gap <= max_gap and (best is None or gap < abs(best.stamp - stamp)):
            best = sample
    return best

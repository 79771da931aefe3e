"""What one perception update leaves on the blackboard (``joistbt.behaviours.keys``)."""

from __future__ import annotations

from dataclasses import dataclass

from joistbt.perception.joist import JoistEstimate
from joistbt.perception.tracks import JoistTrack
from joistbt.pose import StampedPose


@dataclass(frozen=True)
class PerceptionState:
    """What one update leaves on the blackboard (see joistbt.behaviours.keys)."""

    joist: JoistEstimate | None  # compensated to the present pose
    stamp: float | None  # capture stamp of the latest processed frame
    age_s: float  # now - stamp (inf before the first frame)
    paired: bool  # the latest frame had an estimated pose within max_pair_gap_s
    paired_age_s: float  # now - capture stamp of the latest paired frame (inf before one)
    pose: StampedPose | None  # the latest estimated pose
    new_frame: bool  # this update processed a frame
    tracks: tuple[JoistTrack, ...] = ()  # every joist remembered, in the odometry frame
    track_id: int | None = None  # the track of ``joist`` (None: no joist held)

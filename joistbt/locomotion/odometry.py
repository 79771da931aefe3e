"""Dead reckoning from the commanded motion: what a robot with no SLAM knows of where it went.

Each executed motion contributes its commanded displacement of base_footprint
(Motion.displacement) up to the time it was played; poses compose in the odometry
frame, whose origin is where the robot stood when reckoning began.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from joistbt.locomotion.motion import Motion
from joistbt.pose import Pose2D, StampedPose


@dataclass
class DeadReckoner:
    """Composes the displacement of the motion being played onto the pose it started from."""

    origin: Pose2D = field(default_factory=Pose2D)
    history_limit: int = 10000
    _base: Pose2D = field(init=False)
    _motion: Motion | None = field(init=False, default=None)
    _played: float = field(init=False, default=0.0)
    history: list[StampedPose] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        self._base = self.origin

    def begin(self, motion: Motion) -> None:
        """Start reckoning ``motion`` from the current pose (folding in the previous one)."""
        self._base = self.pose()
        self._motion = motion
        self._played = 0.0

    def played(self, t: float) -> None:
        """The current motion has been commanded up to its time ``t``."""
        if self._motion is not None:
            self._played = min(max(t, self._played), self._motion.duration)

    def finish(self) -> None:
        """Fold the current motion in; nothing is being reckoned until the next begin."""
        self._base = self.pose()
        self._motion = None
        self._played = 0.0

    def pose(self) -> Pose2D:
        """The dead-reckoned pose of base_footprint in the odometry frame."""
        if self._motion is None:
            return self._base
        return self._base.compose(self._motion.displacement(self._played))

    def stamp(self, stamp: float) -> StampedPose:
        """The current pose stamped ``stamp``, also appended to ``history``."""
        sample = StampedPose(stamp, self.pose())
        self.history.append(sample)
        if len(self.history) > self.history_limit:
            del self.history[: len(self.history) - self.history_limit]
        return sample

    def reset(self, pose: Pose2D | None = None) -> None:
        """Restart reckoning at ``pose`` (the origin by default), keeping the motion's progress."""
        target = self.origin if pose is None else pose
        # choose the base so that pose() == target now and the motion's rest adds on top
        done = self._motion.displacement(self._played) if self._motion is not None else Pose2D()
        self._base = target.compose(done.inverse())

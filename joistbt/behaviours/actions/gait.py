"""Plain moves: walking ahead, standing up, sitting down and stopping."""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.actions.move import MoveAction
from joistbt.behaviours.base import Param, StatefulAction
from joistbt.behaviours.registry import register


@register
class WalkStraight(MoveAction):
    """Tripod walk ahead (the report's move_straight); FAILURE if perception goes stale.

    It starts only once a frame paired with odometry is at most perception_timeout_s old
    (waiting that long at most), and stops the robot as soon as perception goes stale.
    """

    PARAMS = (
        Param("distance_m", float, 0.0, "how far to walk (m); 0 walks until halted",
              minimum=0.0, maximum=20.0),
        Param("stride_m", float, 0.10, "body travel per gait cycle (m)", minimum=0.01,
              maximum=0.12),
        Param("perception_timeout_s", float, 4.0,
              "stop when no frame paired with odometry is newer than this (s)", minimum=0.0),
    )
    READS = (*MoveAction.READS, keys.PAIRED_AGE)
    CHUNK_M = 1.0  # an endless walk is played one metre at a time

    def plan(self) -> Any:
        self._left = self.params["distance_m"] or math.inf
        self._since = self.context.now()
        self._walking = False
        if self.stale():
            self.feedback_message = "waiting for a frame paired with odometry"
            return Status.RUNNING
        return self._next_leg()

    def _next_leg(self) -> Any:
        self._walking = True
        leg = min(self._left, self.CHUNK_M)
        self._left -= leg
        self.feedback_message = f"walking {leg:.2f} m"
        return self.context.moves.walk(leg, self.params["stride_m"])

    def watch(self) -> Status | None:
        stale = self.stale()
        if not self._walking:
            # Not moving yet: wait for perception, but never longer than the timeout.
            if not stale:
                return self.submit(self._next_leg)
            if self.context.now() - self._since > self.params["perception_timeout_s"]:
                self.feedback_message = stale
                return Status.FAILURE
            return Status.RUNNING
        if stale:
            self.feedback_message = stale
            return Status.FAILURE
        return None

    def finished(self) -> Status:
        if self._left > 1e-6:
            return self.submit(self._next_leg)
        return Status.SUCCESS


@register
class Stand(MoveAction):
    """Stand up to the nominal stance from wherever the legs are."""

    def plan(self) -> Any:
        return self.context.moves.stand()


@register
class Sit(MoveAction):
    """Lower the body to the sitting height on the present footprint."""

    def plan(self) -> Any:
        return self.context.moves.sit()


@register
class Stop(StatefulAction):
    """Stop whatever moves: the runner ends it safely; SUCCESS once the robot stands still."""

    def on_start(self) -> Status:
        self.context.runner.halt()
        return self.on_running()

    def on_running(self) -> Status:
        return Status.RUNNING if self.context.runner.busy else Status.SUCCESS

    def on_halted(self) -> None:
        self.context.runner.halt()

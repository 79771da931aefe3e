"""The base of every move: a leaf that plans a locomotion Motion and lets the runner play it.

``plan`` builds a Motion from the present estimate (or says SUCCESS/FAILURE at once), the
runner plays it across ticks, ``watch`` may abort it, and a halt (a higher-priority
branch, the tree stopped, Ctrl-C) asks the runner to bring the robot to a safe stand on
the feet that are down. A move that starts while the runner still finishes an earlier
halt waits for it first.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.base import Key, StatefulAction
from joistbt.locomotion.refusal import MotionRefused


class PlanRefused(Exception):
    """A move cannot be planned from what the robot knows; the message says why."""


class MoveAction(StatefulAction):
    """A StatefulAction that plays one or more planned motions on the context's runner."""

    READS: ClassVar[tuple[Key, ...]] = (keys.JOIST, keys.AGE, keys.PAIRED, keys.POSE)
    _ended: float | None = None  # when the last motion ended (see odometry_caught_up)

    def plan(self) -> Any:
        """A Motion to play, or a Status to return at once; raise PlanRefused to fail."""
        raise NotImplementedError

    def watch(self) -> Status | None:
        """Checked every tick while the motion plays; a Status stops the move with it."""
        return None

    def finished(self) -> Status:
        """Called when the runner is done with the motion; may plan another (RUNNING)."""
        return Status.SUCCESS

    # -- the state machine ------------------------------------------------------------------
    def on_start(self) -> Status:
        self._waiting = bool(self.context.runner.busy)
        if self._waiting:
            self.feedback_message = "waiting for the previous move to stop"
            return Status.RUNNING
        return self._begin()

    def on_running(self) -> Status:
        if self._waiting:
            if self.context.runner.busy:
                return Status.RUNNING
            self._waiting = False
            return self._begin()
        verdict = self.watch()
        if verdict is not None:
            if verdict != Status.RUNNING:
                self.context.runner.halt()
            return verdict
        if self.context.runner.busy:
            return Status.RUNNING
        return self.finished()

    def on_halted(self) -> None:
        self.context.runner.halt()
        self.feedback_message = "halted"

    def _begin(self) -> Status:
        self._ended = None
        return self.submit(self.plan)

    def submit(self, planner: Any) -> Status:
        """Run ``planner()`` and hand its Motion to the runner; planning errors are FAILURE."""
        t0 = time.perf_counter()
        try:
            motion = planner()
        except PlanRefused as exc:
            self.feedback_message = str(exc)
            return Status.FAILURE
        except MotionRefused as exc:  # the planner's refusal (ClimbRefused, KinematicsError)
            self.feedback_message = f"{type(exc).__name__}: {exc}"
            return Status.FAILURE
        finally:
            if hasattr(self.context, "planning_wall_s"):
                self.context.planning_wall_s += time.perf_counter() - t0
        if isinstance(motion, Status):
            return motion
        self.context.runner.submit(motion)
        return Status.RUNNING

    def odometry_caught_up(self) -> bool:
        """Whether an odometry sample taken after the motion ended is in: the feet slip, so
        a turn or walk is measured again before it is corrected. Call once per tick."""
        if self._ended is None:
            self._ended = self.context.now()
        pose = self.read(keys.POSE)
        if pose is None or pose.stamp < self._ended + 0.05:
            return False
        self._ended = None
        return True

    def stale(self) -> str | None:
        """Why perception is too old to move on (a leaf with ``perception_timeout_s`` that
        reads PAIRED_AGE), or None."""
        age = self.read(keys.PAIRED_AGE, math.inf)
        if age > self.params["perception_timeout_s"]:
            return (f"perception stale: no frame paired with odometry for {age:.1f} s "
                    f"(limit {self.params['perception_timeout_s']} s)")
        return None

    def estimate(self) -> Any:
        est = self.read(keys.JOIST)
        if est is None:
            raise PlanRefused("no joist estimate to plan from")
        return est

"""Moves toward a joist: closing in, backing up to see it again, squaring up, turning back."""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.actions.move import MoveAction, PlanRefused
from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import register
from joistbt.perception.placement import distance_along_x, lateral_to_centre
from joistbt.perception.tracks import clear_behind
from joistbt.pose import wrap_angle


@register
class ApproachJoist(MoveAction):
    """Close in on the joist using the compensated estimate: first step sideways until the
    robot stands in front of the part of the joist it has seen (a yawed joist, once aligned,
    may lie off to one side), then walk until the front feet are stop_distance_m from it."""

    PARAMS = (Param("stop_distance_m", float, 0.05, "gap left between front feet and joist (m)",
                    minimum=0.0, maximum=0.5),
              Param("stride_m", float, 0.05, "body travel per gait cycle (m)", minimum=0.01,
                    maximum=0.12),
              Param("side_margin_m", float, 0.05,
                    "keep the feet this far inside the seen joist's ends (m)", minimum=0.0,
                    maximum=0.5))

    MAX_WALKS = 3  # the first walk and up to two corrections (forward or back)
    MAX_SIDESTEPS = 3  # a long sidestep slips: the first and up to two corrections

    def plan(self) -> Any:
        self._walks = 0
        self._sidesteps = 0
        return self._next(self.estimate())

    def _next(self, est: Any) -> Any:
        if self._walks == 0:
            shift = lateral_to_centre(est, self.context.moves.half_width()
                                      + self.params["side_margin_m"])
            if abs(shift) > 0.02 and self._sidesteps < self.MAX_SIDESTEPS:
                self._sidesteps += 1
                self.feedback_message = (f"stepping {shift:+.3f} m to stand in front of the "
                                         f"joist (sidestep {self._sidesteps})")
                return self.context.moves.sidestep(shift)
        return self._walk(est)

    def _walk(self, est: Any) -> Any:
        gap = distance_along_x(est) - self.context.moves.front_reach()
        d = gap - self.params["stop_distance_m"]
        self.feedback_message = f"front feet {gap:.3f} m from the joist; walking {d:.3f} m"
        if abs(d) < 0.01 or self._walks >= self.MAX_WALKS:
            return Status.SUCCESS
        self._walks += 1
        return self.context.moves.walk(d, self.params["stride_m"])

    def finished(self) -> Status:
        # the feet slip, so a walk comes out a little long or short: re-read the compensated
        # estimate once odometry of the walk's end is in, and correct (the climb's start
        # window is a few cm wide)
        if not self.odometry_caught_up():
            return Status.RUNNING
        return self.submit(lambda: self._next(self.estimate()))


@register
class BackUpToSee(MoveAction):
    """Walk backwards until the joist is seen again, when it has not been for a while.

    Squaring up to a joist met close (the report's Test 5 starts 0.5 m from a 60 deg one)
    can leave it under the camera's view (the L515 sees the floor from about 0.63 m ahead):
    the climb would start on an estimate dead-reckoned through the turn, 2-3 cm and 2 deg
    off. Backing off until a frame shows it again measures it square, within a cm and a
    degree. SUCCESS at once when the estimate's frame is at most seen_within_s old; SUCCESS
    when a newer frame shows it (the robot stops there) or after max_m without one (the
    dead-reckoned estimate stays); FAILURE when perception goes stale while walking. The
    camera looks ahead only, but the joists remembered (/perception/tracks) are known: it
    backs off at most to ``margin_m`` short of the nearest one behind the back feet (in an
    attic, the joist just crossed), and not at all when less than ``min_m`` is clear.
    """

    PARAMS = (Param("max_m", float, 0.3, "farthest to back off (m)", minimum=0.0, maximum=1.0),
              Param("seen_within_s", float, 3.0,
                    "an estimate from a frame at most this old counts as seen (s; allow for "
                    "the perception delay)", minimum=0.0),
              Param("stride_m", float, 0.05, "body travel per gait cycle (m)", minimum=0.01,
                    maximum=0.12),
              Param("perception_timeout_s", float, 4.0,
                    "stop when no frame paired with odometry is newer than this (s)",
                    minimum=0.0),
              Param("margin_m", float, 0.05,
                    "floor left between the back feet and a known joist behind (m)",
                    minimum=0.0),
              Param("min_m", float, 0.05,
                    "no backing off when less than this is clear behind (m)", minimum=0.0))
    READS = (*MoveAction.READS, keys.PAIRED_AGE, keys.TRACKS)

    def plan(self) -> Any:
        est = self.estimate()
        now = self.context.now()
        age = now - est.stamp
        if age <= self.params["seen_within_s"] or self.params["max_m"] <= 0.0:
            self.feedback_message = f"joist seen {age:.1f} s ago"
            return Status.SUCCESS
        distance = self.params["max_m"]
        pose = self.read(keys.POSE)
        if pose is not None:
            moves = self.context.moves
            room = clear_behind(self.read(keys.TRACKS, ()), pose.pose, -moves.rear_reach(),
                                moves.half_width()) - self.params["margin_m"]
            if room < self.params["min_m"]:
                self.feedback_message = (f"joist last seen {age:.1f} s ago; {max(room, 0.0):.2f}"
                                         " m clear before the joist behind: not backing off, "
                                         "going on with the remembered estimate")
                return Status.SUCCESS
            distance = min(distance, room)
        self._since, self._distance = now, distance
        self.feedback_message = (f"joist last seen {age:.1f} s ago; backing up to "
                                 f"{distance:.2f} m to see it again")
        return self.context.moves.walk(-distance, self.params["stride_m"])

    def watch(self) -> Status | None:
        est = self.read(keys.JOIST)
        if est is not None and est.stamp > self._since:
            self.feedback_message = f"joist seen again at {est.distance:.3f} m"
            return Status.SUCCESS
        stale = self.stale()
        if stale:
            self.feedback_message = stale
            return Status.FAILURE
        return None

    def finished(self) -> Status:
        self.feedback_message = (f"joist not seen again within {self._distance:.2f} m; "
                                 "going on with the dead-reckoned estimate")
        return Status.SUCCESS


@register
class AlignYaw(MoveAction):
    """Turn in place until the joist lies perpendicular to the heading (within tolerance_deg).

    After each turn it waits for an odometry sample taken after the turn ended, re-reads
    the compensated estimate and turns again by what is left (the feet slip, so a commanded
    turn comes out short), at most max_turns times.
    """

    PARAMS = (Param("tolerance_deg", float, 3.0, "accepted |yaw| (deg)", minimum=0.0,
                    maximum=90.0),
              Param("max_turns", int, 4, "turns tried before giving up", minimum=1,
                    maximum=20))

    def plan(self) -> Any:
        self._turns = 0
        return self._turn(self.estimate())

    def _turn(self, est: Any) -> Any:
        if abs(est.yaw_deg) <= self.params["tolerance_deg"]:
            self.feedback_message = f"aligned (yaw {est.yaw_deg:.1f} deg)"
            return Status.SUCCESS
        if self._turns >= self.params["max_turns"]:
            raise PlanRefused(f"yaw still {est.yaw_deg:.1f} deg after {self._turns} turns")
        self._turns += 1
        self.feedback_message = f"turning {est.yaw_deg:.1f} deg (turn {self._turns})"
        return self.context.moves.turn(math.radians(est.yaw_deg))

    def finished(self) -> Status:
        if not self.odometry_caught_up():
            return Status.RUNNING
        return self.submit(lambda: self._turn(self.estimate()))


@register
class TurnToHeading(MoveAction):
    """Turn in place to an odometry heading (deg; 0 is the heading the run started with).

    For a traverse: squaring up to a yawed joist and climbing it leaves the robot facing
    across the attic; this turns it back toward the goal. Like AlignYaw it re-reads the
    odometry after each turn and turns again by what is left, at most max_turns times.
    """

    PARAMS = (Param("heading_deg", float, 0.0, "heading to face, in the odometry frame (deg)",
                    minimum=-180.0, maximum=180.0),
              Param("tolerance_deg", float, 3.0, "accepted heading error (deg)", minimum=0.0,
                    maximum=90.0),
              Param("max_turns", int, 3, "turns tried before giving up", minimum=1,
                    maximum=20))
    READS = (keys.POSE,)

    def plan(self) -> Any:
        self._turns = 0
        return self._turn()

    def _turn(self) -> Any:
        pose = self.read(keys.POSE)
        if pose is None:
            raise PlanRefused("no odometry to turn by")
        error = wrap_angle(math.radians(self.params["heading_deg"]) - pose.pose.yaw)
        if abs(math.degrees(error)) <= self.params["tolerance_deg"]:
            self.feedback_message = f"facing {math.degrees(pose.pose.yaw):.1f} deg"
            return Status.SUCCESS
        if self._turns >= self.params["max_turns"]:
            raise PlanRefused(f"heading still {math.degrees(error):+.1f} deg off after "
                              f"{self._turns} turns")
        self._turns += 1
        self.feedback_message = f"turning {math.degrees(error):+.1f} deg (turn {self._turns})"
        return self.context.moves.turn(error)

    def finished(self) -> Status:
        if not self.odometry_caught_up():
            return Status.RUNNING
        return self.submit(self._turn)

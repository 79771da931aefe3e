"""Going around a joist too high to climb: sideways past it (a fixed step, or until
perception shows it clear), on past it, and back to the path line."""

from __future__ import annotations

import math
from typing import Any

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.actions.move import MoveAction, PlanRefused
from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import register
from joistbt.perception.placement import (
    choose_side,
    distance_along_x,
    in_corridor,
    lateral_to_clear,
)
from joistbt.perception.tracks import beside, in_box, next_in_path


@register
class Sidestep(MoveAction):
    """Step sideways by distance_m (the report moved left past a joist too high to climb)."""

    PARAMS = (Param("distance_m", float, 0.5, "lateral distance (m)", minimum=0.0, maximum=3.0),
              Param("direction", str, "auto", "auto picks the shorter way past the joist's end",
                    choices=("auto", "left", "right")))

    def plan(self) -> Any:
        side = choose_side(self.read(keys.JOIST), self.context.moves.half_width(),
                           self.params["direction"])
        d = side * self.params["distance_m"]
        self.feedback_message = f"sidestep {'left' if side > 0 else 'right'} {abs(d):.2f} m"
        return self.context.moves.sidestep(d)


@register
class SidestepUntilClear(MoveAction):
    """Step sideways until fresh perception shows the joist's end margin_m past the robot's side.

    After each step it waits for a frame captured after the step ended, then either
    succeeds (the joist it started to pass is out of the corridor ahead) or steps again;
    FAILURE when perception stays stale or the total passes max_distance_m. The joist is
    followed by its track (/perception/track_id when the sidestep began), so another joist
    in view, such as the next parallel one beyond, does not keep the way "blocked".
    """

    PARAMS = (Param("margin_m", float, 0.15, "clearance between feet and the joist's end (m)",
                    minimum=0.0, maximum=1.0),
              Param("direction", str, "auto", "auto picks the shorter way past the joist's end",
                    choices=("auto", "left", "right")),
              Param("max_distance_m", float, 2.5, "give up after this much sidestepping (m)",
                    minimum=0.0),
              Param("lane_m", float, 3.0, "farthest the body centre may stand from the path "
                    "line (odometry y = 0: the line the run started on) to go around (m): a "
                    "joist whose end lies beyond is not gone around", minimum=0.0,
                    maximum=10.0),
              Param("perception_timeout_s", float, 6.0,
                    "longest wait for a fresh frame after a step (s)", minimum=0.0))
    READS = (*MoveAction.READS, keys.STAMP, keys.TRACKS, keys.TRACK_ID)

    def _corridor(self) -> float:
        return self.context.moves.half_width() + self.params["margin_m"]

    def plan(self) -> Any:
        est = self.estimate()
        self._track = self.read(keys.TRACK_ID)
        self._side = choose_side(est, self._corridor(), self.params["direction"])
        self._total = 0.0
        self._wait_since: float | None = None
        if not in_corridor(est, self._corridor()):
            self.feedback_message = "already clear of the joist"
            return Status.SUCCESS
        return self._step(est)

    def _lane_room(self) -> float:
        """How far the body may still step to ``self._side`` within the lane (m)."""
        sample = self.read(keys.POSE)
        if sample is None:
            return math.inf
        across = math.cos(sample.pose.yaw)  # odometry y gained per metre of sidestep left
        if abs(across) < 0.2:  # facing along the path line's normal: the lane says nothing
            return math.inf
        ahead = self._side * sample.pose.y * (1.0 if across > 0 else -1.0)
        return (self.params["lane_m"] - ahead) / abs(across)

    def _step(self, est: Any) -> Any:
        need = lateral_to_clear(est, self._corridor(), self._side) + 0.02
        room = self._lane_room()
        d = min(need, self.params["max_distance_m"] - self._total, room)
        if d <= 0.01:
            if room <= 0.01 and room < need:
                raise PlanRefused(
                    f"joist not clear within the lane: {need:.2f} m more sidestepping would "
                    f"take the body past {self.params['lane_m']:.2f} m from the path line "
                    f"(after {self._total:.2f} m); no way around it here")
            raise PlanRefused(f"joist not clear after {self._total:.2f} m of sidestepping")
        self._total += d
        self.feedback_message = (f"sidestep {'left' if self._side > 0 else 'right'} {d:.2f} m "
                                 f"(total {self._total:.2f} m)")
        return self.context.moves.sidestep(self._side * d)

    def finished(self) -> Status:
        now = self.context.now()
        if self._wait_since is None:
            self._wait_since = now
        stamp = self.read(keys.STAMP)
        if stamp is None or stamp < self._wait_since:
            if now - self._wait_since > self.params["perception_timeout_s"]:
                self.feedback_message = "no fresh frame after the sidestep"
                return Status.FAILURE
            self.feedback_message = "waiting for a frame taken after the step"
            return Status.RUNNING
        self._wait_since = None
        est = self._passed()
        if est is None or lateral_to_clear(est, self._corridor(), self._side) <= 0.0 \
                or not in_corridor(est, self._corridor()):
            self.feedback_message = f"clear after {self._total:.2f} m"
            return Status.SUCCESS
        return self.submit(lambda: self._step(est))

    def _passed(self) -> Any:
        """The joist being passed, in base_footprint now: its track while it is known, else
        the held estimate."""
        track_id, sample = getattr(self, "_track", None), self.read(keys.POSE)
        if track_id is not None and sample is not None:
            for track in self.read(keys.TRACKS, ()):
                if track.id == track_id:
                    return track.seen_from(sample.pose)
        return self.read(keys.JOIST)


@register
class WalkPast(MoveAction):
    """Walk on past the joist just gone around, until its far face is margin_m behind the
    back feet: a traverse can then step back to its path line. SUCCESS at once when no
    joist is beside (the tracks); stops short when the next joist in the path would come
    closer than keep_m ahead; FAILURE when perception goes stale while walking.
    """

    PARAMS = (Param("margin_m", float, 0.08, "floor left between the back feet and the passed "
                    "joist's far face (m)", minimum=0.0, maximum=1.0),
              Param("keep_m", float, 0.80, "closest the next joist in the path may come to the "
                    "body centre (m; the approach starts from 0.80)", minimum=0.0, maximum=3.0),
              Param("reach_m", float, 0.40, "a joist counts as beside when its end is at most "
                    "this far outside the corridor (m)", minimum=0.0, maximum=2.0),
              Param("width_m", float, 0.06, "a joist's width when unmeasured (m)",
                    minimum=0.0, maximum=0.5),
              Param("stride_m", float, 0.10, "body travel per gait cycle (m)", minimum=0.01,
                    maximum=0.12),
              Param("perception_timeout_s", float, 4.0,
                    "stop when no frame paired with odometry is newer than this (s)",
                    minimum=0.0))
    READS = (*MoveAction.READS, keys.PAIRED_AGE, keys.TRACKS)

    def plan(self) -> Any:
        sample = self.read(keys.POSE)
        if sample is None:
            raise PlanRefused("no odometry to walk past a joist by")
        moves, tracks = self.context.moves, self.read(keys.TRACKS, ())
        passed = beside(tracks, sample.pose, moves.half_width(), self.params["reach_m"])
        if not passed:
            self.feedback_message = "no joist beside to walk past"
            return Status.SUCCESS
        ends = []
        for track in passed:
            est = track.seen_from(sample.pose)
            width = est.width if est.width is not None else self.params["width_m"]
            ends.append(distance_along_x(est) + width)
        far = max(ends)
        walk = far + moves.rear_reach() + self.params["margin_m"]
        nxt = next_in_path(tracks, sample.pose, moves.half_width())
        limit = math.inf
        if nxt is not None:
            limit = distance_along_x(nxt.seen_from(sample.pose)) - self.params["keep_m"]
        distance = min(walk, limit)
        if distance < 0.02:
            self.feedback_message = (f"joist {nxt.id if nxt else '?'} ahead leaves no room to "
                                     f"walk past the joist beside")
            return Status.SUCCESS
        self.feedback_message = (f"walking {distance:.2f} m past joist "
                                 f"{', '.join(str(t.id) for t in passed)}"
                                 + ("" if distance >= walk else
                                    f" (stopping short: joist {nxt.id if nxt else '?'} ahead)"))
        return moves.walk(distance, self.params["stride_m"])

    def watch(self) -> Status | None:
        stale = self.stale()
        if stale:
            self.feedback_message = stale
            return Status.FAILURE
        return None


@register
class ReturnToPath(MoveAction):
    """Step sideways back onto the path line (the odometry's y = offset_m: the line the run
    started on) when the floor beside is clear: no joist known (the tracks) within the
    robot's length of the sideways sweep. SUCCESS when on the line (within tolerance_m),
    back on it, or still blocked (the next call tries again)."""

    PARAMS = (Param("offset_m", float, 0.0, "the path line, in odometry y (m)"),
              Param("tolerance_m", float, 0.05, "close enough to the line (m)", minimum=0.0),
              Param("margin_m", float, 0.05, "clearance kept around the robot's feet while "
                    "sweeping (m)", minimum=0.0, maximum=1.0))
    READS = (keys.POSE, keys.TRACKS)

    def plan(self) -> Any:
        sample = self.read(keys.POSE)
        if sample is None:
            raise PlanRefused("no odometry to find the path line by")
        pose = sample.pose
        lateral = -(pose.y - self.params["offset_m"]) * math.cos(pose.yaw)
        if abs(lateral) <= self.params["tolerance_m"]:
            self.feedback_message = f"on the path line ({-lateral:+.2f} m)"
            return Status.SUCCESS
        moves, m = self.context.moves, self.params["margin_m"]
        reach = moves.half_width() + m
        box = (-moves.rear_reach() - m, moves.front_reach() + m,
               min(0.0, lateral) - reach, max(0.0, lateral) + reach)
        for track in self.read(keys.TRACKS, ()):
            if not track.crossed and in_box(track.seen_from(pose), *box):
                self.feedback_message = (f"path line {abs(lateral):.2f} m "
                                         f"{'left' if lateral > 0 else 'right'}; joist "
                                         f"{track.id} beside: staying")
                return Status.SUCCESS
        self.feedback_message = (f"back to the path line: {abs(lateral):.2f} m "
                                 f"{'left' if lateral > 0 else 'right'}")
        return moves.sidestep(lateral)

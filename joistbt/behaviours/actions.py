"""The moves as long-running actions: each plans a locomotion Motion and lets the runner play it.

Every move is a ``MoveAction``: ``plan`` builds a Motion from the present estimate
(or says SUCCESS/FAILURE at once), the runner plays it across ticks, ``watch`` may
abort it, and a halt (a higher-priority branch, the tree stopped, Ctrl-C) asks the
runner to bring the robot to a safe stand on the feet that are down. A move that
starts while the runner still finishes an earlier halt waits for it first.
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.base import Key, Param, StatefulAction
from joistbt.behaviours.registry import register
from joistbt.locomotion.params import BODY_PRESS
from joistbt.locomotion.refusal import MotionRefused
from joistbt.perception.placement import (
    choose_side,
    distance_along_x,
    in_corridor,
    lateral_to_centre,
    lateral_to_clear,
)
from joistbt.pose import wrap_angle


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
        self.motion_name = motion.name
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


@register
class UpdatePerception(StatefulAction):
    """Polls the backend for a new frame and odometry and writes the perception keys; SUCCESS."""

    WRITES = (*keys.PERCEPTION_KEYS, keys.PAIRED_AGE)

    def on_start(self) -> Status:
        state = self.context.perception.update()
        self.write(keys.JOIST, state.joist)
        self.write(keys.STAMP, state.stamp)
        self.write(keys.AGE, state.age_s)
        self.write(keys.PAIRED, state.paired)
        self.write(keys.PAIRED_AGE, state.paired_age_s)
        self.write(keys.POSE, state.pose)
        est = state.joist
        self.feedback_message = ("no joist" if est is None else
                                 f"joist {est.distance:.2f} m {est.yaw_deg:.1f} deg "
                                 f"h {est.height:.3f} m") + f", age {state.age_s:.2f} s"
        return Status.SUCCESS

    def on_running(self) -> Status:  # never reached: on_start always finishes
        return Status.SUCCESS

    def on_halted(self) -> None:
        pass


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
    camera looks ahead only: the mission must know that max_m of floor behind is clear.
    """

    PARAMS = (Param("max_m", float, 0.3, "farthest to back off (m)", minimum=0.0, maximum=1.0),
              Param("seen_within_s", float, 3.0,
                    "an estimate from a frame at most this old counts as seen (s; allow for "
                    "the perception delay)", minimum=0.0),
              Param("stride_m", float, 0.05, "body travel per gait cycle (m)", minimum=0.01,
                    maximum=0.12),
              Param("perception_timeout_s", float, 4.0,
                    "stop when no frame paired with odometry is newer than this (s)",
                    minimum=0.0))
    READS = (*MoveAction.READS, keys.PAIRED_AGE)

    def plan(self) -> Any:
        est = self.estimate()
        now = self.context.now()
        age = now - est.stamp
        if age <= self.params["seen_within_s"] or self.params["max_m"] <= 0.0:
            self.feedback_message = f"joist seen {age:.1f} s ago"
            return Status.SUCCESS
        self._since = now
        self.feedback_message = (f"joist last seen {age:.1f} s ago; backing up to "
                                 f"{self.params['max_m']:.2f} m to see it again")
        return self.context.moves.walk(-self.params["max_m"], self.params["stride_m"])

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
        self.feedback_message = (f"joist not seen again within {self.params['max_m']:.2f} m; "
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


class ClimbStage(MoveAction):
    """One stage of the three-stage climb, planned from the joist as seen from the present pose.

    The front stage takes the blackboard's estimate and remembers it with the odometry
    pose; later stages re-plan from that memory moved to the present pose (the camera
    no longer sees a joist under the body), as the report plans again between stages.
    """

    STAGE = ""
    PARAMS = (Param("assumed_width_m", float, 0.06,
                    "joist width to plan with when perception gave none (m)", minimum=0.01,
                    maximum=0.3),
              Param("press_m", float, BODY_PRESS,
                    "raise the body this much and lower it back before the stage, so all six "
                    "feet carry the load (m; 0: no press)", minimum=0.0, maximum=0.01))

    def plan(self) -> Any:
        moves = self.context.moves
        target = moves.climb_target(self.read(keys.JOIST), self.read(keys.POSE),
                                    fresh=self.STAGE == "front")
        if target is None:
            raise PlanRefused("no joist estimate to plan the climb from")
        width = target.width if target.width else self.params["assumed_width_m"]
        self.feedback_message = (f"climb {self.STAGE}: joist {distance_along_x(target):.3f} m "
                                 f"ahead, {target.height:.3f} m high, {width:.3f} m wide")
        return moves.climb(self.STAGE, distance_along_x(target), target.height, width,
                           press=self.params["press_m"], yaw=target.yaw)

    # Mid-climb stages end with every foot down; one further than this from its command is
    # held by something (seen: 74 mm against a joist's near face, against <= 11 mm when all
    # is well). The front stage is left out: it ends while a front foot still descends.
    HELD_FOOT_M = 0.03

    def finished(self) -> Status:
        if self.STAGE != "front":
            held = self.context.moves.held_feet(self.HELD_FOOT_M)
            if held:
                feet = ", ".join(f"{leg} foot {1000 * d:.0f} mm" for leg, d in held)
                self.feedback_message = (f"climb {self.STAGE}: {feet} from where it was sent "
                                         "(held back by the joist?); stopping here")
                return Status.FAILURE
        if self.STAGE == "back":
            self.context.moves.forget_climb_target()
            self.context.perception.forget()
        return Status.SUCCESS


@register
class ClimbFront(ClimbStage):
    """Front legs up and over the joist, body reset (Figure 2.12, first stage)."""

    STAGE = "front"


@register
class ClimbMiddle(ClimbStage):
    """Middle legs over the joist, lean forward and reset (Figure 2.12, second stage)."""

    STAGE = "middle"


@register
class ClimbBack(ClimbStage):
    """A tripod cycle, lean forward, back legs over, body and legs reset (Figure 2.12, last)."""

    STAGE = "back"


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
    succeeds (no joist in the corridor ahead) or steps again; FAILURE when perception
    stays stale or the total passes max_distance_m.
    """

    PARAMS = (Param("margin_m", float, 0.15, "clearance between feet and the joist's end (m)",
                    minimum=0.0, maximum=1.0),
              Param("direction", str, "auto", "auto picks the shorter way past the joist's end",
                    choices=("auto", "left", "right")),
              Param("max_distance_m", float, 2.5, "give up after this much sidestepping (m)",
                    minimum=0.0),
              Param("perception_timeout_s", float, 6.0,
                    "longest wait for a fresh frame after a step (s)", minimum=0.0))
    READS = (*MoveAction.READS, keys.STAMP)

    def _corridor(self) -> float:
        return self.context.moves.half_width() + self.params["margin_m"]

    def plan(self) -> Any:
        est = self.estimate()
        self._side = choose_side(est, self._corridor(), self.params["direction"])
        self._total = 0.0
        self._wait_since: float | None = None
        if not in_corridor(est, self._corridor()):
            self.feedback_message = "already clear of the joist"
            return Status.SUCCESS
        return self._step(est)

    def _step(self, est: Any) -> Any:
        d = lateral_to_clear(est, self._corridor(), self._side) + 0.02
        d = min(d, self.params["max_distance_m"] - self._total)
        if d <= 0.01:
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
        est = self.read(keys.JOIST)
        if est is None or lateral_to_clear(est, self._corridor(), self._side) <= 0.0 \
                or not in_corridor(est, self._corridor()):
            self.feedback_message = f"clear after {self._total:.2f} m"
            return Status.SUCCESS
        return self.submit(lambda: self._step(est))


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


@register
class SetOutcome(StatefulAction):
    """Write what the robot did to /mission/outcome (climbed, sidestepped, ...); SUCCESS."""

    PARAMS = (Param("outcome", str, doc="what the robot did, e.g. climbed or sidestepped"),)
    WRITES = (keys.OUTCOME,)

    def on_start(self) -> Status:
        self.write(keys.OUTCOME, self.params["outcome"])
        if self.context is not None and hasattr(self.context, "outcomes"):
            self.context.outcomes.append(self.params["outcome"])
        self.feedback_message = self.params["outcome"]
        return Status.SUCCESS

    def on_running(self) -> Status:
        return Status.SUCCESS

    def on_halted(self) -> None:
        pass

"""The perception stages as conditions: each answers one question about the blackboard.

None of them moves the robot. They read what ``UpdatePerception`` writes (the
compensated estimate, its stamp and age, whether it was paired with odometry) and say
why in ``feedback_message``, so a tree dump or a log shows the stage that decided.
"""

from __future__ import annotations

import math

from joistbt.behaviours import keys
from joistbt.behaviours.base import Condition, Param
from joistbt.behaviours.registry import register
from joistbt.perception.camera import CameraMount
from joistbt.perception.placement import camera_distance, in_corridor
from joistbt.perception.tracks import gap_beyond


@register
class PerceptionFresh(Condition):
    """A grid map no older than max_age_s whose frame was paired with odometry (within 0.2 s)."""

    PARAMS = (Param("max_age_s", float, 4.0, "oldest acceptable frame age (s)", minimum=0.0),)
    READS = (keys.AGE, keys.PAIRED)

    def check(self) -> bool:
        age = self.read(keys.AGE, math.inf)
        paired = self.read(keys.PAIRED, False)
        if not paired:
            self.feedback_message = "latest frame not paired with odometry"
            return False
        if age > self.params["max_age_s"]:
            self.feedback_message = f"perception {age:.2f} s old > {self.params['max_age_s']} s"
            return False
        self.feedback_message = f"fresh ({age:.2f} s)"
        return True


@register
class JoistDetected(Condition):
    """A joist estimate is on the blackboard."""

    READS = (keys.JOIST,)

    def check(self) -> bool:
        est = self.read(keys.JOIST)
        self.feedback_message = "no joist" if est is None else \
            f"joist at {est.distance:.2f} m, yaw {est.yaw_deg:.1f} deg, h {est.height:.3f} m"
        return est is not None


@register
class JoistWithin(Condition):
    """The joist's near edge is within distance_m of the camera (the report's 0.55 m rule)."""

    PARAMS = (Param("distance_m", float, 0.55, "approach threshold, measured from the camera (m)",
                    minimum=0.0, maximum=5.0),
              Param("corridor_m", float, 0.0,
                    "count the joist only if its near edge crosses |y| <= corridor_m ahead "
                    "(0: any joist, the report's rule)", minimum=0.0, maximum=3.0))
    READS = (keys.JOIST,)

    def check(self) -> bool:
        est = self.read(keys.JOIST)
        if est is None:
            self.feedback_message = "no joist"
            return False
        corridor = self.params["corridor_m"]
        if corridor > 0.0 and not in_corridor(est, corridor):
            self.feedback_message = f"joist not in the path (|y| <= {corridor} m)"
            return False
        mount = getattr(self.context, "mount", None) or CameraMount()
        d = camera_distance(est, mount)
        self.feedback_message = f"{d:.2f} m from the camera (limit {self.params['distance_m']})"
        return d <= self.params["distance_m"]


@register
class JoistClimbable(Condition):
    """The joist's estimated height is under max_height_m (the report's 0.14 m)."""

    PARAMS = (Param("max_height_m", float, 0.14, "highest joist the robot climbs (m)",
                    minimum=0.0, maximum=0.4),)
    READS = (keys.JOIST,)

    def check(self) -> bool:
        est = self.read(keys.JOIST)
        if est is None:
            self.feedback_message = "no joist"
            return False
        ok = est.height < self.params["max_height_m"]
        self.feedback_message = (f"height {est.height:.3f} m "
                                 f"{'<' if ok else '>='} {self.params['max_height_m']} m")
        return ok


@register
class RoomBeyondJoist(Condition):
    """The floor between the joist ahead and the next one known in the path (the tracks) is
    at least min_gap_m wide, or no next joist is known: after the climb the robot must stand
    between them. Joists 0.4 m on centre (a 0.36 m gap) fail it, before any climbing move."""

    PARAMS = (Param("min_gap_m", float, 0.50,
                    "narrowest floor between two joists the robot stands on: its feet fore to "
                    "aft (0.42 m) and the margins a climb keeps (m)", minimum=0.0, maximum=3.0),
              Param("corridor_m", float, 0.32,
                    "a next joist counts when its near edge crosses |y| <= corridor_m (m)",
                    minimum=0.0, maximum=3.0))
    READS = (keys.JOIST, keys.TRACKS, keys.TRACK_ID, keys.POSE)

    def check(self) -> bool:
        est, sample = self.read(keys.JOIST), self.read(keys.POSE)
        if est is None or sample is None:
            self.feedback_message = "no joist" if est is None else "no odometry"
            return False
        found = gap_beyond(self.read(keys.TRACKS, ()), est, self.read(keys.TRACK_ID),
                           sample.pose, self.params["corridor_m"])
        if found is None:
            self.feedback_message = "no joist known beyond this one"
            return True
        track, gap = found
        ok = gap >= self.params["min_gap_m"]
        self.feedback_message = (
            f"joist {track.id} lies {gap:.2f} m beyond this joist's far face "
            + (f"(at least {self.params['min_gap_m']:.2f} m)" if ok else
               f"(less than the {self.params['min_gap_m']:.2f} m the robot needs to stand "
               "between: not climbing)"))
        return ok


@register
class YawAligned(Condition):
    """The joist lies perpendicular to the heading within tolerance_deg."""

    PARAMS = (Param("tolerance_deg", float, 3.0, "largest accepted |yaw| (deg)", minimum=0.0,
                    maximum=90.0),)
    READS = (keys.JOIST,)

    def check(self) -> bool:
        est = self.read(keys.JOIST)
        if est is None:
            self.feedback_message = "no joist"
            return False
        ok = abs(est.yaw_deg) <= self.params["tolerance_deg"]
        self.feedback_message = (f"yaw {est.yaw_deg:.1f} deg "
                                 f"(tolerance {self.params['tolerance_deg']})")
        return ok


@register
class GoalReached(Condition):
    """The robot's body centre (odometry, in the world frame) is past the goal line x_m."""

    PARAMS = (Param("x_m", float, None, "goal line in world x (m); null: the world's goal"),)
    READS = (keys.POSE,)

    def check(self) -> bool:
        goal = self.params["x_m"]
        if goal is None:
            goal = getattr(self.context, "goal_x", None)
        if goal is None:
            self.feedback_message = "no goal line (set x_m or the world's goal)"
            return False
        sample = self.read(keys.POSE)
        pose = self.context.world_pose(sample) if self.context is not None else \
            (sample.pose if sample is not None else None)
        if pose is None:
            self.feedback_message = "no odometry"
            return False
        self.feedback_message = f"x {pose.x:.2f} m (goal {goal:.2f} m)"
        return pose.x >= goal

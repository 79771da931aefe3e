"""The three climb stages as leaves (the report's Figure 2.12), planned by locomotion."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.actions.move import MoveAction, PlanRefused
from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import register
from joistbt.locomotion.params import BODY_PRESS
from joistbt.perception.placement import distance_along_x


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
    NEXT_JOIST_SLACK_M = 0.05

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
            # the next joist lies beyond the front feet (less a foot's slip and size)
            self.context.perception.forget(beyond_m=self.context.moves.front_reach()
                                           - self.NEXT_JOIST_SLACK_M)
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

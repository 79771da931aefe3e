"""Climbing over a joist in three stages (the report's Figure 2.12): front, middle, back legs.

Each stage is a slow crawl (one foot in the air at a time, five carrying the body):
the body rises high enough for its belly to clear the joist, moves forward in small
increments, and after each increment the legs step back to front. A leg whose ideal
foothold lies past the joist crosses it on a swing that rises above the joist top and
lands beyond the far face; a leg not yet allowed to cross waits just before the near
face. Every trial step is solved by IK and checked on its samples before it is kept:
the swinging foot clears the joist box by ``clearance``, every femur and tibia by
``leg_clearance``, the body box by ``body_clearance``, and the centre of mass stays
``stability_margin`` inside the standing feet (the body leans first when it would not).

Frames: each stage's ``joist.distance`` is measured at the stage's start from the
base_footprint origin to the near face along +X (the robot has aligned its yaw).

The package: ``params`` (ClimbParams), ``joist`` (JoistGeometry, ClimbRefused, the climb
height), ``legs`` (leg groups, step orders), ``rules`` (the checks of every trial step),
``crawl`` (the crawl search), ``stages`` (the three stage scripts, ``climb``) and
``retry`` (planning a stage again with other advances and footholds).
"""

from joistbt.locomotion.climb.crawl import Crawl
from joistbt.locomotion.climb.joist import ClimbRefused, JoistGeometry, climb_body_height
from joistbt.locomotion.climb.legs import BACK, FRONT, MIDDLE, MIRRORED_ORDER, STEP_ORDER
from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.climb.rules import (
    START_SLACK,
    beyond_gap,
    check_sample_set,
    leg_clearances,
)
from joistbt.locomotion.climb.stages import (
    STAGES,
    climb,
    climb_back,
    climb_front,
    climb_middle,
    stage_distance_range,
    stage_function,
)

__all__ = [
    "BACK",
    "FRONT",
    "MIDDLE",
    "MIRRORED_ORDER",
    "STAGES",
    "START_SLACK",
    "STEP_ORDER",
    "ClimbParams",
    "ClimbRefused",
    "Crawl",
    "JoistGeometry",
    "beyond_gap",
    "check_sample_set",
    "climb",
    "climb_back",
    "climb_body_height",
    "climb_front",
    "climb_middle",
    "leg_clearances",
    "stage_distance_range",
    "stage_function",
]

"""The three climb stages (the report's Figure 2.12) as scripts over the crawl, and the
distances each accepts.

Frames: each stage's ``joist.distance`` is measured at the stage's start from the
base_footprint origin to the near face along +X (the robot has aligned its yaw).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from joistbt.locomotion.climb.crawl import Crawl, Trials
from joistbt.locomotion.climb.joist import ClimbRefused, JoistGeometry
from joistbt.locomotion.climb.legs import BACK, FRONT, MIDDLE, STEP_ORDER
from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.climb.retry import with_finer_steps
from joistbt.locomotion.climb.rules import beyond_gap
from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.stance import infer_stance, resolve_start

STAGES = ("front", "middle", "back")


def _expect_sides(c: Crawl, beyond: tuple[int, ...]) -> None:
    """Refuse when the feet do not stand where this stage starts (a clear reason). Each
    foot is held to the joist's faces at its own lateral offset: the swept box, right for
    planning swings, would move a yawed joist's far face toward a foot on its near end."""
    gap = c.p.clearance + c.robot.collision.foot_radius
    landed = beyond_gap(c.robot, c.p)
    for leg in range(6):
        x, y = float(c.plan.feet[leg][0]), float(c.plan.feet[leg][1])
        near, far = c.joist.faces_at(y)
        if leg in beyond:
            if x < far + landed - 1e-9:
                raise c.refuse(
                    f"{LEG_NAMES[leg]} foot is at x={x:.3f} m, expected past the joist's far "
                    f"face at {far:.3f} m by {landed:.3f} m: joist distance "
                    f"{c.joist.distance:.3f} m is out of range for this stage")
        elif x > near - gap + 1e-9:
            raise c.refuse(
                f"{LEG_NAMES[leg]} foot is at x={x:.3f} m, expected before the joist's near "
                f"face at {near:.3f} m by {gap:.3f} m: joist distance "
                f"{c.joist.distance:.3f} m is out of range for this stage")


def stage_distance_range(robot: RobotModel, stage: str, start: np.ndarray | None,
                         width: float, params: ClimbParams | None = None, yaw: float = 0.0
                         ) -> tuple[float, float]:
    """Near-face distances (m) the stage accepts from ``start`` by its feet alone: foot
    spheres that should be past the joist at least ``clearance`` past the far face, the
    others at least ``clearance`` before the near face, so each can lift where it stands
    (climb_front is also capped at max_start_distance)."""
    p = params or ClimbParams()
    _, feet, _ = infer_stance(robot, resolve_start(robot, start))
    beyond = {"front": (), "middle": FRONT, "back": FRONT + MIDDLE}[stage]
    behind = [j for j in range(6) if j not in beyond]
    gap = p.clearance + robot.collision.foot_radius  # a foot sphere lifting in place
    # each foot against the joist's faces at its own lateral offset (as _expect_sides)
    slope = math.tan(yaw)
    lo = float(max(feet[j][0] + feet[j][1] * slope for j in behind)) + gap
    hi = (float(min(feet[j][0] + feet[j][1] * slope for j in beyond)) - width
          - beyond_gap(robot, p) if beyond else p.max_start_distance)
    if stage == "front":
        hi = min(hi, p.max_start_distance)
    return lo, hi


def _climb_front(robot: RobotModel, joist: JoistGeometry, start: np.ndarray | None = None,
                 params: ClimbParams | None = None, trials: Trials | None = None) -> Motion:
    """Plan stage 1 (see climb_front)."""
    p = params or ClimbParams()
    c = Crawl(robot, "front", joist, start, p, trials)
    if joist.distance > p.max_start_distance + 1e-9:
        raise c.refuse(f"joist {joist.distance:.3f} m ahead is too far to start climbing "
                       f"(at most {p.max_start_distance:.3f} m): walk closer first")
    _expect_sides(c, beyond=())
    c.settle()
    reason = c.body_to(c.plan.body[0], 0.0, c.height)
    if reason is not None:
        raise c.refuse(f"cannot raise the body to {c.height:.3f} m: {reason}")
    c.crawl_until(FRONT, may_cross=FRONT)
    c.recentre()
    return c.finish()


def _climb_middle(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
                  params: ClimbParams | None = None, trials: Trials | None = None) -> Motion:
    """Plan stage 2 (see climb_middle)."""
    p = params or ClimbParams()
    c = Crawl(robot, "middle", joist, start, p, trials)
    _expect_sides(c, beyond=FRONT)
    c.settle()
    c.recentre()
    c.crawl_until(MIDDLE, may_cross=FRONT + MIDDLE)
    c.recentre()
    c.lean_forward()  # the report's pose 5: middle knees clear of the far corner
    return c.finish()


def _climb_back(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
                params: ClimbParams | None = None, trials: Trials | None = None) -> Motion:
    """Plan stage 3 (see climb_back)."""
    p = params or ClimbParams()
    c = Crawl(robot, "back", joist, start, p, trials)
    _expect_sides(c, beyond=FRONT + MIDDLE)
    c.settle()
    c.recentre()
    c.crawl_until(BACK, may_cross=FRONT + MIDDLE + BACK)
    # clear the joist with the whole body and the back feet on their nominal footholds
    need = c.land_x - float(c.nominal[BACK[0], 0])
    c.p = replace(p, advance=p.clear_advance)  # all feet past the joist: longer cycles
    for _ in range(p.max_cycles):
        if c.plan.body[0] >= need - 1e-9:
            break
        c.cycle(FRONT + MIDDLE + BACK)
    c.p = p
    if c.plan.body[0] < need - 1e-9:
        raise ClimbRefused("back", "could not move the body clear of the joist", kind="crawl")
    b = c.plan.body[0]
    for leg in STEP_ORDER:
        target = c.nominal[leg, :2] + np.array([b, 0.0])
        if np.linalg.norm(target - c.plan.feet[leg][:2]) > 1e-6:
            reason = c.step(leg, target, cross=False)
            if reason:
                raise c.refuse(f"cannot reset {LEG_NAMES[leg]}: {reason}")
    reason = c.body_to(b, 0.0, robot.stance.height)
    if reason is not None:
        raise c.refuse(f"cannot lower the body to the stand height: {reason}")
    return c.finish()


def climb_front(robot: RobotModel, joist: JoistGeometry, start: np.ndarray | None = None,
                params: ClimbParams | None = None) -> Motion:
    """Stage 1: raise the body, crawl up to the joist and bring both front legs over it.

    Expects all six feet before the joist: ``joist.distance`` from about 0.232 m (the front
    feet of the stand pose ``clearance`` before the near face) to ``max_start_distance``
    (0.45 m; the crawl closes the gap). Ends standing, front feet past the far face, body
    level at the climb height (joist height + half the body + body_clearance, >= 0.12 m)."""
    return with_finer_steps(_climb_front, robot, joist, start, params)


def climb_middle(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
                 params: ClimbParams | None = None) -> Motion:
    """Stage 2: from the end of climb_front, crawl on and bring the middle legs over.

    Expects the front feet past the far face and the others before the near face, so the
    near face lies between the middle and the front feet: ``joist.distance`` within
    ``stage_distance_range(robot, "middle", start, width)``: after climb_front from 0.25 m
    (10 cm high, 4 cm wide) 0.15 m, accepted 0.055-0.204 m. Ends
    standing with front and middle feet past the joist, body level at the climb height and
    leaned ``lean_forward`` m forward."""
    return with_finer_steps(_climb_middle, robot, joist, start, params)


def climb_back(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
               params: ClimbParams | None = None) -> Motion:
    """Stage 3: from the end of climb_middle, bring the back legs over, carry the body clear
    of the joist and reset to the stand pose (body at the robot file's stand height).

    Expects front and middle feet past the far face and the back feet before the near face:
    the near face lies between the back and the middle feet, ``joist.distance`` within
    ``stage_distance_range(robot, "back", start, width)``: under or behind the body centre,
    -0.03 m after the two stages before from 0.25 m, accepted -0.187..0.024 m."""
    return with_finer_steps(_climb_back, robot, joist, start, params)


def climb(robot: RobotModel, joist: JoistGeometry, start: np.ndarray | None = None,
          params: ClimbParams | None = None) -> list[Motion]:
    """The three stages for a scripted run, each stage's distance taken from the commanded
    displacement of the ones before (what the tree would re-measure)."""
    first = climb_front(robot, joist, start, params)
    moved = first.displacement(first.duration).x
    second = climb_middle(robot, replace(joist, distance=joist.distance - moved), first.end,
                          params)
    moved += second.displacement(second.duration).x
    third = climb_back(robot, replace(joist, distance=joist.distance - moved), second.end,
                       params)
    return [first, second, third]


def stage_function(stage: str) -> Callable[..., Motion]:
    """climb_front / climb_middle / climb_back by stage name."""
    if stage not in STAGES:
        raise ValueError(f"stage: expected one of {', '.join(STAGES)}, found '{stage}'")
    return {"front": climb_front, "middle": climb_middle, "back": climb_back}[stage]

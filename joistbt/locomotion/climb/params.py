"""The climb's margins, speeds and step sizes in one place."""

from __future__ import annotations

import math
from dataclasses import dataclass

from joistbt.locomotion.params import BODY_PRESS


@dataclass(frozen=True)
class ClimbParams:
    """Margins (m), speeds and step sizes of the climb; tune here, not in the planner."""

    clearance: float = 0.02  # swinging foot to the joist box
    # a crossing swing rises and descends this far from the faces: 1 cm more than the check
    # needs, for the joist estimate's error (about 1 cm near the joist, docs/perception.md)
    cross_clearance: float = 0.03
    leg_clearance: float = 0.006  # every femur and tibia surface to the joist box
    body_clearance: float = 0.015  # body box to the joist box
    stability_margin: float = 0.02  # CoM inside the standing feet's polygon
    behind_margin: float = 0.035  # a foot waiting before the joist: centre this far from it
    land_margin: float = 0.07  # a foot landing past the joist: centre this far from it
    # (5 cm: a back foot landing 3.5 cm past a joist estimated 1.2 cm short of its true
    # place stood on the far edge in the simulator and the front legs dragged after it;
    # 7 cm since: the back stage starts on a joist last seen ~1 m of dead reckoning ago,
    # 2-3 cm off in paper-test-5, where a right back foot came down on the joist top; the
    # crossing path also drops vertically onto the foothold, see _cross_path)
    # (land_margin, middle_land_margin) pairs tried when those find no way over: nearer
    # footholds past a wide or high joist
    retry_land_margins: tuple[tuple[float, float], ...] = ((0.05, 0.07), (0.035, 0.05))
    # the front feet too (5 cm until the Dantzig solver: paper-test-5 starts its climb on a
    # joist dead-reckoned 2.3 cm nearer and 2 deg off its true place, and front tibias
    # landing 5 cm past it leaned on its far corner)
    front_land_margin: float = 0.07
    middle_land_margin: float = 0.07  # ... and the middle feet (slack for the back stage)
    # a crossing swing rises this much above top + cross_clearance, the first apex the leg
    # reaches; 0.0 added plans 10 cm wide joists (docs/locomotion.md, known limits)
    cross_apexes: tuple[float, ...] = (0.02,)
    floor_lift: float = 0.03  # foot lift of a step on the floor
    min_body_height: float = 0.12  # body height while climbing, at least
    advance: float = 0.05  # body travel per crawl cycle
    retry_advances: tuple[float, ...] = (0.03,)  # ... tried when the default finds no
    # way over (each a new plan of the stage: more body positions to cross from)
    settle_press: float = BODY_PRESS  # m body press at each stage's start (see settle)
    max_yaw: float = math.radians(10.0)  # rad of residual joist yaw accepted (swept box)
    half_span: float = 0.30  # m: lateral reach of feet and legs the swept box must cover
    lean_forward: float = 0.03  # body forward at the end of the middle stage (pose 5)
    clear_advance: float = 0.08  # ... once every foot is past the joist (stage 3's walk-off)
    step_threshold: float = 0.025  # a foot this close to its ideal foothold does not step
    cross_time: float = 1.6  # s of a swing over the joist (shorter, the compliant servos
    # lag a back foot's long swing by ~4 cm and it comes down on the joist top)
    step_time: float = 0.45  # s of a step on the floor
    body_speed: float = 0.05  # m/s mean of body moves during the climb
    lean_extra: float = 0.008  # lean this much further than the margin strictly needs
    max_cycles: int = 14  # crawl cycles per stage before giving up
    max_start_distance: float = 0.45  # climb_front refuses a joist farther than this
    max_width: float = 0.14  # m: wider is refused (10 cm high: front plans 0.13, not 0.15)
    cross_out: tuple[float, ...] = (0.0, 0.03, 0.05, 0.07)  # sideways arcs tried over the top
    wait_widen: float = 0.04  # m sideways for a front foot waiting to cross
    cross_window: float = 0.15  # try crossing once the ideal foothold is this near past it
    cross_pitch: tuple[float, ...] = (0.12, 0.22)  # rad of hip-raising pitch tried
    max_static_torque: float = 1.2  # N m: estimated static servo load allowed (2/3 of stall)
    load_share_factor: float = 2.0  # each standing foot may carry 2x an even share (statics)

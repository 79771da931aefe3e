"""Periodic gaits on flat floor: walk straight, turn in place, sidestep.

A gait is a sequence of equal phases; in each phase one group of legs swings while
the body moves at constant speed (half a phase's travel to speed up at the start and
to slow down at the end). A swinging foot lands where it will be centred under its
mount during the stance that follows, so the walk ends on the nominal footprint.
Groups: tripod = two groups of three (the report's ``move_straight``), ripple = three
diagonal pairs, wave = one leg at a time (five feet down: the slow, safe one).
"""

from __future__ import annotations

import math

import numpy as np

from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.params import GaitParams, PoseParams
from joistbt.locomotion.plan import Planner
from joistbt.locomotion.stance import body_time, infer_stance, resolve_start, stand_feet

_L = {name: k for k, name in enumerate(LEG_NAMES)}
GAITS: dict[str, tuple[tuple[int, ...], ...]] = {
    "tripod": ((_L["left_front"], _L["right_middle"], _L["left_back"]),
               (_L["right_front"], _L["left_middle"], _L["right_back"])),
    "ripple": ((_L["left_front"], _L["right_back"]), (_L["right_middle"], _L["left_back"]),
               (_L["right_front"], _L["left_middle"])),
    "wave": tuple((_L[n],) for n in ("right_back", "right_middle", "right_front",
                                     "left_back", "left_middle", "left_front")),
}


def gait_groups(gait: str) -> tuple[tuple[int, ...], ...]:
    """The leg groups (indices) swinging in turn; a clear error for an unknown gait name."""
    if gait not in GAITS:
        raise ValueError(f"gait: expected one of {', '.join(GAITS)}, found '{gait}'")
    return GAITS[gait]


def _pose_at(base: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Feet ``local`` (6, 3) in a body-footprint frame at planar pose ``base`` (x, y, yaw)."""
    c, s = math.cos(base[2]), math.sin(base[2])
    out = local.copy()
    out[:, 0] = base[0] + c * local[:, 0] - s * local[:, 1]
    out[:, 1] = base[1] + s * local[:, 0] + c * local[:, 1]
    return out


def swing_path(p0: np.ndarray, p1: np.ndarray, lift: float) -> list[np.ndarray]:
    """Waypoints of a flat-floor step from ``p0`` to ``p1``: up, across at ``lift`` above the
    higher end, down (corners cut at a quarter of the travel)."""
    top = max(p0[2], p1[2]) + lift
    a = p0 + 0.25 * (p1 - p0)
    b = p0 + 0.75 * (p1 - p0)
    return [np.array([a[0], a[1], top]), np.array([b[0], b[1], top]), p1]


def periodic(robot: RobotModel, name: str, delta: tuple[float, float, float],
             per_cycle: float, start: np.ndarray | None, gait: str,
             params: GaitParams | None = None, plan: Planner | None = None) -> Motion:
    """A gait moving the body by ``delta`` = (dx, dy, dyaw) in its start frame, with at most
    ``per_cycle`` of the dominant component per full cycle."""
    p = params or GaitParams()
    groups = gait_groups(gait)
    if plan is None:
        q0 = resolve_start(robot, start)
        body, feet, _ = infer_stance(robot, q0)
        plan = Planner(robot, name, body, feet, start_joints=q0)
        level = np.array([0.0, 0.0, body[2], 0.0, 0.0, 0.0])
        if not np.allclose(body, level, atol=1e-9):
            plan.move(body_time(PoseParams(), body, level), body=level)
    d = np.asarray(delta, dtype=float)
    size = float(np.max(np.abs(d)))
    nominal = stand_feet(robot)
    if size < 1e-9:
        plan.hold(PoseParams().min_phase_time)
        return plan.build()
    g = len(groups)
    # phases: first and last move half a phase's travel, no phase more than per_cycle / g;
    # at least one per group so every foot ends on the nominal footprint
    n_phases = max(g, math.ceil(size / (per_cycle / g) - 1e-9) + 1)
    step = d / (n_phases - 1)  # travel of a full-speed phase
    travel = np.array([0.5 if k in (0, n_phases - 1) else 1.0 for k in range(n_phases)])
    bounds = np.vstack([np.zeros(3), np.cumsum(travel[:, None] * step[None], axis=0)])
    base0 = np.array([plan.body[0], plan.body[1], plan.body[5]])
    bounds = bounds + base0  # start frame is base_footprint: add the current planar pose
    phase_t = p.cycle_time / 2.0  # one swing lasts half a tripod cycle, whatever the gait
    height = plan.body[2]
    swing_phase = {leg: [k for k in range(n_phases) if leg in groups[k % g]] for leg in range(6)}
    for k in range(n_phases):
        swings = {}
        for leg in groups[k % g]:
            later = [j for j in swing_phase[leg] if j > k]
            # centre the stance that follows (or land on the final footprint if it lasts to the end)
            mid_base = 0.5 * (bounds[k + 1] + bounds[later[0]]) if later else bounds[-1]
            target = _pose_at(mid_base, nominal)[leg]
            swings[leg] = swing_path(plan.feet[leg], target, p.step_height)
        body = np.array([bounds[k + 1][0], bounds[k + 1][1], height, 0.0, 0.0, bounds[k + 1][2]])
        profile = "accel" if k == 0 else "decel" if k == n_phases - 1 else "linear"
        if n_phases == 1:
            profile = "smooth"
        plan.move(phase_t, body=body, swings=swings, body_profile=profile)
    settle(plan, p.settle_press, p.settle_time)
    return plan.build()


def settle(plan: Planner, press: float, duration: float) -> None:
    """Raise the body ``press`` m over planted feet and lower it back within ``plan``, so all
    six feet are on the floor again after a walk (``params.BODY_PRESS``)."""
    if press <= 0:
        return
    up = plan.body.copy()
    back = plan.body.copy()
    up[2] += press
    plan.move(duration, body=up)
    plan.move(duration, body=back)


def walk(robot: RobotModel, distance: float, start: np.ndarray | None = None,
         gait: str = "tripod", params: GaitParams | None = None) -> Motion:
    """Walk ``distance`` m straight ahead (negative: backwards) with the given gait."""
    p = params or GaitParams()
    return periodic(robot, f"walk {distance:+.3f} m", (distance, 0.0, 0.0),
                    _per_cycle(p.stride, gait), start, gait, p)


def turn(robot: RobotModel, angle: float, start: np.ndarray | None = None,
         gait: str = "tripod", params: GaitParams | None = None) -> Motion:
    """Turn in place by ``angle`` rad, counter-clockwise positive."""
    p = params or GaitParams()
    return periodic(robot, f"turn {math.degrees(angle):+.1f} deg", (0.0, 0.0, angle),
                    _per_cycle(p.turn_per_cycle, gait), start, gait, p)


def sidestep(robot: RobotModel, distance: float, start: np.ndarray | None = None,
             gait: str = "tripod", params: GaitParams | None = None) -> Motion:
    """Step sideways by ``distance`` m, positive to the left (+Y)."""
    p = params or GaitParams()
    return periodic(robot, f"sidestep {distance:+.3f} m", (0.0, distance, 0.0),
                    _per_cycle(p.sidestep_per_cycle, gait), start, gait, p)


def _per_cycle(per_tripod_cycle: float, gait: str) -> float:
    """Body travel per cycle for ``gait`` giving each foot the same travel under the body
    during its stance as the tripod has (a foot is down for g-1 of the g phases)."""
    g = len(gait_groups(gait))
    return per_tripod_cycle / 2.0 * g / (g - 1)

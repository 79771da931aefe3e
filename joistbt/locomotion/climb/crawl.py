"""The crawl search: one climb stage's planner state, its trial steps and crawl cycles.

One foot is in the air at a time and five carry the body; every trial move is solved by
IK and checked (``rules.check_sample_set``) before it is kept, and outcomes are remembered
so a retried stage does not solve the same move twice.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from joistbt.locomotion.clearance import Box2D
from joistbt.locomotion.climb.joist import ClimbRefused, JoistGeometry, check_joist
from joistbt.locomotion.climb.legs import BACK, FRONT, MIDDLE, MIRRORED_ORDER, STEP_ORDER
from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.climb.rules import check_sample_set, leg_clearances
from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.ik import KinematicsError
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.plan import Planner
from joistbt.locomotion.stability import centre_of_mass, convex_hull, polygon_margin
from joistbt.locomotion.stance import infer_stance, resolve_start, stand_feet

# trial outcomes by Crawl._trial_key: the reason it was refused (None: kept) and the phases
# it added (None when refused)
Trials = dict[tuple[Any, ...], tuple[str | None, tuple[Any, ...] | None]]


class Crawl:
    """The climb planner's state: a Planner, the joist box and the rules for footholds."""

    def __init__(self, robot: RobotModel, stage: str, joist: JoistGeometry,
                 start: np.ndarray | None, params: ClimbParams,
                 trials: Trials | None = None) -> None:
        self.robot = robot
        self.trials = {} if trials is None else trials  # see attempt
        self.leans: dict[tuple[Any, ...], tuple[float, float, float] | str | None] = {}
        self.cycles = 0  # crawl cycles planned (the step order alternates)
        self.stage = stage
        self.joist = joist
        self.p = params
        self.height = check_joist(robot, stage, joist, params)
        q0 = resolve_start(robot, start)
        body, feet, _ = infer_stance(robot, q0)
        self.plan = Planner(robot, f"climb_{stage}", body, feet, start_joints=q0)
        if abs(joist.yaw) > params.max_yaw + 1e-12:
            raise self.refuse(f"joist yaw {math.degrees(joist.yaw):.1f} deg is more than "
                              f"{math.degrees(params.max_yaw):.1f} deg: turn square to it first")
        near, far = joist.swept(params.half_span)
        self.box = Box2D(near, far, 0.0, joist.height)
        self.near, self.far = near, far
        self.nominal = stand_feet(robot)
        self.wait_x = near - params.behind_margin  # furthest foothold before it
        self.land_x = far + params.land_margin  # nearest foothold past it
        self.front_land_x = far + params.front_land_margin
        self.middle_land_x = far + params.middle_land_margin
        self.start_clearances: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # --- queries -------------------------------------------------------------------------
    def beyond(self, leg: int) -> bool:
        return bool(self.plan.feet[leg][0] > self.far)

    def refuse(self, reason: str) -> ClimbRefused:
        return ClimbRefused(self.stage, reason)

    def violation(self, m: Motion) -> str | None:
        """What a trial breaks (clearance, stability, torque), or None when it is acceptable."""
        if self.start_clearances is None:  # the first trial starts where the stage does
            foot, femur, tibia, _ = leg_clearances(self.robot, m, self.box)
            self.start_clearances = (foot[0], femur[0], tibia[0])
        return check_sample_set(self.robot, m, self.box, self.p, self.start_clearances)

    def attempt(self, duration: float, **move: Any) -> str | None:
        """Add the phase ``plan.move(duration, **move)``; keep it if IK and checks pass, else
        roll back and return the reason.

        Outcomes are remembered by the planner's state and the move (the crawl tries the same
        body moves again for each foothold, and a retried stage starts as the first did)."""
        key = self._trial_key(duration, move)
        known = self.trials.get(key)
        if known is not None:
            reason, added = known
            if added is not None:
                self.plan.redo(added)
            return reason
        mark = self.plan.checkpoint()
        try:
            self.plan.move(duration, **move)
            reason = self.violation(self.plan.build(since=mark))
        except KinematicsError as exc:
            reason = str(exc)
        self.trials[key] = (reason, None if reason is not None else self.plan.since(mark))
        if reason is not None:
            self.plan.rollback(mark)
        return reason

    def _trial_key(self, duration: float, move: dict[str, Any]) -> tuple[Any, ...]:
        """Everything a trial's outcome depends on: the planner's state, the move, the rules."""
        p = self.p
        args = tuple((name, _frozen(value)) for name, value in sorted(move.items()))
        rules = (p.clearance, p.leg_clearance, p.body_clearance, p.stability_margin,
                 p.max_static_torque, p.load_share_factor)
        return self.plan.state(), self.box, rules, duration, args

    # --- moves ---------------------------------------------------------------------------
    def body_to(self, x: float, y: float = 0.0, h: float | None = None,
                pitch: float = 0.0) -> str | None:
        """Move the body (all feet down) to (x, y), height ``h`` (None keeps it), ``pitch``."""
        b = self.plan.body
        target = np.array([x, y, b[2] if h is None else h, 0.0, pitch, 0.0])
        dist = float(np.linalg.norm(target[:3] - b[:3]))
        tilt = float(np.max(np.abs(b[3:] - target[3:])))
        if dist < 1e-6 and tilt < 1e-9:
            return None
        duration = max(0.3, 1.875 * max(dist / self.p.body_speed, tilt / 0.25))
        return self.attempt(duration, body=target)

    def lean_for(self, leg: int) -> str | None:
        """Shift the body so the CoM is ``stability_margin`` (+ lean_extra) inside the other
        five feet before ``leg`` lifts; nothing if it already is."""
        q = self.plan.last_joints()
        key = (leg, self.plan.body.tobytes(), self.plan.feet.tobytes(), q.tobytes(),
               self.p.stability_margin, self.p.lean_extra)
        if key not in self.leans:  # remembered like the trials (see attempt)
            self.leans[key] = self._lean_target(leg, q)
        target = self.leans[key]
        if target is None or isinstance(target, str):
            return target
        return self.body_to(*target)

    def _lean_target(self, leg: int, q: np.ndarray) -> tuple[float, float, float] | str | None:
        """lean_for's body (x, y, pitch), None when no lean is needed, or why none works."""
        feet = self.plan.feet
        others = np.array([j for j in range(6) if j != leg])
        hull = convex_hull(feet[others, :2])
        need = self.p.stability_margin + self.p.lean_extra
        body = self.plan.body
        com = centre_of_mass(self.robot, body[None], q[None])[0, :2]
        if polygon_margin(hull, com) >= need:
            return None
        centre = hull.mean(axis=0)
        offset = com - body[:2]
        for frac in np.linspace(0.1, 1.0, 10):
            xy = body[:2] + frac * (centre - com)
            if polygon_margin(hull, xy + offset) >= need:
                return float(xy[0]), float(xy[1]), float(body[4])
        return f"cannot lean far enough to lift {LEG_NAMES[leg]}"

    def step(self, leg: int, target: np.ndarray, cross: bool) -> str | None:
        """Lean if needed, then move ``leg``'s foot to ``target`` (x, y) on the floor.

        A crossing swing tries wider arcs (the foot out sideways over the joist, where the
        leg reaches the height with its femur inside its limits), then body postures that
        lift the crossing leg's hip: higher, and pitched (nose up for a front leg, tail up
        for a back leg), as the report's robot leans while a pair of legs is in the air."""
        goal = np.array([target[0], target[1], 0.0])
        if not cross:
            return self._swing(leg, [self._floor_path(leg, goal)], self.p.step_time, stops=False)
        first = None
        sign = -1.0 if leg in FRONT else 1.0 if leg in BACK else 0.0
        for height, pitch in self._postures(sign):
            mark = self.plan.checkpoint()
            b = self.plan.body
            if abs(height - b[2]) > 1e-9 or abs(pitch - b[4]) > 1e-9:
                reason = self.body_to(b[0], b[1], height, pitch)
                if reason is not None:
                    first = first or f"posture {height:.3f} m, pitch {pitch:+.2f} rad: {reason}"
                    continue
            reason = self._swing(leg, [self._cross_path(leg, goal, out, apex)
                                       for apex in self.p.cross_apexes
                                       for out in self.p.cross_out], self.p.cross_time,
                                 stops=True)
            if reason is None:
                return None
            self.plan.rollback(mark)
            first = first or reason
        return first

    def _postures(self, sign: float) -> list[tuple[float, float]]:
        top = self.robot.max_body_height
        out = [(self.height, 0.0)]
        if top > self.height + 1e-9:
            out.append((top, 0.0))
        if sign:
            out += [(h, sign * a) for a in self.p.cross_pitch for h in dict.fromkeys(
                (self.height, top))]
        return out

    def _swing(self, leg: int, paths: list[list[np.ndarray]], duration: float,
               stops: bool) -> str | None:
        mark = self.plan.checkpoint()
        reason = self.lean_for(leg)
        if reason is not None:
            return reason
        first = None
        for path in paths:
            reason = self.attempt(duration, swings={leg: path}, swing_stops=stops)
            if reason is None:
                return None
            first = first or reason
        self.plan.rollback(mark)
        return first

    def _floor_path(self, leg: int, goal: np.ndarray) -> list[np.ndarray]:
        foot = self.plan.feet[leg]
        top = self.p.floor_lift
        a, b = foot + 0.25 * (goal - foot), foot + 0.75 * (goal - foot)
        return [np.array([a[0], a[1], top]), np.array([b[0], b[1], top]), goal]

    def _cross_path(self, leg: int, goal: np.ndarray, out: float, apex: float
                    ) -> list[np.ndarray]:
        """Rise while moving up to the near face, across above the top to straight above the
        foothold, and down onto it; ``out`` m sideways (away from the body) while above the
        joist. Every point stays ``cross_clearance`` outside the joist box by construction.
        The descent is vertical so that a joist that lies a few cm farther than believed
        (dead reckoning since it was last seen) cannot take the foot on its top."""
        foot = self.plan.feet[leg]
        top = self.joist.height + self.p.cross_clearance + apex
        gap = self.p.cross_clearance + self.robot.collision.foot_radius + 0.005
        x_up = max(foot[0], self.near - gap)
        x_down = max(goal[0], x_up)
        side = 1.0 if self.robot.legs[leg].y > 0 else -1.0

        def at(x: float) -> np.ndarray:
            f = (x - foot[0]) / max(goal[0] - foot[0], 1e-9)
            p = foot + f * (goal - foot)
            return np.array([x, p[1] + side * out, top])

        return [at(x_up), at(x_down), goal]

    def ideal(self, leg: int, ahead: float) -> np.ndarray:
        """Where ``leg`` would stand under the body moved ``ahead`` m forward."""
        b = self.plan.body
        return self.nominal[leg, :2] + np.array([b[0] + ahead, b[1]])

    def cycle(self, may_cross: tuple[int, ...]) -> list[str]:
        """Body forward one increment (as far as it goes), then each leg steps back to front.
        Returns the reasons trials were refused (for the error message if nothing works)."""
        notes = []
        b = self.plan.body
        moved = False
        for adv in (self.p.advance, self.p.advance / 2):
            for h, pitch in dict.fromkeys(((self.height, 0.0), (float(b[2]), 0.0),
                                           (float(b[2]), float(b[4])))):
                reason = self.body_to(b[0] + adv, 0.0, h, pitch)
                if reason is None:
                    moved = True
                    break
                notes.append(f"body forward {adv:.3f} m: {reason}")
            if moved:
                break
        order = STEP_ORDER if self.cycles % 2 == 0 else MIRRORED_ORDER
        self.cycles += 1
        for leg in order:
            want = self.ideal(leg, self.p.advance / 2)
            foot = self.plan.feet[leg]
            land_x = (self.front_land_x if leg in FRONT else
                      self.middle_land_x if leg in MIDDLE else self.land_x)
            if self.beyond(leg):
                target = np.array([max(want[0], land_x), want[1]])
                if np.linalg.norm(target - foot[:2]) > self.p.step_threshold:
                    reason = self.step(leg, target, cross=False)
                    if reason:
                        notes.append(f"{LEG_NAMES[leg]} step: {reason}")
                continue
            if leg in may_cross and want[0] >= land_x - self.p.cross_window:
                done = False
                for extra in (0.0, 0.02, 0.04, 0.06):
                    target = np.array([max(want[0], land_x) + extra, want[1]])
                    reason = self.step(leg, target, cross=True)
                    if reason is None:
                        done = True
                        break
                    notes.append(f"{LEG_NAMES[leg]} over the joist: {reason}")
                if done:
                    continue
            # waiting before the joist: wider, so the body can come further over the foot
            wide = want[1] + (self.p.wait_widen if leg in FRONT else 0.0) * np.sign(want[1])
            target = np.array([min(want[0], self.wait_x), wide])
            if np.linalg.norm(target - foot[:2]) > self.p.step_threshold:
                reason = self.step(leg, target, cross=False)
                if reason:
                    notes.append(f"{LEG_NAMES[leg]} step: {reason}")
        return notes

    def crawl_until(self, legs: tuple[int, ...], may_cross: tuple[int, ...]) -> None:
        """Crawl cycles until every leg in ``legs`` stands past the joist."""
        notes: list[str] = []
        for _ in range(self.p.max_cycles):
            if all(self.beyond(j) for j in legs):
                return
            before = self.plan.time
            notes = self.cycle(may_cross)
            if self.plan.time == before:
                break  # nothing could move: every further cycle would try the same again
        if not all(self.beyond(j) for j in legs):
            which = ", ".join(LEG_NAMES[j] for j in legs if not self.beyond(j))
            last = "; ".join(notes[-3:]) or "no step was possible"
            raise ClimbRefused(self.stage, f"could not bring {which} over the joist in "
                               f"{self.p.max_cycles} crawl cycles ({last})", kind="crawl")

    def settle(self) -> None:
        """Press the body up ``settle_press`` and back so all six feet carry it (BODY_PRESS);
        skipped where a leg resting near the joist leaves no room for the press."""
        b = self.plan.body
        if self.p.settle_press > 0:
            x, y, h, pitch = float(b[0]), float(b[1]), float(b[2]), float(b[4])
            if self.body_to(x, y, h + self.p.settle_press, pitch) is None:
                reason = self.body_to(x, y, h, pitch)
                if reason is not None:
                    raise self.refuse(f"cannot settle the body: {reason}")

    def lean_forward(self) -> None:
        """Move the body forward over planted feet as far as the checks allow (up to
        ``lean_forward`` m): leg segments past the joist stand clear of its far corner."""
        b = self.plan.body
        for ahead in (self.p.lean_forward, self.p.lean_forward * 0.6, self.p.lean_forward * 0.3):
            if self.body_to(float(b[0]) + ahead, 0.0) is None:
                return

    def recentre(self) -> None:
        """Reset the body: level, centred in y, at the climb height (or as high as needed)."""
        first = None
        for h in dict.fromkeys((self.height, float(self.plan.body[2]), self.robot.max_body_height)):
            reason = self.body_to(self.plan.body[0], 0.0, h)
            if reason is None:
                return
            first = first or reason
        raise self.refuse(f"cannot reset the body: {first}")

    def finish(self) -> Motion:
        try:
            return self.plan.build()
        except KinematicsError as exc:  # every phase was solved on trial; kept for safety
            raise self.refuse(str(exc)) from None


def _frozen(value: object) -> object:
    """A hashable stand-in for a move argument: arrays and paths by their values' bytes."""
    if isinstance(value, dict):
        return tuple((k, _frozen(v)) for k, v in value.items())
    if isinstance(value, (list, tuple, np.ndarray)):
        a = np.asarray(value, dtype=float)
        return a.shape, a.tobytes()
    return value

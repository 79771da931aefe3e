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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from joistbt.locomotion.clearance import (
    Box2D,
    body_box_distances,
    point_box_distance,
    segment_box_distance,
)
from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.ik import KinematicsError
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.params import BODY_PRESS
from joistbt.locomotion.plan import Planner
from joistbt.locomotion.refusal import MotionRefused
from joistbt.locomotion.stability import (
    centre_of_mass,
    centre_of_mass_of_points,
    convex_hull,
    leg_points_in_plan,
    margins,
    polygon_margin,
)
from joistbt.locomotion.stance import infer_stance, resolve_start, stand_feet
from joistbt.locomotion.statics import torques_of_points

_L = {name: k for k, name in enumerate(LEG_NAMES)}
FRONT = (_L["left_front"], _L["right_front"])
MIDDLE = (_L["left_middle"], _L["right_middle"])
BACK = (_L["left_back"], _L["right_back"])
STEP_ORDER = (_L["right_back"], _L["left_back"], _L["right_middle"], _L["left_middle"],
              _L["right_front"], _L["left_front"])
# the same back to front, left before right: crawl cycles alternate the two, as a fixed side
# first turned the body a few degrees one way over a stage
MIRRORED_ORDER = (_L["left_back"], _L["right_back"], _L["left_middle"], _L["right_middle"],
                  _L["left_front"], _L["right_front"])
STAGES = ("front", "middle", "back")


class ClimbRefused(MotionRefused):
    """The joist cannot be climbed from here: ``reason`` says why (too high, out of range...)."""

    exit_code = 1

    def __init__(self, stage: str, reason: str, kind: str = "geometry") -> None:
        self.stage = stage
        self.reason = reason
        self.kind = kind  # geometry (out of range, too high) or crawl (no way over found)
        super().__init__(f"climb {stage}: {reason}")


@dataclass(frozen=True)
class JoistGeometry:
    """A joist ahead: ``distance`` from base_footprint to its near face along +X, its
    ``height`` (top above the floor) and ``width`` (near to far face), all in m; ``yaw``
    (rad, the detector's sign) is what is left of its angle after the robot squared up.

    With a yaw the planner treats the joist as the box it sweeps across the robot's width
    (``swept``): conservative, and exact at yaw 0."""

    distance: float
    height: float
    width: float = 0.04
    yaw: float = 0.0

    @property
    def far(self) -> float:
        return self.distance + self.width

    def swept(self, half_span: float) -> tuple[float, float]:
        """Near and far x of the joist over lateral offsets within +/-``half_span`` m."""
        ext = half_span * abs(math.tan(self.yaw))
        return self.distance - ext, self.far + ext

    def faces_at(self, y: float) -> tuple[float, float]:
        """Near and far x of the joist at lateral offset ``y`` (m): its faces where a foot
        standing there meets them (counter-clockwise yaw brings the +y end nearer)."""
        near = self.distance - y * math.tan(self.yaw)
        return near, near + self.width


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
    apex: float = 0.02  # a crossing swing rises this much above top + clearance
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
    cross_out: tuple[float, ...] = (0.0, 0.03, 0.05, 0.07)  # sideways arcs tried over the top
    wait_widen: float = 0.04  # m sideways for a front foot waiting to cross
    cross_window: float = 0.15  # try crossing once the ideal foothold is this near past it
    cross_pitch: tuple[float, ...] = (0.12, 0.22)  # rad of hip-raising pitch tried
    max_static_torque: float = 1.2  # N m: estimated static servo load allowed (2/3 of stall)
    load_share_factor: float = 2.0  # each standing foot may carry 2x an even share (statics)


def climb_body_height(robot: RobotModel, joist: JoistGeometry, params: ClimbParams) -> float:
    """Body height that carries the body box ``body_clearance`` over the joist top."""
    return max(params.min_body_height,
               joist.height + robot.body.thickness / 2.0 + params.body_clearance)


def _check_joist(robot: RobotModel, stage: str, joist: JoistGeometry,
                 params: ClimbParams) -> float:
    if not (joist.height > 0 and joist.width > 0):
        raise ClimbRefused(stage, f"joist height and width must be positive, found height "
                           f"{joist.height:.3f} m, width {joist.width:.3f} m")
    h = climb_body_height(robot, joist, params)
    if h > robot.max_body_height + 1e-9:
        raise ClimbRefused(
            stage, f"joist too high: {joist.height:.3f} m needs the body at {h:.3f} m to clear "
            f"it by {params.body_clearance:.3f} m, above the robot's maximum body height "
            f"{robot.max_body_height:.3f} m (highest climbable: "
            f"{robot.max_body_height - robot.body.thickness / 2 - params.body_clearance:.3f} m)")
    return h


class _Crawl:
    """The climb planner's state: a Planner, the joist box and the rules for footholds."""

    def __init__(self, robot: RobotModel, stage: str, joist: JoistGeometry,
                 start: np.ndarray | None, params: ClimbParams,
                 trials: dict | None = None) -> None:
        self.robot = robot
        self.trials = {} if trials is None else trials  # see attempt
        self.leans: dict = {}  # see lean_for
        self.cycles = 0  # crawl cycles planned (the step order alternates)
        self.stage = stage
        self.joist = joist
        self.p = params
        self.height = _check_joist(robot, stage, joist, params)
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

    def attempt(self, duration: float, **move) -> str | None:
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

    def _trial_key(self, duration: float, move: dict) -> tuple:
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
            reason = self._swing(leg, [self._cross_path(leg, goal, out)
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

    def _cross_path(self, leg: int, goal: np.ndarray, out: float) -> list[np.ndarray]:
        """Rise while moving up to the near face, across above the top to straight above the
        foothold, and down onto it; ``out`` m sideways (away from the body) while above the
        joist. Every point stays ``cross_clearance`` outside the joist box by construction.
        The descent is vertical so that a joist that lies a few cm farther than believed
        (dead reckoning since it was last seen) cannot take the foot on its top."""
        foot = self.plan.feet[leg]
        top = self.joist.height + self.p.cross_clearance + self.p.apex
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


START_SLACK = 2e-4  # m: a leg back where the stage began measures this much nearer (IK)


def leg_clearances(robot: RobotModel, m: Motion, box: Box2D
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per sample and leg (N, 6): foot sphere, femur and tibia surface distances (m) to the
    joist ``box``; and the leg points (N, 6, 4, 3) they were measured on."""
    col = robot.collision
    pts = leg_points_in_plan(robot, m.body, m.positions)  # (N, 6, 4, 3)
    sphere = pts[:, :, 3].copy()
    sphere[..., 2] += col.foot_radius
    side = sphere[..., [0, 2]]
    foot = point_box_distance(box, side.reshape(-1, 2)).reshape(side.shape[:2]) - col.foot_radius
    # femur (femur joint to knee) and tibia (knee to foot sphere) in one call: (N, 6, 2)
    ends = np.stack([pts[:, :, 2], sphere], axis=2)[..., [0, 2]]
    legs = segment_box_distance(box, pts[:, :, 1:3][..., [0, 2]], ends)
    return foot, legs[..., 0] - col.femur_radius, legs[..., 1] - col.tibia_radius, pts


def check_sample_set(robot: RobotModel, m: Motion, box: Box2D, p: ClimbParams,
                     start: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                     ) -> str | None:
    """The first rule a sampled motion breaks near the joist ``box``, or None. Rules: lifted
    foot spheres ``clearance`` from the box, femur and tibia surfaces ``leg_clearance``,
    the body box ``body_clearance``, CoM ``stability_margin`` inside the standing feet,
    static servo torque at most ``max_static_torque``.

    ``start``: the (6,) foot, femur and tibia clearances where the legs stood when the
    stage began (default: the motion's first sample). A leg that stood nearer than its
    margin (its foot landed short of the estimate, which is about 1 cm off) may move from
    there, never nearer; a lifted foot at least ``leg_clearance`` from the box."""
    foot, femur, tibia, pts = leg_clearances(robot, m, box)
    foot0, femur0, tibia0 = start if start is not None else (foot[0], femur[0], tibia[0])
    lifted = ~m.contact
    if lifted.any():
        need = np.maximum(np.minimum(foot0 - START_SLACK, p.clearance), p.leg_clearance)
        short = np.where(lifted, foot - need[None, :], np.inf)
        if short.min() < -1e-9:
            i, j = np.unravel_index(int(np.argmin(short)), short.shape)
            return (f"{LEG_NAMES[j]} foot passes {foot[i, j]:.3f} m from the joist "
                    f"(needs {need[j]:.3f} m)")
    for name, d, d0 in (("femur", femur, femur0), ("tibia", tibia, tibia0)):
        need = np.minimum(d0 - START_SLACK, p.leg_clearance)
        short = d - need[None, :]
        if short.min() < -1e-9:
            i, j = np.unravel_index(int(np.argmin(short)), short.shape)
            return (f"{LEG_NAMES[j]} {name} passes {d[i, j]:.3f} m from the joist "
                    f"(needs {need[j]:.3f} m)")
    d = body_box_distances(robot, box, m.body)
    if d.min() < p.body_clearance - 1e-9:
        return f"body passes {d.min():.3f} m from the joist (needs {p.body_clearance:.3f} m)"
    com = centre_of_mass_of_points(robot, m.body, pts)
    marg = margins(m.feet, m.contact, com[:, :2])
    if marg.min() < p.stability_margin - 1e-9:
        i = int(np.argmin(marg))
        up = ", ".join(LEG_NAMES[j] for j in range(6) if not m.contact[i, j]) or "no leg"
        return (f"stability margin {marg[i]:.3f} m with {up} lifted "
                f"(needs {p.stability_margin:.3f} m)")
    idx = np.arange(0, len(m.times), 10)  # static_torques(robot, m, stride=10, ...)
    tau = torques_of_points(robot, m.body[idx], m.positions[idx], m.contact[idx], pts[idx],
                            com[idx], share_factor=p.load_share_factor)
    if tau.max() > p.max_static_torque + 1e-9:
        j = int(np.unravel_index(int(np.argmax(tau)), tau.shape)[1])
        return (f"{robot.joint_names[j]} would hold {tau.max():.2f} N m "
                f"(allowed {p.max_static_torque:.2f} N m)")
    return None


def beyond_gap(robot: RobotModel, p: ClimbParams) -> float:
    """How far (m) a landed foot's centre must stand past the far face for a stage to start
    from it: its sphere clear by ``leg_clearance``. A foot landed ``land_margin`` past the
    estimate stands a little nearer or farther than planned (the estimate is about 1 cm
    off, the feet slip); one that stays put need not clear the face by a swing's margin."""
    return robot.collision.foot_radius + p.leg_clearance


def _expect_sides(c: _Crawl, beyond: tuple[int, ...]) -> None:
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
                 params: ClimbParams | None = None, trials: dict | None = None) -> Motion:
    """Plan stage 1 (see climb_front)."""
    p = params or ClimbParams()
    c = _Crawl(robot, "front", joist, start, p, trials)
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
                  params: ClimbParams | None = None, trials: dict | None = None) -> Motion:
    """Plan stage 2 (see climb_middle)."""
    p = params or ClimbParams()
    c = _Crawl(robot, "middle", joist, start, p, trials)
    _expect_sides(c, beyond=FRONT)
    c.settle()
    c.recentre()
    c.crawl_until(MIDDLE, may_cross=FRONT + MIDDLE)
    c.recentre()
    c.lean_forward()  # the report's pose 5: middle knees clear of the far corner
    return c.finish()


def _climb_back(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
                params: ClimbParams | None = None, trials: dict | None = None) -> Motion:
    """Plan stage 3 (see climb_back)."""
    p = params or ClimbParams()
    c = _Crawl(robot, "back", joist, start, p, trials)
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


def _with_finer_steps(plan_stage, robot: RobotModel, joist: JoistGeometry,
                      start: np.ndarray | None, params: ClimbParams | None) -> Motion:
    """Plan a stage with the default body advance; if the crawl finds no way over, plan it
    again with each of ``retry_advances`` (other body positions to cross from), then with
    each of ``retry_land_margins`` (nearer footholds past a wide or high joist)."""
    p = params or ClimbParams()
    trials: dict = {}  # shared: each retry starts with the moves the first plan tried
    try:
        return plan_stage(robot, joist, start, p, trials)
    except ClimbRefused as exc:
        if exc.kind != "crawl":
            raise
        first = exc
    tries = [replace(p, advance=a) for a in p.retry_advances]
    for land, middle in p.retry_land_margins:
        tries += [replace(p, land_margin=land, middle_land_margin=middle, advance=a)
                  for a in (p.advance, *p.retry_advances)]
    for q in tries:
        try:
            return plan_stage(robot, joist, start, q, trials)
        except ClimbRefused as exc:
            if exc.kind != "crawl":
                raise
    raise first


def climb_front(robot: RobotModel, joist: JoistGeometry, start: np.ndarray | None = None,
                params: ClimbParams | None = None) -> Motion:
    """Stage 1: raise the body, crawl up to the joist and bring both front legs over it.

    Expects all six feet before the joist: ``joist.distance`` from about 0.232 m (the front
    feet of the stand pose ``clearance`` before the near face) to ``max_start_distance``
    (0.45 m; the crawl closes the gap). Ends standing, front feet past the far face, body
    level at the climb height (joist height + half the body + body_clearance, >= 0.12 m)."""
    return _with_finer_steps(_climb_front, robot, joist, start, params)


def climb_middle(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
                 params: ClimbParams | None = None) -> Motion:
    """Stage 2: from the end of climb_front, crawl on and bring the middle legs over.

    Expects the front feet past the far face and the others before the near face, so the
    near face lies between the middle and the front feet: ``joist.distance`` within
    ``stage_distance_range(robot, "middle", start, width)``: after climb_front from 0.25 m
    (10 cm high, 4 cm wide) 0.15 m, accepted 0.055-0.204 m. Ends
    standing with front and middle feet past the joist, body level at the climb height and
    leaned ``lean_forward`` m forward."""
    return _with_finer_steps(_climb_middle, robot, joist, start, params)


def climb_back(robot: RobotModel, joist: JoistGeometry, start: np.ndarray,
               params: ClimbParams | None = None) -> Motion:
    """Stage 3: from the end of climb_middle, bring the back legs over, carry the body clear
    of the joist and reset to the stand pose (body at the robot file's stand height).

    Expects front and middle feet past the far face and the back feet before the near face:
    the near face lies between the back and the middle feet, ``joist.distance`` within
    ``stage_distance_range(robot, "back", start, width)``: under or behind the body centre,
    -0.03 m after the two stages before from 0.25 m, accepted -0.187..0.024 m."""
    return _with_finer_steps(_climb_back, robot, joist, start, params)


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


def stage_function(stage: str):
    """climb_front / climb_middle / climb_back by stage name."""
    if stage not in STAGES:
        raise ValueError(f"stage: expected one of {', '.join(STAGES)}, found '{stage}'")
    return {"front": climb_front, "middle": climb_middle, "back": climb_back}[stage]


__all__ = ["ClimbParams", "ClimbRefused", "JoistGeometry", "climb", "climb_back",
           "climb_body_height", "climb_front", "climb_middle", "stage_distance_range",
           "stage_function"]

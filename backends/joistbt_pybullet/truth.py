"""Ground truth only a simulator knows: the true pose, falls, and what touched which joist.

Per joist (docs/design.md section 5), judged from the body centre's path sampled at each
``update`` (``joistbt_pybullet.joist_path``): ``crossed`` when the centre last passed the
joist's centre line going away from the start between its ends, with the torso's underside
above its top, and now it and all six feet are beyond the far face; ``gone_around`` the same
with that pass beside an end; walking through the joist counts as neither, and passing back
undoes both. ``time_s``: from the body first within 0.3 m of the joist to all of it beyond the
far face. ``touched_by_body`` when the body (torso, camera or a coxa bracket) ever touched
it; ``shin_contacts`` the number of contact episodes of a femur or tibia with it (a
contact that breaks for less than ``EPISODE_GAP_S`` continues its episode). Contacts
latch: ``step`` after every physics step sees touches shorter than the ``update``
period. ``fell`` latches when roll or pitch passes 45 deg or the torso rests on the
floor or a joist for ``REST_S``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pybullet as p

from joistbt.backend import GroundTruth, JoistTruth
from joistbt.pose import Pose2D
from joistbt.world import Joist
from joistbt_pybullet.joist_path import CLEARANCE_TOL, JoistPath, Passage

__all__ = ["CLEARANCE_TOL", "EPISODE_GAP_S", "Passage", "RobotLinks", "TruthTracker"]

FALL_ANGLE = math.radians(45.0)
EPISODE_GAP_S = 0.1
REST_S = 0.5
# m: beyond the robot's standing extent a leg may reach, for the per-step contact check
REACH_MARGIN = 0.3


@dataclass(frozen=True)
class RobotLinks:
    """PyBullet link indices of the robot's parts (-1 is the torso)."""

    body: tuple[int, ...]
    shins: tuple[int, ...]
    feet: tuple[int, ...]


@dataclass
class _JoistRecord:
    path: JoistPath  # over it, around it, the time with it
    body_id: int
    touched: bool = False
    episodes: int = 0
    last_shin: dict[int, float] = field(default_factory=dict)


def true_footprint(position: np.ndarray, yaw: float) -> Pose2D:
    """``base_footprint`` in world: the body centre projected on the floor, with its yaw."""
    return Pose2D(float(position[0]), float(position[1]), yaw)


def _underside_drop(box_half: tuple[float, float, float] | None,
                    orn: tuple[float, float, float, float]) -> float:
    """How far below the torso's centre its box's surface is, straight down (m)."""
    if box_half is None:
        return 0.0
    x, y, z, w = orn
    # world down in the body frame is minus the rotation matrix's bottom row
    down = (abs(2 * (x * z - w * y)), abs(2 * (y * z + w * x)), abs(1 - 2 * (x * x + y * y)))
    return min(h / d for h, d in zip(box_half, down, strict=True) if d > 1e-9)


class TruthTracker:
    """Watches the body's path, attitude and contacts; ``update`` at the sampling rate,
    ``step`` (optional) after every physics step so that brief contacts are not missed."""

    def __init__(self, client: object, robot: int, links: RobotLinks, floor: int,
                 joists: tuple[Joist, ...], joist_ids: tuple[int, ...],
                 start_xy: tuple[float, float]) -> None:
        self.client = client
        self.robot = robot
        self.links = links
        self.floor = floor
        self._box_half = self._torso_box(client, robot)
        half_length = self._box_half[0] if self._box_half is not None else 0.0
        self.records = [_JoistRecord(JoistPath.facing(j, start_xy, half_length), jid)
                        for j, jid in zip(joists, joist_ids, strict=True)]
        self._paths = tuple(rec.path for rec in self.records)
        self.fell = False
        self.fall_reason = ""
        self._resting_since: float | None = None
        self._torque_peaks: list[float] | None = None
        self._body = set(links.body)
        self._shins = set(links.shins)
        self._by_id = {rec.body_id: rec for rec in self.records}
        # bound once: BulletClient builds a new partial on every attribute lookup
        self._contacts = client.getContactPoints  # type: ignore[attr-defined]
        self._base_pose = client.getBasePositionAndOrientation  # type: ignore[attr-defined]
        self._euler = client.getEulerFromQuaternion  # type: ignore[attr-defined]
        self._link_states = client.getLinkStates  # type: ignore[attr-defined]
        pos, orn = client.getBasePositionAndOrientation(robot)  # type: ignore[attr-defined]
        self._reach = self._standing_extent(pos) + REACH_MARGIN
        self._underside = float(pos[2]) - _underside_drop(self._box_half, orn)
        self._underside_before = self._underside
        self._near: tuple[_JoistRecord, ...] = ()
        self._follow(pos, first=True, stamp=0.0)

    @staticmethod
    def _torso_box(client: object, robot: int) -> tuple[float, float, float] | None:
        """Half extents (m) of the torso's collision box, if it is one box at its centre."""
        shapes = client.getCollisionShapeData(robot, -1)  # type: ignore[attr-defined]
        if len(shapes) != 1 or shapes[0][2] != p.GEOM_BOX or any(
                abs(v) > 1e-6 for v in shapes[0][5]):
            return None
        return tuple(float(d) / 2 for d in shapes[0][3])  # type: ignore[return-value]

    def _standing_extent(self, pos: tuple[float, ...]) -> float:
        """Horizontal distance (m) from the body centre to the robot's farthest part now."""
        c = self.client
        far = 0.0
        for link in range(-1, c.getNumJoints(self.robot)):  # type: ignore[attr-defined]
            lo, hi = c.getAABB(self.robot, link)  # type: ignore[attr-defined]
            for x in (lo[0], hi[0]):
                for y in (lo[1], hi[1]):
                    far = max(far, math.hypot(x - pos[0], y - pos[1]))
        return far

    def _follow(self, pos: tuple[float, ...], first: bool, stamp: float) -> None:
        """Advance each joist's judge to the centre at ``pos``; note the joists within reach."""
        underside = min(self._underside, self._underside_before)
        near = []
        for rec in self.records:
            path = rec.path
            path.follow(stamp, pos[0], pos[1], underside, first=first)
            if path.last_gap <= self._reach:
                near.append(rec)
        self._near = tuple(near)

    def _feet(self) -> list[tuple[float, float]]:
        """The six foot sphere centres now (x, y in world)."""
        return [(s[0][0], s[0][1]) for s in self._link_states(self.robot, list(self.links.feet))]

    def _contact(self, stamp: float, other: int, link: int) -> _JoistRecord | None:
        """Book one contact of robot ``link`` with body ``other``; its joist record, if any."""
        rec = self._by_id.get(other)
        if rec is None:
            return None
        if link in self._body:
            rec.touched = True
        elif link in self._shins:
            last = rec.last_shin.get(link)
            if last is None or stamp - last > EPISODE_GAP_S:
                rec.episodes += 1
            rec.last_shin[link] = stamp
        return rec

    def step(self, stamp: float) -> None:
        """Book the contacts of the physics step just taken with the joists within reach.

        Cheap enough for every step: one contact query per nearby joist, none when the
        robot is far from every joist. Calling it too at ``update`` stamps is harmless.
        """
        robot, contacts, book = self.robot, self._contacts, self._contact
        for rec in self._near:
            for cp in contacts(robot, rec.body_id):
                book(stamp, rec.body_id, cp[3])

    def update(self, stamp: float) -> None:
        """Sample the path, attitude and contacts at ``stamp``."""
        pos, orn = self._base_pose(self.robot)
        self._underside_before = self._underside
        self._underside = float(pos[2]) - _underside_drop(self._box_half, orn)
        self._follow(pos, first=False, stamp=stamp)
        waiting = [path for path in self._paths if path.past_at is None and path.wants_feet()]
        if waiting:  # only while a joist's time runs and the centre is past its far face
            points = [(pos[0], pos[1]), *self._feet()]
            for path in waiting:
                path.feet_at(stamp, points)
        roll, pitch, _ = self._euler(orn)
        if not self.fell and max(abs(roll), abs(pitch)) > FALL_ANGLE:
            tilt = math.degrees(max(abs(roll), abs(pitch)))
            self.fell, self.fall_reason = True, f"tilted {tilt:.0f} deg"
        resting = False
        floor, joists = self.floor, self._by_id
        # one query for all of the robot's contacts: per-joist queries cost a call each
        for cp in self._contacts(bodyA=self.robot):
            other, link = cp[2], cp[3]
            if other not in joists:  # the floor (most contacts: feet) or clutter
                resting = resting or (link == -1 and other == floor)
            else:
                self._contact(stamp, other, link)
                resting = resting or link == -1
        if resting:
            if self._resting_since is None:
                self._resting_since = stamp
            elif not self.fell and stamp - self._resting_since >= REST_S:
                self.fell, self.fall_reason = True, "body resting on the floor or a joist"
        else:
            self._resting_since = None

    def torques(self, efforts: Sequence[float]) -> None:
        """Note the joints' torques (N m) of one sample: the run's peaks are kept."""
        peaks = self._torque_peaks
        if peaks is None:
            self._torque_peaks = [abs(e) for e in efforts]
            return
        for i, e in enumerate(efforts):
            if abs(e) > peaks[i]:
                peaks[i] = abs(e)

    def passages(self, index: int) -> list[Passage]:
        """Every pass of the body centre across joist ``index``'s centre line, in order."""
        return list(self.records[index].path.passages)

    def truth(self, stamp: float) -> GroundTruth:
        """The ground truth now."""
        c = self.client
        pos, orn = c.getBasePositionAndOrientation(self.robot)  # type: ignore[attr-defined]
        roll, pitch, yaw = c.getEulerFromQuaternion(orn)  # type: ignore[attr-defined]
        points = [(float(pos[0]), float(pos[1])), *self._feet()]
        joists = []
        for i, rec in enumerate(self.records):
            path = rec.path
            beyond = path.beyond(points)
            joists.append(JoistTruth(index=i, crossed=path.over and beyond,
                                     touched_by_body=rec.touched, shin_contacts=rec.episodes,
                                     gone_around=path.around and beyond,
                                     time_s=path.time_s()))
        return GroundTruth(stamp=stamp, pose=true_footprint(np.asarray(pos), yaw), roll=roll,
                           pitch=pitch, body_height=float(pos[2]), fell=self.fell, joists=joists,
                           torque_peaks=(tuple(self._torque_peaks)
                                         if self._torque_peaks is not None else None))

"""Ground truth only a simulator knows: the true pose, falls, and what touched which joist.

Per joist (DESIGN.md section 5): ``crossed`` when the body centre and all six feet
are beyond its far face (far from where the robot started); ``touched_by_body``
when the body (torso, camera or a coxa bracket) ever touched it; ``shin_contacts``
the number of contact episodes of a femur or tibia with it (a contact that breaks
for less than ``EPISODE_GAP_S`` continues its episode). ``fell`` latches when roll
or pitch passes 45 deg or the torso rests on the floor or a joist for ``REST_S``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from joistbt.backend import GroundTruth, JoistTruth
from joistbt.pose import Pose2D
from joistbt.world import Joist

FALL_ANGLE = math.radians(45.0)
EPISODE_GAP_S = 0.1
REST_S = 0.5


@dataclass(frozen=True)
class RobotLinks:
    """PyBullet link indices of the robot's parts (-1 is the torso)."""

    body: tuple[int, ...]
    shins: tuple[int, ...]
    feet: tuple[int, ...]


@dataclass
class _JoistRecord:
    joist: Joist
    body_id: int
    normal: np.ndarray  # across the joist, pointing away from the robot's start
    touched: bool = False
    episodes: int = 0
    last_shin: dict[int, float] = field(default_factory=dict)


def true_footprint(position: np.ndarray, yaw: float) -> Pose2D:
    """``base_footprint`` in world: the body centre projected on the floor, with its yaw."""
    return Pose2D(float(position[0]), float(position[1]), yaw)


class TruthTracker:
    """Watches contacts and attitude each time ``update`` is called."""

    def __init__(self, client: object, robot: int, links: RobotLinks, floor: int,
                 joists: tuple[Joist, ...], joist_ids: tuple[int, ...],
                 start_xy: tuple[float, float]) -> None:
        self.client = client
        self.robot = robot
        self.links = links
        self.floor = floor
        self.records = []
        for j, jid in zip(joists, joist_ids, strict=True):
            (ax, ay), _ = j.axes()
            n = np.array([ax, ay])
            if float(n @ (np.array(start_xy) - (j.x, j.y))) > 0:
                n = -n
            self.records.append(_JoistRecord(j, jid, n))
        self.fell = False
        self.fall_reason = ""
        self._resting_since: float | None = None
        self._body = set(links.body)
        self._shins = set(links.shins)
        self._by_id = {rec.body_id: rec for rec in self.records}

    def update(self, stamp: float) -> None:
        """Sample attitude and contacts at ``stamp``."""
        c = self.client
        _, orn = c.getBasePositionAndOrientation(self.robot)  # type: ignore[attr-defined]
        roll, pitch, _ = c.getEulerFromQuaternion(orn)  # type: ignore[attr-defined]
        if not self.fell and max(abs(roll), abs(pitch)) > FALL_ANGLE:
            tilt = math.degrees(max(abs(roll), abs(pitch)))
            self.fell, self.fall_reason = True, f"tilted {tilt:.0f} deg"
        resting = False
        # one query for all of the robot's contacts: per-joist queries cost a call each
        for cp in c.getContactPoints(bodyA=self.robot):  # type: ignore[attr-defined]
            other, link = cp[2], cp[3]
            rec = self._by_id.get(other)
            if rec is None:
                resting = resting or (link == -1 and other == self.floor)
            elif link in self._body:
                rec.touched = True
                resting = resting or link == -1
            elif link in self._shins:
                last = rec.last_shin.get(link)
                if last is None or stamp - last > EPISODE_GAP_S:
                    rec.episodes += 1
                rec.last_shin[link] = stamp
        if resting:
            if self._resting_since is None:
                self._resting_since = stamp
            elif not self.fell and stamp - self._resting_since >= REST_S:
                self.fell, self.fall_reason = True, "body resting on the floor or a joist"
        else:
            self._resting_since = None

    def truth(self, stamp: float) -> GroundTruth:
        """The ground truth now."""
        c = self.client
        pos, orn = c.getBasePositionAndOrientation(self.robot)  # type: ignore[attr-defined]
        roll, pitch, yaw = c.getEulerFromQuaternion(orn)  # type: ignore[attr-defined]
        feet = np.array([s[0][:2] for s in c.getLinkStates(  # type: ignore[attr-defined]
            self.robot, list(self.links.feet))])
        centre = np.asarray(pos[:2])
        joists = []
        for i, rec in enumerate(self.records):
            j = rec.joist
            far = j.width / 2
            beyond = [float(rec.normal @ (pt - (j.x, j.y))) > far for pt in (centre, *feet)]
            joists.append(JoistTruth(index=i, crossed=all(beyond), touched_by_body=rec.touched,
                                     shin_contacts=rec.episodes))
        return GroundTruth(stamp=stamp, pose=true_footprint(np.asarray(pos), yaw), roll=roll,
                           pitch=pitch, body_height=float(pos[2]), fell=self.fell, joists=joists)

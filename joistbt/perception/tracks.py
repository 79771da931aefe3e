"""Joists remembered: every joist seen, kept as a track with an identity in the odometry frame.

A frame shows the joists whose near edges it sees (``DetectionResult.estimates``). Each is
moved into the estimator's odometry frame with the pose its frame was seen from and matched
to the track whose near-edge line it continues: a line's yaw within ``gate_yaw_deg``, the
detection's midpoint within ``gate_offset_m`` of the track's line, and the two edges
overlapping along it. A match updates the track (its estimate becomes the latest detection,
its width the median of the latest widths measured, and the spread of the matched ones is
kept as its uncertainty); no match starts a new track.
Tracks outlive the view: a joist under the camera's blind zone or behind the robot is still
known, so the tree can ask for "the next joist in my path" when no frame shows it. Knows
nothing of py_trees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from joistbt.perception.joist import JoistEstimate, compensate, wrap_half_turn
from joistbt.perception.placement import distance_along_x, in_corridor
from joistbt.pose import Pose2D

ORIGIN = Pose2D(0.0, 0.0, 0.0)
WIDTHS_KEPT = 15  # measured widths a track keeps, latest last


@dataclass(frozen=True)
class JoistTrack:
    """One joist as remembered: ``estimate`` in the odometry frame (as seen from its origin),
    how often and when it was seen (capture stamps, s), and the spread of its detections
    about the track's line (``offset_std_m``, ``yaw_std``, rad; 0 until seen twice)."""

    id: int
    estimate: JoistEstimate
    seen: int
    first_seen: float
    last_seen: float
    offset_std_m: float = 0.0
    yaw_std: float = 0.0
    crossed: bool = False
    # sums of the matched detections' residuals (offset, offset^2, yaw, yaw^2)
    _sums: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    # the latest widths measured (m): a frame whose back edge is hidden measures none
    widths: tuple[float, ...] = ()

    @property
    def width(self) -> float | None:
        """The median of the widths measured (m), None when no frame measured one."""
        return float(np.median(self.widths)) if self.widths else None

    @property
    def confirmed(self) -> bool:
        """Seen in at least two frames: a single frame's reading does not steer the robot."""
        return self.seen >= 2

    def seen_from(self, pose: Pose2D) -> JoistEstimate:
        """The track's estimate in ``base_footprint`` at ``pose`` (odometry frame)."""
        return compensate(self.estimate, ORIGIN, pose)

    def summary(self, pose: Pose2D | None = None) -> dict[str, Any]:
        """The track as the result JSON lists it (seen from ``pose`` when given)."""
        est = self.seen_from(pose) if pose is not None else self.estimate
        return {"id": self.id, "seen": self.seen, "crossed": self.crossed,
                "first_seen_s": round(self.first_seen, 3),
                "last_seen_s": round(self.last_seen, 3),
                "distance_m": round(est.distance, 4), "yaw_deg": round(est.yaw_deg, 2),
                "height_m": round(est.height, 4),
                "width_m": None if est.width is None else round(est.width, 4),
                "offset_std_m": round(self.offset_std_m, 4),
                "yaw_std_deg": round(math.degrees(self.yaw_std), 3)}


def _line(est: JoistEstimate) -> tuple[np.ndarray, np.ndarray, float]:
    """The near edge's start, unit direction and length."""
    a, b = np.array(est.p0), np.array(est.p1)
    d = b - a
    length = float(np.hypot(*d))
    return a, d / max(length, 1e-12), length


def residuals(track: JoistEstimate, detection: JoistEstimate) -> tuple[float, float, float]:
    """How ``detection`` departs from ``track`` (one frame): the offset of its midpoint from
    the track's line (m; positive away from a robot facing the edge, as the normal 90 deg
    left of p0 -> p1 points), the yaw between the two lines (rad), and how far the two
    edges overlap along the track's line (m; negative: the gap between them)."""
    a, d, length = _line(track)
    p, q = np.array(detection.p0), np.array(detection.p1)
    normal = np.array([-d[1], d[0]])
    offset = float(((p + q) / 2.0 - a) @ normal)
    turn = wrap_half_turn(detection.yaw - track.yaw)
    s = sorted([float((p - a) @ d), float((q - a) @ d)])
    overlap = min(length, s[1]) - max(0.0, s[0])
    return offset, turn, overlap


class JoistTracks:
    """The joists seen so far, each a ``JoistTrack``; ``update`` with each frame's detections."""

    def __init__(self, gate_yaw_deg: float = 20.0, gate_offset_m: float = 0.10,
                 gap_m: float = 0.5) -> None:
        """``gap_m``: two collinear edges further apart than this along their line are two
        joists."""
        self.gate_yaw = math.radians(gate_yaw_deg)
        self.gate_offset_m = gate_offset_m
        self.gap_m = gap_m
        self._tracks: dict[int, JoistTrack] = {}
        self._next_id = 1

    @property
    def tracks(self) -> tuple[JoistTrack, ...]:
        """Every track, oldest first."""
        return tuple(self._tracks.values())

    def get(self, track_id: int | None) -> JoistTrack | None:
        return None if track_id is None else self._tracks.get(track_id)

    def to_odometry(self, estimate: JoistEstimate, pose: Pose2D) -> JoistEstimate:
        """``estimate`` (``base_footprint`` at ``pose``) in the odometry frame."""
        return compensate(estimate, pose, ORIGIN)

    def match(self, estimate: JoistEstimate) -> JoistTrack | None:
        """The track ``estimate`` (odometry frame) continues, the closest in offset, or None."""
        best, best_offset = None, math.inf
        for track in self._tracks.values():
            offset, turn, overlap = residuals(track.estimate, estimate)
            if (abs(turn) <= self.gate_yaw and abs(offset) <= self.gate_offset_m
                    and overlap >= -self.gap_m and abs(offset) < best_offset):
                best, best_offset = track, abs(offset)
        return best

    def update(self, estimates: tuple[JoistEstimate, ...] | list[JoistEstimate],
               pose: Pose2D, stamp: float) -> list[int]:
        """Merge one frame's detections (``base_footprint`` at ``pose``); returns the id of the
        track each went to, in order. Two detections of one frame never share a track."""
        ids: list[int] = []
        for est in estimates:
            odom = self.to_odometry(est, pose)
            track = self.match(odom)
            if track is not None and track.id in ids:
                track = None
            ids.append(self._merge(track, odom, stamp).id)
        return ids

    def _merge(self, track: JoistTrack | None, odom: JoistEstimate, stamp: float) -> JoistTrack:
        measured = () if odom.width is None else (odom.width,)
        if track is None:
            track = JoistTrack(self._next_id, odom, 1, stamp, stamp, widths=measured)
            self._next_id += 1
        else:
            offset, turn, _ = residuals(track.estimate, odom)
            s = track._sums
            sums = (s[0] + offset, s[1] + offset * offset, s[2] + turn, s[3] + turn * turn)
            n = track.seen  # residuals so far: one fewer than the detections
            widths = (*track.widths, *measured)[-WIDTHS_KEPT:]
            track = replace(track, estimate=odom, seen=track.seen + 1,
                            last_seen=max(track.last_seen, stamp),
                            offset_std_m=_std(sums[0], sums[1], n),
                            yaw_std=_std(sums[2], sums[3], n), _sums=sums, widths=widths)
        if track.widths:  # the joist keeps its width through frames that miss the back edge
            track = replace(track, estimate=replace(track.estimate, width=track.width))
        self._tracks[track.id] = track
        return track

    def mark_crossed(self, track_id: int | None) -> None:
        """The robot has crossed this joist: it stays known, behind the robot, and is no
        longer anyone's next joist."""
        track = self.get(track_id)
        if track is not None:
            self._tracks[track.id] = replace(track, crossed=True)

    def mark_passed(self, pose: Pose2D, half_width: float) -> list[int]:
        """Mark crossed every track whose near edge lies behind the robot at ``pose`` (its
        line meets the heading behind ``base_footprint``) within the corridor |y| <=
        ``half_width``: after a climb, the joist climbed and any before it. Returns their ids."""
        passed = []
        for track in self._tracks.values():
            if track.crossed:
                continue
            est = track.seen_from(pose)
            (_, y0), (_, y1) = est.p0, est.p1
            if distance_along_x(est) < 0.0 and min(y0, y1) <= half_width \
                    and max(y0, y1) >= -half_width:
                passed.append(track.id)
        for track_id in passed:
            self.mark_crossed(track_id)
        return passed

    def drop(self, track_id: int | None) -> None:
        """Forget a track (its joist was not seen again where it should have been)."""
        if track_id is not None:
            self._tracks.pop(track_id, None)

    def next_in_path(self, pose: Pose2D, half_width: float,
                     exclude: int | None = None) -> JoistTrack | None:
        """The nearest confirmed, uncrossed track whose near edge crosses the corridor
        |y| <= ``half_width`` ahead of the robot at ``pose``."""
        return next_in_path(self.tracks, pose, half_width, exclude)


def next_in_path(tracks: tuple[JoistTrack, ...] | list[JoistTrack], pose: Pose2D,
                 half_width: float, exclude: int | None = None,
                 beyond: float = 0.0) -> JoistTrack | None:
    """The nearest confirmed, uncrossed track (but ``exclude``) whose near edge crosses the
    corridor |y| <= ``half_width`` more than ``beyond`` m ahead of the robot at ``pose``."""
    best, best_x = None, math.inf
    for track in tracks:
        if track.crossed or not track.confirmed or track.id == exclude:
            continue
        est = track.seen_from(pose)
        ahead = distance_along_x(est)
        if ahead > beyond and in_corridor(est, half_width) and ahead < best_x:
            best, best_x = track, ahead
    return best


def gap_beyond(tracks: tuple[JoistTrack, ...] | list[JoistTrack], joist: JoistEstimate,
               track_id: int | None, pose: Pose2D, half_width: float,
               width_m: float = 0.04) -> tuple[JoistTrack, float] | None:
    """The next joist in the path beyond ``joist`` (``base_footprint`` at ``pose``, its track
    ``track_id``) and the floor between them (m, square to ``joist``: from its far face,
    ``width_m`` behind the near edge when unmeasured, to the next one's near edge); None
    when no next joist is known."""
    near = distance_along_x(joist)
    nxt = next_in_path(tracks, pose, half_width, exclude=track_id, beyond=near + 0.02)
    if nxt is None:
        return None
    width = joist.width if joist.width is not None else width_m
    gap = (distance_along_x(nxt.seen_from(pose)) - near) * math.cos(joist.yaw) - width
    return nxt, gap


def clear_behind(tracks: tuple[JoistTrack, ...] | list[JoistTrack], pose: Pose2D,
                 rear_x: float, half_width: float, width_m: float = 0.06) -> float:
    """Floor clear behind the back feet (m; inf when no joist is known behind): from
    ``rear_x`` (the back feet, m along +X in ``base_footprint``, negative) back to the nearest
    face of a known joist across the corridor |y| <= ``half_width``. A crossed joist's
    nearest face is its far one, ``width_m`` (or its measured width) before the near edge
    it was approached by."""
    room = math.inf
    for track in tracks:
        est = track.seen_from(pose)
        (_, y0), (_, y1) = est.p0, est.p1
        if min(y0, y1) > half_width or max(y0, y1) < -half_width:
            continue
        x = distance_along_x(est)
        if track.crossed:
            x += est.width if est.width is not None else width_m
        if x < rear_x:
            room = min(room, rear_x - x)
    return room


def in_box(est: JoistEstimate, x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> bool:
    """Whether ``est``'s near edge (``base_footprint``) passes through the box."""
    (x0, y0), (x1, y1) = est.p0, est.p1
    lo, hi = 0.0, 1.0  # Liang-Barsky: clip the segment's parameter to each slab
    for p0, d, a, b in ((x0, x1 - x0, x_lo, x_hi), (y0, y1 - y0, y_lo, y_hi)):
        if abs(d) < 1e-12:
            if not a <= p0 <= b:
                return False
            continue
        t0, t1 = sorted(((a - p0) / d, (b - p0) / d))
        lo, hi = max(lo, t0), min(hi, t1)
        if lo > hi:
            return False
    return True


def beside(tracks: tuple[JoistTrack, ...] | list[JoistTrack], pose: Pose2D, half_width: float,
           reach_m: float) -> list[JoistTrack]:
    """The uncrossed tracks the robot at ``pose`` has stepped clear of: near edge ahead,
    outside the corridor |y| <= ``half_width``, its nearer end at most ``reach_m`` beyond it
    (a joist just gone around)."""
    out = []
    for track in tracks:
        if track.crossed:
            continue
        est = track.seen_from(pose)
        if distance_along_x(est) <= 0.0 or in_corridor(est, half_width):
            continue
        near_end = min(abs(est.p0[1]), abs(est.p1[1]))
        if near_end <= half_width + reach_m:
            out.append(track)
    return out


def _std(total: float, squares: float, n: int) -> float:
    if n <= 0:
        return 0.0
    mean = total / n
    return math.sqrt(max(0.0, squares / n - mean * mean))

"""The perception pipeline: depth frames and estimated poses in, a compensated estimate out.

Each control period ``update`` polls the backend for a depth frame and reads the state
estimator's pose stream. Without a new frame it only re-expresses the last estimate in
the present pose (cheap); with one it pairs the frame's capture stamp with the nearest
estimated pose (refused beyond 0.2 s, as the report's synchroniser does), turns the
depth into points with the camera pose the estimator gives for that frame, runs the
joist detector and keeps the estimate with the pose it was seen from. The estimate
handed to the tree is always moved by the motion estimated since capture (the report's
J - O). A detection far from the held one (``gate_yaw_deg``, ``gate_distance_m``, the held
one moved to the frame's pose) is kept only when the next detection confirms it: a single
frame that reads a joist's end or a clutter edge as the joist does not steer the robot.
Every joist a frame shows also goes to the tracks (``joistbt.perception.tracks``): when a
climb is done (``forget``) the held joist's track is marked crossed and the next joist in
the path is taken from them, though no frame may show it (at 0.6 m on centre it lies under
the camera's blind zone). Knows nothing of py_trees.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from joistbt.perception.camera import L515_HFOV_DEG, L515_VFOV_DEG, CameraMount, DepthFrame
from joistbt.perception.placement import distance_along_x, in_corridor
from joistbt.perception.state import PerceptionState
from joistbt.perception.tracks import ORIGIN, JoistTracks, next_in_path
from joistbt.pose import StampedPose


@dataclass(frozen=True)
class Detection:
    """One new estimate as it came out of a frame: when it was available and where it was seen."""

    t: float  # backend time when the estimate became available
    stamp: float  # capture stamp of its frame
    estimate: Any  # JoistEstimate in base_footprint at capture
    pose: StampedPose  # the estimated pose paired with the frame
    compensated: Any  # the same estimate moved to the pose at ``t``
    track: int | None = None  # the id of the track it went to


@dataclass
class PipelineStats:
    """Counters for the run record: what the pipeline saw and refused."""

    frames: int = 0
    unpaired: int = 0
    detections: int = 0
    unconfirmed: int = 0  # detections far from the held one that no next frame confirmed
    detect_time_s: float = 0.0
    update_time_s: float = 0.0
    detections_log: list[Detection] = field(default_factory=list)


class PerceptionPipeline:
    """Turns depth frames and estimated poses into a latency-compensated joist estimate.

    ``hold_s``: a frame in which nothing is detected keeps the previous detection (moved
    by the estimated motion) if that detection was captured at most ``hold_s`` earlier; the report's
    detector also misses the joist in single frames (its Appendix A, frames 3-7). Frames
    that could not have seen the held joist (it lies outside their view) never drop it.
    A held joist whose near edge has come closer than where the view's lower border meets
    the floor (plus
    ``blind_margin_m``) and lies across the robot's path (|y| <= ``path_half_width_m``) is
    kept regardless: no frame can see it any more, yet it is still the closest joist, until
    a finished climb calls ``forget``.
    """

    def __init__(self, backend: Any, detector: Any, estimator: Any,
                 mount: CameraMount | None = None,
                 max_pair_gap_s: float = 0.2, hold_s: float = 3.0,
                 blind_margin_m: float = 0.08,
                 path_half_width_m: float = 0.35,
                 gate_yaw_deg: float = 20.0, gate_distance_m: float = 0.10,
                 vfov_deg: float = L515_VFOV_DEG, hfov_deg: float = L515_HFOV_DEG,
                 on_frame: Callable[[DepthFrame, Any, Any], None] | None = None) -> None:
        """``on_frame(frame, analysis, pose)`` sees every processed frame with the detector's
        DetectionResult (None when the frame could not be paired) and its estimated pose.
        ``estimator`` is the StateEstimator the control loop updates (``history``,
        ``latest()``, ``camera_pose(frame)``)."""
        self.backend = backend
        self.detector = detector
        self.estimator = estimator
        self.mount = mount or CameraMount()
        self.max_pair_gap_s = max_pair_gap_s
        self.hold_s = hold_s
        self.blind_margin_m = blind_margin_m
        self.path_half_width_m = path_half_width_m
        self.gate_yaw_deg = gate_yaw_deg
        self.gate_distance_m = gate_distance_m
        self.vfov_deg = vfov_deg
        self.hfov_deg = hfov_deg
        self.on_frame = on_frame
        self.stats = PipelineStats()
        self.tracks = JoistTracks(gate_yaw_deg, gate_distance_m)
        self._last_frame_stamp: float | None = None
        self._last_paired_stamp: float | None = None
        self._paired = False
        self._held: Detection | None = None
        self._candidate: Detection | None = None  # far from the held one, not yet confirmed
        self._state: PerceptionState | None = None

    # -- poses ------------------------------------------------------------------------------
    def _pair(self, stamp: float) -> StampedPose | None:
        from joistbt.perception import pair_with_odometry

        return pair_with_odometry(stamp, self.estimator.history, max_gap=self.max_pair_gap_s)

    # -- update -----------------------------------------------------------------------------
    def update(self) -> PerceptionState:
        """One control period's perception: cheap unless the backend has a new frame."""
        t0 = time.perf_counter()
        try:
            return self._update()
        finally:
            self.stats.update_time_s += time.perf_counter() - t0

    def _update(self) -> PerceptionState:
        from joistbt.perception import compensate, depth_to_points

        now = self.backend.now()
        pose_now = self.estimator.latest()
        frame = self.backend.depth_frame()
        new_frame = frame is not None and (self._last_frame_stamp is None
                                           or frame.stamp > self._last_frame_stamp)
        if new_frame:
            assert frame is not None
            self._last_frame_stamp = frame.stamp
            self.stats.frames += 1
            pose_then = self._pair(frame.stamp)
            self._paired = pose_then is not None
            estimate = analysis = None
            if pose_then is None:
                self.stats.unpaired += 1
            else:
                self._last_paired_stamp = frame.stamp
                t0 = time.perf_counter()
                points = depth_to_points(frame, self.estimator.camera_pose(frame))
                # the frame's scan registration may have corrected the poses since its capture
                pose_then = self._pair(frame.stamp) or pose_then
                pose_now = self.estimator.latest()
                analysis = self.detector.analyse(points, frame.stamp)
                estimate = analysis.estimate
                self.stats.detect_time_s += time.perf_counter() - t0
                blind = self._held_is_blind(pose_then)
                seen = getattr(analysis, "estimates", ()) or (
                    (estimate,) if estimate is not None else ())
                ids = self.tracks.update(seen, pose_then.pose, frame.stamp)
                self._expire_tracks(pose_then, frame.stamp, set(ids))
                if estimate is not None:
                    self.stats.detections += 1
                    track = self.tracks.get(ids[0]) if ids else None
                    if track is not None and track.width is not None:
                        # the width the joist's frames measured, also when this one found
                        # no back edge
                        estimate = replace(estimate, width=track.width)
                    comp = compensate(estimate, pose_then.pose, pose_now.pose) \
                        if pose_now is not None else estimate
                    detection = Detection(now, frame.stamp, estimate, pose_then, comp,
                                          ids[0] if ids else None)
                    self.stats.detections_log.append(detection)
                    if not blind:
                        self._hold(detection)
                elif (self._held is not None and self._held_in_view(pose_then)
                      and frame.stamp - self._held.stamp > self.hold_s):
                    self.tracks.drop(self._held.track)
                    self._held = self._candidate = None
            if self.on_frame is not None:
                self.on_frame(frame, analysis, pose_then)
        joist = None
        if self._held is not None and pose_now is not None:
            joist = compensate(self._held.estimate, self._held.pose.pose, pose_now.pose)
        stamp = self._last_frame_stamp
        paired_stamp = self._last_paired_stamp
        self._state = PerceptionState(
            joist=joist, stamp=stamp,
            age_s=now - stamp if stamp is not None else math.inf,
            paired=self._paired,
            paired_age_s=now - paired_stamp if paired_stamp is not None else math.inf,
            pose=pose_now, new_frame=new_frame, tracks=self.tracks.tracks,
            track_id=self._held.track if self._held is not None else None)
        return self._state

    def _expire_tracks(self, pose: StampedPose, stamp: float, seen: set[int]) -> None:
        """Drop the tracks (but the held one's, whose hold rule is its own, and crossed ones)
        that this frame could have seen and that no frame has seen for ``hold_s``."""
        held = self._held.track if self._held is not None else None
        for track in self.tracks.tracks:
            if (track.id in seen or track.id == held or track.crossed
                    or stamp - track.last_seen <= self.hold_s):
                continue
            if self._in_view(track.seen_from(pose.pose)):
                self.tracks.drop(track.id)

    def _hold(self, detection: Detection) -> None:
        """Keep ``detection`` when it agrees with the held joist, or when it confirms the
        previous frame's detection that did not."""
        held, candidate = self._held, self._candidate
        confirms = candidate is not None and self._agree(candidate, detection)
        if candidate is not None and not confirms:
            self.stats.unconfirmed += 1
        if held is None or confirms or self._agree(held, detection):
            self._held, self._candidate = detection, None
        else:
            self._candidate = detection

    def _agree(self, old: Detection, new: Detection) -> bool:
        """Whether ``old``, moved to the pose ``new`` was seen from, reads as ``new`` within
        the gate (yaw, and distance to the near face's line)."""
        from joistbt.perception import compensate

        moved = compensate(old.estimate, old.pose.pose, new.pose.pose)
        turn = (moved.yaw_deg - new.estimate.yaw_deg + 90.0) % 180.0 - 90.0  # a line's yaw
        return (abs(turn) <= self.gate_yaw_deg
                and abs(moved.distance - new.estimate.distance) <= self.gate_distance_m)

    def _held_is_blind(self, pose: StampedPose) -> bool:
        """Whether the held joist lies between the robot and the camera's view (where no frame
        can see it) at ``pose``: then it stays the closest joist until a climb forgets it."""
        if self._held is None:
            return False
        from joistbt.perception import compensate

        est = compensate(self._held.estimate, self._held.pose.pose, pose.pose)
        ahead = distance_along_x(est)
        if ahead < -0.5:  # long behind the robot: it no longer matters
            self._held = None
            return False
        return (ahead < self.view_near_x + self.blind_margin_m
                and in_corridor(est, self.path_half_width_m))

    def _held_in_view(self, pose: StampedPose) -> bool:
        """Whether any of the held joist's near edge lies where the frame taken at ``pose``
        could see it (inside the crop and the camera's footprint on the floor). A frame that
        could not see it says nothing about it, so only such frames let the hold expire."""
        if self._held is None:
            return False
        from joistbt.perception import compensate

        return self._in_view(compensate(self._held.estimate, self._held.pose.pose, pose.pose))

    def _in_view(self, est: Any) -> bool:
        """Whether any of ``est``'s near edge (``base_footprint`` of a frame) lies inside the
        frame's crop and the camera's footprint on the floor."""
        spec = getattr(self.detector, "spec", None)
        x_far = spec.x_far if spec is not None else self.mount.x + 1.0
        half_lateral = spec.lateral / 2.0 if spec is not None else 0.6
        tan_h = math.tan(math.radians(self.hfov_deg) / 2.0)
        s = np.linspace(0.0, 1.0, 21)[:, None]
        pts = np.asarray(est.p0) * (1.0 - s) + np.asarray(est.p1) * s
        x, y = pts[:, 0], np.abs(pts[:, 1])
        inside = ((x >= self.view_near_x + 0.03) & (x <= x_far - 0.03)
                  & (y <= half_lateral - 0.03) & (y <= (x - self.mount.x) * tan_h))
        return bool(inside.any())

    @property
    def view_near_x(self) -> float:
        """Where the lower border of the camera's view meets the floor (m ahead of the body)."""
        m = self.mount
        low = m.pitch - math.radians(self.vfov_deg) / 2.0
        return m.x + m.height * math.tan(max(0.0, low))

    @property
    def state(self) -> PerceptionState | None:
        """The latest update's result (None before the first update)."""
        return self._state

    def forget(self, beyond_m: float = 0.0) -> None:
        """A climb is done: the joist climbed must not steer the next stage. Every track now
        behind the robot in its path is marked crossed, and the next joist in the path (the
        nearest confirmed track more than ``beyond_m`` ahead: a joist cannot lie under the
        feet the robot stands on) is held instead, if one is known. (The held joist may
        already be the next one: once the climbed joist passed under the body, the joist
        seen beyond took its place.)"""
        self._held = self._candidate = None
        latest = self.estimator.latest()
        if latest is None:
            return
        self.tracks.mark_passed(latest.pose, self.path_half_width_m)
        nxt = next_in_path(self.tracks.tracks, latest.pose, self.path_half_width_m,
                           beyond=beyond_m)
        if nxt is not None:
            seen = StampedPose(nxt.last_seen, ORIGIN)
            self._held = Detection(self.backend.now(), nxt.last_seen, nxt.estimate, seen,
                                   nxt.seen_from(latest.pose), nxt.id)

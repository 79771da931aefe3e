"""One ray-cast test case (a joist ahead of the robot) and how an estimate is scored against it.

Shared by the line-accuracy sweep and the detector comparison, so both score
the same way: yaw, height and near-edge distance errors against the box that
was rendered, and whether the estimate is the joist at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.estimation.floor import floor_camera_pose
from joistbt.perception.camera import CameraIntrinsics, CameraMount
from joistbt.perception.cloud import depth_to_points
from joistbt.perception.joist import DetectionResult, JoistEstimate, wrap_half_turn
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth

# An estimate farther off than this is another line, not a poor measurement of the joist.
MATCH_YAW_DEG = 10.0
MATCH_DISTANCE_M = 0.10


@dataclass(frozen=True)
class Case:
    """A joist whose near face crosses the robot's heading ``ahead`` m in front of
    ``base_footprint`` (the report's "joist at 1 m"), at ``yaw_deg`` (docs/design.md section 2)."""

    ahead: float
    yaw_deg: float
    height: float
    width: float = 0.04
    length: float = 0.83
    lateral: float = 0.0
    seed: int = 0
    pitch_deg: float = 75.0
    resolution: tuple[int, int] = (640, 480)

    def box(self) -> Box:
        yaw = math.radians(self.yaw_deg)
        # Centre: half a width behind the near face, along the across-axis (cos, sin)(yaw).
        cx = self.ahead + (self.width / 2.0) / math.cos(yaw) if abs(math.cos(yaw)) > 1e-6 \
            else self.ahead
        return Box(cx, self.lateral, yaw, self.height, self.width, self.length)

    def true_distance(self) -> float:
        """Perpendicular distance from ``base_footprint`` to the near face's line (m)."""
        return self.box().near_edge_distance()

    def points(self) -> np.ndarray:
        """The case rendered through the L515 model (noise, dropout, reflections) as points."""
        mount = CameraMount(pitch=math.radians(self.pitch_deg))
        frame = render_depth(Scene([self.box()]),
                             intrinsics=CameraIntrinsics.from_fov(*self.resolution),
                             mount=mount, noise=SensorNoise(), seed=self.seed)
        return depth_to_points(frame, floor_camera_pose(frame, mount.transform()))


@dataclass(frozen=True)
class Score:
    """An estimate against the truth: errors in deg and m (NaN when nothing was returned)."""

    detected: bool
    matched: bool
    yaw_err_deg: float
    height_err: float
    distance_err: float
    width_err: float
    yaw_front_deg: float
    yaw_back_deg: float
    height: float


def back_edge_yaw(result: DetectionResult) -> float:
    """Yaw (deg) of the kept back edge closest behind the chosen near edge, NaN if none."""
    est = result.estimate
    if est is None:
        return math.nan
    best, best_w = math.nan, math.inf
    a = np.array(est.p0)
    for ln in result.lines:
        if not ln.kept or ln.front:
            continue
        e = JoistEstimate.from_edge(np.array(ln.p0), np.array(ln.p1), ln.top, None)
        if abs(math.degrees(wrap_half_turn(e.yaw - est.yaw))) > 15.0:
            continue
        normal = np.array([math.cos(est.yaw), math.sin(est.yaw)])
        w = float(np.mean([(np.array(ln.p0) - a) @ normal, (np.array(ln.p1) - a) @ normal]))
        if 0.0 < w < 0.15 and w < best_w:
            best, best_w = e.yaw_deg, w
    return best


def score(case: Case, result: DetectionResult) -> Score:
    est = result.estimate
    if est is None:
        nan = math.nan
        return Score(False, False, nan, nan, nan, nan, nan, nan, nan)
    yaw_err = math.degrees(wrap_half_turn(est.yaw - math.radians(case.yaw_deg)))
    dist_err = est.distance - case.true_distance()
    width_err = (est.width - case.width) if est.width is not None else math.nan
    matched = abs(yaw_err) <= MATCH_YAW_DEG and abs(dist_err) <= MATCH_DISTANCE_M
    return Score(True, matched, yaw_err, est.height - case.height, dist_err, width_err,
                 est.yaw_deg, back_edge_yaw(result), est.height)

"""Where a joist estimate lies relative to the robot, in ``base_footprint``.

Distances along +X and from the camera, whether the near edge crosses the robot's
corridor, and which way and how far to step past it: the geometry conditions and moves
decide with, kept beside the estimate so that leaves stay thin.
"""

from __future__ import annotations

import math

from joistbt.perception.camera import CameraMount
from joistbt.perception.joist import JoistEstimate


def camera_distance(estimate: JoistEstimate, mount: CameraMount) -> float:
    """Perpendicular distance (m) from the camera's ground point to the estimate's near edge line.

    The report's approach rule (0.55 m) is measured from the camera, not from the body centre.
    """
    (x0, y0), (x1, y1) = estimate.p0, estimate.p1
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length < 1e-6:
        return float(estimate.distance) - mount.x
    return abs((mount.x - x0) * dy - (mount.y - y0) * dx) / length


def distance_along_x(estimate: JoistEstimate) -> float:
    """Distance (m) from base_footprint along +X to the near edge line (what a climb plans with).

    For a joist nearly parallel to the heading (|yaw| > 75 deg) the line meets the X axis far
    away or never, so the perpendicular distance is returned instead.
    """
    (x0, y0), (x1, y1) = estimate.p0, estimate.p1
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length < 1e-6 or abs(dy) < 0.26 * length:
        return float(estimate.distance)
    return float(x0 - y0 * dx / dy)


def in_corridor(estimate: JoistEstimate, half_width: float) -> bool:
    """Whether the joist's near edge crosses the strip |y| <= half_width ahead of the robot."""
    (x0, y0), (x1, y1) = estimate.p0, estimate.p1
    if abs(y1 - y0) < 1e-9:
        return abs(y0) <= half_width and max(x0, x1) > 0.0
    ta, tb = (-half_width - y0) / (y1 - y0), (half_width - y0) / (y1 - y0)
    lo, hi = max(0.0, min(ta, tb)), min(1.0, max(ta, tb))
    if lo > hi:
        return False
    return max(x0 + lo * (x1 - x0), x0 + hi * (x1 - x0)) > 0.0


def lateral_to_centre(est: JoistEstimate, half_width: float) -> float:
    """Sideways step (m, + left) that puts the corridor |y| <= half_width inside the seen near
    edge's lateral extent, or onto its middle when the seen part is shorter than the corridor."""
    lo, hi = _blocked_span(est)
    if hi - lo <= 2.0 * half_width:
        return (lo + hi) / 2.0
    if lo + half_width > 0.0:
        return lo + half_width
    if hi - half_width < 0.0:
        return hi - half_width
    return 0.0


def _blocked_span(est: JoistEstimate) -> tuple[float, float]:
    """The lateral extent (y_min, y_max) of the joist's near edge in base_footprint."""
    (_, y0), (_, y1) = est.p0, est.p1
    return (min(y0, y1), max(y0, y1))


def choose_side(est: JoistEstimate | None, half_width: float, direction: str) -> int:
    """+1 for left, -1 for right: the given direction, or (auto) the shorter way past the end."""
    if direction == "left":
        return 1
    if direction == "right":
        return -1
    if est is None:
        return 1
    lo, hi = _blocked_span(est)
    return 1 if hi <= -lo + 1e-9 else -1


def lateral_to_clear(est: JoistEstimate, half_width: float, side: int) -> float:
    """How far (m) to step to ``side`` until the corridor of half_width is past the joist's end."""
    lo, hi = _blocked_span(est)
    need = hi + half_width if side > 0 else half_width - lo
    return max(0.0, need)

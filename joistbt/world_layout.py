"""Where things stand on a world's floor: obstacles never inside one another, and the robot's
start pose clear of them all.

Every obstacle stands on the floor (z = 0), so two overlap exactly when their footprints
do: joists and boxes are rotated rectangles, cylinders circles. The robot at its start
pose is its torso (a box at the stance's body height) and its six standing feet; an
obstacle under the torso's footprint that rises into it, or under a foot, has the robot
start inside it. Touching (within ``TOLERANCE_M``) is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

TOLERANCE_M = 1e-3  # footprints may touch or meet by this much


@dataclass(frozen=True)
class Footprint:
    """A named obstacle's or robot part's floor outline: a rectangle (``corners``, 4 x 2,
    counter-clockwise) or a circle (``centre``, ``radius``); ``bottom``/``top`` its height
    span (m)."""

    label: str
    bottom: float
    top: float
    corners: np.ndarray | None = None
    centre: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0


def rectangle(label: str, x: float, y: float, yaw: float, half_a: float, half_b: float,
              top: float, bottom: float = 0.0) -> Footprint:
    """A rectangle centred at (x, y) with half-extent ``half_a`` along (cos yaw, sin yaw) and
    ``half_b`` along (-sin yaw, cos yaw)."""
    a = np.array([math.cos(yaw), math.sin(yaw)])
    b = np.array([-math.sin(yaw), math.cos(yaw)])
    c = np.array([x, y])
    corners = np.array([c + half_a * a + half_b * b, c - half_a * a + half_b * b,
                        c - half_a * a - half_b * b, c + half_a * a - half_b * b])
    return Footprint(label, bottom, top, corners=corners)


def circle(label: str, x: float, y: float, radius: float, top: float,
           bottom: float = 0.0) -> Footprint:
    return Footprint(label, bottom, top, centre=(x, y), radius=radius)


def _axes(corners: np.ndarray) -> list[np.ndarray]:
    edges = np.roll(corners, -1, axis=0) - corners
    return [np.array([-e[1], e[0]]) / np.hypot(*e) for e in edges[:2]]


def _rect_rect(p: np.ndarray, q: np.ndarray) -> bool:
    """Separating-axis test: the rectangles overlap by more than the tolerance."""
    for axis in _axes(p) + _axes(q):
        a, b = p @ axis, q @ axis
        if min(a.max(), b.max()) - max(a.min(), b.min()) <= TOLERANCE_M:
            return False
    return True


def _rect_circle(corners: np.ndarray, centre: tuple[float, float], radius: float) -> bool:
    c = np.asarray(centre)
    inside = True
    best = math.inf
    for i in range(4):
        p0, p1 = corners[i], corners[(i + 1) % 4]
        edge = p1 - p0
        t = float(np.clip(np.dot(c - p0, edge) / np.dot(edge, edge), 0.0, 1.0))
        best = min(best, float(np.hypot(*(c - (p0 + t * edge)))))
        if edge[0] * (c[1] - p0[1]) - edge[1] * (c[0] - p0[0]) < 0:
            inside = False
    return inside or best < radius - TOLERANCE_M


def overlap(p: Footprint, q: Footprint) -> bool:
    """Whether two footprints overlap, in plan and in height."""
    if min(p.top, q.top) - max(p.bottom, q.bottom) <= TOLERANCE_M:
        return False
    if p.corners is not None and q.corners is not None:
        return _rect_rect(p.corners, q.corners)
    if p.corners is not None:
        return _rect_circle(p.corners, q.centre, q.radius)
    if q.corners is not None:
        return _rect_circle(q.corners, p.centre, p.radius)
    gap = math.hypot(p.centre[0] - q.centre[0], p.centre[1] - q.centre[1])
    return gap < p.radius + q.radius - TOLERANCE_M


def overlapping_pairs(items: Sequence[Footprint]) -> list[tuple[int, int]]:
    """Index pairs (i < j) of the footprints that overlap; a bounding-circle test first."""
    def reach(f: Footprint) -> tuple[np.ndarray, float]:
        if f.corners is None:
            return np.asarray(f.centre), f.radius
        c = f.corners.mean(axis=0)
        return c, float(np.max(np.hypot(*(f.corners - c).T)))

    if len(items) < 2:
        return []
    spheres = [reach(f) for f in items]
    centres = np.array([c for c, _ in spheres])
    radii = np.array([r for _, r in spheres])
    gaps = np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    near = np.argwhere(np.triu(gaps < radii[:, None] + radii[None, :], k=1))
    return sorted((int(i), int(j)) for i, j in near if overlap(items[i], items[j]))

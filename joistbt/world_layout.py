"""Where things stand on a world's floor: footprints, whether two overlap, and the shortest
move that parts them.

Every obstacle stands on the floor (z = 0), so two overlap exactly when their footprints
do and their height spans meet: joists and boxes are rotated rectangles, cylinders circles.
Touching is allowed: footprints may meet or run into each other by ``TOLERANCE_M`` (the
millimetre a hand-written file rounds to). Joists laid face to face are real (a sistered
joist), so no gap between obstacles is asked for.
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

    def middle(self) -> tuple[float, float]:
        """The centre of the outline (m, world)."""
        if self.corners is None:
            return self.centre
        c = self.corners.mean(axis=0)
        return float(c[0]), float(c[1])


@dataclass(frozen=True)
class Push:
    """The shortest move that takes one footprint out of another: ``depth`` (m) along the
    unit vector ``direction`` (world)."""

    depth: float
    direction: tuple[float, float]

    def moved(self, x: float, y: float, step_m: float = 1e-3) -> tuple[float, float]:
        """(x, y) moved by ``depth`` rounded up to a whole ``step_m``: where the moved
        footprint's centre goes to stand clear."""
        distance = math.ceil(self.depth / step_m - 1e-9) * step_m
        return x + distance * self.direction[0], y + distance * self.direction[1]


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


def _rect_rect(fixed: np.ndarray, moving: np.ndarray) -> Push:
    """Separating axes: the least move of ``moving`` along an edge normal of either."""
    best = Push(math.inf, (1.0, 0.0))
    for axis in _axes(fixed) + _axes(moving):
        a, b = fixed @ axis, moving @ axis
        forward, back = float(a.max() - b.min()), float(b.max() - a.min())
        depth, sign = (forward, 1.0) if forward <= back else (back, -1.0)
        if depth < best.depth:
            best = Push(depth, (sign * float(axis[0]), sign * float(axis[1])))
    return best


def _rect_circle(corners: np.ndarray, centre: tuple[float, float], radius: float) -> Push:
    """The least move of the circle out of the rectangle (exact: the rectangle grown by the
    radius, rounded at its corners)."""
    origin = corners.mean(axis=0)
    axes = [corners[0] - corners[3], corners[0] - corners[1]]  # its two edge directions
    half = [float(np.hypot(*e)) / 2 for e in axes]
    units = [e / (2 * h) for e, h in zip(axes, half, strict=True)]
    rel = np.asarray(centre, dtype=float) - origin
    local = [float(rel @ u) for u in units]
    outside = [max(abs(v) - h, 0.0) for v, h in zip(local, half, strict=True)]
    gap = math.hypot(*outside)
    if gap > 0.0:
        nearest = sum((math.copysign(min(abs(v), h), v) * u
                       for v, h, u in zip(local, half, units, strict=True)), np.zeros(2))
        away = (rel - nearest) / gap
        return Push(radius - gap, (float(away[0]), float(away[1])))
    depths = [h - abs(v) + radius for v, h in zip(local, half, strict=True)]
    k = int(np.argmin(depths))
    sign = 1.0 if local[k] >= 0.0 else -1.0
    return Push(depths[k], (sign * float(units[k][0]), sign * float(units[k][1])))


def separation(fixed: Footprint, moving: Footprint) -> Push | None:
    """The shortest move of ``moving`` that takes it out of ``fixed``; None when the two do
    not overlap (in plan by more than ``TOLERANCE_M``, and in height)."""
    if min(fixed.top, moving.top) - max(fixed.bottom, moving.bottom) <= TOLERANCE_M:
        return None
    if fixed.corners is not None and moving.corners is not None:
        push = _rect_rect(fixed.corners, moving.corners)
    elif fixed.corners is not None:
        push = _rect_circle(fixed.corners, moving.centre, moving.radius)
    elif moving.corners is not None:
        back = _rect_circle(moving.corners, fixed.centre, fixed.radius)
        push = Push(back.depth, (-back.direction[0], -back.direction[1]))
    else:
        dx, dy = moving.centre[0] - fixed.centre[0], moving.centre[1] - fixed.centre[1]
        gap = math.hypot(dx, dy)
        away = (dx / gap, dy / gap) if gap > 0.0 else (1.0, 0.0)
        push = Push(fixed.radius + moving.radius - gap, away)
    return push if push.depth > TOLERANCE_M else None


def overlap(p: Footprint, q: Footprint) -> bool:
    """Whether two footprints overlap, in plan and in height."""
    return separation(p, q) is not None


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

"""One joist judged from the body centre's path (no physics here): over it, around it, and how
long the robot took with it.

The path is sampled; between two samples the centre may pass the joist's centre line (a
``Passage``). The last passage decides: forward (away from the start) between the joist's
ends with the torso's underside above its top is going *over* it; forward beside an end,
within ``AROUND_REACH_M`` of it, is going *around* it; a pass back undoes either. ``crossed``
and ``gone_around`` also ask that the body centre and all six feet are now beyond the far
face. The time with the joist runs from the first sample with the body within ``APPROACH_M``
of the joist (the centre within that plus half the torso's length of its footprint) to the
first sample after it with the centre and all feet beyond the far face.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from joistbt.world import Joist

# m: the torso's underside may sit this far into the joist's top and still be over it
# (resting on it, within the contact solver's penetration)
CLEARANCE_TOL = 0.005
APPROACH_M = 0.3  # the body this close to a joist: the robot is dealing with it
AROUND_REACH_M = 1.0  # passing a joist's line farther than this beside its end is not going
# around it: it was not in the way (a sidestep past an end passes 0.4-0.6 m beside it)


@dataclass(frozen=True)
class Passage:
    """One pass of the body centre across a joist's centre line, between two samples.

    ``forward`` is away from the start; ``along`` (m) where on the line, from the
    joist's middle; ``clearance`` (m) the lower of the torso underside's heights above
    the joist's top at the two samples (negative: below the top).
    """

    stamp: float
    forward: bool
    along: float
    clearance: float


@dataclass(slots=True)
class JoistPath:
    """The judge of one joist. ``normal`` (unit, world) points across it away from the start;
    ``near_m`` is how close the body centre comes to its footprint when the body is within
    ``APPROACH_M`` of it."""

    joist: Joist
    normal: tuple[float, float]
    near_m: float
    over: bool = False  # the last passage went over it
    around: bool = False  # the last passage went around an end
    across: float = 0.0  # the centre's last coordinate along ``normal`` from the middle (m)
    along: float = 0.0  # and along the joist's long axis (m)
    passages: list[Passage] = field(default_factory=list)
    near_at: float | None = None  # the first stamp with the body within APPROACH_M
    past_at: float | None = None  # the first stamp after it with all of the robot beyond
    last_gap: float = math.inf  # the centre's last distance from the footprint (m)

    @classmethod
    def facing(cls, joist: Joist, start: tuple[float, float], torso_half_length: float,
               stamp: float = 0.0) -> JoistPath:
        """The judge of ``joist`` for a robot starting at ``start``, its centre there now."""
        (ax, ay), _ = joist.axes()
        if ax * (start[0] - joist.x) + ay * (start[1] - joist.y) > 0:
            ax, ay = -ax, -ay
        path = cls(joist, (ax, ay), APPROACH_M + torso_half_length)
        path.follow(stamp, start[0], start[1], math.inf, first=True)
        return path

    def follow(self, stamp: float, x: float, y: float, underside: float,
               first: bool = False) -> None:
        """The centre sampled at (x, y) at ``stamp``; ``underside`` (m) is the lower of the
        torso underside's heights at this sample and the one before."""
        j = self.joist
        dx, dy = x - j.x, y - j.y
        nx, ny = self.normal
        u = nx * dx + ny * dy
        v = -ny * dx + nx * dy  # along the joist (sign is immaterial)
        if not first:
            u0 = self.across
            if (u0 <= 0.0 < u) or (u <= 0.0 < u0):
                forward = u > 0.0
                along = self.along + (v - self.along) * (-u0) / (u - u0)
                clearance = underside - j.height
                self.passages.append(Passage(stamp, forward, along, clearance))
                beside = abs(along) - j.length / 2
                self.over = forward and beside <= 0.0 and clearance > -CLEARANCE_TOL
                self.around = forward and 0.0 < beside <= AROUND_REACH_M
        self.across, self.along = u, v
        self.last_gap = gap = math.hypot(max(abs(u) - j.width / 2, 0.0),
                                         max(abs(v) - j.length / 2, 0.0))
        if self.near_at is None and gap <= self.near_m:
            self.near_at = stamp

    def beyond(self, points: Iterable[tuple[float, float]]) -> bool:
        """Whether every point (the body centre, the feet) lies beyond the far face."""
        j = self.joist
        nx, ny = self.normal
        return all(nx * (px - j.x) + ny * (py - j.y) > j.width / 2 for px, py in points)

    def wants_feet(self) -> bool:
        """Whether the next ``feet_at`` may end the time with the joist: it has begun, not
        ended, and the centre is beyond the far face (the feet cannot be without it)."""
        return (self.near_at is not None and self.past_at is None
                and self.across > self.joist.width / 2)

    def feet_at(self, stamp: float, points: Iterable[tuple[float, float]]) -> None:
        """The body centre and feet at ``stamp``: the time with the joist ends when all are
        beyond its far face."""
        if self.wants_feet() and self.beyond(points):
            self.past_at = stamp

    def time_s(self) -> float | None:
        """Seconds from the body within APPROACH_M to all of the robot beyond; None if
        either has not happened."""
        if self.near_at is None or self.past_at is None:
            return None
        return self.past_at - self.near_at

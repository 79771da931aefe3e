"""The goals sent to each servo, and where a servo is between reads, reckoned from them.

States are read round-robin, so a servo's last read can be a few ticks old. Where it is
now is that read carried on through the goals sent since, each approached at its Moving
Speed as the firmware does; a hold sent from it does not pull a moving servo back to
where it was read.
"""

from __future__ import annotations

import math

from joistbt.locomotion.geometry import ServoSpec
from joistbt_dynamixel.servos import ServoReading

HISTORY = 8  # goals kept per servo: enough to cover the oldest read of a round-robin cycle


class GoalHistory:
    """The last goal of each servo (counts) and its recent sends: (when, goal, speed units)."""

    def __init__(self, spec: ServoSpec) -> None:
        self.spec = spec
        self.goal_counts: dict[int, int] = {}  # the goal each servo was last given
        self.sent: dict[int, list[tuple[float, int, int]]] = {}

    def remember(self, sid: int, sent: float, goal: int, units: int) -> None:
        """A goal that went out to servo ``sid`` at ``sent`` (backend clock, s)."""
        sends = self.sent.setdefault(sid, [])
        sends.append((sent, goal, units))
        del sends[:-HISTORY]

    def last_units(self, sid: int) -> int | None:
        """The Moving Speed (units) of the last goal sent to ``sid``, None before any."""
        sends = self.sent.get(sid)
        return sends[-1][2] if sends else None

    def estimate(self, sid: int, reading: ServoReading, now: float) -> float:
        """Where servo ``sid`` is at ``now`` (counts): its last read carried on through the
        goals sent since, each approached at its Moving Speed, as the firmware does (a read
        a tick old must not pull the servo back to where it was)."""
        sends = self.sent.get(sid, [])
        active = None
        for ts, goal, units in sends:
            if ts <= reading.stamp:
                active = (goal, units)
        pos, t = float(reading.counts), reading.stamp
        for ts, goal, units in sends:
            if ts > reading.stamp:
                pos = self._approach(pos, active, ts - t)
                active, t = (goal, units), ts
        return self._approach(pos, active, now - t)

    def _approach(self, pos: float, active: tuple[int, int] | None, dt: float) -> float:
        if active is None or dt <= 0:
            return pos
        goal, units = active
        rpm = self.spec.no_load_speed_rpm if units == 0 else units * self.spec.speed_unit_rpm
        step = min(abs(goal - pos), rpm * 6.0 / math.degrees(self.spec.rad_per_count) * dt)
        return pos + math.copysign(step, goal - pos)

"""The AX-18A as a model both backends share: goal quantisation, speed and torque limits, overload.

The simulator uses it to make its joints behave like the servos (it cannot
push harder than the stall torque, move faster than the Moving Speed, or stand
between two encoder counts); the hardware side uses the same arithmetic to
know what the servo will do with a register value, and the overload rule to
name what the real servo reports (its Alarm bit 5, "overload": the load could
not be held with the maximum torque).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from joistbt.locomotion.geometry import RobotModel


@dataclass(frozen=True)
class OverloadRule:
    """An overload is ``|torque| >= fraction * stall`` for at least ``hold_s`` seconds."""

    fraction: float = 0.9
    hold_s: float = 0.5


class ServoModel:
    """Arithmetic of the 18 servos of ``robot``, vectorised in ``joint_names`` order."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.spec = robot.servo
        names = robot.joint_names
        channels = [robot.servos[n] for n in names]
        self.ids = np.array([c.id for c in channels], dtype=int)
        self.direction = np.array([c.direction for c in channels], dtype=float)
        self.offset = np.array([c.offset for c in channels], dtype=float)
        self.rad_per_count = self.spec.rad_per_count
        self.stall_torque = self.spec.stall_torque_nm
        self.max_speed = self.spec.max_speed  # rad/s at no load (97 rpm)
        self.speed_unit = self.spec.speed_unit_rpm * 2.0 * math.pi / 60.0  # rad/s per unit
        self.stiffness = self.spec.compliance_stiffness
        self.punch = self.spec.punch_torque
        self.margin = self.spec.compliance_margin * self.rad_per_count  # rad
        kinds = [n.rsplit("_", 1)[1] for n in names]
        self.lower = np.array([robot.limits[k][0] for k in kinds])
        self.upper = np.array([robot.limits[k][1] for k in kinds])

    def to_counts(self, q: np.ndarray) -> np.ndarray:
        """Goal Position register values for joint angles ``q`` (rad), clamped to 0..counts-1."""
        counts = self.spec.center + self.direction * (q + self.offset) / self.rad_per_count
        return np.clip(np.rint(counts), 0, self.spec.counts - 1).astype(int)

    def from_counts(self, counts: np.ndarray) -> np.ndarray:
        """Joint angles (rad) for register values."""
        return (self.direction * (np.asarray(counts, dtype=float) - self.spec.center)
                * self.rad_per_count - self.offset)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        """The angle the servo can actually take or report: the nearest of its 0.29 deg counts."""
        return self.from_counts(self.to_counts(np.asarray(q, dtype=float)))

    def speed_limit(self, speeds: np.ndarray | None) -> np.ndarray:
        """Joint speed limits (rad/s) for commanded speeds: whole Moving Speed units, at most
        the no-load speed; None means the register's 0, "as fast as it can" (no-load speed)."""
        if speeds is None:
            return np.full(len(self.ids), self.max_speed)
        units = np.clip(np.rint(np.abs(np.asarray(speeds, dtype=float)) / self.speed_unit), 1, 1023)
        return np.minimum(units * self.speed_unit, self.max_speed)

    def torque_limit(self, velocity: np.ndarray) -> np.ndarray:
        """Torque available (N m) at joint speed ``velocity``: the DC motor's line from the
        stall torque at rest to zero at the no-load speed (kept above 5 % so it never lets go)."""
        share = 1.0 - np.abs(np.asarray(velocity, dtype=float)) / self.max_speed
        return self.stall_torque * np.clip(share, 0.05, 1.0)

    def compliance_torque(self, error: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Torque (N m) the servo's P-controller pushes with at position ``error`` (rad): punch
        inside the compliance margin, then rising over the compliance slope to the stall.
        ``out``: a float array of error's shape to write the torques into (none is allocated)."""
        error = np.asarray(error, dtype=float)
        torque = np.abs(error, out=np.empty_like(error) if out is None else out)
        np.subtract(torque, self.margin, out=torque)
        np.maximum(torque, 0.0, out=torque)  # beyond the margin
        np.multiply(torque, self.stiffness, out=torque)
        np.add(torque, self.punch, out=torque)
        return np.minimum(torque, self.stall_torque, out=torque)

    def check_limits(self, q: np.ndarray) -> list[int]:
        """Indices of joints whose angle lies outside the robot file's limits."""
        q = np.asarray(q, dtype=float)
        return [int(i) for i in np.flatnonzero((q < self.lower - 1e-9) | (q > self.upper + 1e-9)
                                               | ~np.isfinite(q))]


class OverloadMonitor:
    """Watches joint torques over time and reports the joints that became overloaded."""

    def __init__(self, model: ServoModel, rule: OverloadRule | None = None) -> None:
        self.model = model
        self.rule = rule or OverloadRule()
        self._since = np.full(len(model.ids), math.nan)
        self.tripped = np.zeros(len(model.ids), dtype=bool)
        self._threshold = self.rule.fraction * model.stall_torque
        self._timing = False  # any joint over the line at the last update

    def update(self, stamp: float, torques: Sequence[float] | np.ndarray) -> list[int]:
        """Feed torques (N m) measured at ``stamp``; returns joints newly overloaded."""
        if not self._timing and all(abs(t) < self._threshold for t in torques):
            return []  # nothing over the line now or at the last update (checked on floats:
            # this runs at the simulator's truth rate, where numpy's calls cost more)
        over = np.abs(np.asarray(torques)) >= self._threshold
        timing, self._timing = self._timing, bool(over.any())
        if not timing and not self._timing:
            return []  # nothing over the line now or at the last update: nothing to time
        self._since[~over] = math.nan
        starting = over & np.isnan(self._since)
        self._since[starting] = stamp
        long_enough = over & (stamp - self._since >= self.rule.hold_s - 1e-9) & ~self.tripped
        self.tripped |= long_enough
        return [int(i) for i in np.flatnonzero(long_enough)]

"""The bus traffic of the running robot: goals out, states and health in, and the holds.

Per control tick: one SYNC_WRITE of goal position + moving speed for all 18 (address 30,
4 bytes), then present position/speed/load reads round-robin within the tick's I/O
budget (at least one) and one servo's health (voltage, temperature). A hold is one
SYNC_WRITE of where each servo is now (``GoalHistory.estimate``); on a fault, ``halt``
holds every servo that answers and turns the torque off on an overloaded or overheating
one, so nothing keeps pushing.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable

import numpy as np

from joistbt.backend import JointTargets
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import BusLost, DynamixelBus
from joistbt_dynamixel.clock import BackendClock
from joistbt_dynamixel.faults import FaultLog, HealthWatch
from joistbt_dynamixel.goals import GoalHistory
from joistbt_dynamixel.servos import ServoMap, ServoReading
from joistbt_dynamixel.watchdog import Watchdog

MIN_SPEED = 0.05  # rad/s: the slowest goal speed sent (Moving Speed 0 means "no limit")
HOLD_SPEED = 0.3  # rad/s: the slowest a hold takes up its estimate's small error


class ServoIO:
    """Goals, reads and holds on ``bus`` for the servos of ``servos``.

    ``now`` is the backend clock (s since it opened) that stamps reads and sends; the
    ``watchdog`` is kicked while a slow bus reads and disarmed by a halt."""

    def __init__(self, bus: DynamixelBus, servos: ServoMap, faults: FaultLog,
                 health: HealthWatch, clock: BackendClock, now: Callable[[], float],
                 watchdog: Watchdog, startup_speed: float) -> None:
        self.bus = bus
        self.servos = servos
        self.faults = faults
        self.health = health
        self.clock = clock
        self.now = now
        self.watchdog = watchdog
        self.startup_speed = startup_speed  # rad/s of a first goal that carries no speeds
        self.readings: dict[int, ServoReading] = {}
        self.goals = GoalHistory(servos.spec)
        self.pending: JointTargets | None = None  # goals sent on the next tick
        self.torque_on = False
        self.halted_at: float | None = None  # when a fault's halt went out
        self._last_goal_q: np.ndarray | None = None
        self._cursor = 0
        self._health_cursor = 0
        self._halt_lock = threading.Lock()

    # --- goals ---
    def send_goals(self, targets: JointTargets, dt: float) -> None:
        """One SYNC_WRITE of the 18 goals; their speeds are the targets' own, else the goal's
        step over the tick ``dt`` (s), else the start-up speed."""
        q = targets.positions
        if targets.velocities is not None:
            speeds = np.abs(np.asarray(targets.velocities, dtype=float))
        elif self._last_goal_q is not None:
            speeds = np.abs(q - self._last_goal_q) / dt
        else:
            speeds = np.full(18, self.startup_speed)
        speeds = np.maximum(speeds, MIN_SPEED)  # never 0: Moving Speed 0 means "no limit"
        spec = self.servos.spec
        payload = {}
        for i, ch in enumerate(self.servos.channels):
            counts = ch.to_counts(q[i], spec)
            units = spec.speed_to_units(speeds[i])
            self.goals.goal_counts[ch.id] = counts
            payload[ch.id] = counts.to_bytes(2, "little") + units.to_bytes(2, "little")
        sent = self.now()
        self.bus.sync_write(*ct.GOAL_BLOCK, payload)
        self._remember(sent, payload)
        self._last_goal_q = q.copy()

    def write_hold(self) -> None:
        """One SYNC_WRITE: goal = where each servo is now (``GoalHistory.estimate``)."""
        if not self.torque_on or not self.bus.is_open or self.bus.lost is not None:
            return
        now = self.now()
        slow = self.servos.spec.speed_to_units(HOLD_SPEED)
        payload = {}
        for sid in self.servos.ids:
            if sid in self.faults.faulted_ids or sid not in self.readings:
                continue
            counts = round(self.estimate(sid, now))
            # the estimate's small error is taken up at the move's own speed, not crept to
            last = self.goals.last_units(sid)
            units = max(slow, last) if last is not None else slow
            self.goals.goal_counts[sid] = counts
            payload[sid] = counts.to_bytes(2, "little") + units.to_bytes(2, "little")
        if payload:
            sent = self.now()
            self.bus.sync_write(*ct.GOAL_BLOCK, payload)
            self._remember(sent, payload)

    def _remember(self, sent: float, payload: dict[int, bytes]) -> None:
        for sid, b in payload.items():
            self.goals.remember(sid, sent, int.from_bytes(b[:2], "little"),
                                int.from_bytes(b[2:], "little"))

    def estimate(self, sid: int, now: float) -> float:
        """Where servo ``sid`` is at ``now`` (counts), from its last read and goals since."""
        return self.goals.estimate(sid, self.readings[sid], now)

    def moving(self, now: float) -> list[int]:
        """The servos still on their way to their goal (more than a count off it) at ``now``."""
        return [sid for sid in self.servos.ids if sid in self.readings
                and abs(self.estimate(sid, now) - self.goals.goal_counts.get(sid, 0)) > 1.0]

    # --- reads ---
    def read_round(self, until: float) -> None:
        """States round-robin until the I/O budget is spent (at least one), then one health."""
        ids = self.servos.ids
        for _ in range(len(ids)):
            sid = ids[self._cursor]
            self._cursor = (self._cursor + 1) % len(ids)
            if sid not in self.faults.faulted_ids:
                self.read_state(sid)
                self.watchdog.kick()  # the loop is alive, however slow the bus
            if self.faults or self.clock.now() > until:
                break
        if not self.faults:
            sid = ids[self._health_cursor]
            self._health_cursor = (self._health_cursor + 1) % len(ids)
            if sid not in self.faults.faulted_ids:
                self.read_health(sid)

    def read_state(self, sid: int) -> None:
        """Present position, speed and load of one servo (one 6-byte READ)."""
        asked = self.now()
        reply = self.faults.checked(self.bus.read(sid, *ct.STATE_BLOCK))
        if reply.ok:
            r = self.readings.setdefault(sid, ServoReading(reply.word()))
            r.counts = reply.word(0)
            r.speed = ct.decode_speed(reply.word(2))
            r.load = ct.decode_speed(reply.word(4))
            r.stamp = 0.5 * (asked + self.now())  # the servo sampled between ask and answer

    def read_health(self, sid: int) -> None:
        """Present voltage and temperature of one servo; a low or hot one is said."""
        reply = self.faults.checked(self.bus.read(sid, *ct.HEALTH_BLOCK))
        if reply.ok and sid in self.readings:
            r = self.readings[sid]
            r.voltage_dv, r.temperature_c = reply.data[0], reply.data[1]
            r.health_stamp = self.now()
            self.health.check(sid, r)

    # --- stopping ---
    def halt(self) -> None:
        """On a fault, once: hold every servo that answers, torque off on the faulted ones
        that overloaded or overheated (nothing keeps pushing)."""
        with self._halt_lock:
            if self.halted_at is not None:
                return
            self.halted_at = self.now()
            self.pending = None
            self.watchdog.disarm()
            try:
                self.write_hold()
                for sid in sorted(self.faults.faulted_ids):
                    if self.faults.kinds_of(sid) & {"overload", "overheating"}:
                        self.bus.write_byte(sid, ct.TORQUE_ENABLE.address, 0)
            except BusLost as lost:
                self.lose_bus(lost)

    def lose_bus(self, lost: BusLost) -> None:
        """The port failed: a ``bus_fault``, and nothing more goes to the bus (the servos
        keep their last goal: it is where each was sent)."""
        self.faults.lose_bus(lost)
        self.pending = None

    def torque_off(self) -> None:
        """Torque off on every servo (one SYNC_WRITE; a lost bus sends nothing)."""
        with contextlib.suppress(Exception):
            self.bus.sync_write(ct.TORQUE_ENABLE.address, 1,
                                {i: b"\x00" for i in self.servos.ids})
        self.torque_on = False

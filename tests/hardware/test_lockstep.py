"""The lock-stepped co-simulation's clock and world: physics time advances only when the
backend sleeps or spends bus time, and only after the bus took every byte sent."""

from __future__ import annotations

import numpy as np
import pytest
from joistbt_dynamixel.clock import WallClock, wire_time
from joistbt_dynamixel.cosim import STEP_S, LockstepClock, LockstepWorld

from joistbt.backend import JointState, JointTargets
from joistbt.errors import JoistbtError


class Physics:
    """A stand-in for the physics: time, joint state, the targets it was given."""

    def __init__(self) -> None:
        self.t = 0.0
        self.commanded: list[tuple[float, JointTargets]] = []

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:
        self.t = round(self.t + dt, 9)

    def command(self, targets: JointTargets) -> None:
        self.commanded.append((self.t, targets))

    def joint_state(self) -> JointState:
        return JointState(self.t, np.zeros(18), np.zeros(18), np.zeros(18))

    def depth_frame(self) -> None:
        return None

    def faults(self) -> list:
        return []


class Bus:
    def __init__(self, handled: int) -> None:
        self.handled = handled
        self.asked: list[int] = []

    def wait_handled(self, count: int, timeout: float) -> bool:
        self.asked.append(count)
        return count <= self.handled


def test_the_wire_time_counts_bits_and_the_latency_before_each_reply():
    # a READ of the 6-byte state block: 8 bytes out, 12 back, one reply at 1 Mbaud
    assert wire_time(8, 12, 1, 1_000_000) == pytest.approx(20 * 10e-6 + 0.001)
    assert wire_time(98, 0, 0, 1_000_000) == pytest.approx(0.98e-3)  # a sync write of 18
    assert wire_time(8, 12, 1, 1_000_000, latency_s=0.016) == pytest.approx(0.0162)


def test_sleeping_steps_the_physics_to_the_time_slept_to():
    targets: list[float] = []
    clock = LockstepClock(lambda t: targets.append(t) or np.floor(t / STEP_S + 1e-9) * STEP_S)
    clock.start(1.0)
    assert clock.now() == 1.0
    clock.sleep(0.04)
    assert targets == [pytest.approx(1.04)] and clock.now() == pytest.approx(1.04)
    clock.sleep(-1.0)  # a late tick sleeps not at all, and nothing steps
    assert len(targets) == 1 and clock.now() == pytest.approx(1.04)


def test_bus_time_steps_the_physics_once_a_step_is_due():
    targets: list[float] = []
    clock = LockstepClock(lambda t: targets.append(t) or t)
    for _ in range(4):
        clock.spend(0.0012)  # a state read each: 4.8 ms, less than a 5 ms step
    assert targets == [] and clock.now() == pytest.approx(0.0048)
    clock.spend(0.0012)
    assert targets == [pytest.approx(0.006)]  # the read's reply sees the physics at 6 ms
    readings = [clock.now()]
    clock.spend(0.0)
    readings.append(clock.now())
    assert readings[0] == readings[1] and len(targets) == 1


def test_the_wall_clock_only_sleeps_forward():
    clock = WallClock()
    t0 = clock.now()
    clock.sleep(-5.0)
    clock.spend(10.0)  # the wall has already seen the bus time
    assert clock.now() - t0 < 1.0


def test_the_world_steps_only_after_the_bus_took_the_bytes_sent():
    sent: list[tuple] = []
    physics = Physics()
    world = LockstepWorld(physics, sent.append, rad_per_count=0.005)
    world.bus = Bus(handled=120)
    world.post(JointTargets(np.ones(18), np.ones(18)))
    assert world.advance_to(0.0201, sent_bytes=120) == pytest.approx(0.02)  # 4 whole steps
    assert world.bus.asked == [120]
    assert [t for t, _ in physics.commanded] == [0.0]  # the goals land before the first step
    assert world.state.stamp == pytest.approx(0.02)
    with pytest.raises(JoistbtError, match="did not take the backend's bytes"):
        world.advance_to(0.04, sent_bytes=121)
    assert physics.now() == pytest.approx(0.02)  # nothing stepped without the barrier

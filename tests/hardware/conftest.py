"""A virtual AX-18A bus in its own process, at a raised priority where allowed.

The SDK busy-waits for each status packet and the machine is shared: a real servo's
MCU answers within microseconds whatever the host does, so the virtual one must not
wait behind other jobs for a core (the SDK gives up after 34 ms).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@dataclass
class Bus:
    port: str
    log_path: Path
    process: subprocess.Popen

    def events(self, ev: str | None = None) -> list[dict]:
        rows = [json.loads(line) for line in self.log_path.read_text().splitlines() if line]
        return [r for r in rows if ev is None or r["ev"] == ev]


    def settled(self, wait: float = 2.0) -> dict[int, float]:
        """Servo positions (counts) once the bus logs every servo still after the last motion."""
        end = time.monotonic() + wait
        while True:
            events = self.events()
            moves = [i for i, e in enumerate(events) if e["ev"] == "motion"]
            stills = [i for i, e in enumerate(events) if e["ev"] == "still"]
            if stills and (not moves or stills[-1] > moves[-1]):
                return {int(k): v for k, v in events[stills[-1]]["positions"].items()}
            assert time.monotonic() < end, "the servos never came to rest"
            time.sleep(0.05)


def _start(tmp_path: Path, *args: str) -> Bus:
    log = tmp_path / f"bus{len(list(tmp_path.glob('bus*.jsonl')))}.jsonl"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "backends")}
    proc = subprocess.Popen([sys.executable, "-m", "joistbt_dynamixel.virtual_bus",
                             "--exit-with-parent", "--nice", "-10", "--log", str(log), *args],
                            stdout=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None
    port = proc.stdout.readline().strip()
    assert port.startswith("/dev/"), f"virtual bus did not start: {port!r}"
    return Bus(port, log, proc)


@pytest.fixture(autouse=True)
def control_loop_priority() -> Iterator[None]:
    """Run each test's control loop at niceness -5 where allowed, as a robot's computer
    would: dynamixel_sdk checks its 34 ms timeout right after an empty read, so a host
    descheduled there for 34 ms on a busy shared machine calls a reply that came late."""
    before = os.getpriority(os.PRIO_PROCESS, 0)
    with contextlib.suppress(OSError):
        os.setpriority(os.PRIO_PROCESS, 0, -5)
    yield
    with contextlib.suppress(OSError):
        os.setpriority(os.PRIO_PROCESS, 0, before)


@pytest.fixture
def virtual_bus(tmp_path: Path) -> Iterator[Callable[..., Bus]]:
    """``virtual_bus("--fault", "overload:7@1")`` starts a bus; all are stopped afterwards."""
    started: list[Bus] = []

    def start(*args: str) -> Bus:
        bus = _start(tmp_path, *args)
        started.append(bus)
        return bus

    yield start
    for bus in started:
        bus.process.send_signal(signal.SIGTERM)
        try:
            bus.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            bus.process.kill()
            bus.process.wait()

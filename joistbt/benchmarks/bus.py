"""``joistbt bench bus``: the bus budget of one control tick, measured, beside the wire time.

Times one SYNC_WRITE of goal position + moving speed for 18 servos and one full
state read (18 READs of present position/speed/load) through the real
dynamixel_sdk, on the virtual bus by default or on a real port with ``--port``.
The wire-time estimate counts 10 bits a byte at the baud rate, plus the return
delay and the USB latency timer for each status packet.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

from joistbt import arguments as num

NAME = "bus"
HELP = "time a sync write and a full state read of 18 servos (virtual bus or --port)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", help="a real bus; default: start a virtual AX-18A bus")
    parser.add_argument("--baud", type=num.baud, default=1_000_000)
    parser.add_argument("--repeats", type=num.positive_count, default=200,
                        help="timed rounds (default 200)")
    parser.add_argument("--latency-ms", type=num.real(0.0, 1000.0), default=1.0,
                        help="USB latency timer for the wire estimate (default 1 ms)")


def wire_time(baud: int, latency_s: float) -> tuple[float, float]:
    """Seconds on the wire: (sync write of 18 x 4 bytes, 18 state reads of 6 bytes)."""
    from joistbt_dynamixel.clock import wire_time as exchange

    sync = exchange(8 + 18 * 5, 0, 0, baud)  # FF FF FE LEN 83 30 04 (ID + 4 bytes) x 18 CHK
    read = exchange(8, 12, 1, baud, latency_s)  # READ 8 bytes, status 6 + 6 data
    return sync, 18 * read


def run(args: argparse.Namespace) -> int:
    from joistbt_dynamixel import control_table as ct
    from joistbt_dynamixel.bus import DynamixelBus

    proc = None
    port = args.port
    if port is None:
        backends = Path(__file__).resolve().parents[2] / "backends"
        env_path = [str(backends), *sys.path]
        proc = subprocess.Popen([sys.executable, "-m", "joistbt_dynamixel.virtual_bus",
                                 "--exit-with-parent", "--nice", "-10"],
                                stdout=subprocess.PIPE, text=True,
                                env={"PYTHONPATH": ":".join(env_path)})
        assert proc.stdout is not None
        port = proc.stdout.readline().strip()
    bus = DynamixelBus(port, args.baud)
    try:
        bus.open()
        ids = list(range(1, 19))
        for sid in ids:  # as the backend's start-up does
            bus.write_byte(sid, ct.RETURN_DELAY_TIME.address, 0)
        payload = {sid: (512).to_bytes(2, "little") + (100).to_bytes(2, "little") for sid in ids}
        sync_t, read_t = [], []
        failures = 0
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            bus.sync_write(*ct.GOAL_BLOCK, payload)
            t1 = time.perf_counter()
            for sid in ids:
                failures += not bus.read(sid, *ct.STATE_BLOCK).ok
            t2 = time.perf_counter()
            sync_t.append(t1 - t0)
            read_t.append(t2 - t1)
    finally:
        bus.close()
        if proc is not None:
            proc.terminate()
            proc.wait()
    wire_sync, wire_read = wire_time(args.baud, args.latency_ms / 1000.0)
    where = "virtual bus (pty)" if args.port is None else port
    print(f"bus budget on {where}, {args.baud} baud, {args.repeats} rounds, "
          f"{failures} failed reads")
    print(f"{'':28}{'median ms':>10}{'p95 ms':>10}{'wire est. ms':>14}")
    for label, xs, wire in (("sync write 18 x 4 bytes", sync_t, wire_sync),
                            ("state read 18 x 6 bytes", read_t, wire_read)):
        p95 = sorted(xs)[int(0.95 * (len(xs) - 1))]
        print(f"{label:28}{statistics.median(xs) * 1e3:>10.3f}{p95 * 1e3:>10.3f}"
              f"{wire * 1e3:>14.3f}")
    tick = statistics.median(sync_t) + statistics.median(read_t)
    print(f"one tick (write + full read): {tick * 1e3:.2f} ms measured, "
          f"{(wire_sync + wire_read) * 1e3:.2f} ms on a real bus with a "
          f"{args.latency_ms:g} ms latency timer; 25 Hz allows 40 ms, 50 Hz 20 ms")
    return 0 if failures == 0 else 1

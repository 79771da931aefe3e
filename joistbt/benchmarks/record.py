"""``joistbt bench record``: what recording a mission costs, the same mission run without and
with ``--record FILE.rrd``: wall time, the overhead and the recording's size.

Numbers are printed, never asserted. The runs alternate (plain, recorded, plain, ...) so a
machine that slows down part way hurts both alike; the overhead is judged on the medians.
The process's CPU time (every thread, rerun's writers included) is printed beside the wall
time: on a machine other work shares, it is the steadier of the two. The first recorded run
also pays for importing the rerun SDK, as ``joistbt run --record`` does; what that import
costs alone is measured in a child process. Runs of the same mission differ by a second or
two of CPU on a shared machine, so the recording's own parts are measured too: the thread
CPU of the recorder's calls (its methods timed while the benchmark runs) and the CPU of the
process's other threads (rerun's encoder and file writer) against the unrecorded runs'.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from joistbt import arguments as num

NAME = "record"
HELP = "wall-time overhead and size of a run recording (.rrd) against an unrecorded run"

OVERHEAD_GOAL = 0.20  # a recorded run costs at most 20 % more wall time
SIZE_GOAL_MB = 50.0  # and its recording of a 90 s mission is at most 50 MB


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--world", default="paper-test-1",
                   help="world to run (default paper-test-1, a climb of about 98 s)")
    p.add_argument("--mission", default="cross_joist",
                   help="a shipped mission's name or a mission file (default cross_joist)")
    p.add_argument("--repeat", type=num.positive_count, default=1, metavar="N",
                   help="pairs of runs (plain, recorded); medians are compared (default 1)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE.rrd",
                   help="keep the (last) recording here (default a temporary file)")


def run(args: argparse.Namespace) -> int:
    from joistbt.recording import read_recording
    from joistbt.runtime.session import RunSettings, run_mission

    plain: list[float] = []
    recorded: list[float] = []
    sizes: list[float] = []
    sims: list[float] = []
    cpu: dict[bool, list[float]] = {False: [], True: []}
    others: dict[bool, list[float]] = {False: [], True: []}  # CPU of the other threads
    calls: list[float] = []  # the recorder's calls, per recorded run
    with (tempfile.TemporaryDirectory(prefix="joistbt-bench-record-") as tmp,
          recorder_clock() as clock):
        path = args.out or Path(tmp) / "run.rrd"
        print(f"{'run':<10}{'recorded':<10}{'outcome':<13}{'sim s':>7}{'ticks':>7}{'frames':>8}"
              f"{'wall s':>8}{'CPU s':>8}{'MB':>7}")
        for i in range(1, max(1, args.repeat) + 1):
            for rec in (False, True):
                settings = RunSettings(mission=args.mission, world=args.world,
                                       record_gif=False, record_frames=False,
                                       rrd_path=path if rec else None)
                c0, m0, k0 = time.process_time(), time.thread_time(), clock[0]
                r = run_mission(settings).result
                cpu[rec].append(time.process_time() - c0)
                others[rec].append(cpu[rec][-1] - (time.thread_time() - m0))
                if rec:
                    calls.append(clock[0] - k0)
                mb = path.stat().st_size / 1e6 if rec else 0.0
                (recorded if rec else plain).append(r["wall_time_s"])
                if rec:
                    sizes.append(mb)
                    sims.append(r["sim_time_s"])
                print(f"{i:<10}{'yes' if rec else 'no':<10}{r['outcome']:<13}"
                      f"{r['sim_time_s']:7.1f}{r['ticks']:7d}{r['perception']['frames']:8d}"
                      f"{r['wall_time_s']:8.1f}{cpu[rec][-1]:8.1f}"
                      f"{f'{mb:.1f}' if rec else '-':>7}", flush=True)
        entities = len(read_recording(path).entities)
    base, with_rec = statistics.median(plain), statistics.median(recorded)
    overhead = with_rec / base - 1.0
    size = max(sizes)
    cpu_overhead = statistics.median(cpu[True]) / statistics.median(cpu[False]) - 1.0
    print()
    print(f"wall median: {base:.1f} s unrecorded, {with_rec:.1f} s recorded: overhead "
          f"{overhead * 100:+.1f} % (goal <= {OVERHEAD_GOAL * 100:.0f} %): "
          f"{'met' if overhead <= OVERHEAD_GOAL else 'MISSED'}; CPU median "
          f"{statistics.median(cpu[False]):.1f} s and {statistics.median(cpu[True]):.1f} s: "
          f"{cpu_overhead * 100:+.1f} %")
    print(f"recording: {size:.1f} MB for {max(sims):.1f} s of the mission, {entities} entities "
          f"(goal <= {SIZE_GOAL_MB:.0f} MB for a 90 s mission): "
          f"{'met' if size <= SIZE_GOAL_MB else 'MISSED'}"
          + (f"; kept at {args.out}" if args.out else ""))
    cost = import_cost_s()
    own = statistics.median(calls)
    threads = statistics.median(others[True]) - statistics.median(others[False])
    parts = own + threads + (cost or 0.0)
    print(f"recording's own CPU (medians): the recorder's calls {own:.1f} s, other threads "
          f"{threads:+.1f} s"
          + (f", import rerun {cost:.1f} s once per process (in run 1's)" if cost else "")
          + f": {parts:.1f} s, {parts / statistics.median(cpu[False]) * 100:+.1f} % of the "
          f"unrecorded CPU")
    return 0


@contextlib.contextmanager
def recorder_clock() -> Iterator[list[float]]:
    """``[s]``: the thread CPU spent in RerunRecorder's calls while open (its methods timed)."""
    from joistbt.recording.recorder import RerunRecorder

    total = [0.0]
    names = ("start", "on_tick", "on_frame", "finish", "close")
    originals = {n: getattr(RerunRecorder, n) for n in names}

    def timed(method: Any) -> Any:
        def call(*args: Any) -> Any:
            t0 = time.thread_time()
            try:
                return method(*args)
            finally:
                total[0] += time.thread_time() - t0
        return call

    for n, method in originals.items():
        setattr(RerunRecorder, n, timed(method))
    try:
        yield total
    finally:
        for n, method in originals.items():
            setattr(RerunRecorder, n, method)


IMPORT_PROBE = ("import time, numpy, py_trees; c = time.process_time(); import rerun; "
                "print(time.process_time() - c)")


def import_cost_s() -> float | None:
    """The CPU seconds ``import rerun`` takes in a fresh interpreter that has already loaded
    what a run loads before it (numpy, py_trees); None if the probe fails."""
    try:
        out = subprocess.run([sys.executable, "-c", IMPORT_PROBE], capture_output=True,
                             text=True, timeout=120, check=True).stdout
        return float(out.strip().splitlines()[-1])
    except (OSError, subprocess.SubprocessError, ValueError, IndexError):
        return None

"""``joistbt bench mission``: wall time of each of the report's seven tests as a simulated
mission, simulated/wall ratio, and the tree's own tick overhead.

Numbers are printed, never asserted (timed tests flake on a shared machine). The results
page (what each run did against the report, with figures) is ``joistbt experiments``'s:
the worlds, the fault variant and Test 7's crop come from the same place,
``joistbt.experiments.paper_tests``, so both run the same missions.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path
from typing import Any

from joistbt.experiments.paper_tests import FAULTS_WORDS, TESTS, detector_for, faulty_world

NAME = "mission"
HELP = "wall time, sim/wall ratio and tick overhead of the seven paper tests as missions"

WORLDS = tuple(t.world for t in TESTS)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--worlds", nargs="+", default=list(WORLDS), metavar="WORLD",
                   help="worlds to run (default the seven paper tests)")
    p.add_argument("--mission", default="trees/cross_joist.yaml", help="mission file")
    p.add_argument("--faults", action="store_true",
                   help="also run each with " + FAULTS_WORDS.replace("%", "%%"))
    p.add_argument("--attics", action="store_true",
                   help="also run the attic worlds with trees/traverse_attic.yaml")
    p.add_argument("--out", type=Path, default=Path("out/bench-mission"),
                   help="where the result JSON of each run goes")


def _settings(world: Any, mission: str, out: Path, tag: str) -> Any:
    from joistbt.session import RunSettings

    name = world if isinstance(world, str) else world.name
    return RunSettings(mission=mission, world=world, record_gif=False,
                       detector=detector_for(name), result_path=out / f"{name}{tag}.json")


HEADER = (f"{'world':<16}{'faults':<8}{'outcome':<13}{'status':<9}{'sim s':>7}{'wall s':>8}"
          f"{'sim/wall':>9}{'ticks':>7}{'tree ms':>9}{'percep s':>9}{'plan s':>8}"
          f"{'physics s':>10}")


def _line(world: str, faults: bool, result: dict[str, Any]) -> str:
    """One run's numbers under ``HEADER``."""
    sim, wall = result["sim_time_s"], result["wall_time_s"]
    timing = result.get("backend_timing_s", {})
    return (f"{world:<16}{'yes' if faults else 'no':<8}{result['outcome']:<13}"
            f"{result['status']:<9}{sim:7.1f}{wall:8.1f}{sim / wall:9.1f}"
            f"{result['ticks']:7d}{result['tick_overhead_ms']:9.3f}"
            f"{result['perception']['detect_wall_s']:9.2f}"
            f"{result.get('planning_wall_s', 0.0):8.2f}"
            f"{timing.get('physics', float('nan')):10.2f}")


def run(args: argparse.Namespace) -> int:
    from joistbt.session import run_mission

    results: list[dict[str, Any]] = []
    variants = [("", False)] + ([("-faults", True)] if args.faults else [])
    print(HEADER)
    for world in args.worlds:
        for tag, faults in variants:
            w = faulty_world(world) if faults else world
            results.append(run_mission(_settings(w, args.mission, args.out, tag)).result)
            print(_line(world, faults, results[-1]), flush=True)
    if args.attics:
        from joistbt.world import builtin_worlds

        for world in [w for w in builtin_worlds() if w.startswith("attic-")]:
            settings = _settings(world, "trees/traverse_attic.yaml", args.out, "")
            results.append(run_mission(settings).result)
            print(_line(world, False, results[-1]), flush=True)
    walls = [r["wall_time_s"] for r in results]
    ratios = [r["sim_time_s"] / r["wall_time_s"] for r in results]
    tick_ms = [r["tick_overhead_ms"] for r in results]
    print(f"wall time per run: median {statistics.median(walls):.1f} s, max {max(walls):.1f} s "
          f"(goal < 10 s); sim/wall median {statistics.median(ratios):.1f}x, "
          f"min {min(ratios):.1f}x (goal >= 10x); tree tick overhead median "
          f"{statistics.median(tick_ms):.3f} ms")
    return 0

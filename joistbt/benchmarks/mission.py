"""``joistbt bench mission``: wall time of each of the report's seven tests as a simulated
mission, simulated/wall ratio, and the tree's own tick overhead.

Numbers are printed, never asserted (timed tests flake on a shared machine). Each world
runs ``--repeat`` times, in rounds (all worlds, then all again), and the goals are judged
on each world's median: a short run (Test 3 takes under 2 s) is slowed by a third when
the machine stalls for half a second, and a median of three sees through one stall,
as ``timeit``'s repeats do. Every single run is printed too, and the worst of them is
in the summary. The results page (what each run did against the report, with figures)
is ``joistbt experiments``'s: the worlds, the fault variant and Test 7's crop come from
the same place, ``joistbt.experiments.paper_tests``, so both run the same missions.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from joistbt.experiments.paper_tests import FAULTS_WORDS, TESTS, detector_for, faulty_world

NAME = "mission"
HELP = "wall time, sim/wall ratio and tick overhead of the seven paper tests as missions"

WORLDS = tuple(t.world for t in TESTS)
WALL_GOAL_S = 10.0  # each run under 10 s of wall time
RATIO_GOAL = 10.0  # and at least 10x real time


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--worlds", nargs="+", default=list(WORLDS), metavar="WORLD",
                   help="worlds to run (default the seven paper tests)")
    p.add_argument("--mission", default="cross_joist",
                   help="a shipped mission's name or a mission file (default cross_joist)")
    p.add_argument("--faults", action="store_true",
                   help="also run each with " + FAULTS_WORDS.replace("%", "%%"))
    p.add_argument("--attics", action="store_true",
                   help="also run the attic worlds with the traverse_attic mission")
    p.add_argument("--repeat", type=_positive, default=3,
                   help="runs of each world, in rounds; the goals are judged on each "
                        "world's median (default 3)")
    p.add_argument("--out", type=Path, default=Path("out/bench-mission"),
                   help="where the result JSON of each world's last run goes")


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, found {text}")
    return value


@dataclass(frozen=True)
class Run:
    """One mission run's numbers, from its result JSON."""

    label: str  # world, "-faults" when the fault settings were on
    outcome: str
    status: str
    sim_s: float
    wall_s: float
    ticks: int
    tick_ms: float
    perception_s: float
    planning_s: float
    physics_s: float

    @property
    def ratio(self) -> float:
        return self.sim_s / self.wall_s

    @classmethod
    def from_result(cls, label: str, result: dict[str, Any]) -> Run:
        return cls(label=label, outcome=result["outcome"], status=result["status"],
                   sim_s=result["sim_time_s"], wall_s=result["wall_time_s"],
                   ticks=result["ticks"], tick_ms=result["tick_overhead_ms"],
                   perception_s=result["perception"]["detect_wall_s"],
                   planning_s=result.get("planning_wall_s", 0.0),
                   physics_s=result.get("backend_timing_s", {}).get("physics", float("nan")))


@dataclass(frozen=True)
class WorldSummary:
    """A world's runs: medians, the worst, and whether the medians meet the goals."""

    label: str
    runs: int
    outcomes: tuple[str, ...]
    wall_median_s: float
    wall_max_s: float
    ratio_median: float
    ratio_min: float

    @property
    def meets_goals(self) -> bool:
        return self.wall_median_s < WALL_GOAL_S and self.ratio_median >= RATIO_GOAL


def summarise(runs: Sequence[Run]) -> list[WorldSummary]:
    """One summary per label, in the order the labels first ran."""
    labels = list(dict.fromkeys(r.label for r in runs))
    out = []
    for label in labels:
        mine = [r for r in runs if r.label == label]
        walls, ratios = [r.wall_s for r in mine], [r.ratio for r in mine]
        out.append(WorldSummary(label=label, runs=len(mine),
                                outcomes=tuple(sorted({r.outcome for r in mine})),
                                wall_median_s=statistics.median(walls), wall_max_s=max(walls),
                                ratio_median=statistics.median(ratios), ratio_min=min(ratios)))
    return out


HEADER = (f"{'world':<16}{'faults':<8}{'run':>4}  {'outcome':<13}{'status':<9}{'sim s':>7}"
          f"{'wall s':>8}{'sim/wall':>9}{'ticks':>7}{'tree ms':>9}{'percep s':>9}{'plan s':>8}"
          f"{'physics s':>10}")


def run_line(run: Run, index: int) -> str:
    """One run's numbers under ``HEADER``."""
    world, faults = run.label.removesuffix("-faults"), run.label.endswith("-faults")
    return (f"{world:<16}{'yes' if faults else 'no':<8}{index:>4}  {run.outcome:<13}"
            f"{run.status:<9}{run.sim_s:7.1f}{run.wall_s:8.1f}{run.ratio:9.1f}"
            f"{run.ticks:7d}{run.tick_ms:9.3f}{run.perception_s:9.2f}{run.planning_s:8.2f}"
            f"{run.physics_s:10.2f}")


def summary_lines(runs: Sequence[Run]) -> list[str]:
    """The per-world table and the verdict on the goals, as printed after the runs."""
    worlds = summarise(runs)
    lines = [f"{'world':<24}{'runs':>5}  {'wall s median / max':>20}  "
             f"{'sim/wall median / min':>22}  {'goals':<8}outcome"]
    for w in worlds:
        lines.append(f"{w.label:<24}{w.runs:>5}  {w.wall_median_s:9.1f} / {w.wall_max_s:<8.1f}"
                     f"  {w.ratio_median:10.1f} / {w.ratio_min:<9.1f}  "
                     f"{'met' if w.meets_goals else 'MISSED':<8}{', '.join(w.outcomes)}")
    slow = [r for r in runs if r.wall_s >= WALL_GOAL_S or r.ratio < RATIO_GOAL]
    lines.append(
        f"per-world medians: wall max {max(w.wall_median_s for w in worlds):.1f} s "
        f"(goal < {WALL_GOAL_S:g} s), sim/wall min {min(w.ratio_median for w in worlds):.1f}x "
        f"(goal >= {RATIO_GOAL:g}x): {sum(w.meets_goals for w in worlds)} of {len(worlds)} "
        f"worlds meet both")
    lines.append(
        f"single runs: {len(slow)} of {len(runs)} missed a goal; worst wall "
        f"{max(r.wall_s for r in runs):.1f} s, worst sim/wall {min(r.ratio for r in runs):.1f}x; "
        f"tree tick overhead median {statistics.median(r.tick_ms for r in runs):.3f} ms")
    return lines


def _name(world: Any) -> str:
    return world if isinstance(world, str) else world.name


def _settings(world: Any, mission: str, out: Path, tag: str) -> Any:
    from joistbt.runtime.session import RunSettings

    name = _name(world)
    return RunSettings(mission=mission, world=world, record_gif=False,
                       detector=detector_for(name), result_path=out / f"{name}{tag}.json")


def _jobs(args: argparse.Namespace) -> list[tuple[Any, str, str]]:
    """(world, mission, tag) of one round; a run's label is the world's name and its tag."""
    jobs = []
    for world in args.worlds:
        jobs.append((world, args.mission, ""))
        if args.faults:
            jobs.append((faulty_world(world), args.mission, "-faults"))  # the name is kept
    if args.attics:
        from joistbt.world import builtin_worlds

        jobs += [(w, "traverse_attic", "") for w in builtin_worlds()
                 if w.startswith("attic-")]
    return jobs


def run(args: argparse.Namespace) -> int:
    from joistbt.runtime.session import run_mission

    runs: list[Run] = []
    jobs = _jobs(args)
    print(HEADER)
    for index in range(1, args.repeat + 1):
        for world, mission, tag in jobs:
            result = run_mission(_settings(world, mission, args.out, tag)).result
            runs.append(Run.from_result(_name(world) + tag, result))
            print(run_line(runs[-1], index), flush=True)
    print()
    print("\n".join(summary_lines(runs)))
    return 0

"""``joistbt worlds``: the built-in worlds, one line each (name, joists, goal, what it is);
with FILEs, a check of each world file; with ``--attic``, random attic world files written
(``joistbt.experiments.attics``) and each read back through the loader."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from joistbt import arguments as num
from joistbt.errors import JoistbtError
from joistbt.world import World, builtin_worlds, load_world

ATTIC_OUT = Path("out") / "attics"
ATTIC_COUNT_MAX = 1000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("worlds", help="list the built-in worlds, check world files, or "
                            "write random attics",
                            description="List the built-in worlds (joistbt/worlds/*.yaml); "
                            "any of these names, or a path to a world file, is a valid --world. "
                            "With FILEs, check each world file instead: one line per valid "
                            "file, file:line:col problems otherwise (exit 2). With --attic, "
                            "write random attic world files (3-6 joists 0.4 or 0.6 m on "
                            "centre, a beam or clutter now and then) and check each.")
    parser.add_argument("files", nargs="*", metavar="FILE", help="world files to check")
    parser.add_argument("--paths", action="store_true", help="also print each world's file")
    parser.add_argument("--attic", action="store_true",
                        help="write random attic world files (joistbt.experiments.attics)")
    parser.add_argument("--seed", type=num.seed, default=None,
                        help=f"with --attic: the attics' seed, 0 to {num.SEED_MAX} (default 0)")
    parser.add_argument("--count", type=num.whole(1, ATTIC_COUNT_MAX), default=None,
                        help=f"with --attic: how many, 1 to {ATTIC_COUNT_MAX} (default 10)")
    parser.add_argument("-o", "--out", default=None, metavar="DIR",
                        help=f"with --attic: the folder to write them in (default {ATTIC_OUT})")
    parser.set_defaults(func=run)


def describe_joists(world: World) -> str:
    """'1 joist: 0.10 m high at x 1.02 m, 45 deg' and the like."""
    if not world.joists:
        return "no joists"
    parts = [f"{j.height:.2f} m high at x {j.x:.2f} m, {math.degrees(j.yaw):.0f} deg"
             for j in world.joists[:3]]
    more = f" (+{len(world.joists) - 3} more)" if len(world.joists) > 3 else ""
    n = len(world.joists)
    return f"{n} joist{'s' if n > 1 else ''}: " + "; ".join(parts) + more


def check(files: list[str]) -> int:
    """Load every file; report all problems of all files, exit 2 if any."""
    status = 0
    for name in files:
        try:
            w = load_world(name)
        except JoistbtError as exc:
            print(str(exc), file=sys.stderr)
            status = 2
            continue
        print(f"{name}: ok, {w.name}: {describe_joists(w)}")
    return status


def write_attics(seed: int, count: int, out: Path) -> int:
    """Write ``count`` attics of ``seed`` into ``out``, each read back by the loader: exit
    0, or 1 naming a file the loader refused (a generator bug, never bad input)."""
    from joistbt.commands._outputs import check_output_folder, write_output
    from joistbt.experiments.attics import attics

    check_output_folder("-o", out)
    status = 0
    for a in attics(count, seed):
        path = out / a.file_name
        write_output(a.text(), str(path))
        try:
            load_world(path)
        except JoistbtError as exc:
            print(f"joistbt worlds --attic: wrote a world the loader refuses:\n{exc}",
                  file=sys.stderr)
            status = 1
            continue
        print(f"{path}: {a.world.description}; "
              f"{'passable' if a.passable else 'blocked by a joist too high to climb'}")
    return status


def run(args: argparse.Namespace) -> int:
    attic_only = [name for name, value in (("--seed", args.seed), ("--count", args.count),
                                           ("-o", args.out)) if value is not None]
    if args.attic and args.files:
        raise JoistbtError("--attic writes world files and FILE... checks them; "
                           "give one or the other")
    if attic_only and not args.attic:
        raise JoistbtError(f"{', '.join(attic_only)} only goes with --attic")
    if args.attic:
        return write_attics(args.seed or 0, args.count or 10,
                            Path(args.out) if args.out is not None else ATTIC_OUT)
    if args.files:
        return check(args.files)
    names = builtin_worlds()
    width = max(len(n) for n in names)
    for name in names:
        w = load_world(name)
        goal = f"goal x {w.goal_x:.2f} m" if w.goal_x is not None else "no goal"
        print(f"{name:<{width}}  {describe_joists(w)}; {goal}")
        if w.description:
            print(f"{'':<{width}}  {w.description}")
        if args.paths:
            print(f"{'':<{width}}  {w.source}")
    return 0

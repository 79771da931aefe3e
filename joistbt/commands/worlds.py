"""``joistbt worlds``: the built-in worlds, one line each (name, joists, goal, what it is)."""

from __future__ import annotations

import argparse
import math

from joistbt.world import World, builtin_worlds, load_world


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("worlds", help="list the built-in worlds, or check world files",
                            description="List the built-in worlds (joistbt/worlds/*.yaml); "
                            "any of these names, or a path to a world file, is a valid --world. "
                            "With FILEs, check each world file instead: one line per valid "
                            "file, file:line:col problems otherwise (exit 2).")
    parser.add_argument("files", nargs="*", metavar="FILE", help="world files to check")
    parser.add_argument("--paths", action="store_true", help="also print each world's file")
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
    import sys

    from joistbt.errors import JoistbtError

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


def run(args: argparse.Namespace) -> int:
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

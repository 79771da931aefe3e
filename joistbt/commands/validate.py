"""``joistbt validate FILE...``: each problem as ``file:line:col: message``; exit 0 only if all
are valid, 2 otherwise (an invalid mission is bad input, as for every command)."""

from __future__ import annotations

import argparse
from pathlib import Path

from joistbt.behaviours.registry import default_registry
from joistbt.commands._missionargs import add_set_argument, allowed_includes, overrides
from joistbt.errors import JoistbtError, SourceError
from joistbt.mission import check_file
from joistbt.mission.shipped import mission_file, missions_folder

SUFFIXES = ("*.yaml", "*.yml", "*.xml")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("validate", help="check mission files; all problems, located")
    parser.add_argument("files", nargs="*", metavar="FILE",
                        help="mission or library files (.yaml, or BT.CPP .xml) or shipped "
                        "missions' names; a directory means every such file in it (default: "
                        "every shipped mission and library file)")
    add_set_argument(parser)
    parser.add_argument("-q", "--quiet", action="store_true", help="print problems only")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    given = overrides(args)
    allow = allowed_includes(args)
    bad = 0
    for path in _expand(args.files or [str(missions_folder())]):
        try:
            target = mission_file(path)
        except JoistbtError as exc:  # an unknown mission name: the others are still checked
            bad += 1
            print(exc, flush=True)
            continue
        try:
            mission = check_file(target, given, registry, allow_include=allow)
        except SourceError as exc:
            bad += 1
            for problem in exc.problems:
                print(problem, flush=True)
            continue
        if not args.quiet:
            what = (f"mission '{mission.name}'" if mission.tree is not None
                    else f"library of {len(mission.subtrees)} subtree"
                    f"{'' if len(mission.subtrees) == 1 else 's'}")
            print(f"{path}: ok ({what})", flush=True)
    return 2 if bad else 0


def _expand(paths: list[str]) -> list[str]:
    """Files as given; a directory becomes its mission files (recursively, sorted)."""
    out: list[str] = []
    for path in paths:
        p = Path(path)
        if p.is_dir():
            out += sorted({str(f) for pattern in SUFFIXES for f in p.rglob(pattern)
                           if f.is_file()})
        else:
            out.append(path)
    return out

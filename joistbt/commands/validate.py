"""``joistbt validate FILE...``: each problem as ``file:line:col: message``; exit 0 only if all
are valid, 2 otherwise (an invalid mission is bad input, as for every command)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from joistbt.behaviours.registry import default_registry
from joistbt.commands._missionargs import add_set_argument, allowed_includes, overrides
from joistbt.errors import JoistbtError, SourceError
from joistbt.mission import check_file
from joistbt.mission.shipped import mission_file, missions_folder

SUFFIXES = (".yaml", ".yml", ".xml")
MAX_FILES = 1000  # a folder of missions and libraries, not a disk
MAX_FOLDERS = 1000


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
            if isinstance(path, JoistbtError):
                raise path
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


def _expand(paths: list[str]) -> list[str | JoistbtError]:
    """Files as given; a directory becomes its mission files (recursively, sorted), or an
    error when it holds more than a mission folder would (``/`` given by mistake)."""
    out: list[str | JoistbtError] = []
    for path in paths:
        p = Path(path)
        if p.is_dir():
            try:
                out += _mission_files(p)
            except JoistbtError as exc:
                out.append(exc)
        else:
            out.append(path)
    return out


def _mission_files(folder: Path) -> list[str]:
    """The ``*.yaml``, ``*.yml`` and ``*.xml`` files under ``folder``, symlinked folders not
    followed, unreadable ones skipped; refused when there is none, or past MAX_FILES files
    or MAX_FOLDERS folders."""
    found: set[str] = set()
    for folders, (top, _, names) in enumerate(os.walk(folder), start=1):
        found.update(str(Path(top) / n) for n in names
                     if Path(n).suffix.lower() in SUFFIXES and (Path(top) / n).is_file())
        if len(found) > MAX_FILES or folders > MAX_FOLDERS:
            raise JoistbtError(f"{folder}: expected a folder of missions (at most {MAX_FILES} "
                               f"mission files in {MAX_FOLDERS} folders), found more; give "
                               "the mission folder")
    if not found:
        raise JoistbtError(f"{folder}: expected mission files (.yaml, .yml or .xml) in the "
                           "folder, found none")
    return sorted(found)

"""``joistbt missions``: the missions shipped with joistbt, one line each (name, what it does)."""

from __future__ import annotations

import argparse

from joistbt.mission.shipped import description, library_folder, missions_folder, shipped_missions


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("missions", help="list the shipped missions",
                            description="List the missions shipped in joistbt/missions/; any "
                            "of these names, or a path to a mission file, is a valid MISSION of "
                            "run, validate, dump and convert. The library they include is "
                            "listed last.")
    parser.add_argument("--paths", action="store_true", help="also print each mission's file")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    folder = missions_folder()
    rows = [(name, folder / f"{name}.yaml") for name in shipped_missions()]
    rows += [(f"lib/{p.stem} (library)", p) for p in sorted(library_folder().glob("*.yaml"))]
    width = max(len(name) for name, _ in rows)
    for name, path in rows:
        print(f"{name:<{width}}  {description(path)}")
        if args.paths:
            print(f"{'':<{width}}  {path}")
    return 0

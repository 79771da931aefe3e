"""``joistbt dump FILE --format ...``: the mission tree as text, a picture, BT.CPP XML or YAML."""

from __future__ import annotations

import argparse

from joistbt.commands._missionargs import (
    add_set_argument,
    allowed_includes,
    overrides,
    refuse_inputs,
    write_output,
)
from joistbt.errors import JoistbtError
from joistbt.mission import check_file, load_mission
from joistbt.mission.dump import BINARY, FORMATS, LIBRARY_FORMATS, dump
from joistbt.mission.shipped import DEFAULT_MISSION


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("dump", help="show a mission tree (text, dot, svg, png, "
                            "BT.CPP XML, normalised YAML)")
    parser.add_argument("file", metavar="MISSION", nargs="?", default=DEFAULT_MISSION,
                        help="a shipped mission's name or a mission file (.yaml or BT.CPP "
                        f".xml; default {DEFAULT_MISSION})")
    parser.add_argument("--format", "-f", choices=FORMATS, default="unicode")
    parser.add_argument("-o", "--output", metavar="OUT", help="write to OUT instead of stdout")
    parser.add_argument("--blackboard", action="store_true",
                        help="dot/svg/png: draw the blackboard keys each leaf uses")
    add_set_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.format in BINARY and not args.output:  # refused before anything is loaded
        import sys

        if sys.stdout.isatty():
            raise JoistbtError(f"--format {args.format} is binary and stdout is a terminal: "
                               f"give -o FILE.{args.format} (or redirect stdout to a file)")
    load = check_file if args.format in LIBRARY_FORMATS else load_mission
    mission = load(args.file, overrides(args), allow_include=allowed_includes(args))
    refuse_inputs(args.output, [mission.path, *mission.files])
    data = dump(mission, args.format, blackboard=args.blackboard)
    write_output(data, args.output)
    return 0

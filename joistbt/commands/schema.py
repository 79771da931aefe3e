"""``joistbt schema``: the JSON Schema of mission files, generated from the registry."""

from __future__ import annotations

import argparse
import json

from joistbt.behaviours.registry import default_registry
from joistbt.commands._missionargs import write_output
from joistbt.mission.schema import mission_schema


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("schema", help="print the JSON Schema of mission files")
    parser.add_argument("-o", "--output", metavar="OUT", help="write to OUT instead of stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    text = json.dumps(mission_schema(default_registry()), indent=2) + "\n"
    write_output(text, args.output)
    return 0

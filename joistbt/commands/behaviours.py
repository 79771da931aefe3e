"""``joistbt behaviours [--markdown]``: every registered behaviour, parameters and keys."""

from __future__ import annotations

import argparse

from joistbt.behaviours.registry import default_registry
from joistbt.commands._missionargs import write_output
from joistbt.mission.listing import behaviours_markdown, behaviours_text


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("behaviours", help="list registered behaviours and parameters")
    parser.add_argument("--markdown", action="store_true",
                        help="Markdown, as docs/behaviours.md")
    parser.add_argument("-o", "--output", metavar="OUT", help="write to OUT instead of stdout")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    text = behaviours_markdown(registry) if args.markdown else behaviours_text(registry)
    write_output(text, args.output)
    return 0

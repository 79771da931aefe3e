"""``joistbt record summary FILE.rrd``: what a run did, from its recording alone (outcome,
estimates, faults, final poses); ``joistbt record entities FILE.rrd``: every entity and its
number of rows; ``joistbt record schema``: what each entity of a recording shows (a Markdown
table). None needs a screen."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("record", help="read a run recording (.rrd) without a viewer",
                            description="Read a run recording written by "
                                        "`joistbt run --record FILE.rrd`.")
    record_sub = parser.add_subparsers(dest="record_command", metavar="COMMAND", required=True)
    p = record_sub.add_parser("summary", help="outcome, estimates and faults of the run")
    p.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording")
    p.set_defaults(func=summary)
    p = record_sub.add_parser("entities", help="every entity and its number of rows")
    p.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording")
    p.set_defaults(func=entities)
    p = record_sub.add_parser("schema", help="what each entity of a recording shows (Markdown)")
    p.set_defaults(func=schema)


def summary(args: argparse.Namespace) -> int:
    from joistbt.recording import read_recording, summary_lines

    for line in summary_lines(read_recording(args.file)):
        print(line)
    return 0


def entities(args: argparse.Namespace) -> int:
    from joistbt.recording import read_recording
    from joistbt.recording.summary import entity_lines

    for line in entity_lines(read_recording(args.file)):
        print(line)
    return 0


def schema(args: argparse.Namespace) -> int:
    from joistbt.recording import ENTITIES

    print("| entity | archetype | logged | shows |")
    print("| --- | --- | --- | --- |")
    for e in ENTITIES:
        print(f"| `{e.path}` | {e.archetype} | {e.rate} | {e.shows} |")
    return 0

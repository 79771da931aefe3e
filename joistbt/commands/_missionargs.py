"""Arguments shared by the mission commands (``--set name=value``)."""

from __future__ import annotations

import argparse

from joistbt.mission import parse_override


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a mission parameter (type-checked like the file)")


def overrides(args: argparse.Namespace) -> dict[str, str]:
    return dict(parse_override(text) for text in args.overrides)


def write_output(data: str | bytes, out: str | None) -> None:
    """To the file ``out``, or to stdout."""
    import sys

    if out:
        mode = "wb" if isinstance(data, bytes) else "w"
        with open(out, mode) as fh:
            fh.write(data)
    elif isinstance(data, bytes):
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
    else:
        sys.stdout.write(data)

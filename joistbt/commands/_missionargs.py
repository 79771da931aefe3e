"""Arguments shared by the mission commands (``--set name=value``, ``--allow-include DIR``)."""

from __future__ import annotations

import argparse
from pathlib import Path

from joistbt.errors import JoistbtError
from joistbt.mission import parse_override


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable) and ``--allow-include DIR`` (repeatable)."""
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a mission parameter (type-checked like the file)")
    add_include_argument(parser)


def add_include_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--allow-include", dest="allow_include", action="append", default=[],
                        metavar="DIR", help="also allow includes from DIR (by default only "
                        "the mission's own folder and the mission library)")


def overrides(args: argparse.Namespace) -> dict[str, str]:
    """The ``--set`` pairs; also makes ``--allow-include`` hold for every load of this command."""
    from joistbt.mission.loader import allow_includes_from

    allow_includes_from(allowed_includes(args))
    return dict(parse_override(text) for text in args.overrides)


def allowed_includes(args: argparse.Namespace) -> list[str]:
    return list(getattr(args, "allow_include", []) or [])


def refuse_inputs(out: str | None, files: list[Path], option: str = "-o") -> None:
    """An output that is the mission or one of its includes is refused: writing it would
    replace what was read (its comments, its includes) by what was made of it."""
    if not out or out == "-":
        return
    try:
        target = Path(out).resolve()
        if any(Path(f).resolve() == target for f in files):
            raise JoistbtError(f"{option} {out}: is an input (the mission or one of its "
                               "includes); give another file")
    except OSError:
        return


def write_output(data: str | bytes, out: str | None, option: str = "-o") -> None:
    """To the file ``out`` (see ``_outputs.write_output``), or to stdout."""
    import sys

    from joistbt.commands import _outputs

    if not out:
        if isinstance(data, bytes):
            sys.stdout.buffer.write(data)
            sys.stdout.flush()
        else:
            sys.stdout.write(data)
        return
    _outputs.write_output(data, out, option)

"""Arguments shared by the mission commands (``--set name=value``, ``--allow-include DIR``)."""

from __future__ import annotations

import argparse
import os
import tempfile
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


def write_output(data: str | bytes, out: str | None) -> None:
    """To the file ``out`` (its folder made if missing; written whole, through a temporary file
    and a rename), or stdout."""
    import sys

    if not out:
        if isinstance(data, bytes):
            sys.stdout.buffer.write(data)
            sys.stdout.flush()
        else:
            sys.stdout.write(data)
        return
    target = Path(out)
    if target.is_dir():
        raise JoistbtError(f"-o {out}: expected a file to write, found a directory")
    folder = target.parent if str(target.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)  # -o .vscode/x.json in a fresh checkout
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise JoistbtError(f"-o {out}: cannot write there ({exc.strerror})") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        mode = target.stat().st_mode & 0o7777 if target.exists() else 0o666 & ~umask
        os.fchmod(fd, mode)  # as open() would have made it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as fh:
            fh.write(data if isinstance(data, bytes) else data.encode())
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise JoistbtError(f"-o {out}: cannot write there ({exc.strerror})") from None

"""The ``joistbt`` command: a thin dispatcher over one module per subcommand.

Each module in ``joistbt/commands/`` exposes ``register(subparsers)``, which adds
its parser and sets ``func`` (``args -> exit code``). New commands need no edit here.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from joistbt import __version__, commands
from joistbt.errors import JoistbtError, SourceError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="joistbt",
        description="Behaviour-tree missions for a hexapod that climbs attic joists.",
    )
    parser.add_argument("--version", action="version", version=f"joistbt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; input errors print a located message and exit 2, never a traceback."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SourceError as exc:
        print(str(exc), file=sys.stderr)  # file:line:col: message, one per line
        return exc.exit_code
    except JoistbtError as exc:
        print(f"joistbt {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"joistbt {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0

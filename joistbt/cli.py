"""The ``joistbt`` command: a thin dispatcher over one module per subcommand.

Each module in ``joistbt/commands/`` exposes ``register(subparsers)``, which adds
its parser and sets ``func`` (``args -> exit code``). New commands need no edit here.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from joistbt import __version__, commands, signals
from joistbt.errors import JoistbtError, SourceError


class _Parser(argparse.ArgumentParser):
    """An argument error is one line naming the argument (the usage is in ``--help``)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


EXIT_CODES = """\
exit codes, the same for every command:
  0      done: the command did what it was asked (a mission ended SUCCESS, all files valid)
  1      a mission or a check failed: the tree ended FAILURE, the backend faulted or lost
         its bus while running, a servo is missing or faulty, the planner refused a climb,
         a benchmark missed its goal, an experiment did not run
  2      bad input or usage: a bad argument or number, a missing or invalid file (a mission
         or world with problems), an unknown name, a port or device that is not there
  128+N  stopped by signal N (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP)

missions: joistbt missions lists the shipped ones; MISSION is one of their names or a file.
output: generated files go to ./out unless --out or -o says otherwise."""


def build_parser() -> argparse.ArgumentParser:
    """The ``joistbt`` parser with every subcommand of ``joistbt/commands/``."""
    parser = _Parser(
        prog="joistbt",
        description="Behaviour-tree missions for a hexapod that climbs attic joists.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"joistbt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{commands.__name__}.{info.name}").register(sub)
    return parser


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """The parser, built once a process (some 80 ms: argparse looks up every help string's
    translation), as in-process callers run many commands."""
    return build_parser()


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; input errors print a located message and exit 2, never a traceback."""
    parser = _parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        # SIGTERM and SIGHUP stop a command as Ctrl-C does (argv None: the process's own)
        with signals.handled(process=argv is None):
            return int(args.func(args) or 0)
    except SourceError as exc:
        print(str(exc), file=sys.stderr)  # file:line:col: message, one per line
        return exc.exit_code
    except JoistbtError as exc:
        print(f"joistbt {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        signum = signals.signum_of(exc)
        print(f"joistbt {args.command}: interrupted ({signals.describe(signum)})",
              file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:
        return 0

"""Generated output goes to ./out by default; only ``make docs`` (explicit paths) replaces
the shipped pages, and the results page names the command that made it."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from joistbt.cli import build_parser
from joistbt.commands.experiments import _command_line

ROOT = Path(__file__).resolve().parents[2]


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """Every subcommand's parser, nested ones (``bench mission``) by their full name."""
    out: dict[str, argparse.ArgumentParser] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out[name] = sub
                out.update({f"{name} {k}": v for k, v in _subcommands(sub).items()})
    return out


def test_no_command_writes_into_docs_by_default():
    into_docs = [f"{name} {action.option_strings or action.dest}: {action.default}"
                 for name, sub in _subcommands(build_parser()).items()
                 for action in sub._actions
                 if isinstance(action.default, (str, Path))
                 and Path(action.default).parts[:1] == ("docs",)]
    assert into_docs == []


def test_experiments_and_plot_climb_default_to_out():
    parser = build_parser()
    args = parser.parse_args(["experiments"])
    assert args.out == Path("out")
    assert _command_line(args)[:1] == ["--workers"]  # the default is not repeated
    args = parser.parse_args(["experiments", "--out", "docs", "--workers", "2"])
    assert _command_line(args) == ["--out", "docs", "--workers", "2"]
    assert parser.parse_args(["plot-climb"]).output == "out/climb.png"


def test_make_docs_makes_the_results_page_with_the_command_it_names():
    makefile = (ROOT / "Makefile").read_text()
    target = makefile.split("\ndocs: ")[1].split("\n\n")[0]
    workers = re.search(r"^WORKERS \?= (\d+)$", makefile, re.M).group(1)
    command = re.search(r"joistbt (experiments .*)$", target, re.M).group(1)
    command = command.replace("$(WORKERS)", workers)
    assert command == "experiments --out docs --workers 2"
    page = (ROOT / "docs" / "results.md").read_text()
    assert f"- command: `joistbt {command}`\n" in page
    for figure in ("docs/img/climb.png", "docs/img/climb_0.13x0.08.png",
                   "docs/img/cross_joist.png", "docs/behaviours.md"):
        assert f"-o {figure}\n" in target + "\n"
        assert (ROOT / figure).exists()

"""Every joistbt command shown in the docs is one the CLI takes, and the blocks marked
``<!-- runnable -->`` run as shown: in an empty folder, with no traceback, the exit code
the block shows (``$ echo $?``) or 0, and, where a ``$ command`` block shows its output,
exactly that output.

A runnable block may name a file that the same page defines as a YAML example whose
``name:`` is the file's stem (``walk_to_joist.yaml``); the test writes it first. Blocks
without the mark are commands that need hardware, a cluster, a user's own file or many
minutes; their arguments are still parsed here, so a renamed option fails the suite.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from joistbt.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
GENERATED = {"results.md", "behaviours.md"}  # written by commands, checked elsewhere
MARK = "<!-- runnable -->"
OUTPUT_LINE = re.compile(r"^joistbt( [a-z-]+)*: ")  # "joistbt pose: error: ..." is output


@dataclass
class Command:
    argv: list[str]
    output: list[str] | None = None  # shown after a "$ " line, if any
    code: int = 0


@dataclass
class Block:
    page: Path
    line: int
    runnable: bool
    commands: list[Command] = field(default_factory=list)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def _argv(line: str) -> list[str]:
    """The first command of a shell line (``a && b``: a; ``a &``: a)."""
    words = shlex.split(line, comments=True)
    for i, word in enumerate(words):
        if word in ("&", "&&", ";", "|"):
            return words[:i]
    return words


def _parse(page: Path) -> list[Block]:
    blocks: list[Block] = []
    lines = page.read_text().splitlines()
    i = 0
    while i < len(lines):
        if not lines[i].startswith("```"):
            i += 1
            continue
        start, body = i + 1, []
        i += 1
        while i < len(lines) and not lines[i].startswith("```"):
            body.append(lines[i])
            i += 1
        i += 1
        if lines[start - 1].strip() not in ("```", "```console", "```sh"):
            continue  # yaml, json, python, ...
        block = Block(page, start, start >= 2 and lines[start - 2].strip() == MARK)
        console = any(b.startswith("$ ") for b in body)
        current: Command | None = None
        for text in body:
            if console and text.startswith("$ "):
                argv = _argv(text[2:])
                if argv[:1] == ["echo"] and argv[1:] == ["$?"]:
                    current = Command(["echo"])
                    continue
                if current is not None and current.argv == ["echo"]:
                    current = None
                current = Command(argv, output=[])
                if argv[:1] == ["joistbt"]:
                    block.commands.append(current)
            elif console and current is not None:
                if current.argv == ["echo"]:
                    block.commands[-1].code = int(text)
                elif current.output is not None:
                    current.output.append(text)
            elif not console and text.startswith("joistbt ") and not OUTPUT_LINE.match(text):
                block.commands.append(Command(_argv(text)))
        if block.commands:
            blocks.append(block)
    return blocks


BLOCKS = [b for page in PAGES if page.name not in GENERATED for b in _parse(page)]
RUNNABLE = [b for b in BLOCKS if b.runnable]


def test_the_docs_show_commands_and_mark_some_runnable():
    assert len(BLOCKS) >= 15
    assert len(RUNNABLE) >= 5
    assert not [p for p in PAGES if MARK in p.read_text()
                and not any(b.page == p and b.runnable for b in BLOCKS)]


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.where)
def test_every_shown_command_parses(block):
    parser = build_parser()
    for command in block.commands:
        if any(w.startswith("[") for w in command.argv):
            continue  # a synopsis, not a command line
        try:
            parser.parse_args(command.argv[1:])
        except SystemExit as stop:
            pytest.fail(f"{block.where}: {shlex.join(command.argv)} is refused "
                        f"(exit {stop.code})")


def _example_files(page: Path) -> dict[str, str]:
    """The page's whole YAML examples by ``name:`` (a mission file named after it)."""
    found = {}
    for text in re.findall(r"```yaml\n(.*?)```", page.read_text(), re.S):
        name = re.match(r"name: (\w+)\n", text)
        if name:
            found[f"{name.group(1)}.yaml"] = text
    return found


@pytest.mark.parametrize("block", RUNNABLE, ids=lambda b: b.where)
def test_runnable_blocks_run_as_shown(block, tmp_path):
    examples = _example_files(block.page)
    for command in block.commands:
        for word in command.argv:
            if word in examples and not (tmp_path / word).exists():
                (tmp_path / word).write_text(examples[word])
        done = subprocess.run([sys.executable, "-m", *command.argv], cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
        shown = f"{block.where}: {shlex.join(command.argv)}"
        both = done.stdout + done.stderr
        assert "Traceback" not in both, f"{shown}\n{both}"
        assert done.returncode == command.code, f"{shown}: exit {done.returncode}\n{both}"
        if command.output:
            assert both.splitlines() == command.output, shown

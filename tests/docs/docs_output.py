"""The docs' generated sections and the transcripts of the commands that make them.

A generated section is a table or a fenced block directly below one or more marks

    <!-- output: joistbt bench locomotion -->

each naming a command whose output the section shows (a table that puts several runs
side by side has one mark per run, one above the other). The command's output is kept in
``docs/output/<slug>.txt``: its first line is the command, the rest its stdout as printed.
``tests/docs/test_outputs.py`` checks every number of a section against its transcripts.

Run as a script it writes the transcripts again (``make docs-output``, ``make docs``)::

    python tests/docs/docs_output.py --list                 # marks, transcripts, where
    python tests/docs/docs_output.py                        # run every marked command
    python tests/docs/docs_output.py --only "joistbt bench locomotion"
    python tests/docs/docs_output.py --skip "joistbt bench mission"

``--only`` and ``--skip`` take command prefixes. Commands run from the repository's root,
one at a time, with this interpreter (``joistbt ...`` as ``python -m joistbt ...``).
"""

from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUTPUT = ROOT / "docs" / "output"
# Pages written whole by a command: the page is the output (make docs), it carries no marks.
GENERATED = {"results.md", "behaviours.md"}
MARK = re.compile(r"^<!-- output: (.+?) -->$")
COMMENT = re.compile(r"^<!--.*-->$")
# What a command needs done first, in the same folder.
BEFORE = {
    "joistbt record summary out/climb.rrd": ["joistbt run --record out/climb.rrd --force"],
}
# A number as the docs write it: not part of a word (p90, L515, 640x480 and 2x are names).
DOC_NUMBER = re.compile(r"(?<![\w.])\d+(?:\.\d+)?(?:/\d+(?:\.\d+)?)?(?![\w/]|\.\d)")
# A number as a transcript prints it: anywhere (0.06x0.03 holds 0.06 and 0.03).
OUTPUT_NUMBER = re.compile(r"\d+(?:\.\d+)?(?:/\d+(?:\.\d+)?)?")
# Inline code that is a command line, not a number the command printed.
COMMAND_SPAN = re.compile(r"`(?:joistbt|python|taskset) [^`]*`")


def pages() -> list[Path]:
    return [ROOT / "README.md",
            *sorted(p for p in (ROOT / "docs").glob("*.md") if p.name not in GENERATED)]


def slug(command: str) -> str:
    """The transcript's name: ``joistbt bench perception --seed 1`` ->
    ``bench-perception-seed-1``; a ``python`` script goes by its file's stem."""
    words = shlex.split(command)
    if words[0] == "joistbt":
        words = words[1:]
    elif words[0] == "python":
        words = [Path(words[1]).stem, *words[2:]]
    text = re.sub(r"[^a-z0-9.]+", "-", " ".join(words).lower())
    return re.sub(r"(?<!\d)\.|\.(?!\d)", "-", text).strip("-")


def transcript_path(command: str) -> Path:
    return OUTPUT / f"{slug(command)}.txt"


@dataclass
class Section:
    page: Path
    line: int  # first line of the table or of the fence, 1-based
    commands: list[str]
    kind: str  # "table" or "block"
    body: list[tuple[int, str]] = field(default_factory=list)  # (line, text)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    def numbers(self) -> list[tuple[int, str]]:
        """Every number the section shows, by line, leaving out its command lines."""
        found = []
        for n, text in self.body:
            if self.kind == "block" and text.startswith("$ "):
                continue  # the command, as a console shows it
            if self.kind == "table" and re.fullmatch(r"\|?(\s*:?-+:?\s*\|)+\s*:?-*:?\s*", text):
                continue  # the header's rule
            found += [(n, m.group()) for m in DOC_NUMBER.finditer(COMMAND_SPAN.sub("", text))]
        return found


def parse(page: Path) -> tuple[list[Section], list[str]]:
    """The marked sections of a page, and what is wrong with its marks. A mark, its
    section and the section's lines may be indented alike (inside a list item)."""
    lines = [line.strip() for line in page.read_text().splitlines()]
    sections: list[Section] = []
    problems: list[str] = []
    rel = page.relative_to(ROOT)
    i = 0
    in_fence = False
    while i < len(lines):
        if lines[i].startswith("```"):
            in_fence = not in_fence
        if in_fence or not MARK.match(lines[i]):
            i += 1
            continue
        start, commands = i, []
        while i < len(lines) and COMMENT.match(lines[i]):
            mark = MARK.match(lines[i])
            if mark:
                commands.append(mark.group(1))
            i += 1
        if i < len(lines) and lines[i].startswith("|"):
            section = Section(page, i + 1, commands, "table")
            while i < len(lines) and lines[i].startswith("|"):
                section.body.append((i + 1, lines[i]))
                i += 1
        elif i < len(lines) and lines[i].startswith("```"):
            section = Section(page, i + 1, commands, "block")
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                section.body.append((i + 1, lines[i]))
                i += 1
            i += 1
        else:
            problems.append(f"{rel}:{start + 1}: the mark is not directly above a table or "
                            "a fenced block")
            continue
        sections.append(section)
    return sections, problems


def all_sections() -> tuple[list[Section], list[str]]:
    sections: list[Section] = []
    problems: list[str] = []
    for page in pages():
        found, wrong = parse(page)
        sections += found
        problems += wrong
    return sections, problems


def commands() -> list[str]:
    """Every marked command once, in the order the docs first mark it."""
    seen: dict[str, None] = {}
    for section in all_sections()[0]:
        seen.update(dict.fromkeys(section.commands))
    return list(seen)


def argv(command: str) -> list[str]:
    words = shlex.split(command)
    if words[0] == "joistbt":
        return [sys.executable, "-m", "joistbt", *words[1:]]
    if words[0] == "python":
        return [sys.executable, *words[1:]]
    return words


def write_transcript(command: str) -> tuple[int, str]:
    """Run the command (and what it needs first) and keep its stdout; its exit code and
    stderr. A command may exit non-zero (a benchmark's missed goal, a refused file);
    a traceback is a failure, and writes no transcript."""
    for first in BEFORE.get(command, []):
        subprocess.run(argv(first), cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    done = subprocess.run(argv(command), cwd=ROOT, capture_output=True, text=True)
    if "Traceback" in done.stderr:
        return done.returncode, done.stderr
    out = done.stdout if done.stdout.endswith("\n") or not done.stdout else done.stdout + "\n"
    OUTPUT.mkdir(parents=True, exist_ok=True)
    transcript_path(command).write_text(f"{command}\n{out}")
    return done.returncode, done.stderr


def main(args: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--list", action="store_true", help="list the marks, run nothing")
    parser.add_argument("--only", nargs="+", default=[], metavar="PREFIX",
                        help="run only the commands that start with one of these")
    parser.add_argument("--skip", nargs="+", default=[], metavar="PREFIX",
                        help="leave out the commands that start with one of these")
    opts = parser.parse_args(args)
    sections, problems = all_sections()
    for problem in problems:
        print(problem, file=sys.stderr)
    chosen = [c for c in commands()
              if (not opts.only or any(c.startswith(p) for p in opts.only))
              and not any(c.startswith(p) for p in opts.skip)]
    if opts.list:
        for command in commands():
            where = ", ".join(s.where for s in sections if command in s.commands)
            path = transcript_path(command)
            state = "" if path.exists() else " (no transcript)"
            print(f"{path.relative_to(ROOT)}{state}: {command}  [{where}]")
        return 0
    failed = 0
    for command in chosen:
        t0 = time.monotonic()
        code, errors = write_transcript(command)
        if "Traceback" in errors:
            failed += 1
            print(f"{command}: failed, no transcript written\n{errors}", file=sys.stderr)
            continue
        print(f"{transcript_path(command).relative_to(ROOT)}: {command} (exit {code}, "
              f"{time.monotonic() - t0:.0f} s)", file=sys.stderr)
    return 1 if problems or failed else 0


if __name__ == "__main__":
    sys.exit(main())

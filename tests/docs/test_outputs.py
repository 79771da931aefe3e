"""Every generated section of the docs shows what its command printed.

A table or fenced block directly below ``<!-- output: COMMAND -->`` marks shows output
kept in ``docs/output/<slug>.txt`` (``tests/docs/docs_output.py``; ``make docs-output``
writes them again). Checked here: each mark sits on a section and has a transcript that
starts with its command, each transcript has a mark, and every number of a section
(table cells and block lines, leaving out the command lines) is a number its transcripts
print, token for token (``0.15``, ``40/40``; signs aside). The commands that are
deterministic and take a second run again here and must print their transcript, and the
behaviours page must be what ``joistbt behaviours --markdown`` prints.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from docs_output import (
    OUTPUT,
    OUTPUT_NUMBER,
    ROOT,
    Section,
    all_sections,
    commands,
    parse,
    transcript_path,
)

from joistbt.cli import main

SECTIONS, PROBLEMS = all_sections()
COMMANDS = commands()
# Deterministic and cheap (about a second in all, run in this process).
RERUN = ["joistbt missions",
         "joistbt validate cross_joist --set yaw_tolerance_deg=60 --set crop_forward=12"]
TIMING = re.compile(r"\d(?:\.\d+)? ?(?:ms|us|s)\b")  # a line that times something


def _printed(path: Path) -> set[str]:
    return set(OUTPUT_NUMBER.findall(path.read_text()))


def test_marks_sit_on_sections_and_the_docs_have_them():
    assert PROBLEMS == []
    assert len(SECTIONS) >= 14
    assert {s.page.name for s in SECTIONS} >= {"perception.md", "locomotion.md",
                                                "hardware.md", "records.md", "missions.md"}
    assert set(RERUN) <= set(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_mark_has_a_transcript_that_starts_with_its_command(command):
    path = transcript_path(command)
    assert path.exists(), f"no {path.relative_to(ROOT)} for {command!r}: make docs-output"
    assert path.read_text().split("\n", 1)[0] == command


def test_every_transcript_has_a_mark():
    marked = {transcript_path(c) for c in COMMANDS}
    assert sorted(p.name for p in OUTPUT.glob("*") if p not in marked) == []


@pytest.mark.parametrize("section", SECTIONS, ids=lambda s: s.where)
def test_every_number_of_a_section_is_printed_by_its_commands(section):
    transcripts = [transcript_path(c) for c in section.commands]
    absent = [str(p.relative_to(ROOT)) for p in transcripts if not p.exists()]
    assert absent == [], f"{section.where}: no transcript {', '.join(absent)}"
    printed = set().union(*(_printed(p) for p in transcripts))
    wrong = [f"line {n}: {number}" for n, number in section.numbers() if number not in printed]
    assert wrong == [], (f"{section.where}: numbers its commands did not print "
                         f"({', '.join(section.commands)}): " + "; ".join(wrong))


def _untimed(lines: list[str]) -> list[str]:
    return [line for line in lines if not TIMING.search(line)]


@pytest.mark.parametrize("command", RERUN)
def test_cheap_commands_print_their_transcript(command, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)  # paths in messages are printed relative to the folder
    main(shlex.split(command)[1:])
    shown = transcript_path(command).read_text().splitlines()[1:]
    assert _untimed(capsys.readouterr().out.splitlines()) == _untimed(shown)


def test_the_behaviours_page_is_the_commands_output(capsys):
    assert main(["behaviours", "--markdown"]) == 0
    assert capsys.readouterr().out == (ROOT / "docs" / "behaviours.md").read_text()


def test_the_number_check_reads_cells_and_lines_but_not_commands(tmp_path, monkeypatch):
    page = tmp_path / "page.md"
    page.write_text(
        "text 7.5\n\n"
        "<!-- output: joistbt bench x --seed 3 -->\n"
        "<!-- output: joistbt bench y -->\n"
        "| run | command | p90 | detected |\n| --- | --- | --- | --- |\n"
        "| 640x480 | `joistbt bench x --seed 3` | 0.15 / 1.50 | 39/40 (97 %) |\n\n"
        "  <!-- output: joistbt bench z -->\n  ```\n  $ joistbt bench z --repeat 9\n"
        "  wall 23.5 s, +15.9 %\n  ```\n"
        "<!-- output: joistbt bench w -->\n\nnot a section\n")
    monkeypatch.setattr("docs_output.ROOT", tmp_path)
    sections, problems = parse(page)
    assert problems == ["page.md:14: the mark is not directly above a table or a fenced block"]
    table, block = sections
    assert (table.commands, table.kind) == (["joistbt bench x --seed 3", "joistbt bench y"],
                                            "table")
    assert [n for _, n in table.numbers()] == ["0.15", "1.50", "39/40", "97"]
    assert (block.commands, [n for _, n in block.numbers()]) == (["joistbt bench z"],
                                                                 ["23.5", "15.9"])
    assert isinstance(table, Section) and table.numbers()[0][0] == 7

"""Errors a user can act on: they carry a located, readable message and never a traceback."""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


class JoistbtError(Exception):
    """An error caused by input or configuration; the CLI prints it and exits 2."""

    exit_code = 2


@dataclass(frozen=True)
class Mark:
    """A position in a source file; line and column are 1-based, as editors show them."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Problem:
    """One located problem: where, and what was expected against what was found."""

    mark: Mark
    message: str

    def __str__(self) -> str:
        return f"{self.mark}: {self.message}"


class SourceError(JoistbtError):
    """One or more located problems in a file, reported together."""

    def __init__(self, problems: Sequence[Problem]) -> None:
        self.problems = sorted(problems, key=lambda p: (p.mark.file, p.mark.line, p.mark.col))
        super().__init__("\n".join(str(p) for p in self.problems))


def number_text(value: object) -> str:
    """A number as a message shows it: an integer too long to read by its count of digits
    (which needs no conversion to text: Python refuses that past 4300 digits)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= 10**20:
        digits = int((abs(value).bit_length() - 1) * math.log10(2))
        while 10**digits <= abs(value):
            digits += 1
        return f"an integer of {digits} digits"
    return str(value)


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """A "; did you mean 'x'?" suffix for a misspelt name, or "" when nothing is close."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""

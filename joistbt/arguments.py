"""Range-checked number arguments of the commands: argparse types that refuse a value outside
its range in one line naming the argument (``argument --seed: expected ...``, exit 2)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

SEED_MAX = 2**32 - 1  # numpy's and PyBullet's seeds are unsigned 32-bit
PORT_MAX = 65_535


def _bounds(low: float | None, high: float | None, low_open: bool) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"<= {high:g}")
    return " and ".join(parts)


def real(low: float | None = None, high: float | None = None, *,
         low_open: bool = False) -> Callable[[str], float]:
    """A finite number in [low, high] (``low_open``: above low, not equal to it)."""
    want = "a finite number" + (f" {_bounds(low, high, low_open)}" if low is not None
                                or high is not None else "")

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {want}, found '{text}'") from None
        inside = (math.isfinite(value)
                  and (low is None or (value > low if low_open else value >= low))
                  and (high is None or value <= high))
        if not inside:
            raise argparse.ArgumentTypeError(f"expected {want}, found {text}")
        return value

    return parse


def whole(low: int, high: int) -> Callable[[str], int]:
    """A whole number from low to high."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number from {low} to {high}, "
                                             f"found '{text}'") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected a whole number from {low} to {high}, "
                                             f"found {text}")
        return value

    return parse


seed = whole(0, SEED_MAX)
port = whole(1, PORT_MAX)
positive_count = whole(1, 1_000_000)
baud = whole(9_600, 4_500_000)

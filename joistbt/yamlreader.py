"""Reading typed values out of a located YAML tree, collecting every problem of a file.

World and robot files are written by hand, so one bad value must not hide the next:
``Reader`` records each problem with its place (``file:line:col``) and returns a
default, and the caller raises ``SourceError(reader.problems)`` once the file is read.
"""

from __future__ import annotations

import math

from joistbt.errors import Mark, Problem, did_you_mean
from joistbt.yamlsource import YMap, YNode, YSeq, kind_name


def finite(v: float) -> bool:
    """A finite number (an integer too large for a float is not)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


class Reader:
    """Collects every located problem of one file, so all are reported together."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def fail(self, mark: Mark, message: str) -> None:
        self.problems.append(Problem(mark, message))

    def mapping(self, node: YNode | None, where: str, allowed: tuple[str, ...],
                required: tuple[str, ...] = (), *, parent: Mark | None = None,
                retired: dict[str, str] | None = None) -> YMap | None:
        """``node`` as a mapping with only ``allowed`` keys and every ``required`` one.

        A missing section (``node`` None) is reported at ``parent``; a ``retired`` key is
        reported with its own message instead of as unknown.
        """
        if node is None:
            if parent is not None:
                self.fail(parent, f"{where}: expected a mapping, found nothing")
            return None
        if not isinstance(node, YMap):
            self.fail(node.mark, f"{where}: expected a mapping, found {kind_name(node)}")
            return None
        for key in node:
            if retired and key in retired:
                self.fail(node.keys[key], retired[key])
            elif key not in allowed:
                self.fail(node.keys[key], f"{where}: unknown key '{key}'"
                          f"{did_you_mean(key, allowed)} (expected one of: {', '.join(allowed)})")
        for key in required:
            if key not in node:
                self.fail(node.mark, f"{where}: missing key '{key}'")
        return node

    def number(self, m: YMap, key: str, where: str, default: float, *, low: float | None = None,
               high: float | None = None, open_low: bool = False) -> float:
        """A finite number within [low, high] (low excluded when ``open_low``), else ``default``."""
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not finite(v):
            number = isinstance(v, (int, float)) and not isinstance(v, bool)
            found = ("a number too large for a float" if isinstance(v, int) and number
                     else kind_name(node))
            self.fail(node.mark, f"{where}.{key}: expected a {'finite ' if number else ''}"
                      f"number, found {found}")
            return default
        if low is not None and (v < low or (open_low and v == low)):
            rel = ">" if open_low else ">="
            self.fail(node.mark, f"{where}.{key}: expected a number {rel} {low}, found {v:g}")
        if high is not None and v > high:
            self.fail(node.mark, f"{where}.{key}: expected a number <= {high}, found {v:g}")
        return float(v)

    def measure(self, m: YMap, key: str, where: str, positive: bool = False) -> float:
        """A number as written, NaN when absent (``mapping`` reports a missing required key)."""
        value = m.get(key)
        if value is None:
            return math.nan
        v = value.plain()
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(value.mark, f"{where}.{key}: expected a number, found {kind_name(value)}")
            return math.nan
        if positive and v <= 0:
            self.fail(value.mark, f"{where}.{key}: expected a positive number, found {v}")
        return float(v)

    def optional_number(self, m: YMap, key: str, where: str, *, low: float | None = None,
                        high: float | None = None) -> float | None:
        """A number, or None when the key is absent or null."""
        node = m.get(key)
        if node is None or node.plain() is None:
            return None
        return self.number(m, key, where, 0.0, low=low, high=high)

    def boolean(self, m: YMap, key: str, where: str, default: bool) -> bool:
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if not isinstance(v, bool):
            self.fail(node.mark, f"{where}.{key}: expected true or false, found {kind_name(node)}")
            return default
        return v

    def string(self, m: YMap, key: str, where: str, default: str) -> str:
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if not isinstance(v, str) or not v:
            self.fail(node.mark, f"{where}.{key}: expected a name, found {kind_name(node)}")
            return default
        return v

    def sequence(self, node: YNode | None, where: str) -> list[YNode]:
        """``node`` as a list (empty when absent)."""
        if node is None:
            return []
        if not isinstance(node, YSeq):
            self.fail(node.mark, f"{where}: expected a list, found {kind_name(node)}")
            return []
        return list(node)

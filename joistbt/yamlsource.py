"""Safe YAML loading that keeps every value's file, line and column.

Mission and world files are written by hand, so their errors must point at the
place to fix. This module turns a YAML file into a small tree of located nodes
(``YMap``, ``YSeq``, ``YScalar``) and refuses what PyYAML silently accepts or
what could hurt the process: duplicate keys, non-string keys, Python tags,
several documents, binary garbage, oversized files and alias bombs (anchors
that expand to millions of nodes; expansion is counted and stopped early, so
memory stays bounded).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from joistbt.errors import Mark, Problem, SourceError

MAX_FILE_BYTES = 1 << 20
MAX_NODES = 20_000
_PLAIN_TAGS = ("tag:yaml.org,2002:map", "tag:yaml.org,2002:seq")


@dataclass
class YNode:
    """A located YAML value."""

    mark: Mark

    def plain(self) -> Any:
        """The value as plain Python data (dicts, lists, scalars), marks dropped."""
        raise NotImplementedError


@dataclass
class YScalar(YNode):
    value: Any = None

    def plain(self) -> Any:
        return self.value


@dataclass
class YSeq(YNode):
    items: list[YNode] = field(default_factory=list)

    def plain(self) -> Any:
        return [item.plain() for item in self.items]

    def __iter__(self) -> Iterator[YNode]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)


@dataclass
class YMap(YNode):
    """A mapping with string keys; ``keys`` keeps each key's own mark for errors."""

    values: dict[str, YNode] = field(default_factory=dict)
    keys: dict[str, Mark] = field(default_factory=dict)

    def plain(self) -> Any:
        return {k: v.plain() for k, v in self.values.items()}

    def get(self, key: str) -> YNode | None:
        return self.values.get(key)

    def __contains__(self, key: object) -> bool:
        return key in self.values

    def __iter__(self) -> Iterator[str]:
        return iter(self.values)

    def items(self) -> Iterator[tuple[str, YNode]]:
        return iter(self.values.items())


def kind_name(node: YNode) -> str:
    """What a node is, in the words an error message uses ("a mapping", "the number 3")."""
    if isinstance(node, YMap):
        return "a mapping"
    if isinstance(node, YSeq):
        return "a list"
    value = node.plain()
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        return f"the number {value}"
    if isinstance(value, str):
        return f"the string '{value}'" if len(value) <= 40 else "a long string"
    return f"a {type(value).__name__}"


def _mark(name: str, yaml_mark: yaml.Mark | None) -> Mark:
    if yaml_mark is None:
        return Mark(name, 1, 1)
    return Mark(name, yaml_mark.line + 1, yaml_mark.column + 1)


class _Builder:
    def __init__(self, name: str, loader: yaml.SafeLoader, max_nodes: int) -> None:
        self.name = name
        self.loader = loader
        self.max_nodes = max_nodes
        self.count = 0
        self.problems: list[Problem] = []

    def build(self, node: yaml.Node) -> YNode:
        self.count += 1
        if self.count > self.max_nodes:
            raise SourceError([Problem(
                _mark(self.name, node.start_mark),
                f"expected at most {self.max_nodes} values, found more (an alias bomb, "
                "or a file that should be split with includes)",
            )])
        mark = _mark(self.name, node.start_mark)
        if not isinstance(node, yaml.ScalarNode) and node.tag not in _PLAIN_TAGS:
            self.problems.append(Problem(mark, f"expected a plain value, found the tag "
                                         f"'{node.tag}'; tags are not allowed"))
            return YScalar(mark, None)
        if isinstance(node, yaml.MappingNode):
            out = YMap(mark)
            self.loader.flatten_mapping(node)
            for key_node, value_node in node.value:
                key_mark = _mark(self.name, key_node.start_mark)
                if not isinstance(key_node, yaml.ScalarNode):
                    self.problems.append(Problem(key_mark, "expected a plain key, found a "
                                                 "mapping or list used as a key"))
                    continue
                key = self._scalar(key_node)
                if not isinstance(key, str):
                    found = kind_name(YScalar(key_mark, key))
                    msg = f"expected a name as key, found {found}"
                    self.problems.append(Problem(key_mark, msg))
                    continue
                if key in out.values:
                    first = out.keys[key]
                    self.problems.append(Problem(
                        key_mark, f"duplicate key '{key}' (first given at line {first.line}); "
                        "remove one of them"))
                    continue
                out.keys[key] = key_mark
                out.values[key] = self.build(value_node)
            return out
        if isinstance(node, yaml.SequenceNode):
            return YSeq(mark, [self.build(item) for item in node.value])
        return YScalar(mark, self._scalar(node))

    def _scalar(self, node: yaml.ScalarNode) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except yaml.constructor.ConstructorError as exc:
            self.problems.append(Problem(
                _mark(self.name, node.start_mark),
                f"expected a plain value, found the tag '{node.tag}' ({exc.problem}); "
                "tags are not allowed",
            ))
            return None


def _reader_problem(name: str, text: str, exc: yaml.reader.ReaderError) -> Problem:
    """A character YAML does not allow (a control character), located by line and column."""
    before = text[: exc.position]
    line = before.count("\n") + 1
    col = exc.position - (before.rfind("\n") + 1) + 1
    char = exc.character if isinstance(exc.character, int) else ord(str(exc.character)[:1] or " ")
    return Problem(Mark(name, line, col), f"expected YAML text, found the control character "
                   f"#x{char:04x}, which YAML does not allow (a binary file?)")


def parse(text: str | bytes, name: str = "<string>", max_nodes: int = MAX_NODES) -> YNode:
    """Parse one YAML document into located nodes; every problem raises one ``SourceError``."""
    if isinstance(text, bytes):
        if len(text) > MAX_FILE_BYTES:
            raise SourceError([Problem(Mark(name, 1, 1), f"expected a file under "
                                       f"{MAX_FILE_BYTES} bytes, found {len(text)} bytes")])
        if b"\x00" in text:
            raise SourceError([Problem(Mark(name, 1, 1), "expected YAML text, found binary "
                                       "data (a NUL byte)")])
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = text[: exc.start].count(b"\n") + 1
            raise SourceError([Problem(Mark(name, line, 1), "expected UTF-8 text, found "
                                       "bytes that are not (a binary file?)")]) from None
    if len(text) > MAX_FILE_BYTES:
        raise SourceError([Problem(Mark(name, 1, 1), f"expected a file under {MAX_FILE_BYTES} "
                                   f"bytes, found {len(text)} characters")])
    try:
        loader = yaml.SafeLoader(text)  # refuses control characters at once (ReaderError)
    except yaml.reader.ReaderError as exc:
        raise SourceError([_reader_problem(name, text, exc)]) from None
    try:
        root = loader.get_single_node()
        if root is None:
            raise SourceError([Problem(Mark(name, 1, 1), "expected a mapping, found an "
                                       "empty file")])
        builder = _Builder(name, loader, max_nodes)
        tree = builder.build(root)
    except yaml.MarkedYAMLError as exc:
        where = exc.problem_mark or exc.context_mark
        what = exc.problem or exc.context or "malformed YAML"
        if "expected a single document" in str(exc):
            what = "expected one YAML document, found several (remove the '---' separators)"
        raise SourceError([Problem(_mark(name, where), f"YAML syntax error: {what}")]) from None
    except yaml.reader.ReaderError as exc:
        raise SourceError([_reader_problem(name, text, exc)]) from None
    except yaml.YAMLError as exc:
        raise SourceError([Problem(Mark(name, 1, 1), f"YAML error: {exc}")]) from None
    finally:
        loader.dispose()
    if builder.problems:
        raise SourceError(builder.problems)
    return tree


def load(path: str | Path, max_nodes: int = MAX_NODES) -> YNode:
    """Read and parse a YAML file; a missing or unreadable file is a ``SourceError`` too."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SourceError([Problem(Mark(str(path), 1, 1), f"expected a file under "
                                       f"{MAX_FILE_BYTES} bytes, found {size} bytes")])
        data = p.read_bytes()
    except OSError as exc:
        raise SourceError([Problem(Mark(str(path), 1, 1),
                                   f"cannot read the file: {exc.strerror}")]) from None
    return parse(data, str(path), max_nodes)

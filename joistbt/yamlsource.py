"""Safe YAML loading that keeps every value's file, line and column.

Mission and world files are written by hand, so their errors must point at the
place to fix. This module turns a YAML file into a small tree of located nodes
(``YMap``, ``YSeq``, ``YScalar``) and refuses what PyYAML silently accepts or
what could hurt the process: duplicate keys, non-string keys, tags, several
documents, binary garbage, special files (a FIFO, a device), oversized files,
nesting too deep to walk, and alias bombs.

Limits hold *before* the work: the file's type and size are checked before it is
read, and the tree is composed from PyYAML's event stream without recursion, so
depth and the number of values (aliases counted as expanded) are checked as the
events arrive. A syntax error does not hide the rest of the file: the offending
line is left out and the rest is read again, up to ``MAX_RECOVERIES`` times.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import yaml

from joistbt.errors import Mark, Problem, SourceError, number_text

MAX_FILE_BYTES = 1 << 20
MAX_NODES = 20_000
MAX_DEPTH = 200
MAX_RECOVERIES = 10
# libyaml's parser when PyYAML has it (the same events, ten times faster), else PyYAML's own.
_LOADER: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_MERGE_TAG = "tag:yaml.org,2002:merge"


@dataclass
class YNode:
    """A located YAML value; ``damaged`` when a line inside it was left out after a syntax error."""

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
    damaged: bool = field(default=False, compare=False, repr=False)
    written: int | None = field(default=None, compare=False, repr=False)  # items in the
    # source, where some could not be read (a BT.CPP XML node refused and reported)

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
    damaged: bool = field(default=False, compare=False, repr=False)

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


@dataclass
class Parsed:
    """What a file gave: its tree (None when nothing could be read) and every problem found."""

    root: YNode | None
    problems: list[Problem] = field(default_factory=list)
    recovered: bool = False  # a syntax error was skipped: the tree lacks the lines named

    def tree(self) -> YNode:
        """The tree, or one ``SourceError`` with every problem."""
        if self.problems or self.root is None:
            raise SourceError(self.problems)
        return self.root


def is_damaged(node: YNode | None) -> bool:
    """True when a syntax error's line inside ``node`` was left out (so "missing" may be false)."""
    return bool(getattr(node, "damaged", False))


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
        shown = number_text(value)
        return shown if shown.startswith("an integer of") else f"the number {shown}"
    if isinstance(value, str):
        return f"the string '{value}'" if len(value) <= 40 else "a long string"
    return f"a {type(value).__name__}"


class _YamlMark(Protocol):
    """A position as PyYAML reports it (0-based): its own Mark, or libyaml's."""

    @property
    def line(self) -> int: ...
    @property
    def column(self) -> int: ...


def _mark(name: str, yaml_mark: _YamlMark | None) -> Mark:
    if yaml_mark is None:
        return Mark(name, 1, 1)
    return Mark(name, yaml_mark.line + 1, yaml_mark.column + 1)


class _Fatal(Exception):
    """A limit was crossed: stop composing (the problem is already recorded)."""


@dataclass
class _Open:
    node: YMap | YSeq
    start_line: int
    anchor: str | None = None
    tagged: bool = False  # refused (a tag): becomes a null value
    key: YScalar | None = None  # a mapping waiting for the value of this key
    merges: list[tuple[YNode, Mark]] = field(default_factory=list)
    explicit: set[str] = field(default_factory=set)
    size: int = 1
    height: int = 1


class _Composer:
    """Builds located nodes from PyYAML events with an explicit stack (no recursion)."""

    def __init__(self, name: str, loader: Any, max_nodes: int, max_depth: int,
                 skipped: set[int]) -> None:
        self.name = name
        self.loader = loader
        self.max_nodes = max_nodes
        self.max_depth = max_depth
        self.skipped = skipped
        self.count = 0
        self.problems: list[Problem] = []
        self.anchors: dict[str, tuple[YNode, int, int]] = {}  # node, size, height
        self.stack: list[_Open] = []
        self.partial = False  # a refused value was left out

    def fatal(self, mark: Mark, message: str) -> None:
        self.problems.append(Problem(mark, message))
        raise _Fatal

    def compose(self) -> YNode | None:
        loader = self.loader
        loader.get_event()  # StreamStart
        if loader.check_event(yaml.StreamEndEvent):
            return None
        loader.get_event()  # DocumentStart
        root: YNode | None = None
        while True:
            event = loader.get_event()
            if isinstance(event, yaml.DocumentEndEvent):
                break
            done = self.event(event)
            if done is not None:
                root = done
        if not loader.check_event(yaml.StreamEndEvent):
            event = loader.get_event()
            self.problems.append(Problem(_mark(self.name, event.start_mark), "expected one YAML "
                                         "document, found several (remove the '---' separators)"))
        return root

    def event(self, event: yaml.Event) -> YNode | None:
        """Feed one event; returns the root when the document's top value is complete."""
        mark = _mark(self.name, event.start_mark)
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            if len(self.stack) >= self.max_depth:
                self.fatal(mark, f"expected at most {self.max_depth} levels of nesting, found "
                           "deeper")
            self.counted(mark, 1)
            node: YMap | YSeq = YMap(mark) if isinstance(event, yaml.MappingStartEvent) \
                else YSeq(mark)
            tag = event.tag
            tagged = tag is not None and tag != "!"
            if tagged:
                self.problems.append(Problem(mark, f"expected a plain value, found the tag "
                                             f"'{tag}'; tags are not allowed"))
            self.stack.append(_Open(node, mark.line, event.anchor, tagged))
            return None
        if isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            top = self.stack.pop()
            if isinstance(top.node, YMap):
                self.apply_merges(top)
            end_line = mark.line
            if any(top.start_line <= line <= end_line for line in self.skipped):
                top.node.damaged = True
            value: YNode = _REFUSED if top.tagged else top.node
            if top.anchor:
                self.anchors[top.anchor] = (value, top.size, top.height)
            return self.add(value, top.size, top.height)
        if isinstance(event, yaml.AliasEvent):
            anchor = event.anchor
            found = None if anchor is None else self.anchors.get(anchor)
            if anchor is None or found is None:
                self.fatal(mark, f"YAML syntax error: found undefined alias '{anchor}'")
                raise AssertionError  # fatal() raised
            node_, size, height = found
            self.counted(mark, size)
            if len(self.stack) + height > self.max_depth:
                self.fatal(mark, f"expected at most {self.max_depth} levels of nesting, found "
                           "deeper through the alias '*" + anchor + "'")
            return self.add(node_, size, height)
        if isinstance(event, yaml.ScalarEvent):
            self.counted(mark, 1)
            plain = self.scalar(event, mark)
            value = _REFUSED if plain is _REFUSED else YScalar(mark, plain)
            if event.anchor:
                self.anchors[event.anchor] = (value, 1, 0)
            return self.add(value, 1, 0)
        raise AssertionError(f"unexpected YAML event {event!r}")

    def counted(self, mark: Mark, n: int) -> None:
        self.count += n
        if self.count > self.max_nodes:
            self.fatal(mark, f"expected at most {self.max_nodes} values, found more (an alias "
                       "bomb, or a file that should be split with includes)")

    def scalar(self, event: yaml.ScalarEvent, mark: Mark) -> Any:
        tag = event.tag
        if tag is not None and tag != "!":
            self.problems.append(Problem(mark, f"expected a plain value, found the tag '{tag}'; "
                                         "tags are not allowed"))
            return _REFUSED
        if tag == "!":
            return event.value
        resolved = self.loader.resolve(yaml.ScalarNode, event.value, event.implicit)
        # the stub takes only PyYAML's Mark; libyaml's events carry its own, which works as well
        node = yaml.ScalarNode(resolved, event.value, event.start_mark,  # type: ignore[arg-type]
                               event.end_mark, event.style)  # type: ignore[arg-type]
        if resolved == _MERGE_TAG:
            return _Merge()
        try:
            return self.loader.construct_object(node, deep=True)
        except (yaml.constructor.ConstructorError, ValueError, OverflowError) as exc:
            why = getattr(exc, "problem", None) or str(exc)
            digits = sum(c.isdigit() for c in event.value)
            if resolved == "tag:yaml.org,2002:int" and digits > 1000:  # past int("...")'s limit
                found = f"an integer of {digits} digits"
            else:
                found = f"'{event.value[:40]}' ({why})"
            self.problems.append(Problem(mark, f"expected a plain value, found {found}"))
            return _REFUSED  # left out, as a tag is: what it would have been is not guessed

    def add(self, value: YNode, size: int, height: int) -> YNode | None:
        """Place a finished value in its parent; the root is returned."""
        if not self.stack:
            return value
        top = self.stack[-1]
        top.size += size
        top.height = max(top.height, height + 1)
        if value is _REFUSED:  # left out, and its container marked as not wholly read
            self.partial = True
            top.node.damaged = True
            if isinstance(top.node, YMap) and top.key is not None:
                top.key = None
            elif isinstance(top.node, YMap):
                top.key = YScalar(value.mark, _Skip())
            return None
        if isinstance(top.node, YSeq):
            top.node.items.append(value)
            return None
        if top.key is None:  # this value is a key
            if not isinstance(value, YScalar):
                self.problems.append(Problem(value.mark, "expected a plain key, found a "
                                             "mapping or list used as a key"))
                top.key = YScalar(value.mark, _Skip())
            else:
                top.key = value
            return None
        key, top.key = top.key, None
        self.set_item(top, key, value)
        return None

    def set_item(self, top: _Open, key: YScalar, value: YNode) -> None:
        ymap = top.node
        assert isinstance(ymap, YMap)
        name = key.value
        if isinstance(name, _Skip):
            return
        if isinstance(name, _Merge):
            top.merges.append((value, key.mark))
            return
        if not isinstance(name, str):
            if name is not None or all(p.mark != key.mark for p in self.problems):
                self.problems.append(Problem(key.mark, "expected a name as key, found "
                                             f"{kind_name(YScalar(key.mark, name))}"))
            return
        if name in ymap.values:
            first = ymap.keys[name]
            self.problems.append(Problem(key.mark, f"duplicate key '{name}' (first given at "
                                         f"line {first.line}); remove one of them"))
            return
        top.explicit.add(name)
        ymap.keys[name] = key.mark
        ymap.values[name] = value

    def apply_merges(self, top: _Open) -> None:
        """YAML merge keys (``<<: *base``): keys not given explicitly come from the merged maps."""
        ymap = top.node
        assert isinstance(ymap, YMap)
        for value, mark in top.merges:
            sources = value.items if isinstance(value, YSeq) else [value]
            for src in sources:
                if not isinstance(src, YMap):
                    self.problems.append(Problem(mark, "expected a mapping (or a list of "
                                                 "mappings) to merge with '<<', found "
                                                 f"{kind_name(src)}"))
                    continue
                for k, v in src.values.items():
                    if k not in ymap.values:
                        ymap.keys[k] = src.keys[k]
                        ymap.values[k] = v


class _Merge:
    """The ``<<`` merge key."""


_REFUSED: Any = YScalar(Mark("", 0, 0), None)  # a value refused (a tag): left out


class _Skip:
    """A key that was refused (its value is dropped)."""


def _reader_problem(name: str, text: str, exc: yaml.reader.ReaderError) -> Problem:
    """A character YAML does not allow (a control character), located by line and column."""
    before = text[: exc.position]
    line = before.count("\n") + 1
    col = exc.position - (before.rfind("\n") + 1) + 1
    char = exc.character if isinstance(exc.character, int) else ord(str(exc.character)[:1] or " ")
    return Problem(Mark(name, line, col), f"expected YAML text, found the control character "
                   f"#x{char:04x}, which YAML does not allow (a binary file?)")


def _decode(data: bytes, name: str) -> str:
    if len(data) > MAX_FILE_BYTES:
        raise SourceError([Problem(Mark(name, 1, 1), f"expected a file under {MAX_FILE_BYTES} "
                                   f"bytes, found {len(data)} bytes")])
    if b"\x00" in data:
        raise SourceError([Problem(Mark(name, 1, 1), "expected YAML text, found binary data "
                                   "(a NUL byte)")])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise SourceError([Problem(Mark(name, line, 1), "expected UTF-8 text, found bytes "
                                   "that are not (a binary file?)")]) from None


_Attempt = tuple["YNode | None", list[Problem], "yaml.MarkedYAMLError | None"]


def _compose_once(text: str, name: str, max_nodes: int, max_depth: int,
                  skipped: set[int], loader_class: Any = None) -> _Attempt:
    bad = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if bad is not None:  # what PyYAML's reader refuses, for either parser
        before = text[: bad.start()]
        mark = Mark(name, before.count("\n") + 1, bad.start() - (before.rfind("\n") + 1) + 1)
        return None, [Problem(mark, f"expected YAML text, found the control character "
                              f"#x{ord(bad.group()):04x}, which YAML does not allow (a binary "
                              "file?)")], None
    try:
        loader = (loader_class or _LOADER)(text)
    except yaml.reader.ReaderError as exc:
        return None, [_reader_problem(name, text, exc)], None
    composer = _Composer(name, loader, max_nodes, max_depth, skipped)
    try:
        root = composer.compose()
        if composer.partial:
            skipped.add(0)  # line 0: nothing dropped, but the file was not wholly read
        return (None if root is _REFUSED else root), composer.problems, None
    except _Fatal:
        return None, composer.problems, None
    except yaml.MarkedYAMLError as exc:
        return None, composer.problems, exc
    except yaml.reader.ReaderError as exc:
        return None, [*composer.problems, _reader_problem(name, text, exc)], None
    except yaml.YAMLError as exc:
        return None, [*composer.problems, Problem(Mark(name, 1, 1), f"YAML error: {exc}")], None
    finally:
        loader.dispose()


def _flow_depth_problem(text: str, name: str, max_depth: int) -> Problem | None:
    """A flow collection nested deeper than ``max_depth``, found by counting brackets.

    PyYAML looks up to 1024 characters ahead for every open flow collection, so
    ``[[[[...`` costs seconds before the composer sees its first event: brackets outside
    quotes and comments are counted first, in one pass.
    """
    depth = 0
    line, col = 1, 0
    i, n = 0, len(text)
    quote = ""
    while i < n:
        c = text[i]
        col += 1
        if c == "\n":
            line, col = line + 1, 0
        elif quote:
            if c == "\\" and quote == '"':
                i += 1
                col += 1
            elif c == quote:
                if quote == "'" and i + 1 < n and text[i + 1] == "'":
                    i += 1
                    col += 1
                else:
                    quote = ""
        elif c in "'\"" and (i == 0 or text[i - 1] in " \t\n[{,:-?"):
            quote = c
        elif c == "#" and (i == 0 or text[i - 1] in " \t\n"):
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        elif c in "[{":
            depth += 1
            if depth > max_depth:
                return Problem(Mark(name, line, col), f"expected at most {max_depth} levels "
                               "of nesting, found deeper")
        elif c in "]}" and depth:
            depth -= 1
        i += 1
    return None


def _lines_to_drop(exc: yaml.MarkedYAMLError, count: int) -> set[int]:
    """The lines to leave out to read on after a syntax error (1-based).

    An unclosed flow collection (``[a, b`` or ``{a: 1``) is dropped from the line it
    opens on; otherwise the line where the parser gave up.
    """
    problem = exc.problem_mark.line + 1 if exc.problem_mark is not None else None
    context = exc.context_mark.line + 1 if exc.context_mark is not None else None
    spans = any(word in (exc.context or "") for word in ("flow", "quoted", "scanning"))
    if context is not None and problem is not None and spans and context < problem:
        return {context}
    line = problem if problem is not None else context
    if line is None or line > count:
        return set() if context is None or context > count else {context}
    return {line}


def lines_after(exc: yaml.MarkedYAMLError) -> bool:
    """True when the parser stopped on a real token (not at the end of the text)."""
    return "end of stream" not in (exc.problem or "") and "<stream end>" not in (exc.problem or "")


def parse_all(text: str | bytes, name: str = "<string>", max_nodes: int = MAX_NODES,
              max_depth: int = MAX_DEPTH) -> Parsed:
    """Parse one YAML document into located nodes, collecting every problem.

    A syntax error is reported and its line left out, and the rest is parsed again,
    so the checks that follow still see what can be read.
    """
    try:
        if isinstance(text, bytes):
            text = _decode(text, name)
        elif len(text) > MAX_FILE_BYTES:
            raise SourceError([Problem(Mark(name, 1, 1), f"expected a file under "
                                       f"{MAX_FILE_BYTES} bytes, found {len(text)} characters")])
    except SourceError as err:
        return Parsed(None, list(err.problems))
    if text.count("[") + text.count("{") > max_depth and \
            (deep := _flow_depth_problem(text, name, max_depth)) is not None:
        return Parsed(None, [deep])
    lines = text.split("\n")
    skipped: set[int] = set()
    syntax: list[Problem] = []
    loader_class = _LOADER
    for _ in range(MAX_RECOVERIES + 1):
        root, problems, exc = _compose_once("\n".join(lines), name, max_nodes, max_depth,
                                            skipped, loader_class)
        if exc is not None and loader_class is not yaml.SafeLoader:
            loader_class = yaml.SafeLoader  # PyYAML's own parser says more about the error
            root, problems, exc = _compose_once("\n".join(lines), name, max_nodes, max_depth,
                                                skipped, loader_class)
        if exc is None:
            if root is None and not problems and not skipped:
                problems = [Problem(Mark(name, 1, 1), "expected a mapping, found an empty file")]
            return Parsed(root, syntax + problems, recovered=bool(skipped))
        where = exc.problem_mark or exc.context_mark
        what = exc.problem or exc.context or "malformed YAML"
        if exc.context_mark is not None and exc.context:
            opened = exc.context.replace("while parsing ", "").replace("while scanning ", "")
            opened = opened.removeprefix("a ").removeprefix("an ")
            ctx = exc.context_mark
            if not lines_after(exc):
                what = f"{what}: the {opened} opened at line {ctx.line + 1}, column " \
                       f"{ctx.column + 1} is not closed"
            elif "flow" in exc.context and where is not None and ctx.line < where.line:
                # the error is where the parser gave up, lines after a bracket left open
                what = f"{what} (in the {opened} opened at line {ctx.line + 1}, column " \
                       f"{ctx.column + 1})"
        syntax.append(Problem(_mark(name, where), f"YAML syntax error: {what}"))
        drop = _lines_to_drop(exc, len(lines))
        if not drop or drop & skipped or len(skipped) >= MAX_RECOVERIES:
            break
        skipped |= drop
        for line in drop:
            lines[line - 1] = ""
    return Parsed(None, syntax, recovered=True)


def parse(text: str | bytes, name: str = "<string>", max_nodes: int = MAX_NODES,
          max_depth: int = MAX_DEPTH) -> YNode:
    """Parse one YAML document into located nodes; every problem raises one ``SourceError``."""
    return parse_all(text, name, max_nodes, max_depth).tree()


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def _not_regular(mode: int) -> str | None:
    if stat.S_ISREG(mode):
        return None
    return next((what for test, what in _KINDS if test(mode)), "not a regular file")


def read_source(path: str | Path, name: str | None = None,
                max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """A regular file's bytes, read only after its type and size are known to be acceptable.

    A FIFO, a device or a directory is refused without being opened for reading, so a
    pipe cannot block and ``/dev/zero`` is not read; at most ``max_bytes`` are read.
    """
    label = str(path) if name is None else name
    where = Mark(label, 1, 1)
    try:
        kind = _not_regular(os.stat(path).st_mode)
        if kind is not None:
            raise SourceError([Problem(where, f"expected a regular file, found {kind}")])
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise SourceError([Problem(where, f"cannot read the file: {exc.strerror}")]) from None
    try:
        info = os.fstat(fd)
        kind = _not_regular(info.st_mode)
        if kind is not None:  # swapped for something else since the stat
            raise SourceError([Problem(where, f"expected a regular file, found {kind}")])
        if info.st_size > max_bytes:
            raise SourceError([Problem(where, f"expected a file under {max_bytes} bytes, "
                                       f"found {info.st_size} bytes")])
        chunks, total = [], 0
        while total <= max_bytes:
            chunk = os.read(fd, min(1 << 16, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > max_bytes:
            raise SourceError([Problem(where, f"expected a file under {max_bytes} bytes, "
                                       "found more")])
        return b"".join(chunks)
    except OSError as exc:
        raise SourceError([Problem(where, f"cannot read the file: {exc.strerror}")]) from None
    finally:
        os.close(fd)


def load_all(path: str | Path, max_nodes: int = MAX_NODES, max_depth: int = MAX_DEPTH,
             name: str | None = None) -> Parsed:
    """Read and parse a YAML file, collecting every problem (an unreadable file is one)."""
    label = str(path) if name is None else name
    try:
        data = read_source(path, label)
    except SourceError as exc:
        return Parsed(None, list(exc.problems))
    return parse_all(data, label, max_nodes, max_depth)


def load(path: str | Path, max_nodes: int = MAX_NODES, max_depth: int = MAX_DEPTH) -> YNode:
    """Read and parse a YAML file; a missing or unreadable file is a ``SourceError`` too."""
    return load_all(path, max_nodes, max_depth).tree()

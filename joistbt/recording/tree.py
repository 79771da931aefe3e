"""The tree's state as a recording shows it: nodes in pre-order with unique labels, a top-down
layout for the graph view, a text tree per tick, and the blackboard values the leaves read."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import py_trees

STATUS_RGB = {"SUCCESS": (80, 190, 80), "FAILURE": (220, 70, 70), "RUNNING": (70, 140, 230),
              "INVALID": (150, 150, 150)}
STATUS_MARK = {"SUCCESS": "+", "FAILURE": "x", "RUNNING": ">", "INVALID": "-"}  # any font
X_STEP, Y_STEP = 150.0, 90.0  # graph-view units between neighbouring leaves and levels


@dataclass(frozen=True)
class TreeNode:
    """One node of the tree: its unique label, depth, parent's label and position."""

    node: py_trees.behaviour.Behaviour
    label: str
    depth: int
    parent: str | None
    x: float
    y: float


def preorder(root: py_trees.behaviour.Behaviour, depth: int = 0
             ) -> Iterator[tuple[py_trees.behaviour.Behaviour, int,
                                 py_trees.behaviour.Behaviour | None]]:
    """(node, depth, parent) parent first, children in order."""
    stack: list[tuple[py_trees.behaviour.Behaviour, int, Any]] = [(root, depth, None)]
    while stack:
        node, d, parent = stack.pop()
        yield node, d, parent
        stack.extend((c, d + 1, node) for c in reversed(node.children))


def layout(root: py_trees.behaviour.Behaviour) -> list[TreeNode]:
    """Every node with a unique label (``Name``, ``Name[2]``, ...) and a tidy top-down position:
    leaves side by side in order, each parent centred over its children."""
    seen: dict[str, int] = {}
    labels: dict[int, str] = {}
    order = list(preorder(root))
    for node, _, _ in order:
        seen[node.name] = seen.get(node.name, 0) + 1
        n = seen[node.name]
        labels[id(node)] = node.name if n == 1 else f"{node.name}[{n}]"
    xs: dict[int, float] = {}
    next_leaf = [0.0]

    def place(node: py_trees.behaviour.Behaviour) -> float:
        if not node.children:
            xs[id(node)] = next_leaf[0]
            next_leaf[0] += X_STEP
        else:
            kids = [place(c) for c in node.children]
            xs[id(node)] = (kids[0] + kids[-1]) / 2.0
        return xs[id(node)]

    place(root)
    return [TreeNode(node, labels[id(node)], d,
                     labels[id(parent)] if parent is not None else None, xs[id(node)], d * Y_STEP)
            for node, d, parent in order]


def status_names(nodes: list[TreeNode]) -> list[str]:
    """Each node's status name, in the nodes' order (``_name_``: ``Enum.name`` is a Python-level
    property, a tenth of a millisecond a tick over a whole tree)."""
    return [n.node.status._name_ for n in nodes]


def text_tree(nodes: list[TreeNode], statuses: list[str] | None = None) -> str:
    """The tree as indented text: status mark, label, status and the feedback message."""
    names = status_names(nodes) if statuses is None else statuses
    return "".join(_text_line(n, s, n.node.feedback_message)
                   for n, s in zip(nodes, names, strict=True))


def _text_line(n: TreeNode, status: str, msg: str) -> str:
    return (f"{'    ' * n.depth}{STATUS_MARK[status]} {n.label} [{status}]"
            + (f": {msg}" if msg else "") + "\n")


class TextTree:
    """``text_tree`` tick after tick, each node's line rebuilt only when its status or its
    feedback message changed. ``snapshot`` takes what a tick's text needs, ``text`` makes the
    text of snapshots in their order (later, in a batch: a recorder's flush)."""

    def __init__(self, nodes: list[TreeNode]) -> None:
        self.nodes = nodes
        self._behaviours = [n.node for n in nodes]
        self._statuses: list[str] = []
        self._messages: list[str] = []
        self._lines = [""] * len(nodes)
        self._text = ""

    def snapshot(self, statuses: list[str]) -> tuple[list[str], list[str]]:
        """The statuses and the feedback messages now."""
        return statuses, [b.feedback_message for b in self._behaviours]

    def text(self, snapshot: tuple[list[str], list[str]]) -> str:
        statuses, messages = snapshot
        if statuses == self._statuses and messages == self._messages:
            return self._text
        for i, (n, s, m) in enumerate(zip(self.nodes, statuses, messages, strict=True)):
            if not self._statuses or s != self._statuses[i] or m != self._messages[i]:
                self._lines[i] = _text_line(n, s, m)
        self._statuses, self._messages = statuses, messages
        self._text = "".join(self._lines)
        return self._text


def format_value(value: Any) -> str:
    """A blackboard value in one short line (m and deg for estimates and poses)."""
    if value is None:
        return "none"
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:.4g}"
    if isinstance(value, (bool, int, str)):
        return str(value)
    if hasattr(value, "distance") and hasattr(value, "yaw_deg") and hasattr(value, "height"):
        width = getattr(value, "width", None)
        return (f"distance {value.distance:.3f} m, yaw {value.yaw_deg:+.1f} deg, height "
                f"{value.height:.3f} m" + (f", width {width:.3f} m" if width else ""))
    pose = getattr(value, "pose", None)
    if pose is not None and hasattr(pose, "yaw_deg"):
        return (f"t {value.stamp:.2f} s: x {pose.x:.3f} m, y {pose.y:.3f} m, "
                f"yaw {pose.yaw_deg:+.1f} deg")
    text = repr(value)
    return text if len(text) <= 120 else text[:117] + "..."


def leaf_reads(nodes: list[TreeNode]) -> dict[str, list[str]]:
    """Blackboard key -> labels of the leaves that declare it in READS, over the whole tree."""
    out: dict[str, list[str]] = {}
    for n in nodes:
        for key in getattr(type(n.node), "READS", ()):
            out.setdefault(key.key, []).append(n.label)
    return out


def blackboard_table(nodes: list[TreeNode], reads: dict[str, list[str]],
                     statuses: list[str] | None = None) -> str:
    """Markdown: each key a leaf that was ticked (status not INVALID) reads, with its value now."""
    names = status_names(nodes) if statuses is None else statuses
    active = {n.label for n, s in zip(nodes, names, strict=True)
              if s != "INVALID" and not n.node.children}
    storage = py_trees.blackboard.Blackboard.storage
    rows = ["| key | value | read by |", "| --- | --- | --- |"]
    for key, readers in reads.items():
        who = [r for r in readers if r in active]
        if not who:
            continue
        value = format_value(storage[key]) if key in storage else "(not written yet)"
        rows.append(f"| `{key}` | {value} | {', '.join(who)} |")
    return "\n".join(rows) + "\n"


_IMMUTABLE = (type(None), bool, int, str)


_UNWRITTEN = "(not written yet)"


class BlackboardTable:
    """``blackboard_table`` tick after tick: a value still the same object as last tick keeps
    its text when it cannot change in place (None, bools, ints, strings, frozen dataclasses).
    ``snapshot`` takes a tick's values (those that can change in place as text at once),
    ``table`` makes the table of snapshots in their order (later, in a batch)."""

    def __init__(self, nodes: list[TreeNode], reads: dict[str, list[str]]) -> None:
        self.reads = reads
        index = {n.label: i for i, n in enumerate(nodes)}
        leaves = {n.label for n in nodes if not n.node.children}
        # per key: (reader label, its index in the nodes) for the leaves among its readers
        self._readers = {key: [(r, index[r]) for r in readers if r in leaves]
                         for key, readers in reads.items()}
        self._values: dict[str, tuple[Any, str]] = {}
        self._statuses: list[str] = []
        self._who: list[tuple[str, str]] = []  # (key, its readers ticked) while statuses hold
        self._kept: dict[type, bool] = {}  # whether a type's values keep their text

    def snapshot(self, statuses: list[str]) -> tuple[list[tuple[str, str]], list[Any]]:
        """The keys read by ticked leaves (with those leaves) and their values now."""
        if statuses != self._statuses:
            self._statuses = statuses
            self._who = [(key, ", ".join(who)) for key, readers in self._readers.items()
                         if (who := [r for r, i in readers if statuses[i] != "INVALID"])]
        storage = py_trees.blackboard.Blackboard.storage
        values = [storage.get(key, _UNWRITTEN) for key, _ in self._who]
        for i, value in enumerate(values):
            if not (type(value) is float or self._keeps(value)):
                values[i] = _Text(format_value(value))  # it may change in place: its text now
        return self._who, values

    def table(self, snapshot: tuple[list[tuple[str, str]], list[Any]]) -> str:
        who, values = snapshot
        rows = ["| key | value | read by |", "| --- | --- | --- |"]
        rows += [f"| `{key}` | {self._text(key, value)} | {readers} |"
                 for (key, readers), value in zip(who, values, strict=True)]
        return "\n".join(rows) + "\n"

    def _keeps(self, value: Any) -> bool:
        keep = self._kept.get(type(value))
        if keep is None:
            keep = self._kept[type(value)] = _keeps_text(value)
        return keep

    def _text(self, key: str, value: Any) -> str:
        if value is _UNWRITTEN:
            return _UNWRITTEN
        if type(value) is _Text:
            return str(value)
        if type(value) is float:
            return format_value(value)
        kept = self._values.get(key)
        if kept is not None and kept[0] is value:
            return kept[1]
        text = format_value(value)
        self._values[key] = (value, text)  # snapshots hold only values that keep their text
        return text


class _Text(str):
    """A blackboard value's text, taken at its tick."""


def _keeps_text(value: Any) -> bool:
    """Whether a value's text cannot change while it is the same object."""
    if isinstance(value, _IMMUTABLE):
        return True
    params = getattr(type(value), "__dataclass_params__", None)
    return bool(getattr(params, "frozen", False))

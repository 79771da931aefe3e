"""A mission as text or a picture: py_trees' own display, Graphviz, BT.CPP XML or normal YAML.

``ascii`` / ``unicode`` / ``dot`` come from ``py_trees.display`` on the built tree (so
what is shown is what runs); text dumps end with the blackboard keys each leaf reads
and writes. ``svg`` / ``png`` pipe the dot text through Graphviz's ``dot``, which must
be installed (``make sysdeps`` does it); without it the dump says so (exit 2).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from typing import TYPE_CHECKING

import py_trees

from joistbt.errors import JoistbtError
from joistbt.mission.spec import LeafNode, walk

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission

FORMATS = ("ascii", "unicode", "dot", "svg", "png", "btcpp-xml", "yaml")
BINARY = ("png",)
LIBRARY_FORMATS = ("btcpp-xml", "yaml")  # a library of subtrees (no tree:) dumps in these


def blackboard_table(mission: Mission) -> str:
    """Which leaves read and write each blackboard key (from the leaves' declarations)."""
    readers: dict[str, set[str]] = {}
    writers: dict[str, set[str]] = {}
    roots = [mission.tree, *(s.root for s in mission.subtrees.values())]
    for root in roots:
        for node in walk(root):
            if isinstance(node, LeafNode):
                spec = mission.registry.get(node.behaviour)
                for key in spec.reads:
                    readers.setdefault(key.key, set()).add(spec.name)
                for key in spec.writes:
                    writers.setdefault(key.key, set()).add(spec.name)
    keys = sorted(set(readers) | set(writers))
    if not keys:
        return ""
    lines = ["", "Blackboard:"]
    width = max(len(k) for k in keys)
    for name in keys:
        parts = []
        if name in writers:
            parts.append("written by " + ", ".join(sorted(writers[name])))
        if name in readers:
            parts.append("read by " + ", ".join(sorted(readers[name])))
        lines.append(f"  {name.ljust(width)}  {'; '.join(parts)}")
    return "\n".join(lines) + "\n"


def dot_text(mission: Mission, blackboard: bool = False) -> str:
    root = mission.build(label_args=True)
    graph = py_trees.display.dot_tree(root, with_blackboard_variables=blackboard)
    graph.set_name(mission.name)
    text = graph.to_string().replace('fontname="times-roman"', 'fontname="DejaVu Sans"')
    # py_trees marks composites with memory by a circled M (U+24C2), which common fonts
    # lack (a missing-glyph box in pictures): say it in words instead.
    return re.sub('label="\u24c2 ([^"]*)"', r'label="\1\\n(memory)"', text)


def render(dot: str, fmt: str) -> bytes:
    """Graphviz ``dot -T<fmt>`` on dot text; a clear error when Graphviz is missing."""
    exe = shutil.which("dot")
    if exe is None:
        raise JoistbtError(f"--format {fmt} needs Graphviz's 'dot' program, which is not "
                           "installed (run `make sysdeps`, or `apt-get install graphviz`); "
                           "--format dot writes the graph as text without it")
    proc = subprocess.run([exe, f"-T{fmt}"], input=dot.encode(), capture_output=True,
                          timeout=60, check=False)
    if proc.returncode != 0:
        raise JoistbtError(f"Graphviz failed: {proc.stderr.decode(errors='replace').strip()}")
    return proc.stdout


def dump(mission: Mission, fmt: str, blackboard: bool = False) -> str | bytes:
    """The mission in ``fmt`` (one of FORMATS); ``png`` is bytes, the rest text."""
    if fmt in ("ascii", "unicode"):
        root = mission.build(label_args=True)
        draw = py_trees.display.ascii_tree if fmt == "ascii" else py_trees.display.unicode_tree
        return draw(root) + blackboard_table(mission)
    if fmt == "dot":
        return dot_text(mission, blackboard)
    if fmt in ("svg", "png"):
        data = render(dot_text(mission, blackboard), fmt)
        return data.decode() if fmt == "svg" else data
    if fmt == "btcpp-xml":
        from joistbt.mission.btcpp import mission_xml

        return mission_xml(mission)
    if fmt == "yaml":
        from joistbt.mission.normal import mission_yaml

        return mission_yaml(mission)
    raise JoistbtError(f"unknown dump format '{fmt}' (expected one of {', '.join(FORMATS)})")

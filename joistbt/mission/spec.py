"""The checked node model of a mission file: what the loader produces and the builders read.

A mission file is first turned into these values (every problem collected with its
file position), and only then into py_trees behaviours, dumps or XML. Nothing here
imports py_trees: the model is plain data, so it can be compared, dumped and rebuilt.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from joistbt.behaviours.base import Param
from joistbt.errors import Mark

COMPOSITES = ("sequence", "selector", "parallel")
PARALLEL_POLICIES = ("success_on_all", "success_on_one")
ONESHOT_POLICIES = ("on_completion", "on_successful_completion")

# Status conversions: decorator kind -> (from, to), as py_trees names them.
CONVERSIONS = {
    "running_is_failure": ("RUNNING", "FAILURE"),
    "running_is_success": ("RUNNING", "SUCCESS"),
    "failure_is_success": ("FAILURE", "SUCCESS"),
    "failure_is_running": ("FAILURE", "RUNNING"),
    "success_is_failure": ("SUCCESS", "FAILURE"),
    "success_is_running": ("SUCCESS", "RUNNING"),
}

# Decorator kind -> its options (besides name and child), typed like leaf parameters.
DECORATORS: dict[str, tuple[Param, ...]] = {
    "inverter": (),
    "retry": (Param("attempts", int, doc="tries in all before giving up",
                    minimum=1, maximum=1_000_000),),
    "repeat": (Param("count", int, doc="successes needed before the repeat succeeds",
                     minimum=1, maximum=1_000_000),),
    "timeout": (Param("duration_s", float, doc="fails the child when it runs longer than "
                      "this, on the backend's clock", minimum=0.001, maximum=86_400.0),),
    "oneshot": (Param("policy", str, "on_completion", doc="when the result is latched",
                      choices=ONESHOT_POLICIES),),
    "eternal_guard": (),  # takes a `condition:` node, checked before every tick of the child
    **{kind: () for kind in CONVERSIONS},
}

DECORATOR_DOCS = {
    "inverter": "SUCCESS <-> FAILURE; RUNNING passes through",
    "retry": "re-runs a failing child up to `attempts` times",
    "repeat": "re-runs a succeeding child until it has succeeded `count` times",
    "timeout": "FAILURE (child halted) when the child is still RUNNING after `duration_s`",
    "oneshot": "runs the child to completion once, then returns that result forever",
    "eternal_guard": "ticks `condition` before every tick of `child`; its FAILURE halts "
                     "the child",
    **{kind: f"{a} becomes {b}" for kind, (a, b) in CONVERSIONS.items()},
}

PARAMETER_TYPES: dict[str, type] = {"number": float, "integer": int, "boolean": bool,
                                    "string": str}


@dataclass(frozen=True)
class ParamRef:
    """A leaf or decorator argument written as ``$name``: the mission parameter's value."""

    name: str
    mark: Mark


@dataclass
class Node:
    """Common part of every node: its optional display name, file position and tree path."""

    name: str | None
    mark: Mark
    path: str

    @property
    def label(self) -> str:
        raise NotImplementedError


@dataclass
class LeafNode(Node):
    behaviour: str = ""
    args: dict[str, Any] = field(default_factory=dict)  # value or ParamRef
    arg_marks: dict[str, Mark] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name or self.behaviour


@dataclass
class CompositeNode(Node):
    kind: str = "sequence"
    memory: bool | None = None  # sequence / selector only
    policy: str | None = None  # parallel only
    synchronise: bool = False  # parallel with success_on_all only
    children: list[Node] = field(default_factory=list)

    @property
    def label(self) -> str:
        return self.name or self.kind.capitalize()


@dataclass
class DecoratorNode(Node):
    kind: str = "inverter"
    child: Node | None = None
    condition: Node | None = None  # eternal_guard only
    options: dict[str, Any] = field(default_factory=dict)  # value or ParamRef
    option_marks: dict[str, Mark] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.name or "".join(w.capitalize() for w in self.kind.split("_"))


@dataclass
class SubtreeNode(Node):
    ref: str = ""

    @property
    def label(self) -> str:
        return self.name or self.ref


@dataclass
class ParameterDecl:
    """A mission-level parameter: typed, with a default that ``--set`` may override."""

    name: str
    type: str  # a key of PARAMETER_TYPES
    default: Any
    mark: Mark
    doc: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None

    def as_param(self) -> Param:
        return Param(self.name, PARAMETER_TYPES[self.type], self.default, self.doc,
                     self.minimum, self.maximum, self.choices)


@dataclass
class SubtreeDef:
    name: str
    root: Node
    mark: Mark


@dataclass
class FileSpec:
    """One checked file: a mission (with ``tree``) or a library of subtrees (without)."""

    path: Path
    name: str
    description: str = ""
    includes: list[tuple[Path, Mark]] = field(default_factory=list)
    parameters: dict[str, ParameterDecl] = field(default_factory=dict)
    subtrees: dict[str, SubtreeDef] = field(default_factory=dict)
    tree: Node | None = None
    is_mapping: bool = True  # False when the file's top level was not a mapping at all


def walk(node: Node | None):
    """Every node under ``node`` (itself first), guard conditions included; subtrees not entered."""
    if node is None:
        return
    yield node
    if isinstance(node, CompositeNode):
        for child in node.children:
            yield from walk(child)
    elif isinstance(node, DecoratorNode):
        yield from walk(node.condition)
        yield from walk(node.child)

"""The checked node model of a mission file: what the loaders produce and the builders read.

A mission file (YAML or BehaviorTree.CPP XML) is first turned into these values (every
problem collected with its file position), and only then into py_trees behaviours,
dumps or XML. Nothing here imports py_trees: the model is plain data, so it can be
compared, dumped and rebuilt.

Every node kind means exactly what the BehaviorTree.CPP node it exports to means
(``EXPORT`` below and docs/missions.md list them); the few that BT.CPP has no node for
(``PY_TREES_ONLY``) run in joistbt and are refused by the XML export.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from joistbt.behaviours.base import Param
from joistbt.errors import Mark

COMPOSITES = ("sequence", "selector", "parallel", "if_then_else")
PARALLEL_POLICIES = {"success_on_all": (-1, 1), "success_on_one": (1, 1)}
ONESHOT_POLICIES = ("on_completion", "on_successful_completion")
MAX_MSEC = 86_400_000  # one day
MAX_COUNT = 1_000_000
INT32 = 2**31 - 1

# Status conversions: decorator kind -> (from, to), as py_trees names them.
CONVERSIONS = {
    "running_is_failure": ("RUNNING", "FAILURE"),
    "running_is_success": ("RUNNING", "SUCCESS"),
    "failure_is_success": ("FAILURE", "SUCCESS"),
    "failure_is_running": ("FAILURE", "RUNNING"),
    "success_is_failure": ("SUCCESS", "FAILURE"),
    "success_is_running": ("SUCCESS", "RUNNING"),
}


def _msec(doc: str, minimum: int = 1) -> Param:
    return Param("msec", int, doc=doc, minimum=minimum, maximum=MAX_MSEC)


# Decorator kind -> its options (besides name and child), typed like leaf parameters.
DECORATORS: dict[str, tuple[Param, ...]] = {
    "inverter": (),
    "retry": (Param("attempts", int, doc="tries in all before giving up",
                    minimum=1, maximum=MAX_COUNT),),
    "repeat": (Param("count", int, doc="successes needed before the repeat succeeds",
                     minimum=1, maximum=MAX_COUNT),),
    "timeout": (_msec("the child fails, halted, when still RUNNING this long after it "
                      "started (ms, on the clock the tree runs on)"),),
    "delay": (_msec("how long to wait before the child is ticked (ms, on the clock the "
                    "tree runs on)"),),
    "oneshot": (Param("policy", str, "on_completion", doc="when the result is latched",
                      choices=ONESHOT_POLICIES),),
    **{kind: () for kind in CONVERSIONS},
}

DECORATOR_DOCS = {
    "inverter": "SUCCESS <-> FAILURE; RUNNING passes through",
    "retry": "re-runs a failing child until it succeeds, `attempts` tries in all",
    "repeat": "re-runs a succeeding child until it has succeeded `count` times; a failure "
              "fails",
    "timeout": "FAILURE, with the child halted, once the child has been RUNNING for `msec`",
    "delay": "RUNNING for `msec`, then ticks the child until it completes",
    "oneshot": "runs the child to completion once, then returns that result on every "
               "later tick",
    "running_is_failure": "RUNNING becomes FAILURE (the child is halted)",
    "running_is_success": "RUNNING becomes SUCCESS (the child is halted)",
    "failure_is_success": "FAILURE becomes SUCCESS",
    "failure_is_running": "FAILURE becomes RUNNING: the child is re-run until it succeeds",
    "success_is_failure": "SUCCESS becomes FAILURE",
    "success_is_running": "SUCCESS becomes RUNNING: the child is re-run until it fails",
}

# Nodes that are written in another node's terms when loaded (so both formats agree).
SUGAR = {
    "eternal_guard": "a sequence with memory: false of [condition, child]: the condition is "
                     "ticked before every tick of the child, whose FAILURE halts the child",
}

# Leaves joistbt itself provides (not behaviours from the registry).
BUILTINS: dict[str, tuple[Param, ...]] = {
    "wait": (_msec("how long to stay RUNNING before SUCCESS (ms, on the clock the tree "
                   "runs on)", minimum=0),),
    "set": (Param("variable", str, doc="the mission variable to write"),
            Param("value", object, doc="the value to write (the variable's type)")),
    "check": (Param("variable", str, doc="the mission variable to compare"),
              Param("equals", object, doc="SUCCESS when the variable has this value")),
}

BUILTIN_DOCS = {
    "wait": "RUNNING for `msec`, then SUCCESS",
    "set": "writes `value` into the mission variable `variable`; SUCCESS",
    "check": "SUCCESS when the mission variable `variable` equals `equals`, else FAILURE",
}

# joistbt node -> the BehaviorTree.CPP v4 node it means (or why there is none).
PY_TREES_ONLY = {
    "running_is_failure": "BehaviorTree.CPP has no node that turns RUNNING into FAILURE",
    "running_is_success": "BehaviorTree.CPP has no node that turns RUNNING into SUCCESS",
    "oneshot on_successful_completion": "BehaviorTree.CPP's RunOnce latches a failure too",
}

PARAMETER_TYPES: dict[str, type] = {"number": float, "integer": int, "boolean": bool,
                                    "string": str}
TYPE_OF_PYTHON = {float: "number", int: "integer", bool: "boolean", str: "string"}


@dataclass(frozen=True)
class ParamRef:
    """An argument written as ``$name``: a mission parameter or the enclosing subtree's own."""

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
    """A behaviour from the registry, with its arguments (values or ``ParamRef``)."""

    behaviour: str = ""
    args: dict[str, Any] = field(default_factory=dict)
    arg_marks: dict[str, Mark] = field(default_factory=dict, compare=False)

    @property
    def label(self) -> str:
        return self.name or self.behaviour


@dataclass
class BuiltinNode(Node):
    """A leaf joistbt provides itself: ``wait``, ``set`` or ``check``."""

    kind: str = "wait"
    args: dict[str, Any] = field(default_factory=dict)
    arg_marks: dict[str, Mark] = field(default_factory=dict, compare=False)

    @property
    def label(self) -> str:
        if self.name:
            return self.name
        if self.kind == "wait":
            return "Wait"
        return f"{self.kind.capitalize()}({self.args.get('variable', '')})"


@dataclass
class CompositeNode(Node):
    kind: str = "sequence"
    memory: bool | None = None  # sequence / selector only
    success_count: int = -1  # parallel only: -1 is all children
    failure_count: int = 1  # parallel only
    children: list[Node] = field(default_factory=list)  # if_then_else: condition, then, else

    @property
    def label(self) -> str:
        return self.name or "".join(w.capitalize() for w in self.kind.split("_"))


@dataclass
class DecoratorNode(Node):
    kind: str = "inverter"
    child: Node | None = None
    options: dict[str, Any] = field(default_factory=dict)  # value or ParamRef
    option_marks: dict[str, Mark] = field(default_factory=dict, compare=False)

    @property
    def label(self) -> str:
        return self.name or "".join(w.capitalize() for w in self.kind.split("_"))


@dataclass
class SubtreeNode(Node):
    """A use of a named subtree, with arguments for its parameters."""

    ref: str = ""
    args: dict[str, Any] = field(default_factory=dict)
    arg_marks: dict[str, Mark] = field(default_factory=dict, compare=False)
    damaged: bool = field(default=False, compare=False)  # arguments left unread, reported

    @property
    def label(self) -> str:
        return self.name or self.ref


@dataclass
class ParameterDecl:
    """A typed, ranged value: a mission or subtree parameter, or a mission variable."""

    name: str
    type: str  # a key of PARAMETER_TYPES
    default: Any  # REQUIRED for a subtree parameter every call must give
    mark: Mark = field(compare=False)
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
    mark: Mark = field(compare=False)
    parameters: dict[str, ParameterDecl] = field(default_factory=dict)
    description: str = ""


@dataclass
class FileSpec:
    """One checked file: a mission (with ``tree``) or a library of subtrees (without)."""

    path: Path
    name: str
    description: str = ""
    includes: list[tuple[Path, Mark]] = field(default_factory=list)
    parameters: dict[str, ParameterDecl] = field(default_factory=dict)
    variables: dict[str, ParameterDecl] = field(default_factory=dict)
    subtrees: dict[str, SubtreeDef] = field(default_factory=dict)
    tree: Node | None = None
    is_mapping: bool = True  # False when the file's top level was not a mapping at all
    damaged: bool = False  # a syntax error left part of the file unread
    broken: set[str] = field(default_factory=set)  # names declared with errors (not reported again)
    name_mark: Mark | None = None


def children_of(node: Node) -> list[Node]:
    if isinstance(node, CompositeNode):
        return node.children
    if isinstance(node, DecoratorNode) and node.child is not None:
        return [node.child]
    return []


def walk(node: Node | None) -> Iterator[Node]:
    """Every node under ``node`` (itself first); subtrees are not entered. No recursion."""
    if node is None:
        return
    todo = [node]
    while todo:
        current = todo.pop()
        yield current
        todo.extend(reversed(children_of(current)))


def value_type(value: Any) -> str | None:
    """The parameter type a plain value has (``3`` an integer, ``3.0`` a number)."""
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, str):
        return "string"
    return None

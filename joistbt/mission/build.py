"""A checked mission -> py_trees behaviours, each node meaning what its BT.CPP export means.

Only called on a mission the loader has fully checked, so nothing here reports file
errors: every name, type and range was settled before the first behaviour is made.
Sequences and selectors are py_trees' own (their memory / reactive forms tick exactly as
BT.CPP's Sequence / ReactiveSequence / Fallback / ReactiveFallback); the nodes whose
py_trees counterpart differs come from ``joistbt.mission.nodes``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import OneShotPolicy

from joistbt.mission import nodes
from joistbt.mission.spec import (
    BuiltinNode,
    CompositeNode,
    DecoratorNode,
    LeafNode,
    Node,
    SubtreeNode,
)

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission

_CONVERSIONS: dict[str, type[py_trees.decorators.Decorator]] = {
    "running_is_failure": py_trees.decorators.RunningIsFailure,
    "running_is_success": py_trees.decorators.RunningIsSuccess,
    "failure_is_success": py_trees.decorators.FailureIsSuccess,
    "success_is_failure": py_trees.decorators.SuccessIsFailure,
    "success_is_running": py_trees.decorators.SuccessIsRunning,
}


def build_tree(mission: Mission, label_args: bool = False) -> Behaviour:
    """A fresh tree for ``mission`` (its ``tree:`` node, subtrees expanded).

    ``label_args`` names unnamed leaves after their arguments too
    (``JoistWithin(distance_m=0.55)``), for dumps a person reads.
    """
    assert mission.tree is not None
    return _Builder(mission, label_args).node(mission.tree, {})


def _arg_text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


class _Builder:
    def __init__(self, mission: Mission, label_args: bool) -> None:
        self.mission = mission
        self.label_args = label_args

    def values(self, args: Mapping[str, Any], env: Mapping[str, Any]) -> dict[str, Any]:
        return {k: self.mission.value(v, env) for k, v in args.items()}

    def labelled(self, name: str, named: bool, args: Mapping[str, Any]) -> str:
        if self.label_args and not named and args:
            name += "(" + ", ".join(f"{k}={_arg_text(v)}" for k, v in args.items()) + ")"
        return name

    def node(self, node: Node, env: Mapping[str, Any]) -> Behaviour:
        if isinstance(node, LeafNode):
            cls = self.mission.registry.get(node.behaviour).cls
            args = self.values(node.args, env)
            return cls(name=self.labelled(node.label, bool(node.name), args), **args)
        if isinstance(node, BuiltinNode):
            return self.builtin(node, env)
        if isinstance(node, CompositeNode):
            children = [self.node(c, env) for c in node.children]
            if node.kind == "sequence":
                return py_trees.composites.Sequence(node.label, memory=bool(node.memory),
                                                    children=children)
            if node.kind == "selector":
                return py_trees.composites.Selector(node.label, memory=bool(node.memory),
                                                    children=children)
            if node.kind == "if_then_else":
                return nodes.IfThenElse(node.label, children)
            return nodes.Parallel(node.label, node.success_count, node.failure_count, children)
        if isinstance(node, SubtreeNode):
            sub = self.mission.subtrees[node.ref]
            bound = self.mission.bind(node, env)
            child = self.node(sub.root, bound)
            label = self.labelled(node.label, bool(node.name),
                                  {k: bound[k] for k in node.args})
            return nodes.Subtree(name=f"{label} (subtree)", child=child)
        if isinstance(node, DecoratorNode):
            return self.decorator(node, env)
        raise TypeError(f"not a node: {node!r}")

    def builtin(self, node: BuiltinNode, env: Mapping[str, Any]) -> Behaviour:
        args = self.values(node.args, env)
        if node.kind == "wait":
            return nodes.Wait(self.labelled(node.label, bool(node.name), args), args["msec"])
        variable = args["variable"]
        if node.kind == "set":
            return nodes.SetVariable(node.label, variable, args["value"])
        default = self.mission.variables[variable].default
        return nodes.CheckVariable(node.label, variable, args["equals"], default)

    def decorator(self, node: DecoratorNode, env: Mapping[str, Any]) -> Behaviour:
        assert node.child is not None
        child = self.node(node.child, env)
        opts = self.values(node.options, env)
        name = node.label
        kind = node.kind
        if kind == "inverter":
            return py_trees.decorators.Inverter(name=name, child=child)
        if kind == "retry":
            return nodes.Retry(name, child, opts["attempts"])
        if kind == "failure_is_running":
            return nodes.Retry(name, child, -1)
        if kind == "repeat":
            return nodes.Repeat(name, child, opts["count"])
        if kind == "timeout":
            return nodes.Timeout(name, child, opts["msec"])
        if kind == "delay":
            return nodes.Delay(name, child, opts["msec"])
        if kind == "oneshot":
            if opts.get("policy") == "on_successful_completion":
                return py_trees.decorators.OneShot(
                    name=name, child=child, policy=OneShotPolicy.ON_SUCCESSFUL_COMPLETION)
            return nodes.RunOnce(name, child)
        return _CONVERSIONS[kind](name=name, child=child)

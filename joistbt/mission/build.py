"""A checked mission -> py_trees behaviours (composites with explicit memory, decorators, leaves).

Only called on a mission the loader has fully checked, so nothing here reports file
errors: every name, type and range was settled before the first behaviour is made.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import OneShotPolicy, ParallelPolicy

from joistbt.mission import nodes
from joistbt.mission.spec import CompositeNode, DecoratorNode, LeafNode, Node, SubtreeNode

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission

_CONVERSIONS: dict[str, type[py_trees.decorators.Decorator]] = {
    "running_is_failure": py_trees.decorators.RunningIsFailure,
    "running_is_success": py_trees.decorators.RunningIsSuccess,
    "failure_is_success": py_trees.decorators.FailureIsSuccess,
    "failure_is_running": py_trees.decorators.FailureIsRunning,
    "success_is_failure": py_trees.decorators.SuccessIsFailure,
    "success_is_running": py_trees.decorators.SuccessIsRunning,
}


def build_tree(mission: Mission, label_args: bool = False) -> Behaviour:
    """A fresh tree for ``mission`` (its ``tree:`` node, subtrees expanded).

    ``label_args`` names unnamed leaves after their arguments too
    (``JoistWithin(distance_m=0.55)``), for dumps a person reads.
    """
    assert mission.tree is not None
    return build_node(mission.tree, mission, label_args)


def _arg_text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def build_node(node: Node, mission: Mission, label_args: bool = False) -> Behaviour:
    if isinstance(node, LeafNode):
        cls = mission.registry.get(node.behaviour).cls
        args = {k: mission.value(v) for k, v in node.args.items()}
        name = node.label
        if label_args and not node.name and args:
            name += "(" + ", ".join(f"{k}={_arg_text(v)}" for k, v in args.items()) + ")"
        return cls(name=name, **args)
    if isinstance(node, CompositeNode):
        children = [build_node(c, mission, label_args) for c in node.children]
        if node.kind == "sequence":
            return py_trees.composites.Sequence(node.label, memory=bool(node.memory),
                                                children=children)
        if node.kind == "selector":
            return py_trees.composites.Selector(node.label, memory=bool(node.memory),
                                                children=children)
        policy: ParallelPolicy.Base = (
            ParallelPolicy.SuccessOnOne() if node.policy == "success_on_one"
            else ParallelPolicy.SuccessOnAll(synchronise=node.synchronise))
        return py_trees.composites.Parallel(node.label, policy=policy, children=children)
    if isinstance(node, SubtreeNode):
        sub = mission.subtrees[node.ref]
        child = build_node(sub.root, mission, label_args)
        return nodes.Subtree(name=f"{node.label} (subtree)", child=child)
    if isinstance(node, DecoratorNode):
        return _decorator(node, mission, label_args)
    raise TypeError(f"not a node: {node!r}")


def _decorator(node: DecoratorNode, mission: Mission, label_args: bool) -> Behaviour:
    assert node.child is not None
    child = build_node(node.child, mission, label_args)
    opts = {k: mission.value(v) for k, v in node.options.items()}
    name = node.label
    kind = node.kind
    if kind == "inverter":
        return py_trees.decorators.Inverter(name=name, child=child)
    if kind == "retry":
        return py_trees.decorators.Retry(name=name, child=child, num_failures=opts["attempts"])
    if kind == "repeat":
        return py_trees.decorators.Repeat(name=name, child=child, num_success=opts["count"])
    if kind == "timeout":
        return nodes.Timeout(name=name, child=child, duration_s=opts["duration_s"])
    if kind == "oneshot":
        policy = (OneShotPolicy.ON_SUCCESSFUL_COMPLETION
                  if opts.get("policy") == "on_successful_completion"
                  else OneShotPolicy.ON_COMPLETION)
        return py_trees.decorators.OneShot(name=name, child=child, policy=policy)
    if kind == "eternal_guard":
        assert node.condition is not None
        condition = build_node(node.condition, mission, label_args)
        return nodes.EternalGuard(name=name, condition=condition, child=child)
    return _CONVERSIONS[kind](name=name, child=child)

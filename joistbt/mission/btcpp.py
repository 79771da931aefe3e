"""A mission as BehaviorTree.CPP v4 XML, with a TreeNodesModel, so it opens in Groot2.

Each subtree becomes its own ``<BehaviorTree>`` used through ``<SubTree ID=...>``.
Mission parameters are written as the values in force (BT.CPP subtrees have their own
blackboards, so ``{name}`` ports would need remapping). Nodes map to BT.CPP's where the
semantics agree; the rest are declared as custom decorators in the model:

- sequence memory true / false -> Sequence / ReactiveSequence
- selector memory true / false -> Fallback / ReactiveFallback
- parallel success_on_all / success_on_one -> Parallel success_count -1 / 1, failure_count 1
- retry -> RetryUntilSuccessful, repeat -> Repeat, timeout -> Timeout (msec),
  oneshot on_completion -> RunOnce then_skip=false, failure_is_success -> ForceSuccess,
  success_is_failure -> ForceFailure, eternal_guard -> ReactiveSequence [condition, child]

One difference remains: BT.CPP's Parallel does not re-tick children that completed,
while py_trees' (unsynchronised) does, so a leaf that succeeds every tick beside a
running task (UpdatePerception) runs once per tick here and once in BT.CPP.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

from joistbt.mission.registry import BehaviourSpec
from joistbt.mission.spec import (
    DECORATOR_DOCS,
    CompositeNode,
    DecoratorNode,
    LeafNode,
    Node,
    SubtreeNode,
)

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission

_PORT_TYPES = {float: "double", int: "int", bool: "bool", str: "std::string"}
_BUILTIN = {"failure_is_success": "ForceSuccess", "success_is_failure": "ForceFailure"}


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _custom_id(kind: str) -> str:
    return "".join(w.capitalize() for w in kind.split("_"))


class _Writer:
    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.leaves: dict[str, BehaviourSpec] = {}
        self.custom: dict[str, str] = {}  # BT.CPP ID -> doc

    def node(self, node: Node, parent: ET.Element) -> None:
        m = self.mission
        if isinstance(node, LeafNode):
            spec = m.registry.get(node.behaviour)
            self.leaves[spec.name] = spec
            el = ET.SubElement(parent, spec.name)
            if node.name:
                el.set("name", node.name)
            for param in spec.params:
                value = m.value(node.args[param.name]) if param.name in node.args \
                    else param.default
                el.set(param.name, _text(value))
            return
        if isinstance(node, SubtreeNode):
            el = ET.SubElement(parent, "SubTree", ID=node.ref)
            return
        if isinstance(node, CompositeNode):
            if node.kind == "parallel":
                el = ET.SubElement(parent, "Parallel")
                el.set("success_count", "1" if node.policy == "success_on_one" else "-1")
                el.set("failure_count", "1")
            else:
                tag = {("sequence", True): "Sequence", ("sequence", False): "ReactiveSequence",
                       ("selector", True): "Fallback", ("selector", False): "ReactiveFallback"}
                el = ET.SubElement(parent, tag[(node.kind, bool(node.memory))])
            if node.name:
                el.set("name", node.name)
            for child in node.children:
                self.node(child, el)
            return
        assert isinstance(node, DecoratorNode) and node.child is not None
        opts = {k: m.value(v) for k, v in node.options.items()}
        kind = node.kind
        if kind == "eternal_guard":
            el = ET.SubElement(parent, "ReactiveSequence", name=node.label)
            assert node.condition is not None
            self.node(node.condition, el)
        elif kind == "inverter":
            el = ET.SubElement(parent, "Inverter")
        elif kind == "retry":
            el = ET.SubElement(parent, "RetryUntilSuccessful", num_attempts=str(opts["attempts"]))
        elif kind == "repeat":
            el = ET.SubElement(parent, "Repeat", num_cycles=str(opts["count"]))
        elif kind == "timeout":
            el = ET.SubElement(parent, "Timeout", msec=str(round(opts["duration_s"] * 1000)))
        elif kind == "oneshot" and opts.get("policy", "on_completion") == "on_completion":
            el = ET.SubElement(parent, "RunOnce", then_skip="false")
        elif kind in _BUILTIN:
            el = ET.SubElement(parent, _BUILTIN[kind])
        else:
            ident = "OneShotOnSuccess" if kind == "oneshot" else _custom_id(kind)
            doc = ("runs the child until it succeeds once, then returns SUCCESS forever"
                   if kind == "oneshot" else DECORATOR_DOCS[kind])
            self.custom[ident] = doc
            el = ET.SubElement(parent, ident)
        if node.name and "name" not in el.attrib:
            el.set("name", node.name)
        self.node(node.child, el)

    def model(self, root: ET.Element) -> None:
        model = ET.SubElement(root, "TreeNodesModel")
        for name in sorted(self.leaves):
            spec = self.leaves[name]
            el = ET.SubElement(model, "Condition" if spec.kind == "condition" else "Action",
                               ID=name)
            for param in spec.params:
                port = ET.SubElement(el, "input_port", name=param.name,
                                     type=_PORT_TYPES.get(param.type, "std::string"))
                if not param.required:
                    port.set("default", _text(param.default))
                port.text = param.doc or None
            if spec.reads or spec.writes:
                keys = [f"reads {k.key}" for k in spec.reads] + \
                       [f"writes {k.key}" for k in spec.writes]
                el.append(ET.Comment(" blackboard: " + "; ".join(keys) + " "))
        for ident in sorted(self.custom):
            el = ET.SubElement(model, "Decorator", ID=ident)
            el.append(ET.Comment(f" {self.custom[ident]} "))


def mission_xml(mission: Mission) -> str:
    """The mission as a BT.CPP v4 document (``<root BTCPP_format="4">``)."""
    main = mission.name if mission.name not in mission.subtrees else f"{mission.name}_main"
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=main)
    writer = _Writer(mission)
    if mission.tree is not None:
        writer.node(mission.tree, ET.SubElement(root, "BehaviorTree", ID=main))
    for name, sub in mission.subtrees.items():
        writer.node(sub.root, ET.SubElement(root, "BehaviorTree", ID=name))
    writer.model(root)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") \
        + "\n"

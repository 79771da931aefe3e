"""A mission as BehaviorTree.CPP v4 XML, with a TreeNodesModel, so it loads in BT.CPP and Groot2.

Every node is written as the BT.CPP node that ticks the same way (``EXPORT_TABLE``;
docs/missions.md has the full table); a node BT.CPP has no equivalent for is refused
with the reason, never written approximately. Parameters stay parameters:

- a mission parameter ``$x`` is the root-blackboard entry ``{@x}``; the model's
  ``<SubTree ID="<mission>">`` lists every one with its value in force as default (the
  host sets them on the root blackboard, as ``joistbt run`` does), and the mission
  variables as ``inout_port``;
- a subtree parameter is a port of that subtree (``<SubTree ID="climb_over">`` in the
  model, with type, default and doc); a call passes literals or remaps ``{@x}`` / ``{y}``.

Literal numbers are written so BT.CPP stores them with the port's type (``2.0`` for a
number, ``2`` for an integer), which BT.CPP needs to connect a subtree's ports.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING, Any

from joistbt.behaviours.registry import BehaviourSpec
from joistbt.errors import JoistbtError
from joistbt.mission.check import REQUIRED
from joistbt.mission.spec import (
    PY_TREES_ONLY,
    BuiltinNode,
    CompositeNode,
    DecoratorNode,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
    SubtreeNode,
    walk,
)

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission

PORT_TYPES = {float: "double", int: "int", bool: "bool", str: "std::string"}
DECL_PORT_TYPES = {"number": "double", "integer": "int", "boolean": "bool",
                   "string": "std::string"}
# joistbt node -> BT.CPP node (composites by memory, decorators by kind).
EXPORT_TABLE: dict[str, str] = {
    "sequence memory: true": "Sequence",
    "sequence memory: false": "ReactiveSequence",
    "selector memory: true": "Fallback",
    "selector memory: false": "ReactiveFallback",
    "parallel": "Parallel",
    "if_then_else": "IfThenElse",
    "inverter": "Inverter",
    "retry": "RetryUntilSuccessful",
    "failure_is_running": "RetryUntilSuccessful",
    "repeat": "Repeat",
    "timeout": "Timeout",
    "delay": "Delay",
    "oneshot": "RunOnce",
    "failure_is_success": "ForceSuccess",
    "success_is_failure": "ForceFailure",
    "success_is_running": "KeepRunningUntilFailure",
    "wait": "Sleep",
    "set": "Script",
    "check": "ScriptCondition",
    "subtree": "SubTree",
}
# The BT.CPP port types of joistbt's own options (BT.CPP takes its times as unsigned int).
OPTION_PORT_TYPES = {("retry", "attempts"): "int", ("repeat", "count"): "int",
                     ("timeout", "msec"): "unsigned int", ("delay", "msec"): "unsigned int",
                     ("wait", "msec"): "unsigned int"}
_NUMERIC = re.compile(r"^-?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-?(inf|infinity|nan)$", re.I)


class ExportError(JoistbtError):
    """The mission uses a node BehaviorTree.CPP cannot express; every such node is named."""


def literal(value: Any) -> str:
    """A value as BT.CPP reads it back with the same type."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        return text if any(c in text for c in ".eEn") else text + ".0"
    return str(value)


def script_literal(value: Any) -> str:
    """A value in BT.CPP's script language (strings quoted, numbers without exponents)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, float):
        text = repr(value)
        if "e" in text or "E" in text:
            text = f"{value:.20f}".rstrip("0")
        return text if "." in text else text + ".0"
    return str(value)


def looks_numeric(text: str) -> bool:
    """True when BT.CPP would store this string as a number in a subtree's blackboard."""
    return bool(_NUMERIC.match(text))


def _uses(mission: Mission) -> tuple[dict[tuple[str | None, str], set[str]],
                                      dict[tuple[str, str], bool]]:
    """The BT.CPP port types each parameter feeds (through subtree calls too), and which
    subtree parameters get a literal (a default or an argument), which BT.CPP stores as int."""
    types: dict[tuple[str | None, str], set[str]] = {}
    edges: list[tuple[tuple[str | None, str], tuple[str | None, str]]] = []
    literal_fed: dict[tuple[str, str], bool] = {}
    roots: list[tuple[str | None, Node | None, set[str]]] = [(None, mission.tree, set())]
    for name, sub in mission.subtrees.items():
        roots.append((name, sub.root, set(sub.parameters)))
        for pname, decl in sub.parameters.items():
            literal_fed[(name, pname)] = decl.default is not REQUIRED

    def key(owner: str | None, local: set[str], ref: ParamRef) -> tuple[str | None, str]:
        return (owner, ref.name) if ref.name in local else (None, ref.name)

    for owner, root, local in roots:
        for node in walk(root):
            pairs: list[tuple[Any, str]] = []
            if isinstance(node, LeafNode):
                spec = mission.registry.get(node.behaviour)
                pairs = [(node.args.get(p.name), PORT_TYPES.get(p.type, "std::string"))
                         for p in spec.params]
            elif isinstance(node, DecoratorNode):
                pairs = [(v, OPTION_PORT_TYPES.get((node.kind, k), "")) for k, v in
                         node.options.items()]
            elif isinstance(node, BuiltinNode) and node.kind == "wait":
                pairs = [(node.args.get("msec"), "unsigned int")]
            elif isinstance(node, SubtreeNode) and node.ref in mission.subtrees:
                for pname, arg in node.args.items():
                    if isinstance(arg, ParamRef):
                        edges.append(((node.ref, pname), key(owner, local, arg)))
                    else:
                        literal_fed[(node.ref, pname)] = True
            for arg, port_type in pairs:
                if isinstance(arg, ParamRef) and port_type:
                    types.setdefault(key(owner, local, arg), set()).add(port_type)
    changed = True
    while changed:
        changed = False
        for inner, outer in edges:
            add = types.get(inner, set()) - types.get(outer, set())
            if add:
                types.setdefault(outer, set()).update(add)
                changed = True
    return types, literal_fed


class _Writer:
    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.leaves: dict[str, BehaviourSpec] = {}
        self.refused: list[str] = []
        self.local: set[str] = set()
        self.types, self.literal_fed = _uses(mission)
        for (owner, name), feeds in sorted(self.types.items(), key=str):
            if "unsigned int" in feeds and "int" in feeds:
                self.refused.append(f"at {'subtrees/' + owner if owner else 'parameters'}: "
                                    f"parameter '{name}' gives both a time in ms and a count; "
                                    "BehaviorTree.CPP takes times as unsigned int and counts "
                                    "as int, and one blackboard entry has one type: declare "
                                    "two parameters")
            elif "unsigned int" in feeds and owner is not None \
                    and self.literal_fed.get((owner, name)):
                self.refused.append(f"at subtrees/{owner}: parameter '{name}' gives a time in "
                                    "ms, but BehaviorTree.CPP stores a subtree's default or "
                                    "literal argument as int, and its Timeout, Delay and Sleep "
                                    "take unsigned int: pass a mission parameter instead")

    def port_type(self, owner: str | None, decl: ParameterDecl) -> str:
        if "unsigned int" in self.types.get((owner, decl.name), set()):
            return "unsigned int"
        return DECL_PORT_TYPES[decl.type]

    def ref(self, arg: ParamRef) -> str:
        return f"{{{arg.name}}}" if arg.name in self.local else f"{{@{arg.name}}}"

    def value(self, arg: Any) -> str:
        return self.ref(arg) if isinstance(arg, ParamRef) else literal(arg)

    def script_value(self, arg: Any) -> str:
        if isinstance(arg, ParamRef):
            return arg.name if arg.name in self.local else f"@{arg.name}"
        return script_literal(arg)

    def refuse(self, node: Node, what: str, why: str) -> None:
        self.refused.append(f"at {node.path}: {what}: {why}")

    def tree(self, name: str, root: Node, parent: ET.Element, local: set[str],
             description: str = "") -> None:
        self.local = local
        el = ET.SubElement(parent, "BehaviorTree", ID=name)
        if description:
            el.set("description", description)
        self.node(root, el)

    def node(self, node: Node, parent: ET.Element) -> None:
        el = self.element(node, parent)
        if node.name and "name" not in el.attrib:
            el.set("name", node.name)
        if isinstance(node, CompositeNode):
            for child in node.children:
                self.node(child, el)
        elif isinstance(node, DecoratorNode) and node.child is not None:
            self.node(node.child, el)

    def element(self, node: Node, parent: ET.Element) -> ET.Element:
        if isinstance(node, LeafNode):
            spec = self.mission.registry.get(node.behaviour)
            self.leaves[spec.name] = spec
            el = ET.SubElement(parent, spec.name)
            for param in spec.params:
                if param.name in node.args:
                    el.set(param.name, self.value(node.args[param.name]))
            return el
        if isinstance(node, BuiltinNode):
            if node.kind == "wait":
                return ET.SubElement(parent, "Sleep", msec=self.value(node.args["msec"]))
            var = node.args["variable"]
            if node.kind == "set":
                code = f"@{var} := {self.script_value(node.args['value'])}"
                return ET.SubElement(parent, "Script", code=code)
            code = f"@{var} == {self.script_value(node.args['equals'])}"
            return ET.SubElement(parent, "ScriptCondition", code=code)
        if isinstance(node, SubtreeNode):
            el = ET.SubElement(parent, "SubTree", ID=node.ref)
            if node.name:
                el.set("name", node.name)
            sub = self.mission.subtrees[node.ref]
            for name, arg in node.args.items():
                if isinstance(arg, str) and sub.parameters[name].type == "string" \
                        and looks_numeric(arg):
                    self.refuse(node, f"{node.ref}.{name} = '{arg}'", "BehaviorTree.CPP "
                                "would store this string as a number and refuse it for a "
                                "string port")
                el.set(name, self.value(arg))
            return el
        if isinstance(node, CompositeNode):
            if node.kind == "parallel":
                return ET.SubElement(parent, "Parallel", success_count=str(node.success_count),
                                     failure_count=str(node.failure_count))
            if node.kind == "if_then_else":
                return ET.SubElement(parent, "IfThenElse")
            tag = {("sequence", True): "Sequence", ("sequence", False): "ReactiveSequence",
                   ("selector", True): "Fallback", ("selector", False): "ReactiveFallback"}
            return ET.SubElement(parent, tag[(node.kind, bool(node.memory))])
        assert isinstance(node, DecoratorNode)
        opts = node.options
        kind = node.kind
        if kind == "retry":
            return ET.SubElement(parent, "RetryUntilSuccessful",
                                 num_attempts=self.value(opts["attempts"]))
        if kind == "failure_is_running":
            return ET.SubElement(parent, "RetryUntilSuccessful", num_attempts="-1")
        if kind == "repeat":
            return ET.SubElement(parent, "Repeat", num_cycles=self.value(opts["count"]))
        if kind == "timeout":
            return ET.SubElement(parent, "Timeout", msec=self.value(opts["msec"]))
        if kind == "delay":
            return ET.SubElement(parent, "Delay", delay_msec=self.value(opts["msec"]))
        if kind == "oneshot":
            policy = opts.get("policy", "on_completion")
            if isinstance(policy, ParamRef) or policy != "on_completion":
                self.refuse(node, "oneshot with policy on_successful_completion",
                            PY_TREES_ONLY["oneshot on_successful_completion"])
            return ET.SubElement(parent, "RunOnce", then_skip="false")
        if kind in EXPORT_TABLE:
            return ET.SubElement(parent, EXPORT_TABLE[kind])
        self.refuse(node, kind, PY_TREES_ONLY.get(kind, "no BehaviorTree.CPP node ticks so"))
        return ET.SubElement(parent, "Inverter")

    def port(self, parent: ET.Element, direction: str, decl: ParameterDecl, owner: str | None,
             value: Any = REQUIRED) -> None:
        """A parameter as a port: type, default, range and choices (which BT.CPP ignores)."""
        el = ET.SubElement(parent, direction, name=decl.name, type=self.port_type(owner, decl))
        default = decl.default if value is REQUIRED else value
        if default is not REQUIRED:
            el.set("default", literal(default))
        if decl.minimum is not None:
            el.set("minimum", literal(decl.minimum))
        if decl.maximum is not None:
            el.set("maximum", literal(decl.maximum))
        if decl.choices:
            if any("|" in c for c in decl.choices):
                self.refused.append(f"parameter '{decl.name}': a choice with '|', which the "
                                    "export uses to list them")
            el.set("choices", "|".join(decl.choices))
        if decl.doc:
            el.set("description", decl.doc)

    def model(self, root: ET.Element) -> None:
        model = ET.SubElement(root, "TreeNodesModel")
        for name in sorted(self.leaves):
            spec = self.leaves[name]
            el = ET.SubElement(model, "Condition" if spec.kind == "condition" else "Action",
                               ID=name)
            for param in spec.params:
                port = ET.SubElement(el, "input_port", name=param.name,
                                     type=PORT_TYPES.get(param.type, "std::string"))
                if not param.required and param.default is not None:
                    port.set("default", literal(param.default))
                port.text = param.doc or None
        m = self.mission
        el = ET.SubElement(model, "SubTree", ID=m.name)  # a library's names no tree
        if m.tree is None and m.description:
            el.set("description", m.description)
        for name, decl in m.declarations.items():
            self.port(el, "input_port", decl, None, m.parameters[name])
        for decl in m.variables.values():
            self.port(el, "inout_port", decl, None)
        for name, sub in m.subtrees.items():
            el = ET.SubElement(model, "SubTree", ID=name)
            for decl in sub.parameters.values():
                if decl.type == "string" and decl.default is not REQUIRED \
                        and looks_numeric(decl.default):
                    self.refused.append(f"at subtrees/{name}: parameter '{decl.name}' "
                                        f"default '{decl.default}': BehaviorTree.CPP would "
                                        "store this string as a number")
                self.port(el, "input_port", decl, name)


def mission_xml(mission: Mission) -> str:
    """The mission as a BT.CPP v4 document (``<root BTCPP_format="4">``), or an ExportError."""
    attrs = {"BTCPP_format": "4"}
    if mission.tree is not None:
        attrs["main_tree_to_execute"] = mission.name
    root = ET.Element("root", attrs)
    writer = _Writer(mission)
    if mission.tree is not None:
        writer.tree(mission.name, mission.tree, root, set(), mission.description)
    for name, sub in mission.subtrees.items():
        writer.tree(name, sub.root, root, set(sub.parameters), sub.description)
    writer.model(root)
    if writer.refused:
        raise ExportError("cannot write BehaviorTree.CPP XML:\n" + "\n".join(writer.refused))
    ET.indent(root, space="  ")
    comment = (f"<!-- joistbt mission '{mission.name}', in BehaviorTree.CPP v4 XML. "
               "Mission parameters and variables are root-blackboard entries, {@name}, with "
               f"their defaults in the TreeNodesModel's SubTree ID=\"{mission.name}\". -->\n")
    if mission.tree is None:
        comment = f"<!-- joistbt library '{mission.name}', in BehaviorTree.CPP v4 XML -->\n"
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + comment + \
        ET.tostring(root, encoding="unicode") + "\n"

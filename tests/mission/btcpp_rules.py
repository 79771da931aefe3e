"""BehaviorTree.CPP 4.x's rules for an XML file, written down to check exports without BT.CPP.

Each rule is what BT.CPP's XML parser (src/xml_parsing.cpp: VerifyXML, createNodeFromXML,
recursivelyCreateSubtree) or its node types refuse, as of 4.10:

R1  the document element is <root BTCPP_format="4">; main_tree_to_execute names a tree
R2  at most one <TreeNodesModel>; each model is Action/Condition/Control/Decorator/SubTree
    with an ID, and its ports are input_port/output_port/inout_port with a name
R3  a tree ID (<BehaviorTree ID>, <SubTree ID>) is a valid model name: not empty, not
    Root/root, none of ' \\t\\n\\r<>&"\\'/\\\\:*?|.' nor a control character; and not the
    name of a registered node
R4  a <BehaviorTree> has exactly one child; a <SubTree> none, and names an existing tree
R5  every other element is a registered node (a built-in or a model); a decorator has
    exactly one child, a control at least one (IfThenElse two or three), a leaf none
R6  nesting is at most 256 deep; subtrees do not call themselves
R7  an attribute of a node is its name or one of its ports (port names start with a
    letter); a value that is not {key} converts to the port's type (stricter than
    BT.CPP for integers: "2.5" is refused, where BT.CPP reads 2)
R8  {@key} is a root-blackboard entry the main tree's model declares; {key} in a subtree
    is one of its model's ports; one key feeds ports of one type only
R9  a SubTree call gives every port of its model without a default, and (joistbt's rule:
    BT.CPP would set any other attribute into the subtree's blackboard) no other
R10 two SubTree calls in one tree do not share a name
"""

from __future__ import annotations

import re

from joistbt.mission.names import BTCPP_BUILTIN_NODES
from joistbt.mission.xmlimport import Element, parse_xml

FORBIDDEN = set(" \t\n\r<>&\"'/\\:*?|.")
CONTROLS = {"Fallback", "AsyncFallback", "Sequence", "AsyncSequence", "SequenceWithMemory",
            "SequenceStar", "Parallel", "ParallelAll", "ReactiveSequence", "ReactiveFallback",
            "IfThenElse", "WhileDoElse", "TryCatch", "Switch2", "Switch3", "Switch4", "Switch5",
            "Switch6"}
DECORATORS = {"Inverter", "RetryUntilSuccessful", "KeepRunningUntilFailure", "Repeat",
              "Timeout", "Delay", "RunOnce", "ForceSuccess", "ForceFailure", "Precondition",
              "LoopInt", "LoopBool", "LoopDouble", "LoopString", "SkipUnlessUpdated",
              "WaitValueUpdate"}
BUILTIN_PORTS = {
    "Parallel": {"success_count": "int", "failure_count": "int"},
    "RetryUntilSuccessful": {"num_attempts": "int"}, "Repeat": {"num_cycles": "int"},
    "Timeout": {"msec": "unsigned int"}, "Delay": {"delay_msec": "unsigned int"},
    "RunOnce": {"then_skip": "bool"}, "Sleep": {"msec": "unsigned int"},
    "Script": {"code": "std::string"}, "ScriptCondition": {"code": "std::string"},
}
_REF = re.compile(r"^\{(@?)([^{}]+)\}$")


def model_name_problem(name: str) -> str | None:
    if not name:
        return "an empty name"
    if name in ("Root", "root"):
        return "'Root' is a reserved name"
    bad = next((c for c in name if c in FORBIDDEN or ord(c) < 32 or ord(c) == 127), None)
    return None if bad is None else f"the forbidden character {bad!r}"


def converts(text: str, port_type: str) -> bool:
    """Whether BT.CPP's convertFromString<T> accepts ``text`` for the port type."""
    t = text.strip()
    if port_type == "double":
        try:
            float(t)
        except ValueError:
            return False
        return bool(re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|[-+]?(inf|nan)", t,
                                 re.I))
    if port_type in ("int", "unsigned int"):
        return bool(re.fullmatch(r"-?\d+" if port_type == "int" else r"\d+", t))
    if port_type == "bool":
        return t in ("true", "false", "TRUE", "FALSE", "True", "False", "1", "0")
    return True


class _Check:
    def __init__(self, root: Element) -> None:
        self.root = root
        self.problems: list[str] = []
        self.models: dict[str, Element] = {}
        self.trees: dict[str, Element] = {}
        self.key_types: dict[str, set[str]] = {}

    def fail(self, el: Element, rule: str, message: str) -> None:
        self.problems.append(f"line {el.mark.line}: {rule}: {message}")

    def run(self) -> list[str]:
        root = self.root
        if root.tag != "root" or root.attrs.get("BTCPP_format") != "4":
            self.fail(root, "R1", "expected <root BTCPP_format=\"4\">")
        models = [e for e in root.children if e.tag == "TreeNodesModel"]
        if len(models) > 1:
            self.fail(models[1], "R2", "a second <TreeNodesModel>")
        for model in models[:1]:
            for el in model.children:
                if el.tag not in ("Action", "Condition", "Control", "Decorator", "SubTree") \
                        or not el.attrs.get("ID"):
                    self.fail(el, "R2", f"model <{el.tag}> without a kind or an ID")
                    continue
                for port in el.children:
                    if port.tag not in ("input_port", "output_port", "inout_port") \
                            or not port.attrs.get("name"):
                        self.fail(port, "R2", f"port <{port.tag}> without a name")
                self.models[el.attrs["ID"]] = el
        registered = BTCPP_BUILTIN_NODES | {i for i, m in self.models.items()
                                            if m.tag != "SubTree"}
        self.registered = registered
        for tree in (e for e in root.children if e.tag == "BehaviorTree"):
            tid = tree.attrs.get("ID", "")
            why = model_name_problem(tid)
            if why or tid in registered:
                self.fail(tree, "R3", f"tree ID '{tid}': {why or 'a registered node name'}")
            if len(tree.children) != 1:
                self.fail(tree, "R4", f"tree '{tid}' has {len(tree.children)} children")
            self.trees[tid] = tree
        main = root.attrs.get("main_tree_to_execute")
        if main is not None and main not in self.trees:
            self.fail(root, "R1", f"main_tree_to_execute '{main}' is no tree")
        if main is None:  # a library: its parameters are the model of no tree
            main = next((i for i, m in self.models.items()
                         if m.tag == "SubTree" and i not in self.trees), None)
        main_model = self.models.get(main or "")
        self.globals = {p.attrs["name"]: p.attrs.get("type", "")
                        for p in (main_model.children if main_model is not None else [])
                        if "name" in p.attrs}
        for tid, tree in self.trees.items():
            model = self.models.get(tid)
            local = {} if tid == main else {p.attrs["name"]: p.attrs.get("type", "")
                                            for p in (model.children if model is not None
                                                      else []) if "name" in p.attrs}
            self.names: set[str] = set()
            for child in tree.children:
                self.node(child, 1, local, tid == main)
        for key, types in self.key_types.items():
            if len(types) > 1:
                self.fail(root, "R8", f"blackboard key '{key}' feeds ports of types "
                          f"{sorted(types)}")
        self.recursion()
        return self.problems

    def node(self, el: Element, depth: int, local: dict[str, str], main: bool) -> None:
        if depth > 256:
            self.fail(el, "R6", "nesting deeper than 256")
            return
        tag = el.tag
        attrs = dict(el.attrs)
        if tag == "SubTree":
            self.call(el, attrs, local, main)
            return
        if tag in ("Action", "Condition", "Control", "Decorator"):
            tag = attrs.pop("ID", "")
        elif "ID" in attrs:
            self.fail(el, "R7", f"attribute ID on <{tag}>")
        if tag not in self.registered:
            self.fail(el, "R5", f"node not recognized: {tag}")
            return
        model = self.models.get(tag)
        n = len(el.children)
        if tag in DECORATORS or (model is not None and model.tag == "Decorator"):
            if n != 1:
                self.fail(el, "R5", f"decorator {tag} has {n} children")
        elif tag in CONTROLS or (model is not None and model.tag == "Control"):
            if n == 0 or (tag == "IfThenElse" and n not in (2, 3)):
                self.fail(el, "R5", f"control {tag} has {n} children")
        elif n:
            self.fail(el, "R5", f"leaf {tag} has {n} children")
        ports = BUILTIN_PORTS.get(tag, {})
        if model is not None:
            ports = {p.attrs["name"]: p.attrs.get("type", "std::string")
                     for p in model.children if "name" in p.attrs}
        for key, value in attrs.items():
            if key == "name":
                if any(ord(c) < 32 and c not in "\t\n\r" for c in value):
                    self.fail(el, "R7", f"instance name {value!r} has a control character")
                continue
            if not key[:1].isalpha() or key not in ports:
                self.fail(el, "R7", f"attribute '{key}' is not a port of {tag}")
                continue
            self.value(el, key, value, ports[key], local, main)
        for child in el.children:
            self.node(child, depth + 1, local, main)

    def value(self, el: Element, key: str, value: str, port_type: str, local: dict[str, str],
              main: bool) -> None:
        ref = _REF.match(value)
        if ref is None:
            if not converts(value, port_type):
                self.fail(el, "R7", f"port {key}: '{value}' does not convert to {port_type}")
            return
        root_ref, name = ref.groups()
        if root_ref or main:
            if name not in self.globals:
                self.fail(el, "R8", f"port {key}: '{value}' is not declared by the main "
                          "tree's model")
                return
            self.key_types.setdefault("@" + name, set()).add(port_type)
        elif name not in local:
            self.fail(el, "R8", f"port {key}: '{value}' is not a port of this subtree")

    def call(self, el: Element, attrs: dict[str, str], local: dict[str, str],
             main: bool) -> None:
        sid = attrs.pop("ID", "")
        if el.children:
            self.fail(el, "R4", f"SubTree '{sid}' has children")
        why = model_name_problem(sid)
        if why or sid in self.registered:
            self.fail(el, "R3", f"SubTree ID '{sid}': {why or 'a registered node name'}")
        if sid not in self.trees:
            self.fail(el, "R4", f"SubTree '{sid}' names no tree")
        name = attrs.pop("name", None)
        if name is not None:
            if name in self.names:
                self.fail(el, "R10", f"two SubTree calls named '{name}'")
            self.names.add(name)
        model = self.models.get(sid)
        ports = {p.attrs["name"]: p for p in (model.children if model is not None else [])
                 if "name" in p.attrs}
        for key, value in attrs.items():
            if key not in ports:
                self.fail(el, "R9", f"SubTree '{sid}' is given '{key}', not a port of its model")
                continue
            ref = _REF.match(value)
            if ref is not None:
                root_ref, ref_name = ref.groups()
                known = ref_name in self.globals if (root_ref or main) else ref_name in local
                if not known:
                    self.fail(el, "R8", f"SubTree '{sid}' port {key}: '{value}' is not declared")
        for pname, port in ports.items():
            if pname not in attrs and "default" not in port.attrs:
                self.fail(el, "R9", f"SubTree '{sid}' is not given its mandatory port "
                          f"'{pname}'")

    def recursion(self) -> None:
        calls = {tid: {e.attrs.get("ID", "") for e in _iter(t) if e.tag == "SubTree"}
                 for tid, t in self.trees.items()}
        for start in calls:
            seen, todo = set(), list(calls[start])
            while todo:
                nxt = todo.pop()
                if nxt == start:
                    self.fail(self.trees[start], "R6", f"tree '{start}' calls itself")
                    break
                if nxt not in seen and nxt in calls:
                    seen.add(nxt)
                    todo.extend(calls[nxt])


def _iter(el: Element):
    todo = [el]
    while todo:
        cur = todo.pop()
        yield cur
        todo.extend(cur.children)


def rule_problems(text: str) -> list[str]:
    """Every BT.CPP rule the XML text breaks (empty: it loads)."""
    return _Check(parse_xml(text.encode(), "export.xml")).run()

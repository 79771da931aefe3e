"""BehaviorTree.CPP 4.x's rules for an XML file, written down to check exports without BT.CPP.

Each rule is what BT.CPP's XML parser (src/xml_parsing.cpp: VerifyXML, createNodeFromXML,
recursivelyCreateSubtree), its blackboard or its node types refuse, as of 4.10, for a host
that registers the file's leaf models and sets the main tree's model ports on the root
blackboard, as ``btcpp_check/check_export.cpp`` does. The built-in
nodes, their kinds and their ports are BT.CPP's own, recorded from its factory
(``data/btcpp_builtins.txt``, ``check_export --builtins``). Where a rule is stricter than
BT.CPP it says so; ``btcpp_check/check_all.py --mutants`` measures how often the rules
and BT.CPP itself agree on mutated exports.

R1  the document element is <root BTCPP_format="4">; main_tree_to_execute names a tree
R2  at most one <TreeNodesModel>; each model is Action/Condition/Control/Decorator/SubTree
    with an ID given once (a leaf's not a built-in's); its ports are input_port,
    output_port or inout_port, each named once and as BT.CPP allows a port (a letter
    first; none of the forbidden characters; not name, ID, _autoremap or a pre/post-
    condition); (stricter) no other element in a model, and a leaf's default is a
    literal of its port's type (a host that registers the model's leaves, as Groot2 and
    check_export do, reads it when the port is not given)
R3  a tree ID (<BehaviorTree ID>, <SubTree ID>) is a valid model name: not empty, not
    Root/root, none of ' \\t\\n\\r<>&"\\'/\\\\:*?|.' nor a control character; and not the
    name of a registered node
R4  a <BehaviorTree> has exactly one child and an ID no other has; a <SubTree> no child,
    and names an existing tree
R5  every other element is a registered node (a built-in or a model); a decorator has
    exactly one child, a control at least one (TryCatch two, IfThenElse and WhileDoElse
    two or three), a leaf none
R6  nesting is at most 256 deep; subtrees do not call themselves
R7  an attribute of a node is its name or one of its ports (stricter: BT.CPP ignores an
    attribute that is no allowed port name); a built-in node is given each input port
    that has no default (Timeout msec, Script code, ...); a value that is not {key}
    converts to the port's type (stricter than BT.CPP, which reads a number's longest
    prefix: "2.5" is 2 for an int, "1e" is 1.0; as strict: no leading space or '+', an
    int within 32 bits)
R8  {@key} is a root-blackboard entry the main tree's model declares, with a default (the
    value the host sets; joistbt's export writes the value in force); {key} in a subtree
    is one of its model's ports; one key feeds ports of one type only
R9  a SubTree call gives every port of its model without a default (an empty default
    counts as none), and (joistbt's rule: BT.CPP would set any other attribute into the
    subtree's blackboard) no other
R10 two SubTree calls in one tree do not share a name, and none is named "" (the main
    tree's own path)
R11 every port reads the entry it is given with its type: BT.CPP stores a SubTree
    literal (or the model's default in its place) as an int when it reads as one, as a
    double when it reads as one, else as a string, and the host a root entry with its
    declared type; a typed entry feeds only ports of its own type, a string entry only
    ports whose type converts its text (followed through every subtree call; a library's
    trees as if each were called with its model's defaults)
R12 (joistbt's subset of BT.CPP's scripts; stricter) Script has code "@var := value" and
    ScriptCondition "@var == value", var a declared root entry, value a literal (quoted
    for a std::string entry, not for another) or a declared parameter
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from joistbt.mission.xmlimport import Element, parse_xml

FORBIDDEN = set(" \t\n\r<>&\"'/\\:*?|.")
RESERVED = {"name", "ID", "_autoremap", "_failureIf", "_successIf", "_skipIf", "_while",
            "_onHalted", "_onFailure", "_onSuccess", "_post"}
TYPED = ("double", "int", "unsigned int", "bool")  # what a host or a literal stores typed
BUILTINS_FILE = Path(__file__).parent / "data" / "btcpp_builtins.txt"


def _builtins() -> tuple[dict[str, str], dict[str, dict[str, str]], dict[str, set[str]]]:
    """BT.CPP's own nodes: ID -> kind, ID -> input port -> type, ID -> ports without a
    default."""
    kinds: dict[str, str] = {}
    ports: dict[str, dict[str, str]] = {}
    mandatory: dict[str, set[str]] = {}
    for line in BUILTINS_FILE.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        node, kind, *fields = line.split("\t")
        kinds[node], ports[node], mandatory[node] = kind, {}, set()
        for field in fields:
            name, direction, port_type, default = field.split("|", 3)
            if direction in ("Input", "InOut"):
                ports[node][name] = port_type
                if not default and direction == "Input":
                    mandatory[node].add(name)
    return kinds, ports, mandatory


BUILTIN_KINDS, BUILTIN_PORTS, BUILTIN_MANDATORY = _builtins()
BTCPP_VERSION = BUILTINS_FILE.read_text().split()[2].rstrip(":")
CONTROLS = {n for n, k in BUILTIN_KINDS.items() if k == "Control"}
DECORATORS = {n for n, k in BUILTIN_KINDS.items() if k == "Decorator"}
_REF = re.compile(r"^\{(@?)([^{}]+)\}$")
_INT = re.compile(r"-?\d+")
_DOUBLE = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
_FROM_CHARS_DOUBLE = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|-?(inf|infinity|nan)",
                                re.I)
_SCRIPT = re.compile(r"^@([A-Za-z][A-Za-z0-9_]*) (:=|==) ('[^']*'|-?\d+(\.\d+)?|true|false|"
                     r"@?[A-Za-z][A-Za-z0-9_]*)$")


def model_name_problem(name: str) -> str | None:
    if not name:
        return "an empty name"
    if name in ("Root", "root"):
        return "'Root' is a reserved name"
    bad = next((c for c in name if c in FORBIDDEN or ord(c) < 32 or ord(c) == 127), None)
    return None if bad is None else f"the forbidden character {bad!r}"


def port_name_problem(name: str) -> str | None:
    """BT.CPP's IsAllowedPortName, as a reason."""
    if not name[:1].isascii() or not name[:1].isalpha():
        return "a port name starts with a letter"
    if any(c in FORBIDDEN for c in name):
        return "a forbidden character"
    if name in RESERVED:
        return "a reserved attribute name"
    return None


def converts(text: str, port_type: str) -> bool:
    """Whether BT.CPP's convertFromString<T> reads ``text`` for the port type, and as the
    whole of it (see R7)."""
    if port_type == "double":
        return bool(_DOUBLE.fullmatch(text)) or text.lower() in ("inf", "-inf", "nan")
    if port_type == "int":
        return bool(_INT.fullmatch(text)) and -2**31 <= int(text) < 2**31
    if port_type == "unsigned int":
        return text.isascii() and text.isdigit() and int(text) < 2**32
    if port_type == "bool":
        return text in ("true", "false", "TRUE", "FALSE", "True", "False", "1", "0")
    return True


def stored_type(text: str) -> str:
    """The type BT.CPP gives a SubTree literal on the subtree's blackboard (see R11)."""
    if _INT.fullmatch(text) and not re.search(r"[.eE]", text):
        return "int" if -2**31 <= int(text) < 2**31 else "int64_t"
    if _FROM_CHARS_DOUBLE.fullmatch(text):
        return "double"
    return "std::string"


def port_type_of(port: Element) -> str:
    """A model port's type as a host registers it (check_export: std::string otherwise)."""
    port_type = port.attrs.get("type", "std::string")
    return port_type if port_type in TYPED else "std::string"


@dataclass(frozen=True)
class Entry:
    """A blackboard entry: its type and, when known, the text it was set from."""

    type: str
    text: str | None
    origin: str

    def problem(self, port_type: str) -> str | None:
        if port_type not in (*TYPED, "std::string"):
            return None  # BT.CPP's generic ports (AnyTypeAllowed, ...)
        if self.type == "std::string":
            if self.text is not None and not converts(self.text, port_type):
                return f"{self.origin} is the string '{self.text}', which does not convert " \
                       f"to {port_type}"
            return None
        if self.type != port_type:
            return f"{self.origin} is stored as {self.type}, read as {port_type}"
        return None


class _Check:
    def __init__(self, root: Element) -> None:
        self.root = root
        self.problems: list[str] = []
        self.models: dict[str, Element] = {}
        self.trees: dict[str, Element] = {}
        self.key_types: dict[str, set[str]] = {}
        self.root_entries: dict[str, Entry] = {}

    def fail(self, el: Element, rule: str, message: str) -> None:
        text = f"line {el.mark.line}: {rule}: {message}"
        if text not in self.problems:
            self.problems.append(text)

    def run(self) -> list[str]:
        root = self.root
        if root.tag != "root" or root.attrs.get("BTCPP_format") != "4":
            self.fail(root, "R1", "expected <root BTCPP_format=\"4\">")
        models = [e for e in root.children if e.tag == "TreeNodesModel"]
        if len(models) > 1:
            self.fail(models[1], "R2", "a second <TreeNodesModel>")
        for model in models[:1]:
            self.read_models(model)
        registered = set(BUILTIN_KINDS) | {i for i, m in self.models.items()
                                           if m.tag != "SubTree"}
        self.registered = registered
        all_trees = [e for e in root.children if e.tag == "BehaviorTree"]
        for tree in all_trees:
            tid = tree.attrs.get("ID", "")
            why = model_name_problem(tid)
            if why or tid in registered:
                self.fail(tree, "R3", f"tree ID '{tid}': {why or 'a registered node name'}")
            if len(tree.children) != 1:
                self.fail(tree, "R4", f"tree '{tid}' has {len(tree.children)} children")
            if tid in self.trees:
                self.fail(tree, "R4", f"a second tree '{tid}'")
            else:
                self.trees[tid] = tree
        main = root.attrs.get("main_tree_to_execute")
        if main is not None and main not in self.trees:
            self.fail(root, "R1", f"main_tree_to_execute '{main}' is no tree")
        if main is None:  # a library: its parameters are the model of no tree
            main = next((i for i, m in self.models.items()
                         if m.tag == "SubTree" and i not in self.trees), None)
        self.main = main
        main_model = self.models.get(main or "")
        self.globals = {p.attrs["name"]: port_type_of(p)
                        for p in (main_model.children if main_model is not None else [])
                        if "name" in p.attrs}
        for port in main_model.children if main_model is not None else []:
            name = port.attrs.get("name")
            if name is None:
                continue
            if "default" not in port.attrs:
                self.fail(port, "R8", f"root entry '{name}' has no default, the value a host "
                          "sets")
                continue
            self.root_entries[name] = Entry(port_type_of(port), port.attrs["default"],
                                            f"root entry '{name}'")
            if port_type_of(port) in TYPED and not converts(port.attrs["default"],
                                                           port_type_of(port)):
                self.fail(port, "R8", f"root entry '{name}': default "
                          f"'{port.attrs['default']}' does not convert to {port_type_of(port)}")
        for tree in all_trees:
            tid = tree.attrs.get("ID", "")
            model = self.models.get(tid)
            local = {} if tid == main else {p.attrs["name"]: port_type_of(p)
                                            for p in (model.children if model is not None
                                                      else []) if "name" in p.attrs}
            self.names: set[str] = set()
            for child in tree.children:
                self.node(child, 1, local, tid == main)
        for key, types in self.key_types.items():
            if len(types) > 1:
                self.fail(root, "R8", f"blackboard key '{key}' feeds ports of types "
                          f"{sorted(types)}")
        if self.recursion():
            return self.problems
        if main in self.trees:
            self.instantiate(main, {}, [main])
        else:  # a library: each tree with its model's defaults
            for tid in self.trees:
                self.instantiate(tid, self.defaults(tid), [tid])
        return self.problems

    def read_models(self, model: Element) -> None:
        for el in model.children:
            if el.tag not in ("Action", "Condition", "Control", "Decorator", "SubTree") \
                    or not el.attrs.get("ID"):
                self.fail(el, "R2", f"model <{el.tag}> without a kind or an ID")
                continue
            if el.attrs["ID"] in self.models:
                self.fail(el, "R2", f"a second model of '{el.attrs['ID']}'")
            if el.tag != "SubTree" and el.attrs["ID"] in BUILTIN_KINDS:
                self.fail(el, "R2", f"model '{el.attrs['ID']}': a built-in node's name")
            seen: set[str] = set()
            for port in el.children:
                if port.tag not in ("input_port", "output_port", "inout_port") \
                        or "name" not in port.attrs:
                    self.fail(port, "R2", f"port <{port.tag}> without a name")
                    continue
                if port.attrs["name"] in seen:
                    self.fail(port, "R2", f"a second port '{port.attrs['name']}'")
                seen.add(port.attrs["name"])
                why = port_name_problem(port.attrs["name"])
                if why:
                    self.fail(port, "R2", f"port name '{port.attrs['name']}': {why}")
                default = port.attrs.get("default")
                if el.tag in ("Action", "Condition") and default is not None and \
                        (_REF.match(default) or not converts(default, port_type_of(port))):
                    self.fail(port, "R2", f"port {port.attrs['name']}: default '{default}' "
                              f"is not a literal of type {port_type_of(port)}")
            self.models[el.attrs["ID"]] = el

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
            if n == 0 or (tag in ("IfThenElse", "WhileDoElse") and n not in (2, 3)) or \
                    (tag == "TryCatch" and n < 2):
                self.fail(el, "R5", f"control {tag} has {n} children")
        elif n:
            self.fail(el, "R5", f"leaf {tag} has {n} children")
        ports = self.ports_of(tag)
        for key, value in attrs.items():
            if key == "name":
                if any(ord(c) < 32 and c not in "\t\n\r" for c in value):
                    self.fail(el, "R7", f"instance name {value!r} has a control character")
                continue
            if port_name_problem(key) or key not in ports:
                self.fail(el, "R7", f"attribute '{key}' is not a port of {tag}")
                continue
            self.value(el, key, value, ports[key], local, main)
        for port in sorted(BUILTIN_MANDATORY.get(tag, set()) - set(attrs)):
            self.fail(el, "R7", f"{tag} is not given its port '{port}', which has no default")
        if tag in ("Script", "ScriptCondition"):
            self.script(el, tag, attrs.get("code"), local, main)
        for child in el.children:
            self.node(child, depth + 1, local, main)

    def ports_of(self, tag: str) -> dict[str, str]:
        model = self.models.get(tag)
        if model is not None:
            return {p.attrs["name"]: port_type_of(p) for p in model.children
                    if "name" in p.attrs}
        return BUILTIN_PORTS.get(tag, {})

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

    def script(self, el: Element, tag: str, code: str | None, local: dict[str, str],
               main: bool) -> None:
        match = _SCRIPT.match(code or "")
        op = ":=" if tag == "Script" else "=="
        if match is None or match.group(2) != op:
            self.fail(el, "R12", f"{tag} code {code!r} is not '@variable {op} value'")
            return
        var, rhs = match.group(1), match.group(3)
        if var not in self.globals:
            self.fail(el, "R12", f"{tag} code {code!r}: '@{var}' is no root entry")
            return
        if re.fullmatch(r"@?[A-Za-z][A-Za-z0-9_]*", rhs) and rhs not in ("true", "false"):
            known = rhs[1:] in self.globals if rhs.startswith("@") or main else rhs in local
            if not known:
                self.fail(el, "R12", f"{tag} code {code!r}: '{rhs}' is not declared")
        elif (self.globals[var] == "std::string") != rhs.startswith("'"):
            self.fail(el, "R12", f"{tag} code {code!r}: '@{var}' is {self.globals[var]}, "
                      f"given {rhs}")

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
            if not name:
                self.fail(el, "R10", f"SubTree '{sid}' named ''")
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
            if pname not in attrs and not port.attrs.get("default"):
                self.fail(el, "R9", f"SubTree '{sid}' is not given its mandatory port "
                          f"'{pname}'")

    # -- R11: what each port reads, tree instance by tree instance -------------------------

    def defaults(self, tid: str) -> dict[str, Entry]:
        model = self.models.get(tid)
        return {p.attrs["name"]: Entry(stored_type(p.attrs["default"]), p.attrs["default"],
                                       f"'{p.attrs['name']}' (default '{p.attrs['default']}')")
                for p in (model.children if model is not None else [])
                if "name" in p.attrs and p.attrs.get("default")}

    def entry(self, value: str, env: dict[str, Entry], main: bool) -> Entry | None:
        ref = _REF.match(value)
        if ref is None:
            return None
        root_ref, name = ref.groups()
        return self.root_entries.get(name) if (root_ref or main) else env.get(name)

    def instantiate(self, tid: str, env: dict[str, Entry], stack: list[str]) -> None:
        main = tid == self.main
        for el in _iter(self.trees[tid]):
            if el is self.trees[tid]:
                continue
            if el.tag == "SubTree":
                sid = el.attrs.get("ID", "")
                if sid not in self.trees or sid in stack or len(stack) > 32:
                    continue
                model = self.models.get(sid)
                inner: dict[str, Entry] = {}
                for port in model.children if model is not None else []:
                    pname = port.attrs.get("name")
                    if pname is None:
                        continue
                    value = el.attrs.get(pname) or port.attrs.get("default")
                    if not value:
                        continue
                    given = self.entry(value, env, main)
                    if given is not None:
                        inner[pname] = given
                    elif _REF.match(value) is None:
                        inner[pname] = Entry(stored_type(value), value,
                                             f"'{pname}' of SubTree '{sid}' (line "
                                             f"{el.mark.line}, '{value}')")
                self.instantiate(sid, inner, [*stack, sid])
                continue
            tag = el.attrs.get("ID", "") if el.tag in ("Action", "Condition", "Control",
                                                       "Decorator") else el.tag
            ports = self.ports_of(tag)
            for key, value in el.attrs.items():
                entry = self.entry(value, env, main) if key in ports else None
                why = entry.problem(ports[key]) if entry is not None else None
                if why:
                    self.fail(el, "R11", f"{tag} port {key} ({ports[key]}): {why}")

    def recursion(self) -> bool:
        calls = {tid: {e.attrs.get("ID", "") for e in _iter(t) if e.tag == "SubTree"}
                 for tid, t in self.trees.items()}
        found = False
        for start in calls:
            seen, todo = set(), list(calls[start])
            while todo:
                nxt = todo.pop()
                if nxt == start:
                    self.fail(self.trees[start], "R6", f"tree '{start}' calls itself")
                    found = True
                    break
                if nxt not in seen and nxt in calls:
                    seen.add(nxt)
                    todo.extend(calls[nxt])
        return found


def _iter(el: Element):
    todo = [el]
    while todo:
        cur = todo.pop()
        yield cur
        todo.extend(reversed(cur.children))


def rule_problems(text: str) -> list[str]:
    """Every BT.CPP rule the XML text breaks (empty: it loads)."""
    return _Check(parse_xml(text.encode(), "export.xml")).run()

"""BehaviorTree.CPP v4 XML -> the same located structure a YAML mission gives, then the same checks.

A ``.xml`` mission (written by hand, by Groot2 or by ``joistbt dump --format btcpp-xml``)
is read with expat, refusing a DOCTYPE, any entity declaration or external reference
(so nothing is fetched and nothing expands), more than ``MAX_DEPTH`` levels or
``MAX_NODES`` elements. Each BT.CPP node it supports becomes the joistbt node that
ticks the same way (the table in ``btcpp.EXPORT_TABLE``, read backwards); the tree is
then checked by the YAML checker itself, so both formats get the same checks and
messages, located at the XML element's line and column.
"""

from __future__ import annotations

import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from joistbt.behaviours.registry import Registry
from joistbt.errors import Mark, Problem, SourceError, did_you_mean
from joistbt.mission.check import FileChecker
from joistbt.mission.names import BTCPP_BUILTIN_NODES, BTCPP_RESERVED_ATTRIBUTES
from joistbt.mission.spec import FileSpec
from joistbt.yamlsource import MAX_NODES, YMap, YNode, YScalar, YSeq, read_source

MAX_DEPTH = 200
BTCPP_TYPES = {"double": "number", "float": "number", "int": "integer", "unsigned int": "integer",
               "bool": "boolean", "std::string": "string", "string": "string"}
GENERIC = ("Action", "Condition", "Control", "Decorator")
COMPOSITE_TAGS = {"Sequence": ("sequence", True), "ReactiveSequence": ("sequence", False),
                  "Fallback": ("selector", True), "ReactiveFallback": ("selector", False)}
DECORATOR_TAGS = {"Inverter": "inverter", "ForceSuccess": "failure_is_success",
                  "ForceFailure": "success_is_failure",
                  "KeepRunningUntilFailure": "success_is_running"}
SUPPORTED = ("Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel",
             "IfThenElse", "Inverter", "ForceSuccess", "ForceFailure", "KeepRunningUntilFailure",
             "RetryUntilSuccessful", "Repeat", "Timeout", "Delay", "RunOnce", "Sleep", "Script",
             "ScriptCondition", "SubTree")
KINDS = {**{tag: kind for tag, (kind, _) in COMPOSITE_TAGS.items()}, **DECORATOR_TAGS,
         "Parallel": "parallel", "IfThenElse": "if_then_else", "RetryUntilSuccessful": "retry",
         "Repeat": "repeat", "Timeout": "timeout", "Delay": "delay", "RunOnce": "oneshot",
         "Sleep": "wait", "Script": "set", "ScriptCondition": "check"}
_REF = re.compile(r"^\{(@?)([A-Za-z_][A-Za-z0-9_]*)\}$")
_SCRIPT = re.compile(r"^\s*@([A-Za-z][A-Za-z0-9_]*)\s*(:=|==)\s*(.*?)\s*$", re.S)


@dataclass
class Element:
    """One XML element with its position (expat's line and 1-based column)."""

    tag: str
    attrs: dict[str, str]
    mark: Mark
    children: list[Element] = field(default_factory=list)
    text: str = ""


class _Refused(Exception):
    """The document is refused outright (DOCTYPE, entity, too deep); the problem is recorded."""


def parse_xml(data: bytes, name: str) -> Element:
    """The document's root element; a located ``SourceError`` for anything refused."""
    parser = xml.parsers.expat.ParserCreate()
    problems: list[Problem] = []
    stack: list[Element] = []
    result: list[Element] = []
    count = [0]

    def here() -> Mark:
        return Mark(name, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)

    def refuse(message: str) -> None:
        problems.append(Problem(here(), message))
        raise _Refused

    def start(tag: str, attrs: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > MAX_NODES:
            refuse(f"expected at most {MAX_NODES} XML elements, found more")
        if len(stack) >= MAX_DEPTH:
            refuse(f"expected at most {MAX_DEPTH} levels of XML nesting, found deeper")
        el = Element(tag, dict(attrs), here())
        if stack:
            stack[-1].children.append(el)
        else:
            result.append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def text(data: str) -> None:
        if stack:
            stack[-1].text += data

    def doctype(*_: Any) -> None:
        refuse("expected XML without a DOCTYPE, found one (a DTD can declare entities that "
               "expand without bound or fetch files; it is refused)")

    def entity(*_: Any) -> None:
        refuse("expected XML without entity declarations, found one (refused)")

    def external(*_: Any) -> int:
        refuse("expected XML without external references, found one (nothing is fetched)")
        return 0

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    parser.SetParamEntityParsing(xml.parsers.expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        parser.Parse(data, True)
    except _Refused:
        pass
    except xml.parsers.expat.ExpatError as exc:
        what = xml.parsers.expat.errors.messages.get(exc.code, str(exc)) \
            if hasattr(exc, "code") else str(exc)
        problems.append(Problem(Mark(name, exc.lineno, exc.offset + 1), f"XML syntax error: "
                                f"{what}"))
    except RecursionError:  # not expected: expat does not recurse into Python
        problems.append(Problem(Mark(name, 1, 1), "expected shallower XML"))
    if problems:
        raise SourceError(problems)
    if not result:
        raise SourceError([Problem(Mark(name, 1, 1), "expected an XML document, found none")])
    return result[0]


# Literals as BehaviorTree.CPP reads them and Python agrees (no whitespace, no '+', no
# '_', no hexadecimal): text BT.CPP would read differently (its integers stop at the first
# non-digit: "2.5" is 2, "1_000" is 1) or not at all (" 3", "+1") stays a string, which
# the checker then refuses with the port's type.
_INTEGER = re.compile(r"-?\d+")
_NUMBER = re.compile(r"-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|-?(inf|infinity|nan)", re.I)
_BOOLEANS = {"true": True, "TRUE": True, "True": True, "1": True,
             "false": False, "FALSE": False, "False": False, "0": False}


def _typed(text: str, kind: str) -> Any:
    """An attribute's text as the type its port has; ``text`` itself when BT.CPP and joistbt
    would not read it as the same value of that type."""
    if kind == "number" and _NUMBER.fullmatch(text):
        return float(text)
    if kind == "integer" and _INTEGER.fullmatch(text):
        return int(text)
    if kind == "boolean" and text in _BOOLEANS:
        return _BOOLEANS[text]
    return text


def _guess_type(text: str | None) -> str:
    """The type of an untyped port, from its default as BT.CPP would store it."""
    if text is None:
        return "string"
    if _INTEGER.fullmatch(text):
        return "integer"
    if _NUMBER.fullmatch(text):
        return "number"
    if text in ("true", "false"):
        return "boolean"
    return "string"


class _Translator:
    """Elements -> YAML-shaped located nodes (YMap / YSeq / YScalar)."""

    def __init__(self, name: str, registry: Registry) -> None:
        self.name = name
        self.registry = registry
        self.problems: list[Problem] = []
        self.mission_params: set[str] = set()
        self.sub_types: dict[str, dict[str, str]] = {}  # subtree -> parameter -> type
        self.local: set[str] = set()
        self.in_main = True
        self.refused: set[str] = set()  # trees whose body was refused, with a message

    def problem(self, mark: Mark, message: str, path: str | None = None) -> None:
        self.problems.append(Problem(mark, f"at {path}: {message}" if path else message))

    @staticmethod
    def scalar(mark: Mark, value: Any) -> YScalar:
        return YScalar(mark, value)

    def ymap(self, mark: Mark, items: dict[str, YNode]) -> YMap:
        return YMap(mark, dict(items), {k: v.mark for k, v in items.items()})

    # -- the document -----------------------------------------------------------------

    def document(self, root: Element) -> YMap | None:
        if root.tag != "root":
            self.problem(root.mark, f"expected the BehaviorTree.CPP document element <root>, "
                         f"found <{root.tag}>")
            return None
        fmt = root.attrs.get("BTCPP_format")
        if fmt is not None and fmt != "4":
            self.problem(root.mark, f"expected BTCPP_format=\"4\", found \"{fmt}\" (joistbt "
                         "reads BehaviorTree.CPP v4 XML; BT.CPP's convert_v3_to_v4.py updates "
                         "a v3 file)")
        for key in root.attrs:
            if key not in ("BTCPP_format", "main_tree_to_execute"):
                self.problem(root.mark, f"unknown attribute '{key}' of <root> (expected: "
                             "BTCPP_format, main_tree_to_execute)")
        trees = [e for e in root.children if e.tag == "BehaviorTree"]
        models = [e for e in root.children if e.tag == "TreeNodesModel"]
        for extra in models[1:]:
            self.problem(extra.mark, "expected one <TreeNodesModel>, found another")
        main = root.attrs.get("main_tree_to_execute")
        ids = [t.attrs.get("ID") for t in trees]
        orphans = [m.attrs["ID"] for m in (models[0].children if models else [])
                   if m.tag == "SubTree" and m.attrs.get("ID") and m.attrs["ID"] not in ids]
        if main is None and len(trees) == 1 and not orphans:
            main = trees[0].attrs.get("ID", "")  # BT.CPP's rule: the only tree is the main one
        if main is not None and main not in ids:
            self.problem(root.mark, f"main_tree_to_execute=\"{main}\": expected the ID of a "
                         f"<BehaviorTree>, found none{did_you_mean(main, [i for i in ids if i])}")
            main = None
        out: dict[str, YNode] = {}
        if main:
            out["name"] = self.scalar(root.mark, main)
        elif orphans:  # a library: its name and parameters are a model of no tree
            main = orphans[0]
            out["name"] = self.scalar(root.mark, main)
            model_el = next(m for m in models[0].children if m.attrs.get("ID") == main)
            if model_el.attrs.get("description"):
                out["description"] = self.scalar(model_el.mark, model_el.attrs["description"])
        main_model, sub_models = self.read_models(models[0] if models else None, main)
        params = [p for p in main_model if p[0] == "input_port"]
        variables = [p for p in main_model if p[0] == "inout_port"]
        self.mission_params = {p[1].attrs.get("name", "") for p in params}
        if params:
            out["parameters"] = self.declarations(params)
        if variables:
            out["variables"] = self.declarations(variables)
        includes: list[YNode] = []
        for el in root.children:
            if el.tag == "include":
                path = el.attrs.get("path")
                if "ros_pkg" in el.attrs or path is None:
                    self.problem(el.mark, "expected <include path=\"FILE\"/> (a path relative "
                                 "to this file; ROS packages are not searched)")
                else:
                    includes.append(self.scalar(el.mark, path))
            elif el.tag not in ("BehaviorTree", "TreeNodesModel"):
                self.problem(el.mark, f"unknown element <{el.tag}> under <root> (expected: "
                             "BehaviorTree, TreeNodesModel, include)")
        if includes:
            out["include"] = YSeq(includes[0].mark, includes)
        subtrees: dict[str, YNode] = {}
        keys: dict[str, Mark] = {}
        if main and main not in ids:
            main = None  # a library's name: no tree of that name
        for tree in trees:
            tid = tree.attrs.get("ID")
            if not tid:
                self.problem(tree.mark, "the tag <BehaviorTree> must have the attribute [ID]")
                continue
            body = self.tree_body(tree, tid, sub_models.get(tid, []), tid == main)
            if body is None:
                self.refused.add("tree:" if tid == main else f"subtree:{tid}")
                continue
            if tid == main:
                out["tree"] = body[0]
                if body[1]:
                    out["description"] = self.scalar(tree.mark, body[1])
            elif tid in subtrees:
                self.problem(tree.mark, f"a second <BehaviorTree ID=\"{tid}\"> (first at line "
                             f"{keys[tid].line})")
            else:
                subtrees[tid], keys[tid] = body[2], tree.mark
        if subtrees:
            out["subtrees"] = YMap(root.mark, subtrees, keys)
        return self.ymap(root.mark, out)

    def read_models(self, model: Element | None, main: str | None
                    ) -> tuple[list[tuple[str, Element]], dict[str, list[tuple[str, Element]]]]:
        """The main tree's ports (mission parameters, variables) and each subtree's."""
        subs: dict[str, list[tuple[str, Element]]] = {}
        if model is None:
            return [], subs
        for el in model.children:
            if el.tag in GENERIC:
                continue  # leaves: the registry, not the file, says what their ports are
            if el.tag != "SubTree":
                self.problem(el.mark, f"unknown model <{el.tag}> in <TreeNodesModel> "
                             "(expected: Action, Condition, Control, Decorator, SubTree)")
                continue
            sid = el.attrs.get("ID")
            if not sid:
                self.problem(el.mark, "the model <SubTree> must have the attribute [ID]")
                continue
            ports = []
            for port in el.children:
                if port.tag not in ("input_port", "inout_port", "output_port"):
                    if port.tag != "MetadataFields":
                        self.problem(port.mark, f"unknown element <{port.tag}> in a SubTree "
                                     "model (expected: input_port, inout_port)")
                    continue
                if port.tag == "output_port":
                    self.problem(port.mark, f"output_port '{port.attrs.get('name', '')}' of "
                                 f"subtree '{sid}': joistbt subtrees take inputs only")
                    continue
                if port.tag == "inout_port" and sid != main:
                    self.problem(port.mark, "inout_port: only the main tree's model declares "
                                 "variables (as inout ports); a subtree's ports are inputs")
                    continue
                ports.append((port.tag, port))
            subs[sid] = ports
        return subs.pop(main, []) if main else [], subs

    def declarations(self, ports: list[tuple[str, Element]]) -> YMap:
        items: dict[str, YNode] = {}
        keys: dict[str, Mark] = {}
        for _, port in ports:
            name = port.attrs.get("name")
            if not name:
                self.problem(port.mark, "missing attribute [name] in a port")
                continue
            text = port.attrs.get("default")
            btype = port.attrs.get("type")
            kind = BTCPP_TYPES.get(btype or "") if btype else _guess_type(text)
            if kind is None:
                self.problem(port.mark, f"port '{name}': expected type double, int, bool or "
                             f"std::string, found '{btype}'")
                continue
            body: dict[str, YNode] = {"type": self.scalar(port.mark, kind)}
            if text is not None:
                body["default"] = self.scalar(port.mark, _typed(text, kind))
            for bound in ("minimum", "maximum"):
                if bound in port.attrs:
                    text_bound = port.attrs[bound]
                    typed = _typed(text_bound, "integer") if kind == "integer" else text_bound
                    if typed == text_bound:
                        typed = _typed(text_bound, "number")
                    body[bound] = self.scalar(port.mark, typed)
            if "choices" in port.attrs:
                body["choices"] = YSeq(port.mark, [self.scalar(port.mark, c) for c in
                                                   port.attrs["choices"].split("|")])
            doc = port.attrs.get("description") or " ".join(port.text.split()) or None
            if doc:
                body["doc"] = self.scalar(port.mark, doc)
            items[name], keys[name] = self.ymap(port.mark, body), port.mark
        return YMap(ports[0][1].mark if ports else Mark(self.name, 1, 1), items, keys)

    def tree_body(self, tree: Element, tid: str, ports: list[tuple[str, Element]],
                  main: bool) -> tuple[YNode, str, YNode] | None:
        for key in tree.attrs:
            if key not in ("ID", "description", "_fullpath"):
                self.problem(tree.mark, f"unknown attribute '{key}' of <BehaviorTree> "
                             "(expected: ID, description)")
        if len(tree.children) != 1:
            self.problem(tree.mark, f"the tag <BehaviorTree> with ID '{tid}' must have exactly "
                         f"1 child, found {len(tree.children)}")
            return None
        self.in_main = main
        self.local = set() if main else {p.attrs.get("name", "") for _, p in ports}
        path = "tree" if main else f"subtrees/{tid}"
        node = self.node(tree.children[0], path)
        if node is None:
            return None
        description = tree.attrs.get("description", "")
        if main or (not ports and not description):
            return node, description, node
        sub: dict[str, YNode] = {}
        if description:
            sub["description"] = self.scalar(tree.mark, description)
        if ports:
            sub["parameters"] = self.declarations(ports)
        sub["tree"] = node
        return node, description, self.ymap(tree.mark, sub)

    # -- nodes ----------------------------------------------------------------------------

    def node(self, el: Element, parent: str) -> YNode | None:
        tag = el.tag
        if tag in GENERIC:
            if "ID" not in el.attrs:
                self.problem(el.mark, f"the tag <{tag}> must have the attribute [ID]", parent)
                return None
            tag = el.attrs["ID"]
            attrs = {k: v for k, v in el.attrs.items() if k != "ID"}
        else:
            attrs = dict(el.attrs)
        kind = attrs.get("ID", tag) if tag == "SubTree" else KINDS.get(tag, tag)
        if tag == "RetryUntilSuccessful" and attrs.get("num_attempts") == "-1":
            kind = "failure_is_running"
        path = f"{parent}/{attrs.get('name') or kind}"
        if "ID" in attrs and tag != "SubTree":
            self.problem(el.mark, f"attribute [ID] is not allowed in <{tag}>", parent)
            del attrs["ID"]
        for key in list(attrs):
            if key in BTCPP_RESERVED_ATTRIBUTES and key not in ("name", "ID"):
                self.problem(el.mark, f"attribute '{key}': joistbt has no pre- or "
                             "post-conditions, nor automatic remapping (pass subtree arguments "
                             "explicitly)", path)
                del attrs[key]
        head: dict[str, YNode] = {}
        if "name" in attrs:
            head["name"] = self.scalar(el.mark, attrs.pop("name"))
        if tag in self.registry:
            return self.leaf(el, tag, attrs, head, path)
        if tag in COMPOSITE_TAGS:
            kind, memory = COMPOSITE_TAGS[tag]
            self.no_attrs(el, attrs, path)
            head["memory"] = self.scalar(el.mark, memory)
            head["children"] = self.children(el, path)
            return self.wrap(el, kind, head)
        if tag == "Parallel":
            for key in ("success_count", "failure_count"):
                count = attrs.pop(key, "-1" if key == "success_count" else "1")
                head[key] = self.scalar(el.mark, _typed(count, "integer"))
            self.no_attrs(el, attrs, path)
            head["children"] = self.children(el, path)
            return self.wrap(el, "parallel", head)
        if tag == "IfThenElse":
            self.no_attrs(el, attrs, path)
            if len(el.children) not in (2, 3):
                self.problem(el.mark, f"IfThenElse must have 2 or 3 children, found "
                             f"{len(el.children)}", path)
                return None
            for slot, child in zip(("condition", "then", "else"), el.children, strict=False):
                sub = self.node(child, path)
                if sub is None:
                    return None
                head[slot] = sub
            return self.wrap(el, "if_then_else", head)
        if tag in DECORATOR_TAGS:
            self.no_attrs(el, attrs, path)
            return self.decorator(el, DECORATOR_TAGS[tag], head, path)
        if tag == "RetryUntilSuccessful":
            text = attrs.pop("num_attempts", None)
            self.no_attrs(el, attrs, path)
            if text == "-1":
                return self.decorator(el, "failure_is_running", head, path)
            return self.option(el, "retry", "attempts", text, "integer", head, path)
        if tag == "Repeat":
            text = attrs.pop("num_cycles", None)
            self.no_attrs(el, attrs, path)
            if text == "-1":
                self.problem(el.mark, "Repeat num_cycles=\"-1\" (forever) has no joistbt "
                             "equivalent (KeepRunningUntilFailure is success_is_running)", path)
                return None
            return self.option(el, "repeat", "count", text, "integer", head, path)
        if tag == "Timeout":
            text = attrs.pop("msec", None)
            self.no_attrs(el, attrs, path)
            return self.option(el, "timeout", "msec", text, "integer", head, path)
        if tag == "Delay":
            text = attrs.pop("delay_msec", None)
            self.no_attrs(el, attrs, path)
            return self.option(el, "delay", "msec", text, "integer", head, path)
        if tag == "RunOnce":
            skip = attrs.pop("then_skip", "true")
            self.no_attrs(el, attrs, path)
            if skip not in _BOOLEANS:
                self.problem(el.mark, f"RunOnce then_skip=\"{skip}\": expected \"false\"",
                             path)
                return None
            if _BOOLEANS[skip]:
                self.problem(el.mark, "RunOnce then_skip=\"true\" (the default) returns "
                             "SKIPPED after the first run, which joistbt has no status for; "
                             "write then_skip=\"false\"", path)
                return None
            return self.decorator(el, "oneshot", head, path)
        if tag == "Sleep":
            text = attrs.pop("msec", None)
            self.no_attrs(el, attrs, path)
            self.no_children(el, path)
            if text is None:
                self.problem(el.mark, "Sleep needs the attribute msec", path)
                return None
            return self.wrap(el, "wait", head, self.put(head, "msec", el, text, "integer", path))
        if tag in ("Script", "ScriptCondition"):
            return self.script(el, tag, attrs, head, path)
        if tag == "SubTree":
            return self.call(el, attrs, head, path)
        if tag in BTCPP_BUILTIN_NODES:
            self.problem(el.mark, f"BehaviorTree.CPP's {tag} has no joistbt equivalent "
                         f"(joistbt reads: {', '.join(SUPPORTED)})", path)
        else:
            self.problem(el.mark, f"unknown node <{tag}>"
                         f"{did_you_mean(tag, [*self.registry.names(), *SUPPORTED])} "
                         "(`joistbt behaviours` lists the leaves)", path)
        return None

    def wrap(self, el: Element, kind: str, head: dict[str, YNode], damaged: bool = False) -> YMap:
        """``{kind: head}``; ``damaged`` when an attribute was refused here and left out, so
        the checker does not report it missing as well."""
        body = self.ymap(el.mark, head)
        body.damaged = damaged
        return self.ymap(el.mark, {kind: body})

    def no_attrs(self, el: Element, attrs: dict[str, str], path: str) -> None:
        for key in attrs:
            self.problem(el.mark, f"unknown attribute '{key}' of <{el.tag}>", path)

    def no_children(self, el: Element, path: str) -> None:
        if el.children:
            self.problem(el.mark, f"the node '{el.tag}' must not have any child", path)

    def children(self, el: Element, path: str) -> YSeq:
        """The children that could be read; damaged when one was refused (and reported),
        so that an only child refused is not reported again as no child."""
        read = [self.node(c, path) for c in el.children]
        items = [n for n in read if n is not None]
        return YSeq(el.mark, items, damaged=len(items) < len(read), written=len(read))

    def decorator(self, el: Element, kind: str, head: dict[str, YNode], path: str,
                  damaged: bool = False) -> YNode | None:
        if len(el.children) != 1:
            self.problem(el.mark, f"the node '{el.tag}' must have exactly 1 child, found "
                         f"{len(el.children)}", path)
            return None
        child = self.node(el.children[0], path)
        if child is None:
            return None
        head["child"] = child
        return self.wrap(el, kind, head, damaged)

    def option(self, el: Element, kind: str, key: str, text: str | None, typ: str,
               head: dict[str, YNode], path: str) -> YNode | None:
        if text is None:
            self.problem(el.mark, f"<{el.tag}> needs its attribute for '{key}'", path)
            return None
        damaged = self.put(head, key, el, text, typ, path)
        return self.decorator(el, kind, head, path, damaged)

    def value(self, el: Element, text: str, kind: str, path: str) -> YScalar | None:
        """An attribute's value: a typed literal, or ``$name`` for ``{@name}`` / ``{name}``;
        None for a blackboard key that is not a parameter here (reported). A literal its
        type cannot take stays a string, for the checker to report once with the port's
        type, as it does for YAML."""
        ref = _REF.match(text)
        if ref is None:
            return self.scalar(el.mark, _typed(text, kind))
        root, name = ref.groups()
        if root or self.in_main:
            if name in self.mission_params:
                return self.scalar(el.mark, f"${name}")
            where, names = ("a mission parameter (a port of the main tree's model); joistbt "
                            "reads blackboard keys only as parameters", self.mission_params)
            if not self.in_main and name in self.local:
                where += f" (this subtree's port '{name}' is {{{name}}})"
        else:
            if name in self.local:
                return self.scalar(el.mark, f"${name}")
            where, names = ("a port of this subtree's model", self.local)
            if name in self.mission_params:
                where += f" (the mission parameter '{name}' is {{@{name}}})"
        self.problem(el.mark, f"blackboard key '{text}': expected {where}"
                     f"{did_you_mean(name, sorted(names))}", path)
        return None

    def put(self, head: dict[str, YNode], key: str, el: Element, text: str, kind: str,
            path: str) -> bool:
        """``head[key]`` = the value of ``text``; True when it was refused and left out."""
        value = self.value(el, text, kind, path)
        if value is None:
            return True
        head[key] = value
        return False

    def leaf(self, el: Element, tag: str, attrs: dict[str, str], head: dict[str, YNode],
             path: str) -> YNode:
        self.no_children(el, path)
        spec = self.registry.get(tag)
        damaged = False
        for key, text in attrs.items():
            param = spec.param(key)
            if param is None:
                head[key] = self.scalar(el.mark, text)  # the checker says it is unknown
                continue
            kind = {float: "number", int: "integer", bool: "boolean"}.get(param.type, "string")
            damaged = self.put(head, key, el, text, kind, path) or damaged
        if not head and not damaged:
            return self.scalar(el.mark, tag)
        return self.wrap(el, tag, head, damaged)

    def script(self, el: Element, tag: str, attrs: dict[str, str], head: dict[str, YNode],
               path: str) -> YNode | None:
        code = attrs.pop("code", None)
        self.no_attrs(el, attrs, path)
        self.no_children(el, path)
        match = _SCRIPT.match(code or "")
        op = ":=" if tag == "Script" else "=="
        if match is None or match.group(2) != op:
            self.problem(el.mark, f"{tag} code=\"{code}\": joistbt reads only "
                         f"'@variable {op} value' (a mission variable and a literal or "
                         "parameter)", path)
            return None
        var, _, rhs = match.groups()
        if rhs.startswith("'") and rhs.endswith("'") and len(rhs) >= 2:
            value: Any = rhs[1:-1]
        elif rhs in ("true", "false"):
            value = rhs == "true"
        elif re.fullmatch(r"-?\d+", rhs):
            value = int(rhs)
        elif re.fullmatch(r"-?(\d+\.\d*|\.\d+)", rhs):
            value = float(rhs)
        elif re.fullmatch(r"@?[A-Za-z_][A-Za-z0-9_]*", rhs):
            value = "$" + rhs.lstrip("@")
        else:
            self.problem(el.mark, f"{tag} code=\"{code}\": expected a literal or a parameter "
                         f"after '{op}', found '{rhs}'", path)
            return None
        head["variable"] = self.scalar(el.mark, var)
        head["value" if tag == "Script" else "equals"] = self.scalar(el.mark, value)
        return self.wrap(el, "set" if tag == "Script" else "check", head)

    def call(self, el: Element, attrs: dict[str, str], head: dict[str, YNode],
             path: str) -> YNode | None:
        self.no_children(el, path)
        ref = attrs.pop("ID", None)
        if not ref:
            self.problem(el.mark, "the tag <SubTree> must have the attribute [ID]", path)
            return None
        body: dict[str, YNode] = {"id": self.scalar(el.mark, ref), **head}
        kinds = self.sub_types.get(ref, {})
        damaged = False
        for key, text in attrs.items():
            damaged = self.put(body, key, el, text, kinds.get(key, _guess_type(text)),
                               path) or damaged
        if len(body) == 1 and not damaged:
            return self.ymap(el.mark, {"subtree": self.scalar(el.mark, ref)})
        call = self.ymap(el.mark, body)
        call.damaged = damaged
        return self.ymap(el.mark, {"subtree": call})


def _port_types(model: Element | None) -> dict[str, dict[str, str]]:
    out: dict[str, dict[str, str]] = {}
    if model is None:
        return out
    for el in model.children:
        if el.tag == "SubTree" and el.attrs.get("ID"):
            out[el.attrs["ID"]] = {
                p.attrs.get("name", ""): BTCPP_TYPES.get(p.attrs.get("type", ""),
                                                         _guess_type(p.attrs.get("default")))
                for p in el.children}
    return out


def read_xml(path: Path, name: str, registry: Registry) -> tuple[FileSpec | None, list[Problem]]:
    """A BT.CPP XML file as a checked ``FileSpec`` and every problem found in it."""
    try:
        root = parse_xml(read_source(path, name), name)
    except SourceError as exc:
        return None, list(exc.problems)
    translator = _Translator(name, registry)
    translator.sub_types = _port_types(next((e for e in root.children
                                             if e.tag == "TreeNodesModel"), None))
    ytree = translator.document(root)
    problems = list(translator.problems)
    if ytree is None:
        return None, problems
    checker = FileChecker(path, registry)
    spec = checker.check_file(ytree)
    spec.broken |= translator.refused  # reported: no "unknown subtree" or "no tree" on top
    if "name" not in ytree:
        spec.name = path.stem if not spec.name else spec.name
    return spec, problems + checker.problems

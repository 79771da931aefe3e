"""Turn one file's located YAML into a ``FileSpec``, collecting every problem on the way.

The checker never stops at the first problem: a bad node is reported and skipped, and
its siblings are still checked, so ``joistbt validate`` lists everything at once. Each
message says where it is in the tree, what was expected and what was found, and offers
a "did you mean" for names that are close to a known one.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from joistbt.behaviours.base import Param
from joistbt.errors import Mark, Problem, did_you_mean
from joistbt.mission.registry import Registry
from joistbt.mission.spec import (
    COMPOSITES,
    DECORATORS,
    PARALLEL_POLICIES,
    PARAMETER_TYPES,
    CompositeNode,
    DecoratorNode,
    FileSpec,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
    SubtreeDef,
    SubtreeNode,
)
from joistbt.yamlsource import YMap, YNode, YScalar, YSeq, kind_name

TOP_KEYS = ("name", "description", "include", "parameters", "subtrees", "tree")
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")
MAX_DEPTH = 64
DECL_KEYS = ("type", "default", "minimum", "maximum", "choices", "doc")


class FileChecker:
    """Checks one parsed file against the format and the registry's leaf specs."""

    def __init__(self, path: Path, registry: Registry) -> None:
        self.path = path
        self.registry = registry
        self.problems: list[Problem] = []

    # -- reporting -----------------------------------------------------------------------

    def problem(self, mark: Mark, message: str, path: str | None = None) -> None:
        self.problems.append(Problem(mark, f"at {path}: {message}" if path else message))

    def unknown_keys(self, ymap: YMap, allowed: tuple[str, ...] | list[str], what: str,
                     path: str | None = None) -> None:
        for key in ymap:
            if key not in allowed:
                choices = ", ".join(allowed) if allowed else "none"
                self.problem(ymap.keys[key], f"unknown key '{key}' in {what} (expected: "
                             f"{choices}){did_you_mean(key, allowed)}", path)

    def string(self, node: YNode, what: str, path: str | None = None) -> str | None:
        if isinstance(node, YScalar) and isinstance(node.value, str) and node.value.strip():
            return node.value
        self.problem(node.mark, f"expected {what} (a non-empty string), found "
                     f"{kind_name(node)}", path)
        return None

    # -- the file ------------------------------------------------------------------------

    def check_file(self, root: YNode) -> FileSpec:
        spec = FileSpec(self.path, self.path.stem)
        if not isinstance(root, YMap):
            self.problem(root.mark, "expected a mapping at the top of a mission file (with "
                         f"'tree:', 'parameters:', ...), found {kind_name(root)}")
            spec.is_mapping = False
            return spec
        if not root.values:
            self.problem(root.mark, "expected a mission (a mapping with 'tree:'), found an "
                         "empty mapping")
        self.unknown_keys(root, TOP_KEYS, "the mission file")
        if (node := root.get("name")) is not None:
            name = self.string(node, "the mission's name")
            if name is not None:
                if IDENTIFIER.match(name):
                    spec.name = name
                else:
                    self.problem(node.mark, "expected a name of letters, digits and '_' "
                                 f"(it names the tree in dumps), found '{name}'")
        if (node := root.get("description")) is not None:
            spec.description = self.string(node, "a description") or ""
        if (node := root.get("include")) is not None:
            self.check_includes(node, spec)
        if (node := root.get("parameters")) is not None:
            self.check_parameters(node, spec)
        if (node := root.get("subtrees")) is not None:
            self.check_subtrees(node, spec)
        if (node := root.get("tree")) is not None:
            spec.tree = self.node(node, "tree", 0)
        return spec

    def check_includes(self, node: YNode, spec: FileSpec) -> None:
        items = node.items if isinstance(node, YSeq) else None
        if items is None:
            self.problem(node.mark, "expected a list of file paths under 'include:', found "
                         f"{kind_name(node)}")
            return
        for item in items:
            text = self.string(item, "a file path to include")
            if text is None:
                continue
            if any(ord(c) < 32 for c in text) or len(text) > 1024:
                self.problem(item.mark, "expected a file path to include, found a string "
                             "with control characters or over 1024 characters")
                continue
            try:
                spec.includes.append(((self.path.parent / text).resolve(), item.mark))
            except (OSError, ValueError, RuntimeError) as exc:
                self.problem(item.mark, f"expected a file path to include, found '{text}' "
                             f"({exc})")

    def check_parameters(self, node: YNode, spec: FileSpec) -> None:
        if not isinstance(node, YMap):
            self.problem(node.mark, "expected a mapping of parameter names to defaults under "
                         f"'parameters:', found {kind_name(node)}")
            return
        for name, body in node.items():
            mark = node.keys[name]
            if not IDENTIFIER.match(name):
                self.problem(mark, "expected a parameter name of letters, digits and '_', "
                             f"found '{name}'")
                continue
            decl = self.parameter(name, mark, body)
            if decl is not None:
                spec.parameters[name] = decl

    def parameter(self, name: str, mark: Mark, body: YNode) -> ParameterDecl | None:
        where = f"parameter '{name}'"
        if isinstance(body, YScalar):
            value = body.value
            kind = _type_of(value)
            if kind is None:
                self.problem(body.mark, f"{where}: expected a default (a number, integer, "
                             f"boolean or string), found {kind_name(body)}")
                return None
            return ParameterDecl(name, kind, value, mark)
        if not isinstance(body, YMap):
            self.problem(body.mark, f"{where}: expected a default value or a mapping with "
                         f"'default:' and 'type:', found {kind_name(body)}")
            return None
        self.unknown_keys(body, DECL_KEYS, f"{where}")
        ok = True
        default_node = body.get("default")
        if default_node is None:
            self.problem(body.mark, f"{where}: expected a 'default:' value (missing)")
            return None
        default = default_node.plain()
        kind = _type_of(default) if not isinstance(default_node, (YMap, YSeq)) else None
        if (type_node := body.get("type")) is not None:
            given = type_node.plain()
            if not isinstance(given, str) or given not in PARAMETER_TYPES:
                self.problem(type_node.mark, f"{where}: expected a type, one of "
                             f"{', '.join(PARAMETER_TYPES)}, found {kind_name(type_node)}"
                             f"{did_you_mean(str(given), PARAMETER_TYPES)}")
                return None
            kind = given
        if kind is None:
            self.problem(default_node.mark, f"{where}: expected a default (a number, "
                         f"integer, boolean or string), found {kind_name(default_node)}")
            return None
        decl = ParameterDecl(name, kind, default, mark)
        if (doc := body.get("doc")) is not None:
            decl.doc = self.string(doc, "a doc string") or ""
        for bound in ("minimum", "maximum"):
            if (bnode := body.get(bound)) is None:
                continue
            value = bnode.plain()
            if kind not in ("number", "integer"):
                self.problem(bnode.mark, f"{where}: '{bound}' applies to numbers, and this "
                             f"parameter is a {kind}")
                ok = False
            elif isinstance(value, bool) or not isinstance(value, (int, float)):
                self.problem(bnode.mark, f"{where}: expected a number for '{bound}', found "
                             f"{kind_name(bnode)}")
                ok = False
            else:
                setattr(decl, bound, value)
        if (cnode := body.get("choices")) is not None:
            values = cnode.plain()
            if kind != "string":
                self.problem(cnode.mark, f"{where}: 'choices' applies to strings, and this "
                             f"parameter is a {kind}")
                ok = False
            elif (not isinstance(values, list) or not values
                  or not all(isinstance(v, str) for v in values)):
                self.problem(cnode.mark, f"{where}: expected a non-empty list of strings for "
                             f"'choices', found {kind_name(cnode)}")
                ok = False
            else:
                decl.choices = tuple(values)
        if ok and (why := decl.as_param().check(default)):
            self.problem(default_node.mark, f"{where}: default: {why}")
            ok = False
        return decl if ok else None

    def check_subtrees(self, node: YNode, spec: FileSpec) -> None:
        if not isinstance(node, YMap):
            self.problem(node.mark, "expected a mapping of subtree names to trees under "
                         f"'subtrees:', found {kind_name(node)}")
            return
        for name, body in node.items():
            mark = node.keys[name]
            if not IDENTIFIER.match(name):
                self.problem(mark, "expected a subtree name of letters, digits and '_', "
                             f"found '{name}'")
                continue
            root = self.node(body, f"subtrees/{name}", 0)
            if root is not None:
                spec.subtrees[name] = SubtreeDef(name, root, mark)

    # -- nodes ---------------------------------------------------------------------------

    def node_names(self) -> list[str]:
        return [*COMPOSITES, *DECORATORS, "subtree", *self.registry.names()]

    def node(self, ynode: YNode, parent: str, depth: int) -> Node | None:
        """One node; ``parent`` is the path of the node holding it (for messages)."""
        if depth > MAX_DEPTH:
            self.problem(ynode.mark, f"expected a tree at most {MAX_DEPTH} levels deep, "
                         "found deeper nesting (split it into subtrees)", parent)
            return None
        if isinstance(ynode, YScalar) and isinstance(ynode.value, str):
            kind, body, kmark = ynode.value, None, ynode.mark
            if kind in COMPOSITES or kind in DECORATORS or kind == "subtree":
                self.problem(kmark, f"'{kind}' needs a body: write '{kind}:' followed by "
                             "its keys", parent)
                return None
        elif isinstance(ynode, YMap) and len(ynode.values) == 1:
            kind = next(iter(ynode.values))
            body, kmark = ynode.values[kind], ynode.keys[kind]
        elif isinstance(ynode, YMap):
            keys = ", ".join(ynode.values) or "none"
            self.problem(ynode.mark, "expected a node: a mapping with exactly one key naming a "
                         f"behaviour, composite or decorator, found keys: {keys} (is a "
                         "'- ' or an indent missing?)", parent)
            return None
        else:
            self.problem(ynode.mark, "expected a node (a behaviour name, or a mapping "
                         "naming a behaviour, composite or decorator), found "
                         f"{kind_name(ynode)}", parent)
            return None
        if kind in COMPOSITES:
            return self.composite(kind, body, kmark, parent, depth)
        if kind in DECORATORS:
            return self.decorator(kind, body, kmark, parent, depth)
        if kind == "subtree":
            return self.subtree(body, kmark, parent)
        if kind in self.registry:
            return self.leaf(kind, body, kmark, parent)
        self.problem(kmark, f"unknown behaviour '{kind}'{did_you_mean(kind, self.node_names())}"
                     " (`joistbt behaviours` lists them)", f"{parent}/{kind}")
        return None

    def body_map(self, kind: str, body: YNode | None, kmark: Mark, parent: str) -> YMap | None:
        if isinstance(body, YMap):
            return body
        found = "nothing" if body is None else kind_name(body)
        self.problem(body.mark if body is not None else kmark,
                     f"expected the keys of '{kind}' (a mapping), found {found}", parent)
        return None

    def name_of(self, body: YMap, path: str) -> str | None:
        if (node := body.get("name")) is None:
            return None
        return self.string(node, "a node name", path)

    def composite(self, kind: str, body: YNode | None, kmark: Mark, parent: str,
                  depth: int) -> Node | None:
        ymap = self.body_map(kind, body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        allowed = (["name", "policy", "synchronise", "children"] if kind == "parallel"
                   else ["name", "memory", "children"])
        self.unknown_keys(ymap, allowed, f"a {kind}", path)
        out = CompositeNode(name, kmark, path, kind=kind)
        if kind == "parallel":
            pnode = ymap.get("policy")
            if pnode is None:
                self.problem(kmark, "a parallel needs 'policy:' (success_on_all or "
                             "success_on_one), found none", path)
            elif pnode.plain() not in PARALLEL_POLICIES:
                self.problem(pnode.mark, f"expected policy success_on_all or success_on_one, "
                             f"found {kind_name(pnode)}"
                             f"{did_you_mean(str(pnode.plain()), PARALLEL_POLICIES)}", path)
            else:
                out.policy = pnode.plain()
            if (snode := ymap.get("synchronise")) is not None:
                if not isinstance(snode.plain(), bool):
                    self.problem(snode.mark, "expected true or false for 'synchronise', "
                                 f"found {kind_name(snode)}", path)
                elif snode.plain() and out.policy == "success_on_one":
                    self.problem(snode.mark, "'synchronise' applies to success_on_all "
                                 "only", path)
                else:
                    out.synchronise = snode.plain()
        else:
            mnode = ymap.get("memory")
            if mnode is None:
                self.problem(kmark, f"a {kind} needs 'memory: true' (resume at the running "
                             "child) or 'memory: false' (restart from the first child every "
                             "tick); py_trees has no default", path)
            elif not isinstance(mnode.plain(), bool):
                self.problem(mnode.mark, "expected true or false for 'memory', found "
                             f"{kind_name(mnode)}", path)
            else:
                out.memory = mnode.plain()
        cnode = ymap.get("children")
        if cnode is None:
            self.problem(kmark, f"a {kind} needs 'children:' (a list of at least one node), "
                         "found none", path)
        elif not isinstance(cnode, YSeq):
            self.problem(cnode.mark, f"expected a list of nodes under 'children:', found "
                         f"{kind_name(cnode)}", path)
        elif not cnode.items:
            self.problem(cnode.mark, f"a {kind} needs at least one child, found an empty "
                         "list", path)
        else:
            for item in cnode.items:
                child = self.node(item, path, depth + 1)
                if child is not None:
                    out.children.append(child)
        return out

    def decorator(self, kind: str, body: YNode | None, kmark: Mark, parent: str,
                  depth: int) -> Node | None:
        ymap = self.body_map(kind, body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        options = DECORATORS[kind]
        allowed = ["name", *(p.name for p in options), "child"]
        if kind == "eternal_guard":
            allowed.insert(1, "condition")
        out = DecoratorNode(name, kmark, path, kind=kind)
        for key in ymap:
            if key == "children":
                found = ymap.values[key]
                count = f"a list of {len(found)}" if isinstance(found, YSeq) else \
                    kind_name(found)
                self.problem(ymap.keys[key], f"a decorator takes exactly one child under "
                             f"'child:', found 'children:' with {count}", path)
            elif key not in allowed:
                self.problem(ymap.keys[key], f"unknown key '{key}' in a {kind} (expected: "
                             f"{', '.join(allowed)}){did_you_mean(key, allowed)}", path)
        self.arguments(ymap, options, out.options, out.option_marks, kind, path)
        for param in options:
            if param.required and param.name not in ymap:
                self.problem(kmark, f"a {kind} needs '{param.name}:' ({param.type_name}: "
                             f"{param.doc}), found none", path)
        for slot in ("condition", "child") if kind == "eternal_guard" else ("child",):
            snode = ymap.get(slot)
            if snode is None:
                if "children" not in ymap:
                    self.problem(kmark, f"a {kind} needs exactly one '{slot}:' node, found "
                                 "none", path)
                continue
            if isinstance(snode, YSeq):
                self.problem(snode.mark, f"a {kind} takes exactly one '{slot}:' node, found "
                             f"a list of {len(snode)} (wrap them in a sequence)", path)
                continue
            setattr(out, slot, self.node(snode, path, depth + 1))
        return out

    def subtree(self, body: YNode | None, kmark: Mark, parent: str) -> Node | None:
        if isinstance(body, YScalar) and isinstance(body.value, str) and body.value:
            return SubtreeNode(None, body.mark, f"{parent}/{body.value}", ref=body.value)
        found = "nothing" if body is None else kind_name(body)
        self.problem(body.mark if body is not None else kmark,
                     f"expected a subtree name after 'subtree:', found {found}", parent)
        return None

    def leaf(self, kind: str, body: YNode | None, kmark: Mark, parent: str) -> Node | None:
        spec = self.registry.get(kind)
        if body is None or (isinstance(body, YScalar) and body.value is None):
            ymap = YMap(kmark)
        elif isinstance(body, YMap):
            ymap = body
        else:
            self.problem(body.mark, f"expected the parameters of '{kind}' (a mapping, or "
                         f"nothing), found {kind_name(body)}", parent)
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        out = LeafNode(name, kmark, path, behaviour=kind)
        names = [p.name for p in spec.params]
        for key in ymap:
            if key != "name" and key not in names:
                expected = ", ".join(names) if names else "no parameters"
                self.problem(ymap.keys[key], f"unknown parameter '{key}' of {kind} (expected: "
                             f"{expected}){did_you_mean(key, names)}", path)
        self.arguments(ymap, spec.params, out.args, out.arg_marks, kind, path)
        for param in spec.params:
            if param.required and param.name not in ymap:
                self.problem(kmark, f"{kind} needs parameter '{param.name}' ({param.type_name}"
                             f"{': ' + param.doc if param.doc else ''}), found none", path)
        return out

    def arguments(self, ymap: YMap, params: tuple[Param, ...], out: dict[str, Any],
                  marks: dict[str, Mark], owner: str, path: str) -> None:
        """Literal values checked now; ``$name`` references kept for the resolver."""
        for param in params:
            node = ymap.get(param.name)
            if node is None:
                continue
            marks[param.name] = node.mark
            value = node.plain()
            if isinstance(value, str) and value.startswith("$"):
                match = REF.match(value)
                if match:
                    out[param.name] = ParamRef(match.group(1), node.mark)
                else:
                    self.problem(node.mark, f"{owner}.{param.name}: expected a parameter "
                                 f"reference like '$approach_distance', found '{value}'", path)
                continue
            if isinstance(node, (YMap, YSeq)):
                self.problem(node.mark, f"{owner}.{param.name}: expected {param.type_name}, "
                             f"found {kind_name(node)}", path)
                continue
            why = param.check(value)
            if why:
                self.problem(node.mark, f"{owner}.{param.name}: {why}", path)
            else:
                out[param.name] = float(value) if param.type is float else value


def _type_of(value: Any) -> str | None:
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "number"
    if isinstance(value, str):
        return "string"
    return None

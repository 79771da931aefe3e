"""Turn one file's located YAML into a ``FileSpec``, collecting every problem on the way.

The checker never stops at the first problem: a bad node is reported and skipped, and
its siblings are still checked (inside a misspelt composite too), so ``joistbt validate``
lists everything at once. Each message says where it is in the tree, what was expected
and what was found, and offers a "did you mean" for names close to a known one.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

from joistbt.behaviours.base import REQUIRED, Param
from joistbt.behaviours.registry import Registry
from joistbt.errors import Mark, Problem, did_you_mean, number_text
from joistbt.mission.names import (
    port_name_problem,
    safe_tree_name,
    string_value_problem,
    tree_name_problem,
)
from joistbt.mission.shipped import library_folder, missions_folder
from joistbt.mission.spec import (
    BUILTINS,
    COMPOSITES,
    DECORATORS,
    INT32,
    MAX_MSEC,
    PARALLEL_POLICIES,
    PARAMETER_TYPES,
    SUGAR,
    BuiltinNode,
    CompositeNode,
    DecoratorNode,
    FileSpec,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
    SubtreeDef,
    SubtreeNode,
    value_type,
)
from joistbt.yamlsource import YMap, YNode, YScalar, YSeq, is_damaged, kind_name

TOP_KEYS = ("name", "description", "include", "parameters", "variables", "subtrees", "tree")
SUBTREE_KEYS = ("description", "parameters", "tree")
REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")
MAX_DEPTH = 64
DECL_KEYS = ("type", "default", "minimum", "maximum", "choices", "doc")
NESTED = ("children", "child", "condition", "then", "else")  # where nodes sit in a body
# A subtree parameter's default is a port default in BT.CPP, which reads "" as none.
EMPTY_DEFAULT = "expected a non-empty string (BehaviorTree.CPP reads an empty default as " \
                "no default, so a call that does not pass it is refused); declare no default " \
                "and pass '' in each call"
_XML_BAD = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ufffe\uffff]")


def _article(word: str) -> str:
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def text_problem(text: str) -> str | None:
    """Why ``text`` cannot be written in XML (a control character), or None."""
    bad = _XML_BAD.search(text)
    if bad is None:
        return None
    return f"expected text without control characters, found #x{ord(bad.group()):04x}"


def include_path(folder: Path, text: str) -> Path:
    """An include, relative to the including file's folder; a relative path missing there
    that names a file of the shipped library (``lib/climb.yaml``) is that file, so a
    mission in any folder includes the library as the shipped missions do."""
    here = (folder / text).resolve()
    if not Path(text).is_absolute() and not here.exists():
        shipped = (missions_folder() / text).resolve()
        if shipped.is_file() and shipped.is_relative_to(library_folder().resolve()):
            return shipped
    return here


class FileChecker:
    """Checks one parsed file against the format and the registry's leaf specs."""

    def __init__(self, path: Path, registry: Registry) -> None:
        self.path = path
        self.registry = registry
        self.problems: list[Problem] = []

    # -- reporting -----------------------------------------------------------------------

    def problem(self, mark: Mark, message: str, path: str | None = None) -> None:
        self.problems.append(Problem(mark, f"at {path}: {message}" if path else message))

    def missing(self, where: YNode | None, mark: Mark, message: str,
                path: str | None = None) -> None:
        """A "needs X, found none" problem, unless a syntax error left part of ``where`` unread."""
        if not is_damaged(where):
            self.problem(mark, message, path)

    def unknown_keys(self, ymap: YMap, allowed: tuple[str, ...] | list[str], what: str,
                     path: str | None = None) -> None:
        for key in ymap:
            if key not in allowed:
                choices = ", ".join(allowed) if allowed else "none"
                self.problem(ymap.keys[key], f"unknown key '{key}' in {what} (expected: "
                             f"{choices}){did_you_mean(key, allowed)}", path)

    def string(self, node: YNode, what: str, path: str | None = None) -> str | None:
        if isinstance(node, YScalar) and isinstance(node.value, str) and node.value.strip():
            why = text_problem(node.value)
            if why is None:
                return node.value
            self.problem(node.mark, f"{what}: {why}", path)
            return None
        self.problem(node.mark, f"expected {what} (a non-empty string), found "
                     f"{kind_name(node)}", path)
        return None

    # -- the file ------------------------------------------------------------------------

    def check_file(self, root: YNode | None, damaged: bool = False) -> FileSpec:
        spec = FileSpec(self.path, self.path.stem, damaged=damaged)
        if root is None:
            spec.is_mapping = False
            return spec
        if not isinstance(root, YMap):
            self.problem(root.mark, "expected a mapping at the top of a mission file (with "
                         f"'tree:', 'parameters:', ...), found {kind_name(root)}")
            spec.is_mapping = False
            return spec
        if not root.values:
            self.missing(root, root.mark, "expected a mission (a mapping with 'tree:'), found "
                         "an empty mapping")
        self.unknown_keys(root, TOP_KEYS, "the mission file")
        if (node := root.get("name")) is not None:
            name = self.string(node, "the mission's name")
            if name is not None:
                why = tree_name_problem(name, "a mission name", set(self.registry.names()))
                if why is None:
                    spec.name, spec.name_mark = name, node.mark
                else:
                    self.problem(node.mark, f"{why} (it names the tree in dumps and in "
                                 "BehaviorTree.CPP XML)")
        else:
            spec.name = safe_tree_name(spec.name, set(self.registry.names()))
        if (node := root.get("description")) is not None:
            spec.description = self.string(node, "a description") or ""
        if (node := root.get("include")) is not None:
            self.check_includes(node, spec)
        if (node := root.get("parameters")) is not None:
            self.declarations(node, spec.parameters, spec.broken, "parameter")
        if (node := root.get("variables")) is not None:
            self.declarations(node, spec.variables, spec.broken, "variable")
        if (node := root.get("subtrees")) is not None:
            self.check_subtrees(node, spec)
        if (node := root.get("tree")) is not None:
            spec.tree = self.node(node, "tree", 0)
            if spec.tree is None:
                spec.broken.add("tree:")  # reported: no "missing tree" on top of it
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
            if len(text) > 1024:
                self.problem(item.mark, "expected a file path to include, found a string "
                             "over 1024 characters")
                continue
            if re.match(r"[A-Za-z][A-Za-z0-9+.-]*://", text):
                self.problem(item.mark, f"expected a file path to include, found the URL "
                             f"'{text}' (an include is a file; nothing is fetched)")
                continue
            try:
                spec.includes.append((include_path(self.path.parent, text), item.mark))
            except (OSError, ValueError, RuntimeError) as exc:
                self.problem(item.mark, f"expected a file path to include, found '{text}' "
                             f"({exc})")

    # -- parameters and variables --------------------------------------------------------

    def declarations(self, node: YNode, out: dict[str, ParameterDecl], broken: set[str],
                     what: str, allow_required: bool = False, path: str | None = None) -> None:
        if not isinstance(node, YMap):
            self.problem(node.mark, f"expected a mapping of {what} names to defaults under "
                         f"'{what}s:', found {kind_name(node)}", path)
            return
        if is_damaged(node):  # a declaration was left out (a tag, a value past reading)
            broken.add("*")
        for name, body in node.items():
            mark = node.keys[name]
            why = port_name_problem(name, f"a {what} name")
            if why is not None:
                self.problem(mark, why, path)
                broken.add(name)
                continue
            decl = self.declaration(name, mark, body, what, allow_required, path)
            if decl is None:
                broken.add(name)
            else:
                out[name] = decl

    def declaration(self, name: str, mark: Mark, body: YNode, what: str = "parameter",
                    allow_required: bool = False, path: str | None = None
                    ) -> ParameterDecl | None:
        where = f"{what} '{name}'"
        if isinstance(body, YScalar):
            value = body.value
            kind = value_type(value)
            if kind is None:
                self.problem(body.mark, f"{where}: expected a default (a number, integer, "
                             f"boolean or string), found {kind_name(body)}", path)
                return None
            decl = ParameterDecl(name, kind, value, mark)
            why = self.value_problem(decl.as_param(), value) or \
                (EMPTY_DEFAULT if allow_required and value == "" else None)
            if why:
                self.problem(body.mark, f"{where}: default: {why}", path)
                return None
            return decl
        if not isinstance(body, YMap):
            self.problem(body.mark, f"{where}: expected a default value or a mapping with "
                         f"'default:' and 'type:', found {kind_name(body)}", path)
            return None
        self.unknown_keys(body, DECL_KEYS, where, path)
        ok = True
        default_node = body.get("default")
        required = default_node is None and allow_required
        if default_node is None and not required:
            self.missing(body, body.mark, f"{where}: expected a 'default:' value (missing)",
                         path)
            return None
        default = default_node.plain() if default_node is not None else REQUIRED
        kind = None
        if default_node is not None and not isinstance(default_node, (YMap, YSeq)):
            kind = value_type(default)
        if (type_node := body.get("type")) is not None:
            given = type_node.plain()
            if not isinstance(given, str) or given not in PARAMETER_TYPES:
                self.problem(type_node.mark, f"{where}: expected a type, one of "
                             f"{', '.join(PARAMETER_TYPES)}, found {kind_name(type_node)}"
                             f"{did_you_mean(str(given), PARAMETER_TYPES)}", path)
                return None
            kind = given
        if kind is None:
            if default_node is None:
                self.missing(body, body.mark, f"{where}: expected 'type:' (a subtree "
                             "parameter without a default needs its type)", path)
            else:
                self.problem(default_node.mark, f"{where}: expected a default (a number, "
                             f"integer, boolean or string), found {kind_name(default_node)}",
                             path)
            return None
        decl = ParameterDecl(name, kind, default, mark)
        if (doc := body.get("doc")) is not None:
            decl.doc = self.string(doc, "a doc string", path) or ""
        for bound in ("minimum", "maximum"):
            if (bnode := body.get(bound)) is None:
                continue
            value = bnode.plain()
            if kind not in ("number", "integer"):
                self.problem(bnode.mark, f"{where}: '{bound}' applies to numbers, and this "
                             f"{what} is a {kind}", path)
                ok = False
            elif isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                self.problem(bnode.mark, f"{where}: expected a finite number for '{bound}', "
                             f"found {kind_name(bnode)}", path)
                ok = False
            else:
                if kind == "number":
                    value = float(value)
                elif isinstance(value, float) and value.is_integer():
                    value = int(value)
                setattr(decl, bound, value)
        if decl.minimum is not None and decl.maximum is not None and decl.minimum > decl.maximum:
            self.problem(body.keys["maximum"], f"{where}: expected 'maximum' >= 'minimum' "
                         f"({decl.minimum}), found {decl.maximum}", path)
            ok = False
        if (cnode := body.get("choices")) is not None:
            values = cnode.plain()
            if kind != "string":
                self.problem(cnode.mark, f"{where}: 'choices' applies to strings, and this "
                             f"{what} is a {kind}", path)
                ok = False
            elif (not isinstance(values, list) or not values
                  or not all(isinstance(v, str) for v in values)):
                self.problem(cnode.mark, f"{where}: expected a non-empty list of strings for "
                             f"'choices', found {kind_name(cnode)}", path)
                ok = False
            else:
                decl.choices = tuple(values)
        if ok and default_node is not None:
            why = self.value_problem(decl.as_param(), default) or \
                (EMPTY_DEFAULT if allow_required and default == "" else None)
            if why:
                self.problem(default_node.mark, f"{where}: default: {why}", path)
                ok = False
        if ok and kind == "number" and default is not REQUIRED:
            decl.default = float(default)
        return decl if ok else None

    @staticmethod
    def value_problem(param: Param, value: Any) -> str | None:
        """``param.check`` plus what BehaviorTree.CPP cannot carry (big integers, ``{x}``)."""
        why = param.check(value)
        if why:
            return why
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) > INT32:
            return f"expected an integer within +-{INT32} (BehaviorTree.CPP's int), found " \
                   f"{number_text(value)}"
        if isinstance(value, str):
            return text_problem(value) or string_value_problem(value)
        return None

    # -- subtrees ------------------------------------------------------------------------

    def check_subtrees(self, node: YNode, spec: FileSpec) -> None:
        if not isinstance(node, YMap):
            self.problem(node.mark, "expected a mapping of subtree names to trees under "
                         f"'subtrees:', found {kind_name(node)}")
            return
        for name, body in node.items():
            mark = node.keys[name]
            why = tree_name_problem(name, "a subtree name", set(self.registry.names()))
            if why is not None:
                self.problem(mark, why)
                spec.broken.add(f"subtree:{name}")
                continue
            path = f"subtrees/{name}"
            params: dict[str, ParameterDecl] = {}
            description = ""
            tree_node: YNode | None = body
            if isinstance(body, YMap) and "tree" in body:
                self.unknown_keys(body, SUBTREE_KEYS, f"subtree '{name}'", path)
                if (pnode := body.get("parameters")) is not None:
                    broken: set[str] = set()
                    self.declarations(pnode, params, broken, "parameter", allow_required=True,
                                      path=path)
                    spec.broken |= {f"{name}.{b}" for b in broken}
                if (dnode := body.get("description")) is not None:
                    description = self.string(dnode, "a description", path) or ""
                tree_node = body.get("tree")
            elif isinstance(body, YMap) and set(body) & {"parameters", "description"}:
                self.missing(body, mark, "expected 'tree:' beside 'parameters:' (a subtree "
                             "with parameters puts its root node under 'tree:')", path)
                spec.broken.add(f"subtree:{name}")
                continue
            assert tree_node is not None
            root = self.node(tree_node, path, 0)
            if root is not None:
                spec.subtrees[name] = SubtreeDef(name, root, mark, params, description)
            else:
                spec.broken.add(f"subtree:{name}")

    # -- nodes ---------------------------------------------------------------------------

    def node_names(self) -> list[str]:
        return [*COMPOSITES, *DECORATORS, *SUGAR, *BUILTINS, "subtree", *self.registry.names()]

    def node(self, ynode: YNode, parent: str, depth: int) -> Node | None:
        """One node; ``parent`` is the path of the node holding it (for messages)."""
        if depth > MAX_DEPTH:
            self.problem(ynode.mark, f"expected a tree at most {MAX_DEPTH} levels deep, "
                         "found deeper nesting (split it into subtrees)", parent)
            return None
        if isinstance(ynode, YScalar) and isinstance(ynode.value, str):
            kind, body, kmark = ynode.value, None, ynode.mark
            if kind in COMPOSITES or kind in DECORATORS or kind in SUGAR or kind == "subtree":
                self.problem(kmark, f"'{kind}' needs a body: write '{kind}:' followed by "
                             "its keys", parent)
                return None
        elif isinstance(ynode, YMap) and len(ynode.values) == 1:
            kind = next(iter(ynode.values))
            body, kmark = ynode.values[kind], ynode.keys[kind]
        elif isinstance(ynode, YMap):
            keys = ", ".join(ynode.values) or "none"
            if ynode.values or not is_damaged(ynode):
                self.problem(ynode.mark, "expected a node: a mapping with exactly one key "
                             "naming a behaviour, composite or decorator, found keys: "
                             f"{keys} (is a '- ' or an indent missing?)", parent)
            for key, value in ynode.items():  # each key's node is checked all the same
                self.node(YMap(ynode.keys[key], {key: value}, {key: ynode.keys[key]}),
                          parent, depth)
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
        if kind == "eternal_guard":
            return self.eternal_guard(body, kmark, parent, depth)
        if kind in BUILTINS:
            return self.builtin(kind, body, kmark, parent)
        if kind == "subtree":
            return self.subtree(body, kmark, parent)
        if kind in self.registry:
            return self.leaf(kind, body, kmark, parent)
        path = f"{parent}/{kind}"
        self.problem(kmark, f"unknown behaviour '{kind}'{did_you_mean(kind, self.node_names())}"
                     " (`joistbt behaviours` lists them)", path)
        self.nested_anyway(body, path, depth)
        return None

    def nested_anyway(self, body: YNode | None, path: str, depth: int) -> None:
        """Check the nodes inside an unknown node too, so one typo hides nothing else."""
        if not isinstance(body, YMap):
            return
        for key in NESTED:
            value = body.get(key)
            for item in (value.items if isinstance(value, YSeq) else [value]):
                if item is not None:
                    self.node(item, path, depth + 1)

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

    def child_node(self, ymap: YMap, slot: str, kind: str, kmark: Mark, path: str,
                   depth: int, required: bool = True) -> Node | None:
        snode = ymap.get(slot)
        if snode is None:
            if required and "children" not in ymap:
                self.missing(ymap, kmark, f"{_article(kind)} needs exactly one '{slot}:' "
                             "node, found none", path)
            return None
        if isinstance(snode, YSeq):
            self.problem(snode.mark, f"{_article(kind)} takes exactly one '{slot}:' node, "
                         f"found a list of {len(snode)} (wrap them in a sequence)", path)
            return None
        return self.node(snode, path, depth + 1)

    def composite(self, kind: str, body: YNode | None, kmark: Mark, parent: str,
                  depth: int) -> Node | None:
        ymap = self.body_map(kind, body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        out = CompositeNode(name, kmark, path, kind=kind)
        if kind == "if_then_else":
            self.unknown_keys(ymap, ["name", "condition", "then", "else"], "an if_then_else",
                              path)
            parts = [self.child_node(ymap, slot, kind, kmark, path, depth, slot != "else")
                     for slot in ("condition", "then", "else")]
            out.children = [p for p in parts if p is not None]
            cond = parts[0]
            action = (isinstance(cond, LeafNode) and self.registry.get(cond.behaviour).kind
                      != "condition") or (isinstance(cond, BuiltinNode) and cond.kind == "wait")
            if action and parts[2] is None and "else" not in ymap:
                self.problem(ymap.keys["condition"], "the condition of an if_then_else without "
                             "'else:' must not be an action: BehaviorTree.CPP leaves a failed "
                             "action's FAILURE in place there and never starts it again "
                             "(joistbt would); use a condition, or give 'else:'", path)
            return out if parts[0] is not None and parts[1] is not None else None
        if kind == "parallel":
            self.unknown_keys(ymap, ["name", "policy", "success_count", "failure_count",
                                     "children", "synchronise"], "a parallel", path)
        else:
            self.unknown_keys(ymap, ["name", "memory", "children"], f"a {kind}", path)
        cnode = ymap.get("children")
        if cnode is None:
            self.missing(ymap, kmark, f"a {kind} needs 'children:' (a list of at least one "
                         "node), found none", path)
        elif not isinstance(cnode, YSeq):
            self.problem(cnode.mark, f"expected a list of nodes under 'children:', found "
                         f"{kind_name(cnode)}", path)
        elif not cnode.items:
            self.missing(cnode, cnode.mark, f"a {kind} needs at least one child, found an "
                         "empty list", path)
        else:
            for item in cnode.items:
                child = self.node(item, path, depth + 1)
                if child is not None:
                    out.children.append(child)
        if kind == "parallel":
            self.parallel_policy(ymap, out, kmark, path,
                                 (cnode.written or len(cnode.items))
                                 if isinstance(cnode, YSeq) else 0)
        else:
            mnode = ymap.get("memory")
            if mnode is None:
                self.missing(ymap, kmark, f"a {kind} needs 'memory: true' (resume at the "
                             "running child) or 'memory: false' (restart from the first child "
                             "every tick); py_trees has no default", path)
            elif not isinstance(mnode.plain(), bool):
                self.problem(mnode.mark, "expected true or false for 'memory', found "
                             f"{kind_name(mnode)}", path)
            else:
                out.memory = mnode.plain()
        return out

    def parallel_policy(self, ymap: YMap, out: CompositeNode, kmark: Mark, path: str,
                        count: int) -> None:
        if "synchronise" in ymap:
            self.problem(ymap.keys["synchronise"], "'synchronise' is gone: a parallel never "
                         "re-ticks a child that has finished until the parallel itself "
                         "finishes (BehaviorTree.CPP's Parallel); for a leaf that must run "
                         "every tick, put it first in a sequence with memory: false", path)
        pnode = ymap.get("policy")
        counts = [k for k in ("success_count", "failure_count") if k in ymap]
        if pnode is not None and counts:
            self.problem(ymap.keys[counts[0]], f"expected 'policy:' or '{counts[0]}:', found "
                         "both (a policy is a pair of counts)", path)
            return
        if pnode is not None:
            if pnode.plain() not in PARALLEL_POLICIES:
                self.problem(pnode.mark, "expected policy success_on_all or success_on_one, "
                             f"found {kind_name(pnode)}"
                             f"{did_you_mean(str(pnode.plain()), PARALLEL_POLICIES)}", path)
                return
            out.success_count, out.failure_count = PARALLEL_POLICIES[pnode.plain()]
            return
        if not counts:
            self.missing(ymap, kmark, "a parallel needs 'policy:' (success_on_all or "
                         "success_on_one) or 'success_count:' and 'failure_count:', found "
                         "none", path)
            return
        for key in counts:
            node = ymap.values[key]
            value = node.plain()
            ok = isinstance(value, int) and not isinstance(value, bool) and value != 0 \
                and (count == 0 or abs(value) <= count)
            if not ok:
                self.problem(node.mark, f"expected '{key}' an integer from 1 to the number of "
                             f"children ({count}), or -1 for all of them, found "
                             f"{kind_name(node)}", path)
            else:
                setattr(out, key, value)

    def decorator(self, kind: str, body: YNode | None, kmark: Mark, parent: str,
                  depth: int) -> Node | None:
        ymap = self.body_map(kind, body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        options = DECORATORS[kind]
        allowed = ["name", *(p.name for p in options), "child"]
        extra = {"timeout": ["duration_s"], "delay": ["duration_s"],
                 "retry": ["backoff_msec", "backoff_s"]}.get(kind, [])
        out = DecoratorNode(name, kmark, path, kind=kind)
        for key in ymap:
            if key == "children":
                found = ymap.values[key]
                count = f"a list of {len(found)}" if isinstance(found, YSeq) else \
                    kind_name(found)
                self.problem(ymap.keys[key], f"a decorator takes exactly one child under "
                             f"'child:', found 'children:' with {count}", path)
            elif key not in allowed and key not in extra:
                self.problem(ymap.keys[key], f"unknown key '{key}' in {_article(kind)} "
                             f"(expected: {', '.join(allowed)}){did_you_mean(key, allowed)}",
                             path)
        self.arguments(ymap, options, out.options, out.option_marks, kind, path)
        if out.options.get("policy") == "on_completion":
            del out.options["policy"]  # the default, in its one spelling
        if "duration_s" in ymap and kind in ("timeout", "delay"):
            self.seconds(ymap, "duration_s", "msec", out.options, out.option_marks, kind, path)
        for param in options:
            if param.required and param.name not in out.options and param.name not in ymap \
                    and not (param.name == "msec" and "duration_s" in ymap):
                self.missing(ymap, kmark, f"{_article(kind)} needs '{param.name}:' "
                             f"({param.type_name}: {param.doc}), found none", path)
        out.child = self.child_node(ymap, "child", kind, kmark, path, depth)
        if kind == "retry" and ("backoff_msec" in ymap or "backoff_s" in ymap):
            return self.backoff(ymap, out, path, depth)
        return out

    def seconds(self, ymap: YMap, key: str, target: str, out: dict[str, Any],
                marks: dict[str, Mark], owner: str, path: str) -> None:
        """``duration_s: 1.5`` written for ``msec: 1500`` (a literal in whole milliseconds)."""
        node = ymap.values[key]
        marks[target] = node.mark
        if target in ymap:
            self.problem(node.mark, f"{owner}: expected '{target}' or '{key}', found both",
                         path)
            return
        value = node.plain()
        if isinstance(value, str) and value.startswith("$"):
            self.problem(node.mark, f"{owner}.{key}: expected a number of seconds, found "
                         f"'{value}': a parameter gives the time in milliseconds, as "
                         f"BehaviorTree.CPP does: write {target}: {value}_ms (an integer "
                         "parameter)", path)
            return
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            self.problem(node.mark, f"{owner}.{key}: expected number, found "
                         f"{kind_name(node)}", path)
            return
        ms = value * 1000.0
        if abs(ms - round(ms)) > 1e-6:
            self.problem(node.mark, f"{owner}.{key}: expected whole milliseconds, found "
                         f"{value} s", path)
            return
        param = next(p for p in (DECORATORS.get(owner) or BUILTINS[owner]) if p.name == target)
        why = param.check(round(ms))
        if why:
            self.problem(node.mark, f"{owner}.{key}: {why} ms", path)
            return
        out[target] = round(ms)

    def backoff(self, ymap: YMap, retry: DecoratorNode, path: str, depth: int) -> Node | None:
        """``retry`` with a back-off: the child, then on its failure a wait, then the retry."""
        key = "backoff_msec" if "backoff_msec" in ymap else "backoff_s"
        wait = BuiltinNode(None, ymap.keys[key], f"{path}/wait", kind="wait")
        if key == "backoff_s":
            self.seconds(ymap, key, "msec", wait.args, wait.arg_marks, "wait", path)
        else:
            sub = YMap(ymap.mark, {"msec": ymap.values[key]}, {"msec": ymap.keys[key]})
            self.arguments(sub, BUILTINS["wait"], wait.args, wait.arg_marks, "retry.backoff",
                           path)
        if retry.child is None or "msec" not in wait.args:
            return retry
        then_fail = DecoratorNode(None, wait.mark, f"{path}/success_is_failure",
                                  kind="success_is_failure", child=wait)
        retry.child = CompositeNode(None, retry.child.mark, f"{path}/selector", kind="selector",
                                    memory=True, children=[retry.child, then_fail])
        return retry

    def eternal_guard(self, body: YNode | None, kmark: Mark, parent: str,
                      depth: int) -> Node | None:
        ymap = self.body_map("eternal_guard", body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or 'eternal_guard'}"
        self.unknown_keys(ymap, ["name", "condition", "child"], "an eternal_guard", path)
        parts = [self.child_node(ymap, slot, "eternal_guard", kmark, path, depth)
                 for slot in ("condition", "child")]
        if parts[0] is None or parts[1] is None:
            return None
        return CompositeNode(name, kmark, path, kind="sequence", memory=False,
                             children=[parts[0], parts[1]])

    def builtin(self, kind: str, body: YNode | None, kmark: Mark, parent: str) -> Node | None:
        ymap = self.body_map(kind, body, kmark, parent)
        if ymap is None:
            return None
        name = self.name_of(ymap, parent)
        path = f"{parent}/{name or kind}"
        params = BUILTINS[kind]
        allowed = ["name", *(p.name for p in params)] + (["duration_s"] if kind == "wait" else [])
        self.unknown_keys(ymap, allowed, f"{_article(kind)}", path)
        out = BuiltinNode(name, kmark, path, kind=kind)
        if kind == "wait":
            self.arguments(ymap, params, out.args, out.arg_marks, kind, path)
            if "duration_s" in ymap:
                self.seconds(ymap, "duration_s", "msec", out.args, out.arg_marks, kind, path)
            elif "msec" not in ymap:
                self.missing(ymap, kmark, "a wait needs 'msec:' (integer: how long, ms), "
                             "found none", path)
            return out
        vnode = ymap.get("variable")
        if vnode is None:
            self.missing(ymap, kmark, f"{_article(kind)} needs 'variable:' (a mission "
                         "variable's name), found none", path)
        elif (var := self.string(vnode, "a variable name", path)) is not None:
            out.args["variable"], out.arg_marks["variable"] = var, vnode.mark
        slot = params[1].name
        snode = ymap.get(slot)
        if snode is None:
            self.missing(ymap, kmark, f"{_article(kind)} needs '{slot}:' (a value of the "
                         "variable's type), found none", path)
        elif isinstance(snode, (YMap, YSeq)):
            self.problem(snode.mark, f"{kind}.{slot}: expected a number, integer, boolean or "
                         f"string, found {kind_name(snode)}", path)
        else:
            value = snode.plain()
            out.arg_marks[slot] = snode.mark
            ref = REF.match(value) if isinstance(value, str) else None
            if isinstance(value, str) and value.startswith("$") and ref is None:
                self.problem(snode.mark, f"{kind}.{slot}: expected a parameter reference "
                             f"like '$approach_distance', found '{value}'", path)
            elif ref is not None:
                out.args[slot] = ParamRef(ref.group(1), snode.mark)
            else:
                out.args[slot] = value
        return out

    def subtree(self, body: YNode | None, kmark: Mark, parent: str) -> Node | None:
        if isinstance(body, YScalar) and isinstance(body.value, str) and body.value:
            return SubtreeNode(None, body.mark, f"{parent}/{body.value}", ref=body.value)
        if not isinstance(body, YMap):
            found = "nothing" if body is None else kind_name(body)
            self.problem(body.mark if body is not None else kmark,
                         f"expected a subtree name after 'subtree:' (or a mapping with 'id:' "
                         f"and its arguments), found {found}", parent)
            return None
        inode = body.get("id")
        if inode is None:
            self.missing(body, kmark, "a subtree call needs 'id:' (the subtree's name), found "
                         "none", parent)
            return None
        ref = self.string(inode, "a subtree name", parent)
        if ref is None:
            return None
        name = self.name_of(body, parent)
        path = f"{parent}/{name or ref}"
        out = SubtreeNode(name, inode.mark, path, ref=ref, damaged=is_damaged(body))
        for key, value in body.items():
            if key in ("id", "name"):
                continue
            vmark = value.mark
            out.arg_marks[key] = vmark
            plain = value.plain()
            if isinstance(value, (YMap, YSeq)) or value_type(plain) is None:
                self.problem(vmark, f"{ref}.{key}: expected a number, integer, boolean, "
                             f"string or $parameter, found {kind_name(value)}", path)
                continue
            match = REF.match(plain) if isinstance(plain, str) else None
            if isinstance(plain, str) and plain.startswith("$") and match is None:
                self.problem(vmark, f"{ref}.{key}: expected a parameter reference like "
                             f"'$approach_distance', found '{plain}'", path)
                continue
            out.args[key] = ParamRef(match.group(1), vmark) if match else plain
        return out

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
                self.missing(ymap, kmark, f"{kind} needs parameter '{param.name}' "
                             f"({param.type_name}{': ' + param.doc if param.doc else ''}), "
                             "found none", path)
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
            why = self.value_problem(param, value)
            if why:
                self.problem(node.mark, f"{owner}.{param.name}: {why}", path)
            else:
                out[param.name] = float(value) if param.type is float else value


def normal_value(kind: str, value: Any) -> Any:
    """A value of a parameter type as stored: numbers as floats."""
    return float(value) if kind == "number" and not isinstance(value, bool) else value


__all__ = ["MAX_DEPTH", "MAX_MSEC", "REQUIRED", "TOP_KEYS", "FileChecker", "normal_value",
           "text_problem"]

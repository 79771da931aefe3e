"""Mission files -> a checked ``Mission`` -> fresh py_trees trees.

Loading runs in three passes and builds nothing until all of them are clean:
1. each file (the mission and, recursively, its includes) is parsed with located YAML
   and checked against the format and the registry (``check.FileChecker``);
2. the names of all files are merged (parameters, subtrees; duplicates refused) and
   include cycles are refused;
3. references are resolved: subtree names (recursion refused), ``$parameter``
   references (type and range checked against the value after ``--set`` overrides).
Every problem of every pass is raised together in one ``SourceError``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
import yaml

from joistbt.behaviours.base import Param
from joistbt.errors import JoistbtError, Mark, Problem, SourceError, did_you_mean
from joistbt.mission.check import FileChecker
from joistbt.mission.registry import Registry, default_registry
from joistbt.mission.spec import (
    DECORATORS,
    PARAMETER_TYPES,
    DecoratorNode,
    FileSpec,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
    SubtreeDef,
    SubtreeNode,
    walk,
)
from joistbt.yamlsource import load as load_yaml


def display_path(path: Path) -> str:
    """A path as messages show it: relative to the working directory when inside it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return str(path)


@dataclass
class Mission:
    """A checked mission file with its includes; ``build()`` makes a fresh tree each call."""

    name: str
    path: Path
    parameters: dict[str, Any]  # name -> value after overrides
    tree: Node | None
    subtrees: dict[str, SubtreeDef]
    declarations: dict[str, ParameterDecl]
    registry: Registry
    description: str = ""
    files: list[Path] = field(default_factory=list)  # this file and every include

    def build(self, label_args: bool = False) -> py_trees.behaviour.Behaviour:
        """A new py_trees tree (its root behaviour); leaves come from the registry.

        ``label_args`` names unnamed leaves with their arguments, for dumps.
        """
        from joistbt.mission.build import build_tree

        if self.tree is None:
            raise SourceError([Problem(Mark(display_path(self.path), 1, 1), "expected "
                                       "'tree:' (this file only defines subtrees)")])
        return build_tree(self, label_args)

    def value(self, arg: Any) -> Any:
        """A leaf or decorator argument with ``$name`` references replaced by their value."""
        return self.parameters[arg.name] if isinstance(arg, ParamRef) else arg


def load_mission(path: str | Path, overrides: Mapping[str, Any] | None = None,
                 registry: Registry | None = None) -> Mission:
    """Load and check a mission; raises one ``SourceError`` listing ALL problems."""
    return _Loader(registry or default_registry()).mission(Path(path), overrides or {},
                                                           require_tree=True)


def check_file(path: str | Path, overrides: Mapping[str, Any] | None = None,
               registry: Registry | None = None) -> Mission:
    """Like ``load_mission`` but a library of subtrees (no ``tree:``) is valid too."""
    return _Loader(registry or default_registry()).mission(Path(path), overrides or {},
                                                           require_tree=False)


def parse_override(text: str) -> tuple[str, str]:
    """``name=value`` from a ``--set`` argument."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise JoistbtError(f"--set expects name=value, found '{text}'")
    return name.strip(), value


class _Loader:
    def __init__(self, registry: Registry) -> None:
        self.registry = registry
        self.files: dict[Path, FileSpec] = {}
        self.order: list[Path] = []
        self.problems: list[Problem] = []

    # -- pass 1: files and includes ---------------------------------------------------------

    def load_file(self, path: Path, stack: tuple[Path, ...], where: Mark | None) -> FileSpec | None:
        path = path.resolve()
        if path in stack:
            cycle = " -> ".join(display_path(p) for p in (*stack[stack.index(path):], path))
            self.problems.append(Problem(where or Mark(display_path(path), 1, 1),
                                         f"include cycle refused: {cycle}"))
            return None
        if path in self.files:
            return self.files[path]
        try:
            missing = where is not None and not path.is_file()
        except (OSError, ValueError):
            missing = True
        if missing:
            assert where is not None
            siblings = [p.name for p in path.parent.glob("*.yaml")] if path.parent.is_dir() \
                else []
            self.problems.append(Problem(where, f"expected a mission file to include, found "
                                         f"no file {display_path(path)}"
                                         f"{did_you_mean(path.name, siblings)}"))
            return None
        try:
            root = load_yaml(display_path(path) if where is not None else self.top_name)
        except SourceError as exc:
            self.problems.extend(exc.problems)
            return None
        checker = FileChecker(path, self.registry)
        spec = checker.check_file(root)
        self.problems.extend(checker.problems)
        self.files[path] = spec
        for inc, mark in spec.includes:
            child = self.load_file(inc, (*stack, path), mark)
            if child is not None and child.tree is not None:
                self.problems.append(Problem(mark, f"expected a library of subtrees to "
                                             f"include, found a mission with 'tree:' "
                                             f"({display_path(inc)}); move its tree into "
                                             "'subtrees:'"))
        self.order.append(path)
        return spec

    # -- pass 2 and 3 --------------------------------------------------------------------------

    def mission(self, path: Path, overrides: Mapping[str, Any], require_tree: bool) -> Mission:
        self.top_name = str(path)
        top = self.load_file(path, (), None)
        if top is None:
            raise SourceError(self.problems)
        top_mark = Mark(self.top_name, 1, 1)
        decls, subtrees = self.merge()
        values = self.apply_overrides(decls, overrides, top_mark)
        roots: list[Node] = [d.root for d in subtrees.values()]
        if top.tree is not None:
            roots.append(top.tree)
        elif require_tree and top.is_mapping:
            self.problems.append(Problem(top_mark, "expected 'tree:' (the mission's root "
                                         "node), found none (a file with only subtrees is a "
                                         "library: include it from a mission)"))
        for root in roots:
            self.resolve(root, decls, values, subtrees)
        self.check_recursion(subtrees)
        if self.problems:
            raise SourceError(self.problems)
        return Mission(top.name, path, values, top.tree, subtrees, decls, self.registry,
                       top.description, list(self.order))

    def merge(self) -> tuple[dict[str, ParameterDecl], dict[str, SubtreeDef]]:
        decls: dict[str, ParameterDecl] = {}
        subtrees: dict[str, SubtreeDef] = {}
        owner: dict[str, Path] = {}
        for path in self.order:  # includes come before the files that include them
            spec = self.files[path]
            for name, decl in spec.parameters.items():
                first = decls.get(name)
                if first is None:
                    decls[name], owner[name] = decl, path
                elif owner[name] not in self.reachable(path):
                    self.problems.append(Problem(decl.mark, f"parameter '{name}' is already "
                                                 f"declared at {first.mark}"))
                elif first.type != decl.type:
                    self.problems.append(Problem(decl.mark, f"parameter '{name}' re-declares "
                                                 f"the included {first.type} parameter at "
                                                 f"{first.mark} as a {decl.type}; keep the "
                                                 "type to change only its default"))
                else:  # a file may change the default of a parameter it includes
                    decls[name], owner[name] = decl, path
            for name, sub in spec.subtrees.items():
                if name in subtrees:
                    self.problems.append(Problem(sub.mark, f"subtree '{name}' is already "
                                                 f"defined at {subtrees[name].mark}"))
                else:
                    subtrees[name] = sub
        return decls, subtrees

    def reachable(self, path: Path) -> set[Path]:
        """The files ``path`` includes, directly or through other includes."""
        seen: set[Path] = set()
        todo = [inc for inc, _ in self.files[path].includes]
        while todo:
            p = todo.pop()
            if p not in seen and p in self.files:
                seen.add(p)
                todo.extend(inc for inc, _ in self.files[p].includes)
        return seen

    def apply_overrides(self, decls: dict[str, ParameterDecl], overrides: Mapping[str, Any],
                        top_mark: Mark) -> dict[str, Any]:
        values = {name: _normal(d, d.default) for name, d in decls.items()}
        self.origin = {name: f"default at line {d.mark.line}" for name, d in decls.items()}
        for name, raw in overrides.items():
            decl = decls.get(name)
            if decl is None:
                declared = ", ".join(decls) or "none"
                self.problems.append(Problem(top_mark, f"--set {name}={raw}: unknown mission "
                                             f"parameter '{name}' (declared: {declared})"
                                             f"{did_you_mean(name, decls)}"))
                continue
            value = _parse_value(raw, decl.type)
            why = decl.as_param().check(value)
            if why:
                self.problems.append(Problem(decl.mark, f"parameter '{name}' set by --set "
                                             f"{name}={raw}: {why}"))
                continue
            values[name] = _normal(decl, value)
            self.origin[name] = f"--set {name}={raw}"
        return values

    def resolve(self, root: Node, decls: dict[str, ParameterDecl], values: dict[str, Any],
                subtrees: dict[str, SubtreeDef]) -> None:
        for node in walk(root):
            if isinstance(node, SubtreeNode) and node.ref not in subtrees:
                self.problems.append(Problem(node.mark, f"at {node.path}: unknown subtree "
                                             f"'{node.ref}' (defined: "
                                             f"{', '.join(subtrees) or 'none'})"
                                             f"{did_you_mean(node.ref, subtrees)}"))
            elif isinstance(node, LeafNode):
                params = self.registry.get(node.behaviour).params
                self.check_refs(node, node.behaviour, params, node.args, decls, values)
            elif isinstance(node, DecoratorNode):
                self.check_refs(node, node.kind, DECORATORS[node.kind], node.options, decls,
                                values)

    def check_refs(self, node: Node, owner: str, params: tuple[Param, ...],
                   args: dict[str, Any], decls: dict[str, ParameterDecl],
                   values: dict[str, Any]) -> None:
        for param in params:
            ref = args.get(param.name)
            if not isinstance(ref, ParamRef):
                continue
            decl = decls.get(ref.name)
            where = f"at {node.path}: {owner}.{param.name} = ${ref.name}"
            if decl is None:
                self.problems.append(Problem(ref.mark, f"{where}: unknown mission parameter "
                                             f"'{ref.name}' (declared: "
                                             f"{', '.join(decls) or 'none'})"
                                             f"{did_you_mean(ref.name, decls)}"))
                continue
            if not _compatible(param.type, decl.type):
                self.problems.append(Problem(ref.mark, f"{where}: expected {param.type_name}, "
                                             f"found a {decl.type} parameter (declared at "
                                             f"line {decl.mark.line})"))
                continue
            why = param.check(values[ref.name])
            if why:
                self.problems.append(Problem(ref.mark, f"{where} ({self.origin[ref.name]}): "
                                             f"{why}"))

    def check_recursion(self, subtrees: dict[str, SubtreeDef]) -> None:
        uses = {name: [n for n in walk(d.root) if isinstance(n, SubtreeNode)]
                for name, d in subtrees.items()}
        done: set[str] = set()

        def visit(name: str, stack: list[str]) -> None:
            for ref in uses.get(name, []):
                if ref.ref in stack:
                    chain = " -> ".join([*stack[stack.index(ref.ref):], ref.ref])
                    self.problems.append(Problem(ref.mark, f"at {ref.path}: subtree "
                                                 f"recursion refused: {chain}"))
                elif ref.ref in uses and ref.ref not in done:
                    visit(ref.ref, [*stack, ref.ref])
            done.add(name)

        for name in subtrees:
            if name not in done:
                visit(name, [name])


def _compatible(param_type: type, decl_type: str) -> bool:
    if param_type is float:
        return decl_type in ("number", "integer")
    return PARAMETER_TYPES[decl_type] is param_type


def _normal(decl: ParameterDecl, value: Any) -> Any:
    return float(value) if decl.type == "number" else value


def _parse_value(raw: Any, kind: str) -> Any:
    """A ``--set`` string read the way YAML reads a scalar (``0.6`` a number, ``true`` a bool)."""
    if not isinstance(raw, str) or kind == "string":
        return raw
    try:
        return yaml.safe_load(raw)
    except yaml.YAMLError:
        return raw


__all__ = ["Mission", "check_file", "load_mission", "parse_override"]

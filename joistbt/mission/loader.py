"""Mission files -> a checked ``Mission`` -> fresh py_trees trees.

Loading runs in passes and builds nothing until all of them are clean:
1. each file (the mission and, recursively, its includes) is read, YAML or
   BehaviorTree.CPP XML, and checked against the format and the registry; an include
   outside the mission's folder and the library is refused before it is read;
2. the names of all files are merged (parameters, variables, subtrees; duplicates
   refused) and the names BehaviorTree.CPP would refuse are refused;
3. references are resolved: subtree names and arguments, ``$parameter`` references
   (type and range checked against the values after ``--set``, and through every
   subtree call against the values the call passes); subtree recursion, expanded tree
   size and depth are bounded.
Every problem of every pass is raised together in one ``SourceError``.
"""

from __future__ import annotations

import contextlib
import operator
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees
import yaml

from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import Registry, default_registry
from joistbt.errors import JoistbtError, Mark, Problem, SourceError, did_you_mean
from joistbt.mission.check import REQUIRED, FileChecker, normal_value
from joistbt.mission.limits import check_expansion, check_recursion
from joistbt.mission.names import listing
from joistbt.mission.runparams import RUN_PARAMETERS
from joistbt.mission.shipped import library_folder, mission_file, missions_folder
from joistbt.mission.spec import (
    BUILTINS,
    DECORATORS,
    PARAMETER_TYPES,
    TYPE_OF_PYTHON,
    BuiltinNode,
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
from joistbt.yamlsource import load_all

INCLUDE_SUFFIXES = (".yaml", ".yml", ".xml")


def display_path(path: Path) -> str:
    """A path as messages show it: relative to the working directory when inside it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except (ValueError, OSError):
        return str(path)


_CLI_INCLUDE_DIRS: list[str] = []


def allow_includes_from(folders: Iterable[str | Path]) -> None:
    """Folders every load in this process may include from too (``--allow-include DIR``)."""
    _CLI_INCLUDE_DIRS[:] = [str(f) for f in folders]


def library_dirs() -> list[Path]:
    """The mission library shipped with joistbt (``joistbt/missions/lib``)."""
    lib = library_folder().resolve()
    return [lib] if lib.is_dir() else []


@dataclass
class Binding:
    """A parameter's value in one scope, and where it came from (for messages)."""

    value: Any
    origin: str
    mark: Mark | None = None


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
    variables: dict[str, ParameterDecl] = field(default_factory=dict)

    def build(self, label_args: bool = False) -> py_trees.behaviour.Behaviour:
        """A new py_trees tree (its root behaviour); leaves come from the registry.

        ``label_args`` names unnamed leaves with their arguments, for dumps.
        """
        from joistbt.mission.build import build_tree

        if self.tree is None:
            raise SourceError([Problem(Mark(display_path(self.path), 1, 1), "expected "
                                       "'tree:' (this file only defines subtrees)")])
        return build_tree(self, label_args)

    def value(self, arg: Any, env: Mapping[str, Any] | None = None) -> Any:
        """An argument with ``$name`` replaced by its value (``env``: a subtree's own)."""
        if not isinstance(arg, ParamRef):
            return arg
        if env is not None and arg.name in env:
            return env[arg.name]
        return self.parameters[arg.name]

    def bind(self, call: SubtreeNode, env: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The values of a subtree's parameters in one call (arguments over defaults)."""
        sub = self.subtrees[call.ref]
        out = {n: d.default for n, d in sub.parameters.items()}
        for name, arg in call.args.items():
            out[name] = normal_value(sub.parameters[name].type, self.value(arg, env))
        return out


def load_mission(path: str | Path, overrides: Mapping[str, Any] | None = None,
                 registry: Registry | None = None,
                 allow_include: Iterable[str | Path] = ()) -> Mission:
    """Load and check a mission (YAML or BT.CPP XML), a file or a shipped mission's name
    (``cross_joist``); one ``SourceError`` lists ALL problems."""
    loader = _Loader(registry or default_registry(), allow_include)
    return loader.mission(mission_file(path), overrides or {}, require_tree=True)


def check_file(path: str | Path, overrides: Mapping[str, Any] | None = None,
               registry: Registry | None = None,
               allow_include: Iterable[str | Path] = ()) -> Mission:
    """Like ``load_mission`` but a library of subtrees (no ``tree:``) is valid too."""
    loader = _Loader(registry or default_registry(), allow_include)
    return loader.mission(mission_file(path), overrides or {}, require_tree=False)


def parse_override(text: str) -> tuple[str, str]:
    """``name=value`` from a ``--set`` argument."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise JoistbtError(f"--set expects name=value, found '{text}'")
    return name.strip(), value


def _shown(raw: str) -> str:
    """A ``--set`` value as a message quotes it: a long one by its start and length."""
    return raw if len(raw) <= 40 else f"{raw[:20]}... ({len(raw)} characters)"


def _type_name(param_type: type) -> str:
    return TYPE_OF_PYTHON.get(param_type, "value")


class _Loader:
    def __init__(self, registry: Registry, allow_include: Iterable[str | Path]) -> None:
        self.registry = registry
        self.files: dict[Path, FileSpec] = {}
        self.order: list[Path] = []
        self.problems: list[Problem] = []
        self.bad_args: set[tuple[int, str]] = set()  # (call, argument) already reported
        self.mismatched: set[tuple[str, str]] = set()  # (use, message) of type mismatches
        self.lost_include = False  # an include could not be read: its names are unknown
        self.allowed: list[Path] = []
        for folder in [*allow_include, *_CLI_INCLUDE_DIRS]:
            p = Path(folder)
            try:
                if not p.is_dir():
                    raise JoistbtError(f"--allow-include {folder}: expected a folder, found "
                                       f"{'a file' if p.exists() else 'nothing'}")
                self.allowed.append(p.resolve())
            except OSError as exc:
                raise JoistbtError(f"--allow-include {folder}: {exc.strerror}") from None

    # -- pass 1: files and includes ---------------------------------------------------------

    def include_refused(self, path: Path) -> str | None:
        """Why an include may not be read (outside the allowed folders), before reading it."""
        shown = display_path(path)
        if path.suffix.lower() not in INCLUDE_SUFFIXES:
            return f"include refused: {shown} is not a mission file (.yaml, .yml or .xml)"
        roots = [self.root, *library_dirs(), *self.allowed]
        if any(path.is_relative_to(r) for r in roots):
            return None
        return (f"include refused: {shown} is outside the mission's folder "
                f"({display_path(self.root)}) and the mission library; "
                "`--allow-include DIR` allows another folder")

    def load_file(self, path: Path, stack: tuple[Path, ...], where: Mark | None) -> FileSpec | None:
        with contextlib.suppress(OSError, RuntimeError):
            path = path.resolve()
        if path in stack:
            cycle = " -> ".join(display_path(p) for p in (*stack[stack.index(path):], path))
            self.problems.append(Problem(where or Mark(display_path(path), 1, 1),
                                         f"include cycle refused: {cycle}"))
            return None
        if path in self.files:
            return self.files[path]
        label = display_path(path) if where is not None else self.top_name
        if where is not None:
            refused = self.include_refused(path)
            if refused:
                self.problems.append(Problem(where, refused))
                self.lost_include = True
                return None
            try:
                missing = not path.exists()
            except (OSError, ValueError):
                missing = True
            if missing:
                siblings = [p.name for p in path.parent.glob("*.yaml")] \
                    if path.parent.is_dir() else []
                self.problems.append(Problem(where, f"expected a mission file to include, "
                                             f"found no file {display_path(path)}"
                                             f"{did_you_mean(path.name, siblings)}"))
                self.lost_include = True
                return None
        if path.suffix.lower() == ".xml":
            from joistbt.mission.xmlimport import read_xml

            spec, problems = read_xml(path, label, self.registry)
            self.problems.extend(problems)
            if spec is None:
                self.lost_include = where is not None
                return None
        else:
            parsed = load_all(path, name=label)
            self.problems.extend(parsed.problems)
            if parsed.root is None:
                self.lost_include = where is not None
                return None
            checker = FileChecker(path, self.registry)
            spec = checker.check_file(parsed.root, parsed.recovered)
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

    # -- the passes ----------------------------------------------------------------------------

    def mission(self, path: Path, overrides: Mapping[str, Any], require_tree: bool) -> Mission:
        # a shipped mission is named as display_path shows it; any other file as given
        shipped = path.is_absolute() and path.is_relative_to(missions_folder())
        self.top_name = display_path(path) if shipped else str(path)
        try:
            self.root = path.resolve().parent
        except (OSError, RuntimeError):
            self.root = path.parent
        if path.suffix.lower() not in INCLUDE_SUFFIXES:
            with contextlib.suppress(OSError):
                if path.is_file():  # anything else: read_source names what it is, unread
                    raise SourceError([Problem(Mark(self.top_name, 1, 1), "expected a "
                                               "mission file (.yaml, .yml or .xml); a file "
                                               "without one of these suffixes is not read")])
        top = self.load_file(path, (), None)
        if top is None:
            raise SourceError(self.problems)
        top_mark = Mark(self.top_name, 1, 1)
        self.broken = set().union(*(s.broken for s in self.files.values()))
        decls, variables, subtrees = self.merge()
        self.subtrees = subtrees
        self.check_names(top, decls, variables, subtrees)
        values = self.apply_overrides(decls, overrides, top_mark)
        if top.tree is None and require_tree and top.is_mapping and not top.damaged \
                and "tree:" not in top.broken:
            self.problems.append(Problem(top_mark, "expected 'tree:' (the mission's root "
                                         "node), found none (a file with only subtrees is a "
                                         "library: include it from a mission)"))
        mission_scope = {n: Binding(values[n], self.origin[n], decls[n].mark) for n in decls}
        self.resolve(top.tree, decls, mission_scope, {}, variables, subtrees)
        for sub in subtrees.values():
            self.resolve(sub.root, decls, mission_scope, sub.parameters, variables, subtrees)
        before = len(self.problems)
        self.problems += check_recursion(subtrees)
        if len(self.problems) == before:
            expansion = check_expansion(top.tree, subtrees)
            self.problems += expansion
            if not expansion and len(self.problems) == before:
                self.propagate(top.tree, mission_scope, decls, subtrees, variables)
        if self.problems:
            raise SourceError(_unique(self.problems))
        return Mission(top.name, path, values, top.tree, subtrees, decls, self.registry,
                       top.description, list(self.order), variables)

    def merge(self) -> tuple[dict[str, ParameterDecl], dict[str, ParameterDecl],
                             dict[str, SubtreeDef]]:
        decls: dict[str, ParameterDecl] = {}
        variables: dict[str, ParameterDecl] = {}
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
                else:  # a file may change the default of a parameter it includes
                    merged = self.redeclare(first, decl)
                    if merged is not None:
                        decls[name], owner[name] = merged, path
            for name, decl in spec.variables.items():
                if name in variables:
                    self.problems.append(Problem(decl.mark, f"variable '{name}' is already "
                                                 f"declared at {variables[name].mark}"))
                else:
                    variables[name] = decl
            for name, sub in spec.subtrees.items():
                if name in subtrees:
                    self.problems.append(Problem(sub.mark, f"subtree '{name}' is already "
                                                 f"defined at {subtrees[name].mark}"))
                else:
                    subtrees[name] = sub
        for name, decl in variables.items():
            if name in decls:
                self.problems.append(Problem(decl.mark, f"variable '{name}' has the name of "
                                             f"the parameter declared at {decls[name].mark}; "
                                             "rename one (they share the blackboard)"))
        return decls, variables, subtrees

    def redeclare(self, first: ParameterDecl, decl: ParameterDecl) -> ParameterDecl | None:
        """An included parameter with a new default: its type, range and choices are kept."""
        where = f"parameter '{decl.name}' re-declares the included {first.type} parameter " \
                f"at {first.mark}"
        if decl.type != first.type and not (first.type == "number" and decl.type == "integer"
                                            and decl.minimum is None and decl.maximum is None):
            self.problems.append(Problem(decl.mark, f"{where} as a {decl.type}; keep the type "
                                         "to change only its default"))
            return None
        for bound, wider in (("minimum", operator.lt), ("maximum", operator.gt)):
            new, old = getattr(decl, bound), getattr(first, bound)
            if new is not None and old is not None and wider(new, old):
                self.problems.append(Problem(decl.mark, f"{where}: expected a {bound} within "
                                             f"the included range ({old}), found {new}"))
                return None
        if decl.choices and first.choices and not set(decl.choices) <= set(first.choices):
            self.problems.append(Problem(decl.mark, f"{where}: expected choices among the "
                                         f"included ones ({', '.join(first.choices)})"))
            return None
        merged = ParameterDecl(
            decl.name, first.type, normal_value(first.type, decl.default), decl.mark,
            decl.doc or first.doc,
            decl.minimum if decl.minimum is not None else first.minimum,
            decl.maximum if decl.maximum is not None else first.maximum,
            decl.choices or first.choices)
        why = FileChecker.value_problem(merged.as_param(), merged.default)
        if why:
            self.problems.append(Problem(decl.mark, f"parameter '{decl.name}': default: {why} "
                                         f"(the range declared at {first.mark})"))
            return None
        return merged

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

    def check_names(self, top: FileSpec, decls: dict[str, ParameterDecl],
                    variables: dict[str, ParameterDecl], subtrees: dict[str, SubtreeDef]) -> None:
        """Names that would collide in BehaviorTree.CPP XML (one namespace of tree IDs, ports)."""
        while top.name in subtrees and top.name_mark is None:
            top.name += "_mission"  # named after its file, which a subtree shares
        if top.name in subtrees:
            sub = subtrees[top.name]
            self.problems.append(Problem(sub.mark, f"subtree '{top.name}' has the mission's "
                                         "name; rename one (BehaviorTree.CPP needs one ID per "
                                         "tree)"))
        for sub in subtrees.values():
            for name, decl in sub.parameters.items():
                if name in decls or name in variables:
                    other = decls.get(name) or variables[name]
                    self.problems.append(Problem(decl.mark, f"at subtrees/{sub.name}: "
                                                 f"parameter '{name}' has the name of the "
                                                 f"mission's, declared at {other.mark}; rename "
                                                 "it ($name would be ambiguous)"))

    def apply_overrides(self, decls: dict[str, ParameterDecl], overrides: Mapping[str, Any],
                        top_mark: Mark) -> dict[str, Any]:
        values = {name: normal_value(d.type, d.default) for name, d in decls.items()}
        self.origin = {name: f"default at {d.mark}" for name, d in decls.items()}
        for name, d in decls.items():  # what the run itself reads, from the file
            rule = RUN_PARAMETERS.get(name)
            if rule is None:
                continue
            why = rule.check(values[name])
            if why:
                self.problems.append(Problem(d.mark, f"parameter '{name}' is read by "
                                             f"`joistbt run` ({rule.doc}): {why}"))
        for name, raw in overrides.items():
            decl = decls.get(name)
            if decl is None:
                declared = listing(decls)
                self.problems.append(Problem(top_mark, f"--set {_shown(name)}={_shown(raw)}: "
                                             f"unknown mission parameter '{_shown(name)}' "
                                             f"(declared: {declared})"
                                             f"{did_you_mean(name, decls)}"))
                continue
            value = _parse_value(raw, decl.type)
            why = FileChecker.value_problem(decl.as_param(), value)
            rule = RUN_PARAMETERS.get(name)
            if not why and rule is not None and (why := rule.check(value)):
                why = f"read by `joistbt run` ({rule.doc}): {why}"
            if why:
                self.problems.append(Problem(decl.mark, f"parameter '{name}' set by --set "
                                             f"{name}={_shown(raw)}: {why}"))
                continue
            values[name] = normal_value(decl.type, value)
            self.origin[name] = f"--set {name}={raw}"
        return values

    # -- pass 3: references --------------------------------------------------------------

    def resolve(self, root: Node | None, decls: dict[str, ParameterDecl],
                mission_scope: dict[str, Binding], own: dict[str, ParameterDecl],
                variables: dict[str, ParameterDecl], subtrees: dict[str, SubtreeDef]) -> None:
        scope = dict(mission_scope)
        for name, decl in own.items():
            scope[name] = Binding(decl.default, f"default at {decl.mark}", decl.mark)
        types = {n: d.type for n, d in decls.items()} | {n: d.type for n, d in own.items()}
        call_names: dict[str, SubtreeNode] = {}
        for node in walk(root):
            if isinstance(node, LeafNode):
                params = self.registry.get(node.behaviour).params
                self.check_refs(node, node.behaviour, params, node.args, types, scope)
            elif isinstance(node, DecoratorNode):
                self.check_refs(node, node.kind, DECORATORS[node.kind], node.options, types,
                                scope)
            elif isinstance(node, BuiltinNode):
                self.builtin(node, types, scope, variables)
            elif isinstance(node, SubtreeNode):
                self.call(node, types, scope, subtrees)
                if node.name is not None:
                    if node.name in call_names:
                        self.problems.append(Problem(node.mark, f"at {node.path}: a second "
                                                     f"subtree call named '{node.name}' in "
                                                     "this tree (first at "
                                                     f"{call_names[node.name].mark}); "
                                                     "BehaviorTree.CPP names subtree instances "
                                                     "by path, so they must differ"))
                    else:
                        call_names[node.name] = node

    def unread(self) -> str:
        return "; an include was not read" if self.lost_include else ""

    def unknown_ref(self, ref: ParamRef, where: str, types: Mapping[str, str]) -> None:
        if ref.name in self.broken or any(b.endswith((f".{ref.name}", "*"))
                                          for b in self.broken):
            return  # its declaration is already reported, or was left out where reported
        self.problems.append(Problem(ref.mark, f"{where}: unknown mission parameter "
                                     f"'{ref.name}' (declared: {listing(types)}{self.unread()})"
                                     f"{did_you_mean(ref.name, types)}"))

    def type_mismatch(self, ref: ParamRef, where: str, expected: str, found: str,
                      mark: Mark | None) -> None:
        key = (str(ref.mark), where)
        if key in self.mismatched:
            return  # one use, reached again through another call: reported once
        self.mismatched.add(key)
        note = " (BehaviorTree.CPP keeps one type per blackboard entry: declare it " \
               "type: number)" if expected == "number" and found == "integer" else ""
        line = f" (declared at line {mark.line})" if mark is not None else ""
        article = "an" if found[:1] in "aeiou" else "a"
        self.problems.append(Problem(ref.mark, f"{where}: expected {expected}, found "
                                     f"{article} {found} parameter{line}{note}"))

    def check_refs(self, node: Node, owner: str, params: tuple[Param, ...],
                   args: dict[str, Any], types: Mapping[str, str],
                   scope: Mapping[str, Binding]) -> None:
        for param in params:
            ref = args.get(param.name)
            if not isinstance(ref, ParamRef):
                continue
            where = f"at {node.path}: {owner}.{param.name} = ${ref.name}"
            if ref.name not in types:
                self.unknown_ref(ref, where, types)
                continue
            expected = _type_name(param.type)
            if types[ref.name] != expected:
                self.type_mismatch(ref, where, expected, types[ref.name], scope[ref.name].mark)
                continue
            bound = scope[ref.name]
            if bound.value is REQUIRED:
                continue  # checked against each call's argument
            why = param.check(bound.value)
            if why:
                self.problems.append(Problem(ref.mark, f"{where} ({bound.origin}): {why}"))

    def builtin(self, node: BuiltinNode, types: Mapping[str, str], scope: Mapping[str, Binding],
                variables: dict[str, ParameterDecl]) -> None:
        if node.kind == "wait":
            self.check_refs(node, "wait", BUILTINS["wait"], node.args, types, scope)
            return
        var = node.args.get("variable")
        if var is None:
            return
        decl = variables.get(var)
        if decl is None:
            self.problems.append(Problem(node.arg_marks["variable"], f"at {node.path}: "
                                         f"unknown mission variable '{var}' (declared: "
                                         f"{listing(variables)})"
                                         f"{did_you_mean(var, variables)}"))
            return
        slot = "value" if node.kind == "set" else "equals"
        if slot not in node.args:
            return
        param = Param(slot, PARAMETER_TYPES[decl.type], doc=decl.doc, minimum=decl.minimum,
                      maximum=decl.maximum, choices=decl.choices)
        value = node.args[slot]
        if isinstance(value, ParamRef):
            self.check_refs(node, node.kind, (param,), node.args, types, scope)
            return
        why = FileChecker.value_problem(param, value) or _script_problem(value)
        if why:
            self.problems.append(Problem(node.arg_marks[slot], f"at {node.path}: {node.kind}."
                                         f"{slot} for the {decl.type} variable '{var}': {why}"))
        else:
            node.args[slot] = normal_value(decl.type, value)

    def call(self, node: SubtreeNode, types: Mapping[str, str], scope: Mapping[str, Binding],
             subtrees: dict[str, SubtreeDef]) -> None:
        sub = subtrees.get(node.ref)
        if sub is None and f"subtree:{node.ref}" in self.broken:
            return  # defined with problems, which are reported
        if sub is None:
            self.problems.append(Problem(node.mark, f"at {node.path}: unknown subtree "
                                         f"'{node.ref}' (defined: {listing(subtrees)}"
                                         f"{self.unread()})"
                                         f"{did_you_mean(node.ref, subtrees)}"))
            return
        for name in list(node.args):
            decl = sub.parameters.get(name)
            where = f"at {node.path}: {node.ref}.{name}"
            if decl is None and f"{node.ref}.{name}" in self.broken:
                del node.args[name]  # its declaration is broken, and reported
                continue
            if decl is None:
                declared = listing(sub.parameters)
                self.problems.append(Problem(node.arg_marks[name], f"{where}: unknown "
                                             f"parameter of subtree '{node.ref}' (declared: "
                                             f"{declared}){did_you_mean(name, sub.parameters)}"))
                del node.args[name]
                continue
            arg = node.args[name]
            if isinstance(arg, ParamRef):
                self.check_refs(node, node.ref, (decl.as_param(),), node.args, types, scope)
                continue
            why = FileChecker.value_problem(decl.as_param(), arg)
            if why:
                self.problems.append(Problem(node.arg_marks[name], f"{where}: {why}"))
                self.bad_args.add((id(node), name))
            else:
                node.args[name] = normal_value(decl.type, arg)
        for name, decl in sub.parameters.items():
            given = name in node.args or name in node.arg_marks  # given, but wrong: reported
            if decl.default is REQUIRED and not given and not node.damaged:
                self.problems.append(Problem(node.mark, f"at {node.path}: subtree "
                                             f"'{node.ref}' needs the argument '{name}' "
                                             f"({decl.type}{': ' + decl.doc if decl.doc else ''})"
                                             ", found none"))

    def propagate(self, tree: Node | None, mission_scope: dict[str, Binding],
                  decls: dict[str, ParameterDecl], subtrees: dict[str, SubtreeDef],
                  variables: dict[str, ParameterDecl]) -> None:
        """Check each subtree's body against the values every call passes (memoised)."""
        seen: set[tuple[str, tuple[tuple[str, Any], ...]]] = set()
        roots: list[tuple[Node | None, dict[str, Binding]]] = [(tree, mission_scope)]
        for sub in subtrees.values():
            own = {n: Binding(d.default, f"default at {d.mark}", d.mark)
                   for n, d in sub.parameters.items()}
            roots.append((sub.root, {**mission_scope, **own}))
        todo = list(roots)
        while todo:
            root, scope = todo.pop()
            for node in walk(root):
                if not isinstance(node, SubtreeNode) or node.ref not in subtrees:
                    continue
                sub = subtrees[node.ref]
                bound: dict[str, Binding] = {}
                for name, decl in sub.parameters.items():
                    arg = node.args.get(name, REQUIRED)
                    if (id(node), name) in self.bad_args:
                        break  # reported at the call
                    if isinstance(arg, ParamRef):
                        outer = scope.get(arg.name)
                        if outer is None or outer.value is REQUIRED or \
                                FileChecker.value_problem(decl.as_param(), outer.value):
                            break  # reported at the call
                        bound[name] = Binding(normal_value(decl.type, outer.value),
                                              f"{outer.origin}, passed by the call at "
                                              f"{node.arg_marks[name]}", outer.mark)
                    elif arg is not REQUIRED:
                        bound[name] = Binding(arg, f"the argument at {node.arg_marks[name]}",
                                              node.arg_marks[name])
                    elif decl.default is not REQUIRED:
                        bound[name] = Binding(decl.default, f"default at {decl.mark}",
                                              decl.mark)
                    else:
                        break
                else:
                    key = (sub.name, tuple(sorted((n, b.value) for n, b in bound.items())))
                    if key in seen:
                        continue
                    seen.add(key)
                    inner = {**mission_scope, **bound}
                    types = {n: d.type for n, d in decls.items()} | \
                        {n: d.type for n, d in sub.parameters.items()}
                    self.resolve_values(sub, inner, types, variables)
                    todo.append((sub.root, inner))

    def resolve_values(self, sub: SubtreeDef, scope: dict[str, Binding],
                       types: Mapping[str, str], variables: dict[str, ParameterDecl]) -> None:
        """Range checks of one subtree's references with the values of one call."""
        for node in walk(sub.root):
            if isinstance(node, LeafNode):
                self.check_refs(node, node.behaviour, self.registry.get(node.behaviour).params,
                                node.args, types, scope)
            elif isinstance(node, DecoratorNode):
                self.check_refs(node, node.kind, DECORATORS[node.kind], node.options, types,
                                scope)
            elif isinstance(node, BuiltinNode) and node.kind == "wait":
                self.check_refs(node, "wait", BUILTINS["wait"], node.args, types, scope)
            elif isinstance(node, BuiltinNode) and node.kind == "set" and \
                    isinstance(node.args.get("value"), ParamRef):
                self.builtin(node, types, scope, variables)
            elif isinstance(node, SubtreeNode) and node.ref in self.subtrees:
                callee = self.subtrees[node.ref].parameters
                for name, arg in node.args.items():
                    if isinstance(arg, ParamRef) and name in callee:
                        self.check_refs(node, node.ref, (callee[name].as_param(),),
                                        {name: arg}, types, scope)


def _unique(problems: list[Problem]) -> list[Problem]:
    seen: set[tuple[Mark, str]] = set()
    out = []
    for p in problems:
        if (p.mark, p.message) not in seen:
            seen.add((p.mark, p.message))
            out.append(p)
    return out


def _script_problem(value: Any) -> str | None:
    """Why a variable's value cannot be written in a BehaviorTree.CPP script, or None."""
    if isinstance(value, str) and any(c in value for c in "'\\;\n\r"):
        return f"expected a string without quotes, backslashes, ';' or line breaks (it is " \
               f"written in a BehaviorTree.CPP script), found '{value}'"
    return None


def _parse_value(raw: Any, kind: str) -> Any:
    """A ``--set`` string read the way YAML reads a scalar (``0.6`` a number, ``true`` a bool)."""
    if not isinstance(raw, str) or kind == "string":
        return raw
    try:
        return yaml.safe_load(raw)
    except (yaml.YAMLError, ValueError, OverflowError):  # an integer past 4300 digits too
        return raw


__all__ = ["Mission", "allow_includes_from", "check_file", "library_dirs", "load_mission",
           "parse_override"]

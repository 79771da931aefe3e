"""A mission as normalised plain data: one canonical spelling of every node, includes inlined.

Used by ``joistbt dump --format yaml`` and ``joistbt convert`` (load, dump, load gives
the same tree) and by the tests that compare missions, in either format. Parameters
keep their declarations, with the values in force (``--set`` applied) as defaults.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import yaml

from joistbt.mission.check import REQUIRED
from joistbt.mission.spec import (
    BuiltinNode,
    CompositeNode,
    DecoratorNode,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
    SubtreeDef,
    SubtreeNode,
)

if TYPE_CHECKING:
    from joistbt.mission.loader import Mission


def _arg(value: Any) -> Any:
    return f"${value.name}" if isinstance(value, ParamRef) else value


def node_data(node: Node) -> Any:
    """One node in canonical form (the long form of each kind; bare name for a plain leaf)."""
    head: dict[str, Any] = {"name": node.name} if node.name else {}
    if isinstance(node, LeafNode):
        body = {**head, **{k: _arg(v) for k, v in node.args.items()}}
        return {node.behaviour: body} if body else node.behaviour
    if isinstance(node, BuiltinNode):
        return {node.kind: {**head, **{k: _arg(v) for k, v in node.args.items()}}}
    if isinstance(node, CompositeNode):
        if node.kind == "if_then_else":
            for slot, child in zip(("condition", "then", "else"), node.children, strict=False):
                head[slot] = node_data(child)
            return {node.kind: head}
        if node.kind == "parallel":
            head["success_count"] = node.success_count
            head["failure_count"] = node.failure_count
        else:
            head["memory"] = node.memory
        head["children"] = [node_data(c) for c in node.children]
        return {node.kind: head}
    if isinstance(node, DecoratorNode):
        head.update({k: _arg(v) for k, v in node.options.items()})
        head["child"] = node_data(node.child) if node.child is not None else None
        return {node.kind: head}
    if isinstance(node, SubtreeNode):
        if not node.name and not node.args:
            return {"subtree": node.ref}
        return {"subtree": {"id": node.ref, **head,
                            **{k: _arg(v) for k, v in node.args.items()}}}
    raise TypeError(f"not a node: {node!r}")


def decl_data(decl: ParameterDecl, value: Any = REQUIRED) -> dict[str, Any]:
    """One declaration in long form; ``value`` replaces the default (the value in force)."""
    default = decl.default if value is REQUIRED else value
    out: dict[str, Any] = {"type": decl.type}
    if default is not REQUIRED:
        out["default"] = default
    for key in ("minimum", "maximum"):
        if getattr(decl, key) is not None:
            out[key] = getattr(decl, key)
    if decl.choices:
        out["choices"] = list(decl.choices)
    if decl.doc:
        out["doc"] = decl.doc
    return out


def subtree_data(sub: SubtreeDef) -> Any:
    if not sub.parameters and not sub.description:
        return node_data(sub.root)
    out: dict[str, Any] = {}
    if sub.description:
        out["description"] = sub.description
    if sub.parameters:
        out["parameters"] = {n: decl_data(d) for n, d in sub.parameters.items()}
    out["tree"] = node_data(sub.root)
    return out


def mission_data(mission: Mission) -> dict[str, Any]:
    """The whole mission, self-contained (subtrees of included files copied in)."""
    out: dict[str, Any] = {"name": mission.name}
    if mission.description:
        out["description"] = mission.description
    if mission.declarations:
        out["parameters"] = {n: decl_data(d, mission.parameters[n])
                             for n, d in mission.declarations.items()}
    if mission.variables:
        out["variables"] = {n: decl_data(d) for n, d in mission.variables.items()}
    if mission.subtrees:
        out["subtrees"] = {n: subtree_data(s) for n, s in mission.subtrees.items()}
    if mission.tree is not None:
        out["tree"] = node_data(mission.tree)
    return out


def mission_yaml(mission: Mission, header: str | None = None) -> str:
    """The normal form as YAML text, with a comment line saying what made it."""
    line = header if header is not None else (
        f"# {mission.name}: normalised by `joistbt dump --format yaml` "
        "(includes inlined, parameters as in force)")
    return line + "\n" + yaml.safe_dump(mission_data(mission), sort_keys=False,
                                        default_flow_style=False, allow_unicode=True,
                                        width=100)

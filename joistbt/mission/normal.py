"""A mission as normalised plain data: one canonical spelling of every node, includes inlined.

Used by ``joistbt dump --format yaml`` (load, dump, load gives the same tree) and by
tests that compare missions. Parameters keep their declarations, with the values in
force (``--set`` overrides applied) as their defaults.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import yaml

from joistbt.mission.spec import (
    CompositeNode,
    DecoratorNode,
    LeafNode,
    Node,
    ParameterDecl,
    ParamRef,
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
    if isinstance(node, CompositeNode):
        if node.kind == "parallel":
            head["policy"] = node.policy
            if node.synchronise:
                head["synchronise"] = True
        else:
            head["memory"] = node.memory
        head["children"] = [node_data(c) for c in node.children]
        return {node.kind: head}
    if isinstance(node, DecoratorNode):
        head.update({k: _arg(v) for k, v in node.options.items()})
        if node.condition is not None:
            head["condition"] = node_data(node.condition)
        head["child"] = node_data(node.child) if node.child is not None else None
        return {node.kind: head}
    if isinstance(node, SubtreeNode):
        return {"subtree": node.ref}
    raise TypeError(f"not a node: {node!r}")


def _decl(decl: ParameterDecl, value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {"type": decl.type, "default": value}
    for key in ("minimum", "maximum"):
        if getattr(decl, key) is not None:
            out[key] = getattr(decl, key)
    if decl.choices:
        out["choices"] = list(decl.choices)
    if decl.doc:
        out["doc"] = decl.doc
    return out


def mission_data(mission: Mission) -> dict[str, Any]:
    """The whole mission, self-contained (subtrees of included files copied in)."""
    out: dict[str, Any] = {"name": mission.name}
    if mission.description:
        out["description"] = mission.description
    if mission.declarations:
        out["parameters"] = {n: _decl(d, mission.parameters[n])
                             for n, d in mission.declarations.items()}
    if mission.subtrees:
        out["subtrees"] = {n: node_data(s.root) for n, s in mission.subtrees.items()}
    if mission.tree is not None:
        out["tree"] = node_data(mission.tree)
    return out


def mission_yaml(mission: Mission) -> str:
    header = (f"# {mission.name}: normalised by `joistbt dump --format yaml` "
              "(includes inlined, parameters as in force)\n")
    return header + yaml.safe_dump(mission_data(mission), sort_keys=False,
                                   default_flow_style=False, allow_unicode=True, width=100)

"""A JSON Schema (draft-07) of mission files, generated from the registry so it never goes stale.

Editors that know JSON Schema (VS Code's YAML extension, for one) use it to complete
behaviour and parameter names and to flag wrong types as people type. The loader
remains the authority: it also checks what a schema cannot say (references,
include cycles, subtree recursion, duplicate keys), with file positions.
"""

from __future__ import annotations

from typing import Any

from joistbt.behaviours.base import Param
from joistbt.mission.check import TOP_KEYS
from joistbt.mission.registry import BehaviourSpec, Registry
from joistbt.mission.spec import (
    DECORATOR_DOCS,
    DECORATORS,
    ONESHOT_POLICIES,
    PARALLEL_POLICIES,
    PARAMETER_TYPES,
)

DRAFT = "http://json-schema.org/draft-07/schema#"
_JSON_TYPES = {float: "number", int: "integer", bool: "boolean", str: "string"}
_NODE = {"$ref": "#/definitions/node"}
_NAME = {"type": "string", "minLength": 1, "description": "the node's name in dumps and logs"}
_IDENT = "^[A-Za-z_][A-Za-z0-9_]*$"


def param_schema(param: Param) -> dict[str, Any]:
    """One parameter: its typed value, or a ``$name`` reference to a mission parameter."""
    typed: dict[str, Any] = {"type": _JSON_TYPES.get(param.type, "string")}
    if param.choices is not None:
        typed["enum"] = list(param.choices)
    if param.minimum is not None:
        typed["minimum"] = param.minimum
    if param.maximum is not None:
        typed["maximum"] = param.maximum
    out: dict[str, Any] = {"anyOf": [typed, {"$ref": "#/definitions/parameter_ref"}]}
    if param.doc:
        out["description"] = param.doc
    if not param.required:
        out["default"] = param.default
    return out


def _single(key: str, body: dict[str, Any], doc: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": {key: body}, "required": [key],
                           "additionalProperties": False}
    if doc:
        out["description"] = doc
    return out


def _leaf_doc(spec: BehaviourSpec) -> str:
    parts = [f"{spec.kind}: {spec.doc}" if spec.doc else spec.kind]
    if spec.reads:
        parts.append("reads " + ", ".join(k.key for k in spec.reads))
    if spec.writes:
        parts.append("writes " + ", ".join(k.key for k in spec.writes))
    return "; ".join(parts)


def _leaf(spec: BehaviourSpec) -> dict[str, Any]:
    props: dict[str, Any] = {"name": _NAME}
    props.update({p.name: param_schema(p) for p in spec.params})
    required = [p.name for p in spec.params if p.required]
    body: dict[str, Any] = {"type": "object", "properties": props,
                            "additionalProperties": False}
    if required:
        body["required"] = required
    else:
        body = {"anyOf": [{"type": "null"}, body]}
    body["description"] = _leaf_doc(spec)
    return _single(spec.name, body, _leaf_doc(spec))


def _composites() -> list[dict[str, Any]]:
    children = {"type": "array", "minItems": 1, "items": _NODE}
    out = []
    for kind, doc in (("sequence", "children in order until one fails"),
                      ("selector", "children in order until one succeeds")):
        out.append(_single(kind, {
            "type": "object", "required": ["memory", "children"], "additionalProperties": False,
            "properties": {"name": _NAME, "children": children, "memory": {
                "type": "boolean", "description": "true: resume at the running child; "
                "false: restart from the first child every tick"}}}, doc))
    out.append(_single("parallel", {
        "type": "object", "required": ["policy", "children"], "additionalProperties": False,
        "properties": {"name": _NAME, "children": children,
                       "policy": {"enum": list(PARALLEL_POLICIES)},
                       "synchronise": {"type": "boolean", "default": False}}},
        "every child every tick; fails when one fails"))
    return out


def _decorators() -> list[dict[str, Any]]:
    out = []
    for kind, options in DECORATORS.items():
        props: dict[str, Any] = {"name": _NAME, "child": _NODE}
        required = ["child"]
        if kind == "eternal_guard":
            props["condition"] = _NODE
            required.insert(0, "condition")
        for p in options:
            props[p.name] = param_schema(p)
            if p.name == "policy":
                props[p.name]["anyOf"][0]["enum"] = list(ONESHOT_POLICIES)
            if p.required:
                required.append(p.name)
        out.append(_single(kind, {"type": "object", "properties": props, "required": required,
                                  "additionalProperties": False}, DECORATOR_DOCS[kind]))
    return out


def mission_schema(registry: Registry) -> dict[str, Any]:
    """The JSON Schema of mission files for the behaviours in ``registry``."""
    specs = list(registry)
    bare = [s.name for s in specs if not any(p.required for p in s.params)]
    node_forms: list[dict[str, Any]] = []
    if bare:
        node_forms.append({"enum": bare, "description": "a behaviour with default parameters"})
    node_forms += _composites() + _decorators()
    node_forms.append(_single("subtree", {"type": "string", "pattern": _IDENT,
                                          "description": "a subtree defined under 'subtrees:' "
                                          "here or in an included file"}))
    node_forms += [_leaf(s) for s in specs]
    scalar = {"type": ["number", "integer", "boolean", "string"]}
    declaration = {"anyOf": [scalar, {
        "type": "object", "required": ["default"], "additionalProperties": False,
        "properties": {"type": {"enum": list(PARAMETER_TYPES)}, "default": scalar,
                       "minimum": {"type": "number"}, "maximum": {"type": "number"},
                       "choices": {"type": "array", "items": {"type": "string"}, "minItems": 1},
                       "doc": {"type": "string"}}}]}
    props: dict[str, Any] = {
        "name": {"type": "string", "pattern": _IDENT, "description": "the mission's name"},
        "description": {"type": "string"},
        "include": {"type": "array", "items": {"type": "string", "minLength": 1},
                    "description": "library files (paths relative to this file) whose "
                    "subtrees and parameters this file uses"},
        "parameters": {"type": "object", "propertyNames": {"pattern": _IDENT},
                       "additionalProperties": declaration,
                       "description": "mission parameters: leaves refer to them as $name; "
                       "`--set name=value` overrides the default"},
        "subtrees": {"type": "object", "propertyNames": {"pattern": _IDENT},
                     "additionalProperties": _NODE},
        "tree": _NODE,
    }
    assert set(props) == set(TOP_KEYS)
    return {
        "$schema": DRAFT,
        "title": "joistbt mission file",
        "description": "A behaviour tree for joistbt (see docs/missions.md). Generated by "
                       "`joistbt schema` from the behaviour registry.",
        "type": "object",
        "properties": props,
        "additionalProperties": False,
        "minProperties": 1,
        "definitions": {
            "node": {"anyOf": node_forms},
            "parameter_ref": {"type": "string", "pattern": r"^\$[A-Za-z_][A-Za-z0-9_]*$",
                              "description": "$name of a mission parameter"},
        },
    }

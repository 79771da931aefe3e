"""A JSON Schema (draft-07) of mission files, generated from the registry so it never goes stale.

Editors that know JSON Schema (VS Code's YAML extension, for one) use it to complete
node and parameter names, with each one's description, and to flag wrong types as people
type. A node is one object whose single key names it: the key's ``properties`` are every
behaviour, composite and decorator, so a misspelt one is flagged as that one key, and
completion offers the names with their docs. Every enumeration is a ``oneOf`` of
``const`` values with a description. The schema is strict-mode clean for ajv (no union
types, every ``required`` key declared beside it, no unknown keywords).

The loader remains the authority: it also checks what a schema cannot say (references,
include cycles, subtree recursion, duplicate keys, counts against children), with
file positions.
"""

from __future__ import annotations

from typing import Any

from joistbt import __version__
from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import BehaviourSpec, Registry
from joistbt.mission.check import TOP_KEYS
from joistbt.mission.spec import (
    BUILTIN_DOCS,
    BUILTINS,
    DECORATOR_DOCS,
    DECORATORS,
    PARALLEL_POLICIES,
    SUGAR,
)

DRAFT = "http://json-schema.org/draft-07/schema#"
SCHEMA_ID = f"urn:joistbt:mission-schema:{__version__}"
_JSON_TYPES = {float: "number", int: "integer", bool: "boolean", str: "string"}
_NODE = {"$ref": "#/definitions/node"}
_REF = {"$ref": "#/definitions/parameter_ref"}
_NAME = {"type": "string", "minLength": 1, "description": "the node's name in dumps and logs"}
_IDENT = "^[A-Za-z_][A-Za-z0-9_]*$"
_PORT = "^[A-Za-z][A-Za-z0-9_]*$"
_SCALAR = {"anyOf": [{"type": "number"}, {"type": "boolean"}, {"type": "string"}]}
TYPE_DOCS = {"number": "a real number (a float)", "integer": "a whole number",
             "boolean": "true or false", "string": "text"}
POLICY_DOCS = {"success_on_all": "SUCCESS when every child has succeeded (success_count -1, "
               "failure_count 1)",
               "success_on_one": "SUCCESS when one child has succeeded (success_count 1, "
               "failure_count 1)"}
ONESHOT_DOCS = {"on_completion": "latch the first SUCCESS or FAILURE",
                "on_successful_completion": "latch the first SUCCESS only (py_trees only: not "
                "exported to BehaviorTree.CPP)"}


def choices(values: dict[str, str]) -> dict[str, Any]:
    """An enumeration editors complete with each value's description."""
    return {"type": "string", "oneOf": [{"const": v, "description": d}
                                        for v, d in values.items()]}


def typed(param: Param) -> dict[str, Any]:
    out: dict[str, Any] = {"type": _JSON_TYPES.get(param.type, "string")}
    if param.choices is not None:
        out["enum"] = list(param.choices)
    if param.minimum is not None:
        out["minimum"] = param.minimum
    if param.maximum is not None:
        out["maximum"] = param.maximum
    return out


def param_schema(param: Param) -> dict[str, Any]:
    """One parameter: its typed value, or a ``$name`` reference to a parameter."""
    out: dict[str, Any] = {"anyOf": [typed(param), _REF]}
    if param.doc:
        out["description"] = param.doc
    if not param.required and param.default is not None:
        out["default"] = param.default
    return out


def _object(props: dict[str, Any], required: list[str] | None = None,
            doc: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "object", "properties": props, "additionalProperties": False}
    if required:
        out["required"] = required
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
    body = _object(props, required)
    if required:
        body["description"] = _leaf_doc(spec)
        return body
    return {"description": _leaf_doc(spec), "anyOf": [{"type": "null"}, body]}


def _kinds() -> dict[str, dict[str, Any]]:
    children = {"type": "array", "minItems": 1, "items": _NODE}
    memory = {"type": "boolean", "description": "true: resume at the running child; false: "
              "start again from the first child on every tick (required: py_trees has no "
              "default)"}
    count = {"type": "integer", "description": "a number of children, or -1 for all"}
    out: dict[str, dict[str, Any]] = {
        "sequence": _object({"name": _NAME, "memory": memory, "children": children},
                            ["memory", "children"], "children in order until one fails "
                            "(BT.CPP Sequence, or ReactiveSequence without memory)"),
        "selector": _object({"name": _NAME, "memory": memory, "children": children},
                            ["memory", "children"], "children in order until one succeeds "
                            "(BT.CPP Fallback, or ReactiveFallback without memory)"),
        "parallel": _object({"name": _NAME, "children": children,
                             "policy": choices(POLICY_DOCS),
                             "success_count": count, "failure_count": count},
                            ["children"], "ticks the children that have not finished, in "
                            "order, until enough succeeded or failed (BT.CPP Parallel); give "
                            "'policy' or the two counts"),
        "if_then_else": _object({"name": _NAME, "condition": _NODE, "then": _NODE,
                                 "else": _NODE}, ["condition", "then"],
                                "the condition picks 'then' or 'else' (BT.CPP IfThenElse)"),
        "eternal_guard": _object({"name": _NAME, "condition": _NODE, "child": _NODE},
                                 ["condition", "child"], SUGAR["eternal_guard"]),
        "subtree": {"description": "a subtree defined under 'subtrees:' here or in an "
                    "included file: its name, or 'id' with arguments for its parameters",
                    "anyOf": [{"type": "string", "pattern": _IDENT},
                              {"type": "object", "required": ["id"],
                               "properties": {"id": {"type": "string", "pattern": _IDENT},
                                              "name": _NAME},
                               "propertyNames": {"pattern": _PORT},
                               "additionalProperties": _SCALAR}]},
    }
    seconds = {"type": "number", "minimum": 0, "description": "the same time in seconds "
               "(whole milliseconds; a literal only)"}
    for kind, options in DECORATORS.items():
        props: dict[str, Any] = {"name": _NAME, "child": _NODE}
        required = ["child"]
        for p in options:
            props[p.name] = param_schema(p)
            if p.name == "policy":
                props[p.name]["anyOf"][0] = choices(ONESHOT_DOCS)
            if p.required and p.name != "msec":
                required.append(p.name)
        if kind in ("timeout", "delay"):
            props["duration_s"] = seconds
        if kind == "retry":
            props["backoff_msec"] = param_schema(BUILTINS["wait"][0])
            props["backoff_s"] = seconds
        out[kind] = _object(props, required, DECORATOR_DOCS[kind])
    scalar_or_ref = {"anyOf": [{"type": "number"}, {"type": "boolean"}, {"type": "string"}]}
    out["wait"] = _object({"name": _NAME, "msec": param_schema(BUILTINS["wait"][0]),
                           "duration_s": seconds}, None, BUILTIN_DOCS["wait"])
    for kind, slot in (("set", "value"), ("check", "equals")):
        out[kind] = _object({"name": _NAME, "variable": {"type": "string", "pattern": _PORT,
                                                         "description": "a mission variable"},
                             slot: scalar_or_ref}, ["variable", slot], BUILTIN_DOCS[kind])
    return out


def _declaration(allow_required: bool = False) -> dict[str, Any]:
    body = _object({"type": choices(TYPE_DOCS), "default": _SCALAR,
                    "minimum": {"type": "number"}, "maximum": {"type": "number"},
                    "choices": {"type": "array", "items": {"type": "string"}, "minItems": 1},
                    "doc": {"type": "string"}},
                   None if allow_required else ["default"])
    return {"anyOf": [{"type": "number"}, {"type": "boolean"}, {"type": "string"}, body]}


def mission_schema(registry: Registry) -> dict[str, Any]:
    """The JSON Schema of mission files for the behaviours in ``registry``."""
    specs = list(registry)
    kinds = _kinds()
    kinds.update({s.name: _leaf(s) for s in specs})
    bare = {s.name: _leaf_doc(s) for s in specs if not any(p.required for p in s.params)}
    node_forms: list[dict[str, Any]] = []
    if bare:
        node_forms.append({**choices(bare), "description": "a behaviour with its parameters "
                           "at their defaults"})
    node_forms.append({"type": "object", "minProperties": 1, "maxProperties": 1,
                       "properties": kinds, "additionalProperties": False,
                       "description": "a node: one key naming a behaviour, composite, "
                       "decorator or subtree"})
    parameters = {"type": "object", "propertyNames": {"pattern": _PORT},
                  "additionalProperties": _declaration(),
                  "description": "mission parameters: nodes refer to them as $name; "
                  "`--set name=value` overrides the default"}
    subtree_def = {"anyOf": [_NODE, _object({
        "description": {"type": "string"},
        "parameters": {"type": "object", "propertyNames": {"pattern": _PORT},
                       "additionalProperties": _declaration(allow_required=True),
                       "description": "the subtree's parameters ($name inside it); a call "
                       "passes them as arguments"},
        "tree": _NODE}, ["tree"], "a subtree with parameters")]}
    props: dict[str, Any] = {
        "name": {"type": "string", "pattern": _IDENT, "description": "the mission's name"},
        "description": {"type": "string"},
        "include": {"type": "array", "items": {"type": "string", "minLength": 1},
                    "description": "library files (paths relative to this file) whose "
                    "subtrees and parameters this file uses"},
        "parameters": parameters,
        "variables": {"type": "object", "propertyNames": {"pattern": _PORT},
                      "additionalProperties": _declaration(),
                      "description": "mission variables: written by 'set' and read by "
                      "'check' while the mission runs"},
        "subtrees": {"type": "object", "propertyNames": {"pattern": _IDENT},
                     "additionalProperties": subtree_def},
        "tree": _NODE,
    }
    assert set(props) == set(TOP_KEYS)
    return {
        "$schema": DRAFT,
        "$id": SCHEMA_ID,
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
                              "description": "$name of a parameter"},
        },
    }


__all__ = ["PARALLEL_POLICIES", "SCHEMA_ID", "mission_schema", "param_schema"]

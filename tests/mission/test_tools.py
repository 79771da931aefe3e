"""The mission tools: JSON Schema, normalised YAML round trip, BT.CPP XML, dumps, CLI."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET

import jsonschema
import pytest
import yaml
from btcpp_rules import rule_problems

from joistbt.cli import main
from joistbt.errors import JoistbtError
from joistbt.mission.btcpp import mission_xml
from joistbt.mission.dump import dump, render
from joistbt.mission.listing import behaviours_markdown, behaviours_text
from joistbt.mission.normal import mission_data, mission_yaml
from joistbt.mission.schema import mission_schema

RICH = """
name: rich
description: every kind of node once
include: [lib.yaml]
parameters:
  limit: {type: number, default: 0.5, minimum: 0.0, maximum: 2.0, doc: how near (m)}
  mode: {type: string, default: down, choices: [up, down]}
  tries: 2
variables:
  phase: {type: string, default: idle}
tree:
  parallel:
    name: Root
    policy: success_on_all
    children:
      - Count: {ticks: 0}
      - sequence:
          name: Task
          memory: true
          children:
            - selector:
                memory: false
                children:
                  - Near: {limit_m: $limit}
                  - Count: {ticks: 3, mode: $mode}
            - retry: {attempts: $tries, child: {subtree: probe}}
            - eternal_guard: {condition: IsSet, child: {Say: {text: hello, name: greet}}}
            - oneshot: {child: Count}
            - timeout: {duration_s: 1.5, child: {repeat: {count: 2, child: Count}}}
            - failure_is_running: {child: {inverter: {child: IsSet}}}
            - if_then_else: {condition: IsSet, then: {wait: {msec: 20}},
                             else: {set: {variable: phase, value: busy}}}
            - delay: {msec: 10, child: {check: {variable: phase, equals: busy}}}
            - retry: {attempts: 3, backoff_msec: 100,
                      child: {subtree: {id: probe, name: again, reach: 0.25}}}
"""
LIB = """
subtrees:
  probe:
    parameters:
      reach: {type: number, default: 0.5, maximum: 1.0}
    tree:
      sequence: {memory: false, children: [{Near: {limit_m: $reach}},
                                           {success_is_failure: {child: Count}}]}
"""


@pytest.fixture
def rich(files):
    files.write("lib.yaml", LIB)
    return files.load("m.yaml", RICH)


def test_schema_accepts_the_format_and_refuses_what_the_loader_refuses(files, registry, rich):
    schema = mission_schema(registry)
    jsonschema.Draft7Validator.check_schema(schema)
    validator = jsonschema.Draft7Validator(schema)
    for name, text in (("m.yaml", RICH), ("lib.yaml", LIB)):
        assert list(validator.iter_errors(yaml.safe_load(text))) == [], name
    bad = [
        "tree: {Cuont: {ticks: 1}}",
        "tree: {Near: {limit_m: -1}}",
        "tree: {Near: {limit: 1}}",
        "tree: {sequence: {children: [Count]}}",  # memory missing
        "tree: {selector: {memory: true, children: []}}",
        "tree: {inverter: {children: [Count]}}",
        "tree: Say",  # required parameter
        "tree: Count\nextra: 1",
        "tree: {Count: {mode: sideways}}",
        "parameters: {x: {minimum: 0}}\ntree: Count",  # no default
        "tree: {Count: {}, IsSet: {}}",  # two keys
        "tree: {parallel: {policy: success_on_some, children: [Count]}}",
    ]
    for text in bad:
        assert list(validator.iter_errors(yaml.safe_load(text))), text


KNOWN = {"$schema", "$id", "$ref", "title", "description", "type", "properties", "required",
         "additionalProperties", "minProperties", "maxProperties", "definitions", "anyOf",
         "oneOf", "const", "enum", "minimum", "maximum", "pattern", "minLength", "items",
         "minItems", "default", "propertyNames"}
OBJECT_ONLY = {"properties", "required", "additionalProperties", "minProperties",
               "maxProperties", "propertyNames"}


def strict_problems(node, path="#"):
    """ajv's strict mode as far as this schema uses keywords: none unknown, no union types,
    object keywords only beside type object, every required key declared beside it."""
    out = []
    if isinstance(node, dict):
        unknown = set(node) - KNOWN
        if unknown:
            out.append(f"{path}: unknown keywords {sorted(unknown)}")
        if isinstance(node.get("type"), list):
            out.append(f"{path}: a union type")
        if OBJECT_ONLY & set(node) and node.get("type") != "object":
            out.append(f"{path}: object keywords without type object")
        missing = set(node.get("required", [])) - set(node.get("properties", {}))
        if missing:
            out.append(f"{path}: required but not declared: {sorted(missing)}")
        for key, value in node.items():
            if key in ("properties", "definitions"):
                for name, sub in value.items():
                    out += strict_problems(sub, f"{path}/{key}/{name}")
            elif key not in ("enum", "const", "default", "required"):
                out += strict_problems(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, item in enumerate(node):
            out += strict_problems(item, f"{path}/{i}")
    return out


def test_schema_has_an_id_and_keeps_ajvs_strict_rules(registry):
    schema = mission_schema(registry)
    assert schema["$id"].startswith("urn:joistbt:mission-schema:")
    assert strict_problems(schema) == []


def test_schema_lists_every_node_with_a_description(registry):
    schema = mission_schema(registry)
    bare, keyed = schema["definitions"]["node"]["anyOf"]
    assert {c["const"] for c in bare["oneOf"]} == {"Count", "IsSet", "Near"}  # no Say: required
    assert all(c["description"] for c in bare["oneOf"])
    kinds = keyed["properties"]
    assert set(registry.names()) <= set(kinds)
    assert {"sequence", "selector", "parallel", "if_then_else", "retry", "timeout", "delay",
            "eternal_guard", "wait", "set", "check", "subtree"} <= set(kinds)
    assert all(k.get("description") for k in kinds.values())
    assert keyed["maxProperties"] == 1 and keyed["additionalProperties"] is False
    validator = jsonschema.Draft7Validator(schema)
    (error,) = validator.iter_errors({"tree": {"Cuont": None}})
    assert "'Cuont' was unexpected" in str(error.context[-1].message)


def test_yaml_round_trip_gives_the_same_tree(files, rich):
    text = mission_yaml(rich)
    again = files.load("normal.yaml", text)
    assert mission_data(again) == mission_data(rich)
    assert mission_yaml(again) == text
    assert "include" not in yaml.safe_load(text)  # self-contained: the library is inlined

    def shape(b):
        return (type(b).__name__, b.name, getattr(b, "params", None),
                [shape(c) for c in b.children])

    assert shape(again.build()) == shape(rich.build())


def test_yaml_dump_keeps_overrides_as_defaults(files, rich):
    over = files.load("m.yaml", limit="1.25")
    assert yaml.safe_load(mission_yaml(over))["parameters"]["limit"]["default"] == 1.25


def test_btcpp_xml_has_trees_subtrees_and_a_node_model(rich):
    xml = mission_xml(rich)
    assert rule_problems(xml) == []
    root = ET.fromstring(xml)
    assert root.tag == "root"
    assert root.attrib == {"BTCPP_format": "4", "main_tree_to_execute": "rich"}
    trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
    assert list(trees) == ["rich", "probe"]
    main_tree = trees["rich"][0]
    assert (main_tree.tag, main_tree.attrib) == ("Parallel", {
        "success_count": "-1", "failure_count": "1", "name": "Root"})
    task = main_tree[1]
    assert [c.tag for c in task] == ["ReactiveFallback", "RetryUntilSuccessful",
                                     "ReactiveSequence", "RunOnce", "Timeout",
                                     "RetryUntilSuccessful", "IfThenElse", "Delay",
                                     "RetryUntilSuccessful"]
    assert task[0][0].attrib == {"limit_m": "{@limit}"}
    assert task[0][1].attrib == {"ticks": "3", "mode": "{@mode}"}
    assert task[1].attrib == {"num_attempts": "{@tries}"} and task[1][0].attrib == {"ID": "probe"}
    assert task[3].attrib == {"then_skip": "false"}
    assert task[4].attrib == {"msec": "1500"} and task[4][0].attrib == {"num_cycles": "2"}
    assert task[5].attrib == {"num_attempts": "-1"}
    assert [c.tag for c in task[6]] == ["IsSet", "Sleep", "Script"]
    assert task[6][2].attrib == {"code": "@phase := 'busy'"}
    assert task[7][0].attrib == {"code": "@phase == 'busy'"}
    backoff = task[8][0]  # the child, then on its failure a wait, then the next try
    assert [c.tag for c in backoff] == ["SubTree", "ForceFailure"]
    assert backoff.tag == "Fallback" and backoff[1][0].attrib == {"msec": "100"}
    assert [c.tag for c in trees["probe"][0]] == ["Near", "ForceFailure"]
    model = root.find("TreeNodesModel")
    declared = {(m.tag, m.get("ID")) for m in model}
    assert declared == {("Action", "Count"), ("Action", "Say"), ("Condition", "IsSet"),
                        ("Condition", "Near"), ("SubTree", "rich"), ("SubTree", "probe")}
    near = next(m for m in model if m.get("ID") == "Near")
    assert near.find("input_port").attrib == {"name": "limit_m", "type": "double",
                                              "default": "0.55"}
    ports = {p.get("name"): (p.tag, p.get("type"), p.get("default"))
             for p in next(m for m in model if m.get("ID") == "rich")}
    assert ports == {"limit": ("input_port", "double", "0.5"),
                     "mode": ("input_port", "std::string", "down"),
                     "tries": ("input_port", "int", "2"),
                     "phase": ("inout_port", "std::string", "idle")}


def test_text_dumps_show_the_tree_and_its_blackboard_keys(rich):
    text = dump(rich, "unicode")
    assert "Root" in text and "Near(limit_m=0.5)" in text and "greet" in text
    assert "probe (subtree)" in text and "again (subtree)" in text
    assert "/test/count  written by Count; read by Near" in text
    assert "/test/flag   read by IsSet" in text
    assert dump(rich, "ascii").isascii()
    dot = dump(rich, "dot")
    assert dot.startswith("digraph rich {") or dot.startswith('digraph "rich" {')


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' is not installed")
def test_png_and_svg_through_graphviz(rich):
    png = dump(rich, "png")
    assert isinstance(png, bytes) and png.startswith(b"\x89PNG\r\n\x1a\n")
    assert "<svg" in dump(rich, "svg")


def test_png_without_graphviz_says_so(rich, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(JoistbtError, match="needs Graphviz's 'dot' program, which is not "
                       "installed"):
        render("digraph {}", "png")


def test_behaviour_listing(registry):
    text = behaviours_text(registry)
    assert "Near  (condition, mission_leaves.Near)" in text
    assert "    limit_m: number = 0.55 [0, 3]  distance threshold" in text
    assert "    writes /test/count  ticks counted by Count" in text
    md = behaviours_markdown(registry)
    assert "| [Near](#near) | condition | `limit_m` | `/test/count` | - |" in md
    assert "| `limit_m` | number | 0.55 | [0, 3] | distance threshold |" in md
    assert "| `text` | string | required | - | what to say |" in md


def test_cli_validate(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ok.yaml").write_text("tree: {SetOutcome: {outcome: climbed}}\n")
    (tmp_path / "bad.yaml").write_text("tree:\n  sequence:\n    children: [Stnd]\n")
    assert main(["validate", "ok.yaml"]) == 0
    assert capsys.readouterr().out == "ok.yaml: ok (mission 'ok')\n"
    assert main(["validate", "ok.yaml", "bad.yaml"]) == 2
    out = capsys.readouterr().out.splitlines()
    assert out == [
        "ok.yaml: ok (mission 'ok')",
        "bad.yaml:2:3: at tree/sequence: a sequence needs 'memory: true' (resume at the "
        "running child) or 'memory: false' (restart from the first child every tick); "
        "py_trees has no default",
        "bad.yaml:3:16: at tree/sequence/Stnd: unknown behaviour 'Stnd'; did you mean "
        "'Stand'? (`joistbt behaviours` lists them)",
    ]
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "parts.yaml").write_text("subtrees:\n  done: Stop\n")
    assert main(["validate", "lib"]) == 0
    assert capsys.readouterr().out == "lib/parts.yaml: ok (library of 1 subtree)\n"
    assert main(["validate", "ok.yaml", "--set", "nothing"]) == 2
    assert "--set expects name=value, found 'nothing'" in capsys.readouterr().err


def test_cli_dump_and_schema(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.yaml").write_text("parameters: {d: 0.5}\ntree: {JoistWithin: "
                                     "{distance_m: $d}}\n")
    assert main(["dump", "m.yaml", "--format", "btcpp-xml", "--set", "d=0.7"]) == 0
    leaf = ET.fromstring(capsys.readouterr().out).find("BehaviorTree/JoistWithin")
    assert leaf is not None and leaf.get("distance_m") == "{@d}"
    assert main(["dump", "m.yaml", "--set", "d=-1"]) == 2
    assert capsys.readouterr().err == (
        "m.yaml:2:34: at tree/JoistWithin: JoistWithin.distance_m = $d (--set d=-1): "
        "expected a value >= 0.0, found -1.0\n")
    assert main(["schema", "-o", "s.json"]) == 0
    schema = json.loads((tmp_path / "s.json").read_text())
    assert schema["$schema"] == "http://json-schema.org/draft-07/schema#"
    assert main(["schema", "-o", ".vscode/s.json"]) == 0  # the folder is made
    assert json.loads((tmp_path / ".vscode" / "s.json").read_text()) == schema
    (tmp_path / "plain").write_text("")
    assert main(["schema", "-o", "plain/s.json"]) == 2
    assert capsys.readouterr().err.startswith(
        "joistbt schema: error: -o plain/s.json: cannot write there")
    assert main(["dump", "missing.yaml"]) == 2
    assert capsys.readouterr().err == (
        "missing.yaml:1:1: cannot read the file: No such file or directory\n")

"""Subtree parameters: declared like a mission's, passed by each call, checked at load, built
per call, shown in dumps and exported as BehaviorTree.CPP ports with remapping."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from joistbt.mission.btcpp import mission_xml
from joistbt.mission.dump import dump
from joistbt.mission.normal import mission_data

LIB = """
parameters:
  limit: {type: number, default: 0.5, minimum: 0.0, maximum: 2.0}
subtrees:
  probe:
    description: a Near check and a Count, both set by the call
    parameters:
      reach: {type: number, default: 0.3, minimum: 0.0, maximum: 2.5, doc: how near (m)}
      ticks: {type: integer, doc: how long}
      mode: {type: string, default: up, choices: [up, down]}
    tree:
      sequence:
        memory: true
        children:
          - Near: {limit_m: $reach}
          - Count: {ticks: $ticks, mode: $mode}
  twice:
    parameters:
      reach: {type: number, default: 0.2}
    tree:
      sequence:
        memory: true
        children:
          - subtree: {id: probe, reach: $reach, ticks: 1}
          - subtree: {id: probe, name: Second, reach: $limit, ticks: 2}
"""


def test_each_call_builds_its_own_values(files):
    files.write("lib.yaml", LIB)
    mission = files.load("m.yaml", """
        include: [lib.yaml]
        tree:
          sequence:
            memory: true
            children:
              - subtree: {id: probe, name: First, reach: 1.25, ticks: 3, mode: down}
              - subtree: {id: twice, reach: 0.75}
    """)
    root = mission.build()
    first, twice = root.children
    assert first.name == "First (subtree)"
    near, count = first.children[0].children
    assert (near.params, count.params) == ({"limit_m": 1.25}, {"ticks": 3, "mode": "down"})
    inner1, inner2 = twice.children[0].children
    assert inner1.children[0].children[0].params == {"limit_m": 0.75}  # passed down
    assert inner2.children[0].children[0].params == {"limit_m": 0.5}  # a mission parameter
    assert inner2.children[0].children[1].params == {"ticks": 2, "mode": "up"}  # default
    text = dump(mission, "unicode")
    assert "First(reach=1.25, ticks=3, mode=down) (subtree)" not in text
    assert "First (subtree)" in text and "Near(limit_m=1.25)" in text
    assert "twice(reach=0.75) (subtree)" in text
    data = mission_data(mission)
    assert data["tree"]["sequence"]["children"][0] == {
        "subtree": {"id": "probe", "name": "First", "reach": 1.25, "ticks": 3, "mode": "down"}}
    assert data["subtrees"]["probe"]["parameters"]["ticks"] == {"type": "integer",
                                                                "doc": "how long"}


def test_arguments_are_checked_at_load(files):
    files.write("lib.yaml", LIB)
    msgs = files.problems("m.yaml", """
        include: [lib.yaml]
        parameters:
          far: 2.4
          flag: true
        tree:
          sequence:
            memory: true
            children:
              - subtree: {id: probe, ticks: 1, reech: 0.1}
              - subtree: {id: probe, ticks: 1.5, mode: sideways}
              - subtree: {id: probe, ticks: 1, reach: $flag}
              - subtree: {id: probe, ticks: 1, reach: $far}
              - subtree: {id: probe}
              - subtree: {id: probe, ticks: 1, reach: 3.0}
    """)
    assert msgs == [
        "m.yaml:9:47: at tree/sequence/probe: probe.reech: unknown parameter of subtree "
        "'probe' (declared: reach, ticks, mode); did you mean 'reach'?",
        "m.yaml:10:37: at tree/sequence/probe: probe.ticks: expected integer, found the "
        "number 1.5",
        "m.yaml:10:48: at tree/sequence/probe: probe.mode: expected one of up, down, found "
        "'sideways'",
        "m.yaml:11:47: at tree/sequence/probe: probe.reach = $flag: expected number, found a "
        "boolean parameter (declared at line 4)",
        "m.yaml:13:23: at tree/sequence/probe: subtree 'probe' needs the argument 'ticks' "
        "(integer: how long), found none",
        "m.yaml:14:47: at tree/sequence/probe: probe.reach: expected a value <= 2.5, found 3.0",
    ]


def test_a_value_passed_through_calls_is_checked_where_it_is_used(files):
    msgs = files.problems("m.yaml", """
        subtrees:
          inner:
            parameters:
              r: {type: number, default: 0.1}
            tree: {Near: {limit_m: $r}}
          outer:
            parameters:
              r: {type: number, default: 0.1}
            tree: {subtree: {id: inner, r: $r}}
        tree: {subtree: {id: outer, r: 5.0}}
    """)
    assert len(msgs) == 1
    assert msgs[0].startswith("m.yaml:5:28: at subtrees/inner/Near: Near.limit_m = $r (the "
                              "argument at ")
    assert msgs[0].endswith("): expected a value <= 3.0, found 5.0")


def test_subtree_parameters_export_as_ports_with_remapping(files):
    files.write("lib.yaml", LIB)
    mission = files.load("m.yaml", """
        include: [lib.yaml]
        tree: {subtree: {id: twice, reach: 0.75}}
    """)
    root = ET.fromstring(mission_xml(mission))
    trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
    assert trees["m"][0].attrib == {"ID": "twice", "reach": "0.75"}
    calls = trees["twice"][0]
    assert calls[0].attrib == {"ID": "probe", "reach": "{reach}", "ticks": "1"}
    assert calls[1].attrib == {"ID": "probe", "name": "Second", "reach": "{@limit}",
                               "ticks": "2"}
    assert [c.attrib for c in trees["probe"][0]] == [
        {"limit_m": "{reach}"}, {"ticks": "{ticks}", "mode": "{mode}"}]
    model = {m.get("ID"): m for m in root.find("TreeNodesModel") if m.tag == "SubTree"}
    assert [p.attrib for p in model["probe"]] == [
        {"name": "reach", "type": "double", "default": "0.3", "minimum": "0.0",
         "maximum": "2.5", "description": "how near (m)"},
        {"name": "ticks", "type": "int", "description": "how long"},
        {"name": "mode", "type": "std::string", "default": "up", "choices": "up|down"}]
    assert [p.attrib for p in model["m"]] == [
        {"name": "limit", "type": "double", "default": "0.5", "minimum": "0.0",
         "maximum": "2.0"}]


def test_an_empty_default_is_refused_and_its_uses_are_not_reported_again(files):
    """BT.CPP reads a subtree port's empty default as none, so a call that leaves it out
    would be refused there: validate refuses the declaration, once."""
    msgs = files.problems("m.yaml", """
        subtrees:
          s:
            parameters:
              text: {type: string, default: ""}
              other: ""
              mode: {type: nope, default: up}
            tree: {Say: {text: $text}}
        tree:
          sequence:
            memory: true
            children:
              - subtree: s
              - subtree: {id: s, text: hello, other: x, mode: down}
    """)
    empty = "default: expected a non-empty string (BehaviorTree.CPP reads an empty default " \
            "as no default, so a call that does not pass it is refused); declare no default " \
            "and pass '' in each call"
    assert msgs == [
        f"m.yaml:4:37: at subtrees/s: parameter 'text': {empty}",
        f"m.yaml:5:14: at subtrees/s: parameter 'other': {empty}",
        "m.yaml:6:20: at subtrees/s: parameter 'mode': expected a type, one of number, "
        "integer, boolean, string, found the string 'nope'",
    ]
    mission = files.load("ok.yaml", """
        subtrees:
          s:
            parameters:
              text: {type: string}
            tree: {Say: {text: $text}}
        tree: {subtree: {id: s, text: ""}}
    """)
    assert 'text=""' in mission_xml(mission)

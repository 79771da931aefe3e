"""Every problem of a file at once: after a duplicate key, after a syntax error, inside a
misspelt composite, without cascades from a broken declaration; and the names
BehaviorTree.CPP would refuse, refused at validate time with the rule."""

from __future__ import annotations

import pytest


def test_a_duplicate_key_hides_nothing(files):
    msgs = files.problems("m.yaml", """
        name: first
        name: second
        tree:
          sequence:
            memory: true
            memory: false
            children:
              - Near: {limit_m: 9}
              - Count: {mode: sideways}
    """)
    assert msgs == [
        "m.yaml:2:1: duplicate key 'name' (first given at line 1); remove one of them",
        "m.yaml:6:5: duplicate key 'memory' (first given at line 5); remove one of them",
        "m.yaml:8:25: at tree/sequence/Near: Near.limit_m: expected a value <= 3.0, found 9",
        "m.yaml:9:23: at tree/sequence/Count: Count.mode: expected one of up, down, found "
        "'sideways'",
    ]


def test_a_syntax_error_hides_nothing_the_parser_can_still_read(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - Count: {ticks: [1, 2}
              - Near: {limit_m: 9}
              - Say: {text: hi}
              - Count: {mode: sideways}
    """)
    assert msgs == [
        "m.yaml:5:29: YAML syntax error: expected ',' or ']', but got '}'",
        "m.yaml:6:25: at tree/sequence/Near: Near.limit_m: expected a value <= 3.0, found 9",
        "m.yaml:8:23: at tree/sequence/Count: Count.mode: expected one of up, down, found "
        "'sideways'",
    ]
    msgs = files.problems("b.yaml", """
        parameters:
          a: 1
         b: 2
        tree:
          Near: {limit_m: 7}
    """)
    assert msgs[0].startswith("b.yaml:3:2: YAML syntax error:")
    assert msgs[1:] == ["b.yaml:5:19: at tree/Near: Near.limit_m: expected a value <= 3.0, "
                        "found 7"]


def test_a_misspelt_composite_is_reported_and_its_children_checked(files):
    msgs = files.problems("m.yaml", """
        tree:
          seqeunce:
            memory: true
            children:
              - Count: {ticks: -1}
              - Cuont
              - selector: {memory: false, children: [{Near: {limit_m: 5}}]}
    """)
    assert msgs == [
        "m.yaml:2:3: at tree/seqeunce: unknown behaviour 'seqeunce'; did you mean 'sequence'? "
        "(`joistbt behaviours` lists them)",
        "m.yaml:5:24: at tree/seqeunce/Count: Count.ticks: expected a value >= 0, found -1",
        "m.yaml:6:9: at tree/seqeunce/Cuont: unknown behaviour 'Cuont'; did you mean 'Count'? "
        "(`joistbt behaviours` lists them)",
        "m.yaml:7:63: at tree/seqeunce/selector/Near: Near.limit_m: expected a value <= 3.0, "
        "found 5",
    ]


def test_a_broken_declaration_is_reported_once(files):
    msgs = files.problems("m.yaml", """
        parameters:
          limit: {type: nmber, default: 0.5}
        subtrees:
          probe:
            parameters:
              reach: {type: number}
            tree: {Near: {limit_m: $reach}}
        tree:
          sequence:
            memory: true
            children: [{Near: {limit_m: $limit}}, {subtree: {id: probe, reach: 0.3}}]
    """)
    assert msgs == [
        "m.yaml:2:17: parameter 'limit': expected a type, one of number, integer, boolean, "
        "string, found the string 'nmber'; did you mean 'number'?",
    ]


@pytest.mark.parametrize("name, rule", [
    ("Sequence", "which BehaviorTree.CPP registers itself"),
    ("Count", "the name of a registered behaviour"),
    ("root", "BehaviorTree.CPP reserves 'Root' and 'root'"),
    ("has space", "of letters, digits and '_'"),
    ("3d", "of letters, digits and '_'"),
])
def test_names_behaviortree_cpp_refuses_are_refused(files, name, rule):
    (msg,) = files.problems("m.yaml", f"name: {name}\ntree: Count\n")
    assert msg.startswith("m.yaml:1:7: expected a mission name")
    assert rule in msg
    (msg,) = files.problems("s.yaml", f"subtrees:\n  {name}: Count\ntree: Count\n")
    assert msg.startswith("s.yaml:2:3: expected a subtree name")
    assert rule in msg


def test_parameter_and_subtree_names_that_would_collide_in_xml(files):
    msgs = files.problems("m.yaml", """
        name: demo
        parameters:
          _hidden: 1
          name: x
          reach: 0.5
        subtrees:
          demo: Count
          probe:
            parameters:
              reach: {type: number, default: 0.1}
            tree: {Near: {limit_m: $reach}}
        tree:
          sequence:
            memory: true
            children:
              - subtree: {id: probe, name: twice}
              - subtree: {id: probe, name: twice}
              - Say: {text: "{x}"}
    """)
    assert msgs == [
        "m.yaml:3:3: expected a parameter name of letters, digits and '_' starting with a "
        "letter (a BehaviorTree.CPP port name), found '_hidden'",
        "m.yaml:4:3: expected a parameter name other than 'name', which names the node itself "
        "in BehaviorTree.CPP and in a subtree call",
        "m.yaml:7:3: subtree 'demo' has the mission's name; rename one (BehaviorTree.CPP needs "
        "one ID per tree)",
        "m.yaml:10:7: at subtrees/probe: parameter 'reach' has the name of the mission's, "
        "declared at m.yaml:5:3; rename it ($name would be ambiguous)",
        "m.yaml:17:23: at tree/sequence/twice: a second subtree call named 'twice' in this "
        "tree (first at m.yaml:16:23); BehaviorTree.CPP names subtree instances by path, so "
        "they must differ",
        "m.yaml:18:21: at tree/sequence/Say: Say.text: expected a plain string, found '{x}', "
        "which BehaviorTree.CPP reads as a blackboard key (write $name for a parameter)",
    ]


def test_an_action_as_the_only_condition_of_if_then_else(files):
    (msg,) = files.problems("m.yaml", "tree: {if_then_else: {condition: Count, then: IsSet}}\n")
    assert msg.startswith("m.yaml:1:23: at tree/if_then_else: the condition of an "
                          "if_then_else without 'else:' must not be an action")
    files.load("ok.yaml", "tree: {if_then_else: {condition: Count, then: IsSet, else: IsSet}}\n")
    files.load("ok2.yaml", "tree: {if_then_else: {condition: IsSet, then: Count}}\n")


def test_a_number_option_takes_only_a_number_parameter(files):
    assert files.problems("m.yaml", "parameters:\n  n: 3\ntree: {Near: {limit_m: $n}}\n") == [
        "m.yaml:3:24: at tree/Near: Near.limit_m = $n: expected number, found an integer "
        "parameter (declared at line 2) (BehaviorTree.CPP keeps one type per blackboard "
        "entry: declare it type: number)"]
    assert files.load("ok.yaml", "parameters:\n  n: 3.0\ntree: {Near: {limit_m: $n}}\n")


def test_a_wrong_subtree_argument_is_not_also_reported_missing(files):
    msgs = files.problems("m.yaml", """
        subtrees:
          s:
            parameters:
              r: {type: number, maximum: 3.0}
            tree: {Near: {limit_m: $r}}
        tree:
          sequence:
            memory: true
            children:
              - subtree: {id: s, r: [1, 2]}
              - subtree: {id: s, r: many}
              - subtree: {id: s}
    """)
    assert msgs == [
        "m.yaml:10:29: at tree/sequence/s: s.r: expected a number, integer, boolean, string or "
        "$parameter, found a list",
        "m.yaml:11:29: at tree/sequence/s: s.r: expected number, found the string 'many'",
        "m.yaml:12:23: at tree/sequence/s: subtree 's' needs the argument 'r' (number), found "
        "none",
    ]


def test_a_type_mismatch_reached_through_two_calls_is_reported_once(files):
    msgs = files.problems("m.yaml", """
        subtrees:
          s:
            parameters:
              n: {type: integer, default: 1}
            tree: {Near: {limit_m: $n}}
        tree:
          sequence:
            memory: true
            children:
              - subtree: {id: s, n: 2}
              - subtree: {id: s, name: again}
    """)
    assert msgs == [
        "m.yaml:5:28: at subtrees/s/Near: Near.limit_m = $n: expected number, found an integer "
        "parameter (declared at line 4) (BehaviorTree.CPP keeps one type per blackboard "
        "entry: declare it type: number)",
    ]


def test_a_syntax_error_lines_after_an_open_bracket_names_the_bracket(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - Count: {ticks: 1
              - IsSet
              - Count: {tcks: 1}
    """)
    assert msgs == [
        "m.yaml:7:14: YAML syntax error: expected ',' or '}', but got ':' (in the flow mapping "
        "opened at line 5, column 16)",
        "m.yaml:7:17: at tree/sequence/Count: unknown parameter 'tcks' of Count (expected: "
        "ticks, mode); did you mean 'ticks'?",
    ]

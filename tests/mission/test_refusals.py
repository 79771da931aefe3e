"""Every refusal of the mission loader: the exact message and its line (and column)."""

from __future__ import annotations

import time

from joistbt.yamlsource import MAX_FILE_BYTES

GOOD_TREE = """
tree:
  sequence:
    memory: true
    children:
      - Count: {ticks: 2}
"""


def test_yaml_syntax_error(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children: [Count
    """)
    assert len(msgs) == 1
    assert msgs[0] == ("m.yaml:5:1: YAML syntax error: expected ',' or ']', but got "
                       "'<stream end>': the flow sequence opened at line 4, column 15 is not "
                       "closed")


def test_empty_file(files):
    assert files.problems("m.yaml", "") == ["m.yaml:1:1: expected a mapping, found an empty file"]
    assert files.problems("c.yaml", "# only a comment\n") == [
        "c.yaml:1:1: expected a mapping, found an empty file"]


def test_non_mapping_file(files):
    assert files.problems("m.yaml", "- Count\n- Say\n") == [
        "m.yaml:1:1: expected a mapping at the top of a mission file (with 'tree:', "
        "'parameters:', ...), found a list"]
    assert files.problems("s.yaml", "just words\n") == [
        "s.yaml:1:1: expected a mapping at the top of a mission file (with 'tree:', "
        "'parameters:', ...), found the string 'just words'"]


def test_duplicate_keys(files):
    msgs = files.problems("m.yaml", """
        name: first
        tree:
          sequence:
            memory: true
            memory: false
            children: [Count]
        name: second
    """)
    assert msgs == [
        "m.yaml:5:5: duplicate key 'memory' (first given at line 4); remove one of them",
        "m.yaml:7:1: duplicate key 'name' (first given at line 1); remove one of them",
    ]


def test_unknown_keys_at_every_level(files):
    msgs = files.problems("m.yaml", """
        nmae: x
        parameters:
          limit: {default: 0.5, minimun: 0}
        tree:
          sequence:
            memory: true
            childs: []
            children:
              - Near: {limit: 0.3}
              - retry: {attempts: 2, child: Count, atempts: 3}
    """)
    assert msgs == [
        "m.yaml:1:1: unknown key 'nmae' in the mission file (expected: name, description, "
        "include, parameters, variables, subtrees, tree); did you mean 'name'?",
        "m.yaml:3:25: unknown key 'minimun' in parameter 'limit' (expected: type, default, "
        "minimum, maximum, choices, doc); did you mean 'minimum'?",
        "m.yaml:7:5: at tree/sequence: unknown key 'childs' in a sequence (expected: name, "
        "memory, children); did you mean 'children'?",
        "m.yaml:9:16: at tree/sequence/Near: unknown parameter 'limit' of Near (expected: "
        "limit_m); did you mean 'limit_m'?",
        "m.yaml:10:44: at tree/sequence/retry: unknown key 'atempts' in a retry (expected: "
        "name, attempts, child); did you mean 'attempts'?",
    ]


def test_wrong_types(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: yes please
            children:
              - Near: {limit_m: far}
              - Count: {ticks: 1.5}
              - Say: {text: [a, b]}
              - timeout: {duration_s: soon, child: Count}
              - selector: {memory: false, children: Count}
    """)
    assert msgs == [
        "m.yaml:3:13: at tree/sequence: expected true or false for 'memory', found the "
        "string 'yes please'",
        "m.yaml:5:25: at tree/sequence/Near: Near.limit_m: expected number, found the "
        "string 'far'",
        "m.yaml:6:24: at tree/sequence/Count: Count.ticks: expected integer, found the "
        "number 1.5",
        "m.yaml:7:21: at tree/sequence/Say: Say.text: expected string, found a list",
        "m.yaml:8:31: at tree/sequence/timeout: timeout.duration_s: expected number, found "
        "the string 'soon'",
        "m.yaml:9:45: at tree/sequence/selector: expected a list of nodes under 'children:', "
        "found the string 'Count'",
    ]


def test_values_out_of_range(files):
    msgs = files.problems("m.yaml", """
        parameters:
          reach: {type: number, default: -0.2, minimum: 0.0}
        tree:
          sequence:
            memory: true
            children:
              - Near: {limit_m: -0.1}
              - Near: {limit_m: 7.5}
              - Count: {ticks: 2, mode: sideways}
              - retry: {attempts: 0, child: Count}
    """)
    assert msgs == [
        "m.yaml:2:34: parameter 'reach': default: expected a value >= 0.0, found -0.2",
        "m.yaml:7:25: at tree/sequence/Near: Near.limit_m: expected a value >= 0.0, found -0.1",
        "m.yaml:8:25: at tree/sequence/Near: Near.limit_m: expected a value <= 3.0, found 7.5",
        "m.yaml:9:33: at tree/sequence/Count: Count.mode: expected one of up, down, found "
        "'sideways'",
        "m.yaml:10:27: at tree/sequence/retry: retry.attempts: expected a value >= 1, found 0",
    ]


def test_composites_need_children_and_memory(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - selector: {memory: true, children: []}
              - sequence: {memory: false}
              - selector: {children: [Count]}
              - parallel: {children: [Count]}
              - parallel: {policy: success_on_some, children: [Count]}
              - sequence
    """)
    assert msgs == [
        "m.yaml:5:44: at tree/sequence/selector: a selector needs at least one child, found "
        "an empty list",
        "m.yaml:6:9: at tree/sequence/sequence: a sequence needs 'children:' (a list of at "
        "least one node), found none",
        "m.yaml:7:9: at tree/sequence/selector: a selector needs 'memory: true' (resume at the "
        "running child) or 'memory: false' (restart from the first child every tick); "
        "py_trees has no default",
        "m.yaml:8:9: at tree/sequence/parallel: a parallel needs 'policy:' (success_on_all or "
        "success_on_one) or 'success_count:' and 'failure_count:', found none",
        "m.yaml:9:28: at tree/sequence/parallel: expected policy success_on_all or "
        "success_on_one, found the string 'success_on_some'; did you mean 'success_on_one'?",
        "m.yaml:10:9: at tree/sequence: 'sequence' needs a body: write 'sequence:' followed by "
        "its keys",
    ]


def test_decorators_need_exactly_one_child(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - inverter: {children: [Count, IsSet]}
              - inverter: {}
              - inverter:
                  child: [Count, IsSet]
              - timeout: {child: Count}
              - eternal_guard: {child: Count}
    """)
    assert msgs == [
        "m.yaml:5:20: at tree/sequence/inverter: a decorator takes exactly one child under "
        "'child:', found 'children:' with a list of 2",
        "m.yaml:6:9: at tree/sequence/inverter: an inverter needs exactly one 'child:' node, "
        "found none",
        "m.yaml:8:18: at tree/sequence/inverter: an inverter takes exactly one 'child:' node, "
        "found a list of 2 (wrap them in a sequence)",
        "m.yaml:9:9: at tree/sequence/timeout: a timeout needs 'msec:' (integer: the child "
        "fails, halted, when still RUNNING this long after it started (ms, on the clock the "
        "tree runs on)), found none",
        "m.yaml:10:9: at tree/sequence/eternal_guard: an eternal_guard needs exactly one "
        "'condition:' node, found none",
    ]


def test_unknown_behaviour_with_did_you_mean(files):
    msgs = files.problems("m.yaml", """
        tree:
          selector:
            memory: false
            children:
              - Cuont: {ticks: 1}
              - Sequence: {memory: true, children: [Count]}
              - Fly
    """)
    assert msgs == [
        "m.yaml:5:9: at tree/selector/Cuont: unknown behaviour 'Cuont'; did you mean "
        "'Count'? (`joistbt behaviours` lists them)",
        "m.yaml:6:9: at tree/selector/Sequence: unknown behaviour 'Sequence'; did you mean "
        "'sequence'? (`joistbt behaviours` lists them)",
        "m.yaml:7:9: at tree/selector/Fly: unknown behaviour 'Fly' (`joistbt behaviours` "
        "lists them)",
    ]


def test_required_leaf_parameter(files):
    assert files.problems("m.yaml", "tree: Say\n") == [
        "m.yaml:1:7: at tree/Say: Say needs parameter 'text' (string: what to say), found none"]


def test_node_shapes(files):
    msgs = files.problems("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - Count: {ticks: 1}
                Say: {text: hi}
              - 42
              - {}
    """)
    assert msgs == [
        "m.yaml:5:9: at tree/sequence: expected a node: a mapping with exactly one key naming "
        "a behaviour, composite or decorator, found keys: Count, Say (is a '- ' or an indent "
        "missing?)",
        "m.yaml:7:9: at tree/sequence: expected a node (a behaviour name, or a mapping naming "
        "a behaviour, composite or decorator), found the number 42",
        "m.yaml:8:9: at tree/sequence: expected a node: a mapping with exactly one key naming "
        "a behaviour, composite or decorator, found keys: none (is a '- ' or an indent "
        "missing?)",
    ]


def test_include_cycles_refused(files):
    files.write("lib/a.yaml", """
        include: [b.yaml]
        subtrees:
          a: Count
    """)
    files.write("lib/b.yaml", """
        include: [a.yaml]
        subtrees:
          b: Count
    """)
    msgs = files.problems("m.yaml", "include: [lib/a.yaml]\n" + GOOD_TREE)
    assert msgs == ["lib/b.yaml:1:11: include cycle refused: lib/a.yaml -> lib/b.yaml -> "
                    "lib/a.yaml"]
    assert files.problems("self.yaml", "include: [self.yaml]\n" + GOOD_TREE) == [
        "self.yaml:1:11: include cycle refused: self.yaml -> self.yaml"]


def test_include_problems(files):
    files.write("lib/climb.yaml", "subtrees:\n  up: Count\n")
    files.write("other.yaml", "tree: Count\n")
    msgs = files.problems("m.yaml", """
        include: [lib/clmb.yaml, other.yaml, lib/climb.yaml]
        tree: {subtree: upp}
    """)
    assert msgs == [
        "m.yaml:1:11: expected a mission file to include, found no file lib/clmb.yaml; did "
        "you mean 'climb.yaml'?",
        "m.yaml:1:26: expected a library of subtrees to include, found a mission with 'tree:' "
        "(other.yaml); move its tree into 'subtrees:'",
        "m.yaml:2:17: at tree/upp: unknown subtree 'upp' (defined: up; an include was not "
        "read); did you mean 'up'?",
    ]


def test_problems_in_included_files_are_reported_with_their_file(files):
    files.write("lib.yaml", "subtrees:\n  up:\n    Cuont: {}\n")
    msgs = files.problems("m.yaml", "include: [lib.yaml]\n" + GOOD_TREE)
    assert msgs == ["lib.yaml:3:5: at subtrees/up/Cuont: unknown behaviour "
                    "'Cuont'; did you mean 'Count'? (`joistbt behaviours` lists them)"]


def test_subtree_recursion_and_duplicates(files):
    files.write("lib.yaml", "subtrees:\n  leg: Count\n")
    msgs = files.problems("m.yaml", """
        include: [lib.yaml]
        subtrees:
          leg: IsSet
          loop:
            sequence: {memory: true, children: [{subtree: again}]}
          again: {subtree: loop}
        tree: {subtree: loop}
    """)
    assert msgs == [
        "m.yaml:3:3: subtree 'leg' is already defined at lib.yaml:2:3",
        "m.yaml:6:20: at subtrees/again/loop: subtree recursion refused: loop -> again -> "
        "loop",
    ]


def test_parameter_references(files):
    msgs = files.problems("m.yaml", """
        parameters:
          limit: 0.5
          flag: true
          steps: 3
        tree:
          sequence:
            memory: true
            children:
              - Near: {limit_m: $limt}
              - Near: {limit_m: $flag}
              - Count: {ticks: $limit}
              - Count: {ticks: $steps, mode: $$}
    """)
    assert msgs == [
        "m.yaml:9:25: at tree/sequence/Near: Near.limit_m = $limt: unknown mission parameter "
        "'limt' (declared: limit, flag, steps); did you mean 'limit'?",
        "m.yaml:10:25: at tree/sequence/Near: Near.limit_m = $flag: expected number, found a "
        "boolean parameter (declared at line 3)",
        "m.yaml:11:24: at tree/sequence/Count: Count.ticks = $limit: expected integer, found a "
        "number parameter (declared at line 2)",
        "m.yaml:12:38: at tree/sequence/Count: Count.mode: expected a parameter reference "
        "like '$approach_distance', found '$$'",
    ]


def test_parameter_default_out_of_a_leaf_range(files):
    msgs = files.problems("m.yaml", """
        parameters:
          limit: 4.0
        tree:
          Near: {limit_m: $limit}
    """)
    assert msgs == ["m.yaml:4:19: at tree/Near: Near.limit_m = $limit (default at m.yaml:2:3): "
                    "expected a value <= 3.0, found 4.0"]


MISSION = """
parameters:
  approach_distance: {type: number, default: 0.55, minimum: 0.2, maximum: 1.0}
  mode: {type: string, default: up, choices: [up, down]}
tree:
  sequence:
    memory: true
    children:
      - Near: {limit_m: $approach_distance}
      - Count: {ticks: 1, mode: $mode}
"""


def test_set_overrides_are_type_checked(files):
    assert files.load("m.yaml", MISSION, approach_distance="0.6").parameters == {
        "approach_distance": 0.6, "mode": "up"}
    assert files.problems("m.yaml", approach_distance="near") == [
        "m.yaml:2:3: parameter 'approach_distance' set by --set approach_distance=near: "
        "expected number, found the string 'near'"]
    assert files.problems("m.yaml", approach_distance="1.5") == [
        "m.yaml:2:3: parameter 'approach_distance' set by --set approach_distance=1.5: "
        "expected a value <= 1.0, found 1.5"]
    assert files.problems("m.yaml", mode="left") == [
        "m.yaml:3:3: parameter 'mode' set by --set mode=left: expected one of up, down, found "
        "'left'"]
    assert files.problems("m.yaml", approach_distanse="0.6") == [
        "m.yaml:1:1: --set approach_distanse=0.6: unknown mission parameter 'approach_distanse' "
        "(declared: approach_distance, mode); did you mean 'approach_distance'?"]


def test_set_override_checked_against_the_leaf_range(files):
    files.write("m.yaml", """
        parameters:
          reach: 1.0
        tree:
          Near: {limit_m: $reach}
    """)
    assert files.problems("m.yaml", reach="9") == [
        "m.yaml:4:19: at tree/Near: Near.limit_m = $reach (--set reach=9): expected a value "
        "<= 3.0, found 9.0"]


def test_all_problems_reported_at_once_before_anything_is_built(files, monkeypatch):
    from mission_leaves import Count

    built = []
    monkeypatch.setattr(Count, "__init__", lambda self, *a, **k: built.append(1))
    msgs = files.problems("m.yaml", """
        name: has space
        tree:
          sequence:
            memory: maybe
            children:
              - Count: {ticks: -1}
              - Cuont
              - inverter: {}
    """)
    assert [m.split(":")[1] for m in msgs] == ["1", "4", "6", "7", "8"]
    assert built == []


def test_missing_tree(files):
    assert files.problems("lib.yaml", "subtrees:\n  a: Count\n") == [
        "lib.yaml:1:1: expected 'tree:' (the mission's root node), found none (a file with "
        "only subtrees is a library: include it from a mission)"]


def test_python_tags_refused(files):
    msgs = files.problems("m.yaml", """
        tree: !!python/object/apply:os.system ["echo owned"]
    """)
    assert msgs == ["m.yaml:1:7: expected a plain value, found the tag "
                    "'tag:yaml.org,2002:python/object/apply:os.system'; tags are not allowed"]


def test_alias_bomb_refused_quickly(files):
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x","x"]']
    for i in range(1, 9):
        prev, cur = chr(ord("a") + i - 1), chr(ord("a") + i)
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 10) + "]")
    lines.append("tree: {Say: {text: *i}}")
    start = time.perf_counter()
    msgs = files.problems("bomb.yaml", "\n".join(lines) + "\n")
    assert time.perf_counter() - start < 5.0  # 10**9 values if expanded: refused early
    assert len(msgs) == 1
    assert msgs[0].startswith("bomb.yaml:")
    assert "expected at most 20000 values, found more (an alias bomb" in msgs[0]


def test_oversized_file_refused(files):
    text = "tree: Count\n" + "# padding\n" * (MAX_FILE_BYTES // 10 + 1)
    assert files.problems("big.yaml", text) == [
        f"big.yaml:1:1: expected a file under {MAX_FILE_BYTES} bytes, found "
        f"{len(text.encode())} bytes"]


def test_binary_garbage_refused(files):
    assert files.problems("bin.yaml", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR") == [
        "bin.yaml:1:1: expected YAML text, found binary data (a NUL byte)"]
    assert files.problems("latin.yaml", b"tree: Count\nname: caf\xe9\n") == [
        "latin.yaml:2:1: expected UTF-8 text, found bytes that are not (a binary file?)"]


def test_missing_file(files):
    assert files.problems("nothere.yaml") == [
        "nothere.yaml:1:1: cannot read the file: No such file or directory"]

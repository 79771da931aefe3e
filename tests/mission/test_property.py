"""Property: a mutated mission file either loads (and builds) or fails with located messages.

Random edits of valid files (characters deleted or inserted, lines dropped, doubled,
swapped or re-indented, words replaced by troublesome YAML) must never escape as a
Python traceback: the only acceptable failure is a SourceError whose every problem
names one of the files, a line inside it and a column.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_leaves import make_registry

from joistbt.behaviours.registry import default_registry
from joistbt.errors import SourceError
from joistbt.mission import check_file

TREES = Path(__file__).resolve().parents[2] / "joistbt" / "missions"
TOKENS = [":", "-", " ", "  ", "\n", "\t", "{", "}", "[", "]", ",", "&a ", "*a", "!", "!!str ",
          "!!python/object:os.system ", "$", "$nope", "'", '"', "#", "|", ">", "?", "%", "@",
          "~", "null", "-1", "1e9", ".inf", "yes", "0x1F", "\x00", "\x07", "é", "memory: true",
          "children: []", "child: Count", "subtree: climb_over", "include: [x.yaml]",
          "- Count", "Cuont", "sequence:", "parallel:", "timeout:", "<<: *a"]
SETTINGS = settings(max_examples=100, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])

edit = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10_000), st.integers(1, 12)),
    st.tuples(st.just("insert"), st.integers(0, 10_000), st.sampled_from(TOKENS)),
    st.tuples(st.just("dropline"), st.integers(0, 500)),
    st.tuples(st.just("dupline"), st.integers(0, 500)),
    st.tuples(st.just("swaplines"), st.integers(0, 500), st.integers(0, 500)),
    st.tuples(st.just("indent"), st.integers(0, 500), st.sampled_from([-4, -2, 2, 4])),
    st.tuples(st.just("word"), st.integers(0, 10_000), st.sampled_from(TOKENS)),
)


def mutate(text: str, edits: list[tuple]) -> str:
    for op, *args in edits:
        lines = text.split("\n")
        if op == "delete":
            pos = args[0] % (len(text) + 1)
            text = text[:pos] + text[pos + args[1]:]
        elif op == "insert":
            pos = args[0] % (len(text) + 1)
            text = text[:pos] + args[1] + text[pos:]
        elif op == "dropline":
            del lines[args[0] % len(lines)]
            text = "\n".join(lines)
        elif op == "dupline":
            i = args[0] % len(lines)
            lines.insert(i, lines[i])
            text = "\n".join(lines)
        elif op == "swaplines":
            i, j = args[0] % len(lines), args[1] % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
        elif op == "indent":
            i = args[0] % len(lines)
            lines[i] = " " * args[1] + lines[i] if args[1] > 0 else lines[i][-args[1]:]
            text = "\n".join(lines)
        elif op == "word":
            words = list(re.finditer(r"[A-Za-z_$][A-Za-z0-9_.]*", text))
            if words:
                w = words[args[0] % len(words)]
                text = text[:w.start()] + args[1] + text[w.end():]
    return text


def check_located(path: Path, registry, allowed: dict[str, int]) -> None:
    """Load ``path``; on failure every problem must be located in one of ``allowed``."""
    try:
        mission = check_file(path, registry=registry)
    except SourceError as exc:
        assert exc.problems, "a SourceError without problems"
        for problem in exc.problems:
            mark = problem.mark
            assert mark.file in allowed, str(problem)
            assert 1 <= mark.line <= allowed[mark.file] + 1, str(problem)
            assert mark.col >= 1, str(problem)
            assert problem.message.strip(), str(problem)
            assert str(problem).startswith(f"{mark.file}:{mark.line}:{mark.col}: ")
        return
    if mission.tree is not None:
        mission.build()


RICH = """
name: rich
include: [lib.yaml]
parameters:
  limit: {type: number, default: 0.5, minimum: 0.0, maximum: 2.0}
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
          memory: true
          children:
            - selector:
                memory: false
                children:
                  - Near: {limit_m: $limit}
                  - Count: {ticks: 3, mode: $mode}
            - retry: {attempts: $tries, child: {subtree: {id: probe, reach: 0.2}}}
            - eternal_guard: {condition: IsSet, child: {Say: {text: hello}}}
            - timeout: {duration_s: 1.5, child: {repeat: {count: 2, child: Count}}}
            - oneshot: {child: {inverter: {child: IsSet}}}
            - if_then_else: {condition: IsSet, then: {wait: {msec: 5}}, else: Count}
            - set: {variable: phase, value: busy}
"""
LIB = """subtrees:
  probe:
    parameters:
      reach: {type: number, default: 0.5}
    tree: {sequence: {memory: false, children: [IsSet, {Near: {limit_m: $reach}}]}}
"""


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    root = tmp_path_factory.mktemp("mutations")
    (root / "lib.yaml").write_text(LIB)
    (root / "lib").mkdir()
    shutil.copy(TREES / "lib" / "climb.yaml", root / "lib" / "climb.yaml")
    return root


def test_the_unmutated_files_load(workdir):
    (workdir / "rich.yaml").write_text(RICH)
    check_file(workdir / "rich.yaml", registry=make_registry()).build()
    shutil.copy(TREES / "cross_joist.yaml", workdir / "cross_joist.yaml")
    check_file(workdir / "cross_joist.yaml", registry=default_registry()).build()


@SETTINGS
@given(st.lists(edit, min_size=1, max_size=4))
def test_mutated_mission_loads_or_fails_located(workdir, edits):
    path = workdir / "mutant.yaml"
    text = mutate(RICH, edits)
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    allowed = {str(path): text.count("\n") + 1, str(workdir / "lib.yaml"): LIB.count("\n") + 1}
    check_located(path, make_registry(), allowed)


@SETTINGS
@given(st.lists(edit, min_size=1, max_size=3))
def test_mutated_cross_joist_loads_or_fails_located(workdir, edits):
    path = workdir / "cross_mutant.yaml"
    text = mutate((TREES / "cross_joist.yaml").read_text(), edits)
    path.write_text(text, encoding="utf-8")
    lib = workdir / "lib" / "climb.yaml"
    allowed = {str(path): text.count("\n") + 1, str(lib): lib.read_text().count("\n")}
    check_located(path, default_registry(), allowed)


PIECES = [*"abcdeCSTmnor_$:-[]{},&*!|>'\"#%@ \n\t0123456789.", "sequence", "memory",
          "children", "tree", "Count", "child", "subtree", "parameters", "\u00e9", "\x85"]
YAMLISH = st.lists(st.sampled_from(PIECES), max_size=80).map("".join)


@settings(max_examples=100, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.one_of(YAMLISH, st.binary(max_size=120)))
def test_arbitrary_text_or_bytes_loads_or_fails_located(workdir, data):
    path = workdir / "noise.yaml"
    if isinstance(data, bytes):
        path.write_bytes(data)
        lines = data.count(b"\n") + 1
    else:
        path.write_text(data, encoding="utf-8")
        lines = data.count("\n") + data.count("\x85") + 1
    check_located(path, make_registry(), {str(path): lines,
                                          str(workdir / "lib.yaml"): LIB.count("\n") + 1})


# Faults planted on one line each, in a file whose other lines are all valid: each is
# reported on its line (a syntax error on that line or where the bracket it left open is
# named), in its own words, once, and no valid line gets a message.
FAULTS = {  # kind: (the line, what its message says)
    "behaviour": ("- Cuont: {ticks: 1}", "unknown behaviour 'Cuont'; did you mean 'Count'?"),
    "range": ("- Near: {limit_m: 9.5}", "Near.limit_m: expected a value <= 3.0, found 9.5"),
    "type": ("- Count: {ticks: many}", "Count.ticks: expected integer, found the string 'many'"),
    "parameter": ("- Count: {tcks: 1}", "unknown parameter 'tcks' of Count"),
    "reference": ("- Near: {limit_m: $nope}", "unknown mission parameter 'nope'"),
    "subtree": ("- subtree: nope", "unknown subtree 'nope'"),
    "duplicate": ("- Count: {ticks: 1, ticks: 2}", "duplicate key 'ticks'"),
    "syntax": ("- Count: {ticks: 1", "YAML syntax error"),
    "composite": ("- seqeunce: {memory: true, children: [IsSet]}",
                  "unknown behaviour 'seqeunce'; did you mean 'sequence'?"),
    "memory": ("- selector: {children: [IsSet]}", "a selector needs 'memory: true'"),
    "decorator": ("- inverter: {child: [IsSet, IsSet]}",
                  "an inverter takes exactly one 'child:' node, found a list of 2"),
    "choice": ("- Count: {mode: sideways}", "Count.mode: expected one of up, down, found "
               "'sideways'"),
    "tag": ("- Count: !!python/name:os.system {}", "tags are not allowed"),
    "argument": ("- subtree: {id: probe, reech: 0.1}", "unknown parameter of subtree 'probe'"),
    "variable": ("- set: {variable: phse, value: x}", "unknown mission variable 'phse'"),
}
GOOD = ["- IsSet", "- Count: {ticks: 2}", "- Near: {limit_m: $limit}", "- subtree: probe",
        "- selector: {memory: true, children: [IsSet, Count]}", "- Say: {text: fine}",
        "- inverter: {child: Count}", "- wait: {msec: 10}"]


def plant(good: list[str], planted: list[tuple[int, str]], indent: str = "      "
          ) -> tuple[list[str], dict[int, str]]:
    """The lines with faults planted (index -> kind), none next to a syntax error."""
    lines = [f"{indent}{g}" for g in good]
    faults: dict[int, str] = {}
    for slot, kind in planted:
        i = slot % len(lines)
        near_syntax = any(abs(i - j) <= 1 and "syntax" in (kind, k) for j, k in faults.items())
        if i in faults or near_syntax:
            continue
        faults[i] = kind
        lines[i] = f"{indent}{FAULTS[kind][0]}"
    return lines, faults


def assert_each_fault_reported_once(problems, path: Path, first: int, faults: dict[int, str],
                                    said: dict[str, str], last: int) -> None:
    """Each planted fault (line ``first + index``) has one message, saying what it is; no
    other line has any. A syntax error belongs to the fault on its line or the line before,
    or to the one whose bracket it names."""
    assert all(p.mark.file == str(path) and 1 <= p.mark.line <= last for p in problems), \
        [str(p) for p in problems]
    lines = {first + i: kind for i, kind in faults.items()}
    owner: dict[int, list[str]] = {line: [] for line in lines}
    for problem in problems:
        line = problem.mark.line
        if "YAML syntax error" in problem.message:
            line = next((n for n, k in lines.items() if k == "syntax" and (
                f"opened at line {n}," in problem.message or problem.mark.line in (n, n + 1))),
                        line)
        assert line in owner, (str(problem), lines)
        owner[line].append(problem.message)
    for line, kind in lines.items():
        assert len(owner[line]) == 1 and said[kind] in owner[line][0], (kind, line, owner)


@settings(max_examples=60, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(GOOD), min_size=8, max_size=16),
       st.lists(st.tuples(st.integers(0, 15), st.sampled_from(sorted(FAULTS))), min_size=1,
                max_size=5))
def test_every_planted_fault_is_reported_on_its_line(workdir, good, planted):
    lines, faults = plant(good, planted)
    head = ["include: [lib.yaml]", "parameters:", "  limit: 0.5",
            "variables:", "  phase: idle", "tree:", "  sequence:", "    memory: true",
            "    children:"]
    text = "\n".join(head + lines) + "\n"
    path = workdir / "planted.yaml"
    path.write_text(text)
    with pytest.raises(SourceError) as info:
        check_file(path, registry=make_registry())
    assert_each_fault_reported_once(info.value.problems, path, len(head) + 1, faults,
                                    {k: v[1] for k, v in FAULTS.items()}, len(head + lines) + 1)


XML_TOKENS = ["<", ">", "/>", "</Sequence>", "<Sequence>", '"', "=", "&", "&amp;", "&x;",
              "<!DOCTYPE r>", "{", "}", "{@limit}", "{x}", "ID", "name", " ", "\n", "-1",
              "<SubTree ID=\"probe\"/>", "<Cuont/>", "<![CDATA[x]]>", "<?pi?>", "\x00"]
xml_edit = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10_000), st.integers(1, 12)),
    st.tuples(st.just("insert"), st.integers(0, 10_000), st.sampled_from(XML_TOKENS)),
    st.tuples(st.just("dropline"), st.integers(0, 500)),
    st.tuples(st.just("dupline"), st.integers(0, 500)),
    st.tuples(st.just("swaplines"), st.integers(0, 500), st.integers(0, 500)),
    st.tuples(st.just("word"), st.integers(0, 10_000), st.sampled_from(XML_TOKENS)),
)


@settings(max_examples=80, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(xml_edit, min_size=1, max_size=4))
def test_mutated_xml_loads_or_fails_located(workdir, edits):
    from joistbt.mission.btcpp import mission_xml

    (workdir / "rich.yaml").write_text(RICH)
    base = mission_xml(check_file(workdir / "rich.yaml", registry=make_registry()))
    path = workdir / "mutant.xml"
    text = mutate(base, edits)
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    check_located(path, make_registry(), {str(path): text.count("\n") + 1})


# The same for BT.CPP XML. An XML syntax error ends the read (XML has no recovery: a
# conforming parser stops at the first one), so the faults planted here are all the
# others: unknown tags, wrong ports and values, BT.CPP nodes joistbt lacks.
XML_FAULTS = {
    "tag": ('<Cuont ticks="1"/>', "unknown node <Cuont>; did you mean 'Count'?"),
    "port": ('<Count tcks="1"/>', "unknown parameter 'tcks' of Count"),
    "type": ('<Count ticks="many"/>', "Count.ticks: expected integer, found the string "
             "'many'"),
    "range": ('<Near limit_m="9.5"/>', "Near.limit_m: expected a value <= 3.0, found 9.5"),
    "key": ('<Near limit_m="{nope}"/>', "blackboard key '{nope}': expected a mission parameter"),
    "choice": ('<Count mode="sideways"/>', "Count.mode: expected one of up, down"),
    "btcpp": ("<WhileDoElse><IsSet/><IsSet/></WhileDoElse>",
              "BehaviorTree.CPP's WhileDoElse has no joistbt equivalent"),
    "decorator": ("<Inverter><IsSet/><IsSet/></Inverter>",
                  "the node 'Inverter' must have exactly 1 child, found 2"),
    "subtree": ('<SubTree ID="Gone"/>', "unknown subtree 'Gone'"),
    "argument": ('<SubTree ID="probe" reech="0.1"/>', "unknown parameter of subtree 'probe'"),
    "script": ('<Script code="phase = 1"/>', "joistbt reads only '@variable := value'"),
    "variable": ("<Script code=\"@phse := 'x'\"/>", "unknown mission variable 'phse'"),
    "condition": ('<IsSet _skipIf="true"/>', "joistbt has no pre- or post-conditions"),
    "missing": ("<Say/>", "Say needs parameter 'text'"),
    "wait": ('<Sleep msec="-5"/>', "wait.msec: expected a value >= 0, found -5"),
    "retry": ('<RetryUntilSuccessful num_attempts="0"><IsSet/></RetryUntilSuccessful>',
              "retry.attempts: expected a value >= 1, found 0"),
    "attribute": ('<Sequence foo="1"><IsSet/></Sequence>', "unknown attribute 'foo' of "
                  "<Sequence>"),
    "empty": ("<Sequence/>", "a sequence needs at least one child"),
    "runonce": ("<RunOnce><IsSet/></RunOnce>", 'RunOnce then_skip="true" (the default)'),
}
XML_GOOD = ["<IsSet/>", '<Count ticks="2"/>', '<Near limit_m="{@limit}"/>',
            '<SubTree ID="probe"/>', "<Fallback><IsSet/><Count/></Fallback>",
            '<Say text="fine"/>', "<Inverter><Count/></Inverter>", '<Sleep msec="10"/>',
            "<Script code=\"@phase := 'busy'\"/>", '<SubTree ID="probe" reach="{@limit}"/>']
XML_WRAPS = ["FAULT", "<ReactiveFallback>FAULT</ReactiveFallback>", "<Inverter>FAULT</Inverter>",
             '<Parallel success_count="2" failure_count="1">FAULT<IsSet/></Parallel>',
             "<IfThenElse><IsSet/>FAULT</IfThenElse>"]  # the fault as an only or counted child
XML_HEAD = ['<root BTCPP_format="4" main_tree_to_execute="M">', '  <BehaviorTree ID="M">',
            "    <Sequence>"]
XML_TAIL = ["    </Sequence>", "  </BehaviorTree>", '  <BehaviorTree ID="probe">',
            '    <Near limit_m="{reach}"/>', "  </BehaviorTree>", "  <TreeNodesModel>",
            '    <SubTree ID="M">', '      <input_port name="limit" type="double" default="0.5"/>',
            '      <inout_port name="phase" type="std::string" default="idle"/>',
            "    </SubTree>",
            '    <SubTree ID="probe"><input_port name="reach" type="double" default="0.5"/>'
            "</SubTree>", "  </TreeNodesModel>", "</root>"]


@settings(max_examples=60, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(XML_GOOD), min_size=8, max_size=16),
       st.lists(st.tuples(st.integers(0, 15), st.sampled_from(sorted(XML_FAULTS)),
                          st.sampled_from(XML_WRAPS)), min_size=1, max_size=6))
def test_every_fault_planted_in_xml_is_reported_on_its_line(workdir, good, planted):
    lines = [f"      {g}" for g in good]
    faults: dict[int, str] = {}
    for slot, kind, wrap in planted:
        faults[slot % len(lines)] = kind
        lines[slot % len(lines)] = "      " + wrap.replace("FAULT", XML_FAULTS[kind][0])
    text = "\n".join(XML_HEAD + lines + XML_TAIL) + "\n"
    path = workdir / "planted.xml"
    path.write_text(text)
    with pytest.raises(SourceError) as info:
        check_file(path, registry=make_registry())
    assert_each_fault_reported_once(info.value.problems, path, len(XML_HEAD) + 1, faults,
                                    {k: v[1] for k, v in XML_FAULTS.items()},
                                    text.count("\n"))


@settings(max_examples=40, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.sampled_from(["yaml", "xml"]), st.lists(edit, min_size=1, max_size=4))
def test_validate_never_raises_on_a_mutated_file(workdir, capsys, suffix, edits):
    """``joistbt validate`` itself, on the shipped cross_joist (YAML, or its XML export):
    exit 0 and "ok", or exit 2 and only located messages."""
    from joistbt.cli import main
    from joistbt.mission.btcpp import mission_xml

    base = (TREES / "cross_joist.yaml").read_text() if suffix == "yaml" else \
        mission_xml(check_file(TREES / "cross_joist.yaml"))
    path = workdir / f"cli_mutant.{suffix}"
    path.write_text(mutate(base, edits), encoding="utf-8", errors="surrogateescape")
    capsys.readouterr()
    code = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert code in (0, 2), (code, out, err)
    if code == 0:
        assert out.startswith(f"{path}: ok"), out
        return
    assert err == "" and out, (out, err)
    for line in out.splitlines():
        assert re.match(rf"({re.escape(str(workdir))}/[\w./]+):\d+:\d+: \S", line), line

"""BehaviorTree.CPP v4 XML in: the same checks as YAML, located in the XML, refusals of what
could hurt (DOCTYPE, entities, external references, depth), and round trips both ways."""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import pytest
import yaml
from btcpp_rules import rule_problems

from joistbt.cli import main
from joistbt.errors import SourceError
from joistbt.mission import check_file, load_mission
from joistbt.mission.btcpp import ExportError, mission_xml
from joistbt.mission.normal import mission_data

TREES = Path(__file__).resolve().parents[2] / "joistbt" / "missions"

HAND = """<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <ReactiveSequence>
      <Action ID="Count" ticks="2"/>
      <Sequence name="Task">
        <ReactiveFallback>
          <Condition ID="Near" limit_m="{reach}"/>
          <Count mode="down"/>
        </ReactiveFallback>
        <IfThenElse>
          <IsSet/>
          <SubTree ID="Probe" name="probe" limit="{@tol}"/>
          <Say text="no"/>
        </IfThenElse>
        <Timeout msec="8000">
          <KeepRunningUntilFailure>
            <ForceSuccess><Count/></ForceSuccess>
          </KeepRunningUntilFailure>
        </Timeout>
        <Parallel success_count="1" failure_count="2"><IsSet/><Count/></Parallel>
        <RetryUntilSuccessful num_attempts="-1"><IsSet/></RetryUntilSuccessful>
        <Delay delay_msec="100"><Sleep msec="50"/></Delay>
        <RunOnce then_skip="false">
          <Inverter><ForceFailure><Count/></ForceFailure></Inverter>
        </RunOnce>
        <Repeat num_cycles="3"><ScriptCondition code="@phase == 'start'"/></Repeat>
      </Sequence>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="Probe">
    <Sequence>
      <Near limit_m="{limit}"/>
      <Script code="@phase := 'done'"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <SubTree ID="MainTree">
      <input_port name="reach" type="double" default="0.55">stop this close (m)</input_port>
      <input_port name="tol" default="2.5"/>
      <inout_port name="phase" type="std::string" default="start"/>
    </SubTree>
    <SubTree ID="Probe"><input_port name="limit" default="1.0"/></SubTree>
  </TreeNodesModel>
</root>
"""


def problems_of(files, name: str, text: str) -> list[str]:
    files.write(name, text)
    with pytest.raises(SourceError) as info:
        load_mission(files.root / name, registry=files.registry)
    return [str(p).replace(str(files.root) + "/", "") for p in info.value.problems]


def test_a_hand_written_btcpp_file_loads_with_every_supported_node(files):
    files.write("hand.xml", HAND)
    mission = load_mission(files.root / "hand.xml", registry=files.registry)
    assert (mission.name, mission.parameters) == ("MainTree", {"reach": 0.55, "tol": 2.5})
    assert mission.variables["phase"].default == "start"
    data = mission_data(mission)
    task = data["tree"]["sequence"]["children"][1]["sequence"]
    kinds = [next(iter(c)) for c in task["children"]]
    assert kinds == ["selector", "if_then_else", "timeout", "parallel", "failure_is_running",
                     "delay", "oneshot", "repeat"]
    assert task["children"][1]["if_then_else"]["then"] == {
        "subtree": {"id": "Probe", "name": "probe", "limit": "$tol"}}
    assert data["subtrees"]["Probe"]["parameters"]["limit"] == {"type": "number",
                                                                "default": 1.0}
    mission.build()


def test_xml_to_yaml_to_xml_gives_the_same_tree(files):
    files.write("hand.xml", HAND)
    first = load_mission(files.root / "hand.xml", registry=files.registry)
    files.write("again.yaml", yaml.safe_dump(mission_data(first), sort_keys=False))
    second = load_mission(files.root / "again.yaml", registry=files.registry)
    xml = mission_xml(second)
    assert rule_problems(xml) == []
    files.write("third.xml", xml)
    third = load_mission(files.root / "third.xml", registry=files.registry)
    assert mission_data(third) == mission_data(first)
    assert mission_xml(third) == xml


@pytest.mark.parametrize("path", sorted(TREES.rglob("*.yaml")),
                         ids=lambda p: p.relative_to(TREES).as_posix())
def test_every_tree_goes_to_xml_and_back_unchanged(tmp_path, path):
    mission = check_file(path)
    xml = mission_xml(mission)
    assert rule_problems(xml) == []
    (tmp_path / "m.xml").write_text(xml)
    back = check_file(tmp_path / "m.xml")
    assert mission_data(back) == mission_data(mission)


def test_bad_xml_is_refused_with_its_line(files):
    msgs = problems_of(files, "bad.xml", """<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <Sequence>
      <Cuont ticks="1"/>
      <Near limit="0.5"/>
      <Near limit_m="far"/>
      <Count ticks="{nope}"/>
      <WhileDoElse><IsSet/><Count/></WhileDoElse>
      <Inverter><IsSet/><IsSet/></Inverter>
      <Sequence _skipIf="true"><IsSet/></Sequence>
      <SubTree ID="Gone"/>
      <Script code="x = 1"/>
      <RunOnce><IsSet/></RunOnce>
    </Sequence>
  </BehaviorTree>
  <Metadata/>
</root>
""")
    assert msgs == [
        "bad.xml:4:7: at tree/sequence/Cuont: unknown node <Cuont>; did you mean 'Count'? "
        "(`joistbt behaviours` lists the leaves)",
        "bad.xml:5:7: at tree/sequence/Near: unknown parameter 'limit' of Near (expected: "
        "limit_m); did you mean 'limit_m'?",
        "bad.xml:6:7: at tree/sequence/Near: Near.limit_m: expected number, found the string "
        "'far'",
        "bad.xml:7:7: at tree/sequence/Count: blackboard key '{nope}': expected a mission "
        "parameter (a port of the main tree's model); joistbt reads blackboard keys only as "
        "parameters",
        "bad.xml:8:7: at tree/sequence/WhileDoElse: BehaviorTree.CPP's WhileDoElse has no "
        "joistbt equivalent (joistbt reads: Sequence, ReactiveSequence, Fallback, "
        "ReactiveFallback, Parallel, IfThenElse, Inverter, ForceSuccess, ForceFailure, "
        "KeepRunningUntilFailure, RetryUntilSuccessful, Repeat, Timeout, Delay, RunOnce, "
        "Sleep, Script, ScriptCondition, SubTree)",
        "bad.xml:9:7: at tree/sequence/inverter: the node 'Inverter' must have exactly 1 "
        "child, found 2",
        "bad.xml:10:7: at tree/sequence/sequence: attribute '_skipIf': joistbt has no pre- or "
        "post-conditions, nor automatic remapping (pass subtree arguments explicitly)",
        "bad.xml:11:7: at tree/sequence/Gone: unknown subtree 'Gone' (defined: none)",
        "bad.xml:12:7: at tree/sequence/set: Script code=\"x = 1\": joistbt reads only "
        "'@variable := value' (a mission variable and a literal or parameter)",
        "bad.xml:13:7: at tree/sequence/oneshot: RunOnce then_skip=\"true\" (the default) "
        "returns SKIPPED after the first run, which joistbt has no status for; write "
        "then_skip=\"false\"",
        "bad.xml:16:3: unknown element <Metadata> under <root> (expected: BehaviorTree, "
        "TreeNodesModel, include)",
    ]


@pytest.mark.parametrize("text, found", [
    ('<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY a "aaaa">]>\n<root/>',
     "bomb.xml:2:16: expected XML without a DOCTYPE, found one"),
    ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
     + "".join(f' <!ENTITY lol{i} "{"&lol" + str(i - 1) + ";" if i > 1 else "&lol;"}' * 10
               + '">\n' for i in range(1, 10)) + ']>\n<root>&lol9;</root>\n',
     "bomb.xml:2:16: expected XML without a DOCTYPE, found one"),
    ('<root BTCPP_format="4">\n  <x>&xxe;</x>\n</root>\n',
     "bomb.xml:2:6: XML syntax error: undefined entity"),
    ("<root>" + "<Sequence>" * 300 + "</Sequence>" * 300 + "</root>",
     "bomb.xml:1:1997: expected at most 200 levels of XML nesting, found deeper"),
    ('<root BTCPP_format="4"><BehaviorTree ID="a">',
     "bomb.xml:1:45: XML syntax error: no element found"),
])
def test_dangerous_xml_is_refused_before_anything_expands(files, text, found):
    start = time.perf_counter()
    msgs = problems_of(files, "bomb.xml", text)
    assert time.perf_counter() - start < 1.0
    assert len(msgs) == 1 and msgs[0].startswith(found), msgs


def test_an_external_entity_is_never_fetched(files, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP SECRET")
    text = (f'<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY x SYSTEM "file://{secret}">]>\n'
            '<root BTCPP_format="4"><BehaviorTree ID="m"><Say text="&x;"/></BehaviorTree></root>')
    msgs = problems_of(files, "xxe.xml", text)
    assert msgs == ["xxe.xml:2:16: expected XML without a DOCTYPE, found one (a DTD can declare "
                    "entities that expand without bound or fetch files; it is refused)"]
    assert "SECRET" not in " ".join(msgs)


def test_exports_refuse_what_btcpp_cannot_say(files):
    mission = files.load("m.yaml", """
        tree:
          sequence:
            memory: true
            children:
              - running_is_failure: {child: Count}
              - oneshot: {policy: on_successful_completion, child: Count}
    """)
    with pytest.raises(ExportError) as info:
        mission_xml(mission)
    assert str(info.value).splitlines() == [
        "cannot write BehaviorTree.CPP XML:",
        "at tree/sequence/running_is_failure: running_is_failure: BehaviorTree.CPP has no node "
        "that turns RUNNING into FAILURE",
        "at tree/sequence/oneshot: oneshot with policy on_successful_completion: "
        "BehaviorTree.CPP's RunOnce latches a failure too",
    ]


def test_convert_validate_and_dump_take_xml(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copytree(TREES, tmp_path / "missions")
    assert main(["convert", "missions/cross_joist.yaml", "cj.xml"]) == 0
    assert main(["validate", "cj.xml"]) == 0
    assert capsys.readouterr().out == "cj.xml: ok (mission 'cross_joist')\n"
    assert main(["convert", "cj.xml", "cj.yaml"]) == 0
    assert main(["convert", "cj.yaml", "cj2.xml"]) == 0
    assert (tmp_path / "cj2.xml").read_text() == (tmp_path / "cj.xml").read_text()
    assert main(["dump", "cj.xml", "--format", "ascii"]) == 0
    assert "CrossJoist" in capsys.readouterr().out
    assert main(["convert", "cj.xml", "cj.txt"]) == 2
    assert "cj.txt: expected a .yaml, .yml or .xml file to write" in capsys.readouterr().err
    assert main(["convert", "missions/lib/climb.yaml", "-", "--to", "xml"]) == 0
    assert capsys.readouterr().out.count("<BehaviorTree ID=") == 3


def test_each_fault_in_xml_is_reported_once(files):
    msgs = problems_of(files, "once.xml", """<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <Sequence>
      <Timeout msec="soon"><IsSet/></Timeout>
      <Timeout msec="{nope}"><IsSet/></Timeout>
      <Sleep msec="x"/>
      <Near limit_m="{reech}"/>
      <SubTree ID="S" r="far"/>
      <SubTree ID="S" r="{nope}"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="S">
    <Sequence>
      <Near limit_m="{@r}"/>
      <Near limit_m="{reach}"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <SubTree ID="M"><input_port name="reach" type="double" default="0.5"/></SubTree>
    <SubTree ID="S"><input_port name="r" type="double"/></SubTree>
  </TreeNodesModel>
</root>
""")
    key = "blackboard key '{%s}': expected a mission parameter (a port of the main tree's " \
          "model); joistbt reads blackboard keys only as parameters"
    assert msgs == [
        "once.xml:4:7: at tree/sequence/timeout: timeout.msec: expected integer, found the "
        "string 'soon'",
        f"once.xml:5:7: at tree/sequence/timeout: {key % 'nope'}",
        "once.xml:6:7: at tree/sequence/wait: wait.msec: expected integer, found the string 'x'",
        f"once.xml:7:7: at tree/sequence/Near: {key % 'reech'}; did you mean 'reach'?",
        "once.xml:8:7: at tree/sequence/S: S.r: expected number, found the string 'far'",
        f"once.xml:9:7: at tree/sequence/S: {key % 'nope'}",
        f"once.xml:14:7: at subtrees/S/sequence/Near: {key % '@r'} (this subtree's port 'r' "
        "is {r})",
        "once.xml:15:7: at subtrees/S/sequence/Near: blackboard key '{reach}': expected a port "
        "of this subtree's model (the mission parameter 'reach' is {@reach})",
    ]


@pytest.mark.parametrize("attrs, found", [
    ('ticks=" 3"', "Count.ticks: expected integer, found the string ' 3'"),
    ('ticks="+1"', "Count.ticks: expected integer, found the string '+1'"),
    ('ticks="1_000"', "Count.ticks: expected integer, found the string '1_000'"),
    ('ticks="2.5"', "Count.ticks: expected integer, found the string '2.5'"),
    ('ticks="0x10"', "Count.ticks: expected integer, found the string '0x10'"),
])
def test_a_literal_btcpp_would_read_otherwise_is_refused(files, attrs, found):
    """BT.CPP reads "1_000" as 1 and "2.5" as 2 for an int, refuses " 3" and "+1"; Python
    would read 1000, 3 and 1: each is refused rather than read differently."""
    msgs = problems_of(files, "lit.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                       f'  <BehaviorTree ID="M"><Count {attrs}/></BehaviorTree>\n</root>\n')
    assert msgs == [f"lit.xml:2:24: at tree/Count: {found}"]


def test_literals_are_read_as_btcpp_reads_them(files):
    files.write("ok.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                '  <BehaviorTree ID="M"><Sequence><Near limit_m="1e-1"/><Near limit_m=".5"/>'
                '<Near limit_m="2"/><RunOnce then_skip="False"><IsSet/></RunOnce>'
                '<Count ticks="-0" mode="up"/></Sequence></BehaviorTree>\n</root>\n')
    tree = mission_data(check_file(files.root / "ok.xml", registry=files.registry))["tree"]
    assert tree["sequence"]["children"] == [
        {"Near": {"limit_m": 0.1}}, {"Near": {"limit_m": 0.5}}, {"Near": {"limit_m": 2.0}},
        {"oneshot": {"child": "IsSet"}}, {"Count": {"ticks": 0, "mode": "up"}}]
    for text in ("1_0", "+1", " 1", "0x1", "1,5"):
        files.write("bad.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                    f'  <BehaviorTree ID="M"><Near limit_m="{text}"/></BehaviorTree>\n</root>\n')
        with pytest.raises(SourceError) as info:
            check_file(files.root / "bad.xml", registry=files.registry)
        assert [p.message for p in info.value.problems] == [
            f"at tree/Near: Near.limit_m: expected number, found the string '{text}'"]


def test_nothing_is_fetched_from_outside(files):
    """A DTD, an external entity, a parameter entity, an XInclude or an include naming a
    URL: each refused on its line, and the server they name never asked for anything."""
    import http.server
    import threading

    asked: list[str] = []

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            asked.append(self.path)
            self.send_response(404)
            self.end_headers()

        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_port}"
    tree = '<BehaviorTree ID="M"><IsSet/></BehaviorTree>'
    cases = {
        "dtd.xml": (f'<?xml version="1.0"?>\n<!DOCTYPE root SYSTEM "{url}/r.dtd">\n'
                    f'<root BTCPP_format="4">{tree}</root>\n', 2, "without a DOCTYPE"),
        "entity.xml": (f'<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY x SYSTEM "{url}/x">]>\n'
                       '<root BTCPP_format="4"><BehaviorTree ID="M"><Say text="&x;"/>'
                       "</BehaviorTree></root>\n", 2, "without a DOCTYPE"),
        "param.xml": (f'<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY % p SYSTEM "{url}/p">'
                      f' %p;]>\n<root BTCPP_format="4">{tree}</root>\n', 2, "without a DOCTYPE"),
        "xinclude.xml": ('<root BTCPP_format="4" main_tree_to_execute="M">\n  <BehaviorTree '
                         f'ID="M"><xi:include href="{url}/t.xml"/></BehaviorTree>\n</root>\n',
                         2, "unknown node <xi:include>"),
        "include.xml": (f'<root BTCPP_format="4">\n  <include path="{url}/lib.xml"/>\n  {tree}\n'
                        "</root>\n", 2, f"found the URL '{url}/lib.xml' (an include is a file; "
                        "nothing is fetched)"),
    }
    try:
        for name, (text, line, said) in cases.items():
            msgs = problems_of(files, name, text)
            assert msgs[0].startswith(f"{name}:{line}:") and said in msgs[0], msgs
    finally:
        server.shutdown()
        server.server_close()
    assert asked == []


def test_a_refused_tree_is_not_reported_again_where_it_is_used(files):
    msgs = problems_of(files, "m.xml", """<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M"><Sequence><SubTree ID="S"/><SubTree ID="T"/></Sequence></BehaviorTree>
  <BehaviorTree ID="S"><Frob/></BehaviorTree>
  <BehaviorTree ID="T"><IsSet/><IsSet/></BehaviorTree>
</root>
""")
    assert msgs == [
        "m.xml:3:24: at subtrees/S/Frob: unknown node <Frob> (`joistbt behaviours` lists the "
        "leaves)",
        "m.xml:4:3: the tag <BehaviorTree> with ID 'T' must have exactly 1 child, found 2",
    ]
    assert problems_of(files, "n.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                       '  <BehaviorTree ID="M"><Frob/></BehaviorTree>\n</root>\n') == [
        "n.xml:2:24: at tree/Frob: unknown node <Frob> (`joistbt behaviours` lists the leaves)"]

"""docs/missions.md's comparison with py_trees, BehaviorTree.CPP and Nav2, cell by cell:
py_trees' claims against the installed py_trees (its API and XML parser), BT.CPP's
against what BT.CPP 4.10 itself registered and did, Nav2's against its recorded sources,
and the semantics table's py_trees column against py_trees' own nodes."""

from __future__ import annotations

import inspect
import json
import re
import textwrap
import time
from pathlib import Path
from typing import ClassVar

import py_trees
import pytest
from btcpp_rules import BUILTIN_KINDS
from py_trees.common import Status
from py_trees.parsers import behaviour_tree_xml as ptxml

from joistbt.behaviours import registry as registry_module
from joistbt.behaviours.base import Condition
from joistbt.errors import SourceError
from joistbt.mission import check_file

DATA = Path(__file__).parent / "data"
DOC = (Path(__file__).resolve().parents[2] / "docs" / "missions.md").read_text()
SECTION = DOC.split("## Compared with py_trees, BehaviorTree.CPP and Nav2")[1].split("\n## ")[0]
COLUMNS = ["joistbt", "py_trees", "py_trees XML", "BT.CPP", "Nav2"]
ROWS = {m.group(1): dict(zip(COLUMNS, (c.strip() for c in m.group(2).split(" | ")),
                             strict=True))
        for m in re.finditer(r"^\| ([a-z][^|]*?) \| (.*) \|$", SECTION, re.M)
        if m.group(1) != "feature"}
FACTS = json.loads((DATA / "btcpp_facts.json").read_text())["facts"]
CASES = json.loads((DATA / "btcpp_rule_cases.json").read_text())["cases"]
NAV2 = json.loads((DATA / "nav2_facts.json").read_text())


def names_in(cell: str) -> set[str]:
    """The node names a cell lists ("Switch2 to Switch6" is the five of them)."""
    cell = re.sub(r"Switch(\d) to Switch(\d)",
                  lambda m: ", ".join(f"Switch{i}" for i in range(int(m[1]), int(m[2]) + 1)),
                  cell)
    return set(re.findall(r"\b[A-Z][A-Za-z0-9]+\b", cell))


def test_the_table_has_every_row():
    assert list(ROWS) == ["authoring", "what leaves can be", "composites", "decorators",
                          "built-in leaves", "checked before anything is built", "errors",
                          "subtrees", "includes", "parameters", "schema", "dumps",
                          "round trip", "runs on"]
    assert py_trees.version.__version__.startswith("2.6")
    assert "py_trees 2.6" in SECTION and "BehaviorTree.CPP 4.10" in SECTION
    assert f"`nav2_behavior_tree` {NAV2['nav2_behavior_tree']}" in SECTION
    assert f"navigation2 commit {NAV2['source'].split()[1][:10]}" in SECTION


# -- BehaviorTree.CPP: its own registry and behaviour, as recorded -------------------------

def test_btcpp_node_lists_are_btcpp_s_own():
    kinds = BUILTIN_KINDS
    assert names_in(ROWS["composites"]["BT.CPP"]) == {n for n, k in kinds.items()
                                                      if k == "Control"}
    assert names_in(ROWS["decorators"]["BT.CPP"]) == {n for n, k in kinds.items()
                                                      if k == "Decorator"}
    assert names_in(ROWS["built-in leaves"]["BT.CPP"]) == {n for n, k in kinds.items()
                                                           if k in ("Action", "Condition")}


def test_btcpp_behaviour_as_recorded():
    # includes relative to the file, and _autoremap sharing the parent's blackboard
    assert FACTS["include and _autoremap"] == "SUCCESS, trees 3"
    # VerifyXML: an exception with the line, the first problem only
    assert FACTS["VerifyXML with two unknown nodes"] == \
        "refused: Error at line 4: -> Node not recognized: Atc"
    assert "<xs:schema" in FACTS["writeTreeXSD"]
    assert "<TreeNodesModel>" in FACTS["writeTreeNodesModelXML"]
    written = FACTS["WriteTreeToXML"]  # the tree was <Inverter><AlwaysFailure/></Inverter>
    assert '<Inverter name="Inverter">' in written and '<AlwaysFailure name="AlwaysFailure"/>' \
        in written
    assert FACTS["Groot2"] == "behaviortree_cpp/loggers/groot2_publisher.h"
    # refused before any tree is created; the line is of BT.CPP's re-printed copy of the
    # text (one line here, three once re-printed)
    assert FACTS["registering a file with an unknown node"] == \
        "refused: Error at line 3: -> Node not recognized: Atc"
    assert any("factory_.registerFromPlugin" in line  # BT.CPP's factory loads plugins
               for line in NAV2["evidence"]["nodes come from plugin libraries"])
    # structure refused when the file is registered, values when a node is created
    assert CASES["R5 unknown node"].startswith("FAIL Error at line 4: -> Node not recognized")
    assert CASES["R7 double None"].startswith('FAIL The port with name "d" and value "None" '
                                              "can not be converted")
    # a subtree model's port: a default, but no type (an int literal stays an int)
    assert CASES["R11 int literal into a double port"].startswith(
        "FAIL The creation of the tree failed because the port [x] was initially created "
        "with type [int]")
    for cell, words in [(ROWS["errors"]["BT.CPP"], ["Error at line N", "first problem only",
                                                   "re-printed"]),
                        (ROWS["schema"]["BT.CPP"], ["writeTreeXSD"]),
                        (ROWS["round trip"]["BT.CPP"], ["WriteTreeToXML", "instance name"]),
                        (ROWS["includes"]["BT.CPP"], ["<include path>"]),
                        (ROWS["subtrees"]["BT.CPP"], ["_autoremap", "no type"])]:
        assert all(w in cell for w in words), (cell, words)


# -- Nav2: its sources, as recorded ------------------------------------------------------

def test_nav2_node_lists_are_nav2_s_own():
    nodes = NAV2["nodes"]
    assert names_in(ROWS["composites"]["Nav2"]) - {"BT", "CPP"} == set(nodes["Control"])
    assert names_in(ROWS["decorators"]["Nav2"]) - {"BT", "CPP"} == set(nodes["Decorator"])
    assert f"{len(nodes['Action'])} actions and {len(nodes['Condition'])} conditions" in \
        ROWS["built-in leaves"]["Nav2"]


def test_nav2_claims_rest_on_its_sources():
    evidence = NAV2["evidence"]
    for statement, lines in evidence.items():
        assert lines, statement  # the source line each statement rests on was found
    assert "plugin_lib_names" in ROWS["what leaves can be"]["Nav2"]
    assert evidence["plugin_lib_names, a ROS parameter, adds libraries"][0].startswith(
        "nav2_bt_navigator/src/bt_navigator.cpp")  # a C++ ROS 2 node: the BT navigator
    assert "the BT navigator" in ROWS["runs on"]["Nav2"]
    assert "Groot2 monitoring" in ROWS["dumps"]["Nav2"]
    assert "nav2_tree_nodes.xml" in ROWS["schema"]["Nav2"]


# -- py_trees 2.6's API -------------------------------------------------------------------

def test_py_trees_composites_and_what_they_require():
    assert names_in(ROWS["composites"]["py_trees"]) == {
        n for n, c in inspect.getmembers(py_trees.composites, inspect.isclass)
        if c.__module__ == "py_trees.composites" and n != "Composite"}
    for cls in (py_trees.composites.Sequence, py_trees.composites.Selector):
        assert inspect.signature(cls).parameters["memory"].default is inspect.Parameter.empty
    assert inspect.signature(py_trees.composites.Parallel).parameters["policy"].default is \
        inspect.Parameter.empty
    with pytest.raises(TypeError):  # checked by the constructor, nothing before
        py_trees.composites.Sequence("s")  # type: ignore[call-arg]


def test_py_trees_decorators_and_leaves():
    decorators = {n for n, c in inspect.getmembers(py_trees.decorators, inspect.isclass)
                  if c.__module__ == "py_trees.decorators" and n != "Decorator"}
    assert names_in(ROWS["decorators"]["py_trees"]) == decorators
    assert names_in(ROWS["built-in leaves"]["py_trees"]) <= \
        set(dir(py_trees.behaviours)) | {"Timer"}
    assert py_trees.timers.Timer
    for name in ("ascii_tree", "unicode_tree", "dot_tree", "render_dot_tree", "xhtml_tree"):
        assert callable(getattr(py_trees.display, name))
    assert not [m for m in dir(py_trees) if "schema" in m.lower()]
    assert not [n for n in dir(py_trees.composites) + dir(py_trees.decorators)
                if "subtree" in n.lower()]  # a subtree is a Python function's result


# -- py_trees 2.6's XML parser ------------------------------------------------------------

class Leaf(py_trees.ports.PortsMixin, py_trees.behaviour.Behaviour):
    """A PortsMixin leaf that records its construction."""

    INPUT_PORTS: ClassVar = {"value": py_trees.ports.PortInformation(data_type=str,
                                                                   required=False)}
    OUTPUT_PORTS: ClassVar[dict] = {}
    built: ClassVar[list[str]] = []

    def __init__(self, name: str, **kwargs):
        super().__init__(name=name, **kwargs)
        Leaf.built.append(name)

    def update(self) -> Status:
        return Status.SUCCESS


def parse(tmp_path: Path, body: str, **kwargs) -> py_trees.behaviour.Behaviour:
    path = tmp_path / "tree.xml"
    path.write_text(textwrap.dedent(body))
    return ptxml.parse_behaviour_tree_xml(str(path), node_registry={"Leaf": Leaf}, **kwargs)


def test_py_trees_xml_defaults_and_case(tmp_path):
    root = parse(tmp_path, """
        <root main_tree_to_execute="M"><BehaviorTree ID="M">
          <SEQUENCE><Fallback><Leaf/></Fallback><parallel><Leaf/></parallel></SEQUENCE>
        </BehaviorTree></root>""")
    assert isinstance(root, py_trees.composites.Sequence) and root.memory
    selector, parallel = root.children
    assert isinstance(selector, py_trees.composites.Selector) and selector.memory
    assert isinstance(parallel.policy, py_trees.common.ParallelPolicy.SuccessOnOne)
    assert set(ptxml.DECORATOR_NODES) == {
        n.lower() for n in names_in(ROWS["decorators"]["py_trees"])}
    assert py_trees.ports.get_ports_registry().keys() <= {"Leaf"}  # no leaves of its own


def test_py_trees_xml_builds_as_it_reads_and_stops_at_the_first_error(tmp_path):
    Leaf.built.clear()
    with pytest.raises(ValueError, match="Unsupported tag 'Frist'") as info:
        parse(tmp_path, """
            <root main_tree_to_execute="M"><BehaviorTree ID="M">
              <Sequence><Leaf name="made"/><Frist/><Second/></Sequence>
            </BehaviorTree></root>""")
    assert "Second" not in str(info.value)
    assert Leaf.built == ["made"]  # built before the error was met
    with pytest.raises(ValueError, match="must have exactly one child"):
        parse(tmp_path, '<root main_tree_to_execute="M"><BehaviorTree ID="M"><Inverter>'
                        "<Leaf/><Leaf/></Inverter></BehaviorTree></root>")
    with pytest.raises(ptxml.XMLParserError, match="unexpected keyword argument 'bogus'"):
        parse(tmp_path, '<root main_tree_to_execute="M"><BehaviorTree ID="M"><Timeout '
                        'bogus="1"><Leaf/></Timeout></BehaviorTree></root>')
    with pytest.raises(AssertionError):
        parse(tmp_path, '<root main_tree_to_execute="M"><BehaviorTree ID="M"><Leaf/><Leaf/>'
                        "</BehaviorTree></root>")


def test_py_trees_xml_subtrees_includes_and_input_mappings(tmp_path):
    (tmp_path / "a.xml").write_text('<root><BehaviorTree ID="A"><Leaf value="{v}"/>'
                                    "</BehaviorTree></root>")
    (tmp_path / "b.xml").write_text('<root><BehaviorTree ID="B"><Leaf/></BehaviorTree></root>')
    body = """
        <root main_tree_to_execute="M">
          <Import src="a.xml"/><Include file="b.xml"/>
          <BehaviorTree ID="M" x="one">
            <Sequence>
              <SubTree ID="A" name="first" v="{x}"/><SubTree ID="B" name="second"/>
            </Sequence>
          </BehaviorTree>
        </root>"""
    for mappings, value in ((None, "one"), ({"x": "two"}, "two")):
        root = parse(tmp_path, body, input_mappings=mappings)
        first, second = root.children
        assert (first._subtree_namespace, second._subtree_namespace) == ("/first", "/second")
        root.setup_with_descendants()
        assert first.get_input("value") == value  # {v} -> {x}, the main tree's, or the mapping
    writers = [n for n in dir(ptxml) if re.search(r"write|dump|serial|to_xml", n, re.I)]
    assert writers == []  # it reads XML and writes none


# -- the semantics table's py_trees column: py_trees' own nodes ---------------------------

class Scripted(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, statuses: str) -> None:
        super().__init__(name)
        self.statuses, self.ticks = statuses, 0

    def update(self) -> Status:
        self.ticks += 1
        s = self.statuses[min(self.ticks, len(self.statuses)) - 1]
        return {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}[s]


def tick(root: py_trees.behaviour.Behaviour, times: int = 1) -> Status:
    for _ in range(times):
        root.tick_once()
    return root.status


def test_py_trees_retry_and_repeat_wait_for_the_next_tick():
    child = Scripted("c", "F")
    retry = py_trees.decorators.Retry("r", child, num_failures=3)
    assert (tick(retry), child.ticks) == (Status.RUNNING, 1)  # not tried again in the tick
    child = Scripted("c", "S")
    repeat = py_trees.decorators.Repeat("r", child, num_success=3)
    assert (tick(repeat), child.ticks) == (Status.RUNNING, 1)
    child = Scripted("c", "F")
    assert tick(py_trees.decorators.FailureIsRunning("f", child)) == Status.RUNNING


def test_py_trees_timeout_ticks_the_child_first_on_time_monotonic(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(time, "monotonic", lambda: now[0])
    child = Scripted("c", "R")
    timeout = py_trees.decorators.Timeout("t", child, duration=1.0)
    assert tick(timeout) == Status.RUNNING
    now[0] = 102.0  # past the deadline: the child is ticked, then the timeout fails
    assert (tick(timeout), child.ticks) == (Status.FAILURE, 2)


def test_py_trees_parallel_ticks_every_child_and_re_ticks_finished_ones():
    done, running = Scripted("done", "S"), Scripted("running", "R")
    parallel = py_trees.composites.Parallel(
        "p", policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False),
        children=[done, running])
    assert tick(parallel, 2) == Status.RUNNING
    assert (done.ticks, running.ticks) == (2, 2)  # the finished child ticked again
    done, running = Scripted("done", "S"), Scripted("running", "R")
    parallel = py_trees.composites.Parallel(
        "p", policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True),
        children=[done, running])
    tick(parallel, 2)
    assert (done.ticks, running.ticks) == (1, 2)  # unless synchronised
    first, second = Scripted("first", "S"), Scripted("second", "F")
    parallel = py_trees.composites.Parallel(
        "p", policy=py_trees.common.ParallelPolicy.SuccessOnOne(), children=[first, second])
    assert tick(parallel) == Status.FAILURE  # decided after ticking all: a failure wins
    assert second.ticks == 1


def test_py_trees_timer_is_a_wait_on_time_time(monkeypatch):
    now = [50.0]
    monkeypatch.setattr(time, "time", lambda: now[0])
    timer = py_trees.timers.Timer("w", duration=0.5)
    assert tick(timer) == Status.RUNNING
    now[0] = 51.0
    assert tick(timer) == Status.SUCCESS


def test_joistbt_oneshot_is_py_trees_oneshot_on_completion():
    """The semantics table: joistbt's oneshot (BT.CPP's RunOnce) ticks as py_trees'
    OneShot(ON_COMPLETION), through every child script and halt between ticks tried."""
    import itertools

    from joistbt.mission.nodes import RunOnce

    def run(make, script, plan):
        child = Scripted("c", script)
        node, seen = make(child), []
        for step in plan:
            if step == "halt":
                node.stop(Status.INVALID)
            else:
                node.tick_once()
            seen.append(node.status)
        return seen, child.ticks

    ours = lambda c: RunOnce("o", c)  # noqa: E731
    theirs = lambda c: py_trees.decorators.OneShot(  # noqa: E731
        "o", c, policy=py_trees.common.OneShotPolicy.ON_COMPLETION)
    for script in ("S", "F", "RS", "RF", "RRS", "RRF", "RSF", "FS"):
        for plan in itertools.product(("tick", "halt"), repeat=5):
            assert run(ours, script, plan) == run(theirs, script, plan), (script, plan)


def test_what_py_trees_has_no_node_for():
    classes = {n for m in (py_trees.composites, py_trees.decorators, py_trees.behaviours,
                           py_trees.timers) for n, _ in inspect.getmembers(m, inspect.isclass)}
    assert not classes & {"IfThenElse", "Delay", "SubTree", "Subtree"}
    assert {"SetBlackboardVariable", "CheckBlackboardVariableValue"} <= classes


def test_py_trees_oneshot_on_completion_latches_either_result():
    child = Scripted("c", "FS")
    once = py_trees.decorators.OneShot("o", child,
                                       policy=py_trees.common.OneShotPolicy.ON_COMPLETION)
    assert tick(once, 3) == Status.FAILURE and child.ticks == 1


# -- joistbt: plug-ins, and what its smaller format refuses in XML ------------------------

class PlugInLeaf(Condition):
    """A leaf a plug-in package adds."""

    def check(self) -> bool:
        return True


def test_a_plug_in_s_leaves_come_from_its_entry_point(monkeypatch):
    class EntryPoint:
        name = "PlugInLeaf"

        def load(self):
            return PlugInLeaf

    own = registry_module.Registry()
    for spec in registry_module.default_registry():  # joistbt's own leaves, loaded once
        own.add(spec.cls, spec.name)
    monkeypatch.setattr(registry_module, "_loaded", False)  # as in a fresh process
    monkeypatch.setattr(registry_module, "_DEFAULT", own)
    monkeypatch.setattr(registry_module, "entry_points",
                        lambda group: [EntryPoint()] if group == "joistbt.behaviours" else [])
    reg = registry_module.default_registry()
    assert "PlugInLeaf" in reg and "JoistWithin" in reg
    assert registry_module.ENTRY_POINT_GROUP == "joistbt.behaviours"


@pytest.mark.parametrize("xml, said", [
    ('<Script code="@phase := @phase + 1"/>', "expected a literal or a parameter after ':='"),
    ('<IsSet _while="true"/>', "joistbt has no pre- or post-conditions"),
    ('<SubTree ID="S" _autoremap="true"/>', "nor automatic remapping"),
])
def test_the_xml_import_refuses_what_joistbt_lacks(files, xml, said):
    files.write("m.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                f'  <BehaviorTree ID="M"><Sequence>{xml}</Sequence></BehaviorTree>\n'
                '  <BehaviorTree ID="S"><IsSet/></BehaviorTree>\n'
                '  <TreeNodesModel><SubTree ID="M"><inout_port name="phase" type="std::string" '
                'default="a"/></SubTree></TreeNodesModel>\n</root>\n')
    with pytest.raises(SourceError) as info:
        check_file(files.root / "m.xml", registry=files.registry)
    assert [p.mark.line for p in info.value.problems] == [2]
    assert said in info.value.problems[0].message


def test_the_xml_import_refuses_output_ports(files):
    files.write("m.xml", '<root BTCPP_format="4" main_tree_to_execute="M">\n'
                '  <BehaviorTree ID="M"><SubTree ID="S"/></BehaviorTree>\n'
                '  <BehaviorTree ID="S"><IsSet/></BehaviorTree>\n'
                '  <TreeNodesModel>\n    <SubTree ID="S"><output_port name="out"/></SubTree>\n'
                "  </TreeNodesModel>\n</root>\n")
    with pytest.raises(SourceError) as info:
        check_file(files.root / "m.xml", registry=files.registry)
    assert [str(p).split(": ", 1)[1] for p in info.value.problems] == [
        "output_port 'out' of subtree 'S': joistbt subtrees take inputs only"]
    assert info.value.problems[0].mark.line == 5

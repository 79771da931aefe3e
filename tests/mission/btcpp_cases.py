"""Small BehaviorTree.CPP XML files, each breaking one rule of btcpp_rules.py (or none).

Each case is a change to one valid file, the rule ``rule_problems`` must report for it
("" for a file that keeps every rule) and whether BT.CPP itself refuses it: what BT.CPP
4.10 said of each (``btcpp_check/check_all.py --record-cases``, loading it with dummy
leaves as ``check_export`` does) is kept in ``data/btcpp_rule_cases.json``, and
``test_btcpp_rules.py`` checks the rules against it on every run. A case BT.CPP loads
but the rules refuse is one where the rules are stricter than BT.CPP, on purpose.
"""

from __future__ import annotations

BASE = """<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <Sequence>
      BODY
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="S">
    <Act d="{x}"/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Act">
      <input_port name="d" type="double" default="1.0"/>
      <input_port name="n" type="int" default="1"/>
      <input_port name="u" type="unsigned int" default="1"/>
      <input_port name="b" type="bool" default="true"/>
      <input_port name="s" type="std::string" default="x"/>
    </Action>
    <Condition ID="Cond"/>
    <SubTree ID="M">
      <input_port name="p" type="double" default="0.5"/>
      <input_port name="k" type="int" default="2"/>
      <input_port name="t" type="std::string" default="a"/>
      <inout_port name="v" type="std::string" default="idle"/>
    </SubTree>
    <SubTree ID="S">
      <input_port name="x" type="double"/>
    </SubTree>MODELS
  </TreeNodesModel>
</root>
"""
BODY = '<Act/>\n      <SubTree ID="S" x="2.0"/>'

# name: (rule the rules report, "" for none; {placeholder or text: replacement})
CASES: dict[str, tuple[str, dict[str, str]]] = {
    "valid": ("", {}),
    "valid: every port given": ("", {"<Act/>": '<Act d="-1.5e3" n="-7" u="4294967295" '
                                              'b="False" s="{@t}"/>'}),
    "valid: parameters and literals into a subtree": ("", {
        '<SubTree ID="S" x="2.0"/>': '<SubTree ID="S" name="a" x="{@p}"/>\n      '
                                     '<SubTree ID="S" name="b" x="1e3"/>'}),
    "valid: scripts": ("", {"<Act/>": "<Script code=\"@v := 'busy'\"/>\n      "
                                      "<ScriptCondition code=\"@v == 'busy'\"/>"}),
    "R1 main tree is no tree": ("R1", {'main_tree_to_execute="M"': 'main_tree_to_execute="X"'}),
    "R1 format 3 (stricter)": ("R1", {'BTCPP_format="4"': 'BTCPP_format="3"'}),
    "R2 port name starts with a digit": ("R2", {'name="d"': 'name="1d"'}),
    "R2 port named name": ("R2", {'name="s"': 'name="name"'}),
    "R2 leaf model named as a built-in": ("R2", {"MODELS": '\n    <Action ID="Sequence"/>'}),
    "R2 leaf default that is no double": ("R2", {'default="1.0"': 'default="None"'}),
    "R3 tree ID root": ("R3", {'ID="S"': 'ID="root"'}),
    "R3 tree ID with a space": ("R3", {'ID="S"': 'ID="a b"'}),
    "R3 tree ID of a registered node": ("R3", {'<BehaviorTree ID="S">': '<BehaviorTree ID="Act">',
                                               '<SubTree ID="S" x': '<SubTree ID="Act" x'}),
    "R4 tree with two children": ("R4", {'<Act d="{x}"/>': '<Act d="{x}"/><Cond/>'}),
    "R4 SubTree of no tree": ("R4", {'<SubTree ID="S" x="2.0"/>': '<SubTree ID="Gone"/>'}),
    "R5 unknown node": ("R5", {"<Act/>": "<Atc/>"}),
    "R5 decorator with two children": ("R5", {"<Act/>": "<Inverter><Cond/><Cond/></Inverter>"}),
    "R5 IfThenElse with one child": ("R5", {"<Act/>": "<IfThenElse><Cond/></IfThenElse>"}),
    "R5 leaf with a child": ("R5", {"<Act/>": "<Act><Cond/></Act>"}),
    "R6 subtree that calls itself": ("R6", {'<Act d="{x}"/>': '<SubTree ID="S" x="{x}"/>'}),
    "R7 attribute that is no port": ("R7", {"<Act/>": '<Act dd="1.0"/>'}),
    "R7 double with a leading space": ("R7", {"<Act/>": '<Act d=" 1.0"/>'}),
    "R7 int with a plus sign": ("R7", {"<Act/>": '<Act n="+1"/>'}),
    "R7 int beyond 32 bits": ("R7", {"<Act/>": '<Act n="99999999999"/>'}),
    "R7 int 2.5, which BT.CPP reads as 2 (stricter)": ("R7", {"<Act/>": '<Act n="2.5"/>'}),
    "R7 negative unsigned": ("R7", {"<Act/>": '<Act u="-1"/>'}),
    "R7 bool yes": ("R7", {"<Act/>": '<Act b="yes"/>'}),
    "R7 double None": ("R7", {"<Act/>": '<Act d="None"/>'}),
    "R7 Timeout without msec": ("R7", {"<Act/>": "<Timeout><Act/></Timeout>"}),
    "R8 undeclared root entry": ("R8", {"<Act/>": '<Act d="{@nope}"/>'}),
    "R8 key that is no port of the subtree": ("R8", {'<Act d="{x}"/>': '<Act d="{y}"/>'}),
    "R8 root entry without a default": ("R8", {'name="p" type="double" default="0.5"':
                                               'name="p" type="double"',
                                               "<Act/>": '<Act d="{@p}"/>'}),
    "R8 one key, two types": ("R8", {"<Act/>": '<Act d="{@p}" n="{@p}"/>'}),
    "R9 mandatory subtree port not given": ("R9", {'<SubTree ID="S" x="2.0"/>':
                                                   '<SubTree ID="S"/>'}),
    "R9 an empty default is none": ("R9", {'<input_port name="x" type="double"/>':
                                           '<input_port name="x" type="double" default=""/>',
                                           '<SubTree ID="S" x="2.0"/>': '<SubTree ID="S"/>'}),
    "R10 two calls with one name": ("R10", {'<SubTree ID="S" x="2.0"/>':
                                            '<SubTree ID="S" name="a" x="2.0"/>\n      '
                                            '<SubTree ID="S" name="a" x="3.0"/>'}),
    "R10 a call named nothing": ("R10", {'<SubTree ID="S" x="2.0"/>':
                                         '<SubTree ID="S" name="" x="2.0"/>'}),
    "R11 int literal into a double port": ("R11", {'<SubTree ID="S" x="2.0"/>':
                                                   '<SubTree ID="S" x="2"/>'}),
    "R11 string literal into a double port": ("R11", {'<SubTree ID="S" x="2.0"/>':
                                                      '<SubTree ID="S" x="abc"/>'}),
    "R11 int parameter into a double port": ("R11", {'<SubTree ID="S" x="2.0"/>':
                                                     '<SubTree ID="S" x="{@k}"/>'}),
    "R11 double parameter into a string port": ("R11", {"<Act/>": '<Act s="{@p}"/>'}),
    "R12 a number into a string variable": ("R12", {"<Act/>": '<Script code="@v := 2"/>'}),
    "R12 script that is no assignment": ("R12", {"<Act/>": '<Script code="@v = = 1"/>'}),
    "R12 undeclared variable (stricter)": ("R12", {"<Act/>": "<Script code=\"@w := 'a'\"/>"}),
}


def case_xml(name: str) -> str:
    """The file of a case: BASE with BODY, then the case's replacements, each used once."""
    text = BASE.replace("BODY", BODY)
    for old, new in CASES[name][1].items():
        assert old in text, (name, old)
        text = text.replace(old, new, 1)
    return text.replace("MODELS", "")

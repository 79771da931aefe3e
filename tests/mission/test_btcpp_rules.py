"""btcpp_rules.py against what BehaviorTree.CPP 4.10 itself did: its built-in nodes, and
its verdict on each rule case of btcpp_cases.py (both recorded with btcpp_check/)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from btcpp_cases import CASES, case_xml
from btcpp_rules import BTCPP_VERSION, BUILTIN_KINDS, BUILTIN_PORTS, rule_problems

from joistbt.mission.btcpp import EXPORT_TABLE
from joistbt.mission.names import BTCPP_BUILTIN_NODES
from joistbt.mission.xmlimport import SUPPORTED

RECORD = json.loads((Path(__file__).parent / "data" / "btcpp_rule_cases.json").read_text())


def test_the_records_are_of_one_btcpp_version():
    assert RECORD["recorded_with"] == f"BehaviorTree.CPP {BTCPP_VERSION}" == \
        "BehaviorTree.CPP 4.10.0"


def test_joistbt_knows_every_node_btcpp_registers():
    # the names a tree may not take, and the nodes the XML import names as BT.CPP's own
    assert set(BUILTIN_KINDS) <= BTCPP_BUILTIN_NODES
    assert BTCPP_BUILTIN_NODES - set(BUILTIN_KINDS) == {"SequenceStar"}  # BT.CPP 3's name
    assert set(SUPPORTED) <= set(BUILTIN_KINDS)
    assert set(EXPORT_TABLE.values()) <= set(BUILTIN_KINDS)


def test_the_ports_the_export_writes_are_btcpp_s():
    assert BUILTIN_PORTS["Parallel"] == {"success_count": "int", "failure_count": "int"}
    assert BUILTIN_PORTS["RetryUntilSuccessful"] == {"num_attempts": "int"}
    assert BUILTIN_PORTS["Repeat"] == {"num_cycles": "int"}
    assert BUILTIN_PORTS["Timeout"] == {"msec": "unsigned int"}
    assert BUILTIN_PORTS["Delay"] == {"delay_msec": "unsigned int"}
    assert BUILTIN_PORTS["Sleep"] == {"msec": "unsigned int"}
    assert BUILTIN_PORTS["RunOnce"] == {"then_skip": "bool"}
    assert set(BUILTIN_PORTS["Script"]) == set(BUILTIN_PORTS["ScriptCondition"]) == {"code"}


def test_every_case_is_recorded():
    assert set(RECORD["cases"]) == set(CASES)


@pytest.mark.parametrize("name", list(CASES))
def test_the_rules_refuse_what_btcpp_refuses(name):
    rule, _ = CASES[name]
    verdict = RECORD["cases"][name]
    found = {p.split(": ")[1] for p in rule_problems(case_xml(name))}
    if not rule:
        assert verdict.startswith("OK"), verdict
        assert found == set()
        return
    assert rule in found, (found, verdict)
    if "(stricter)" in name:
        assert verdict.startswith("OK"), verdict  # BT.CPP loads it; the rules do not
    else:
        assert verdict.startswith("FAIL"), verdict

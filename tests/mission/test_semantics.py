"""joistbt ticks every exported node as BehaviorTree.CPP does: replayed against traces that
BehaviorTree.CPP 4.10 itself recorded (tests/mission/btcpp_trace.py --record)."""

from __future__ import annotations

import json
from pathlib import Path

import btcpp_trace
import pytest

RECORD = json.loads((Path(__file__).parent / "data" / "btcpp_traces.json").read_text())


def test_the_record_covers_every_node_that_exports():
    assert RECORD["recorded_with"].startswith("BehaviorTree.CPP 4.")
    text = json.dumps([c["mission"] for c in RECORD["cases"]])
    for kind in ("sequence", "selector", "parallel", "if_then_else", "subtree", "inverter",
                 "retry", "repeat", "failure_is_success", "success_is_failure",
                 "success_is_running", "failure_is_running", "oneshot", '"memory": false',
                 '"memory": true'):
        assert kind in text, kind
    assert sum(len(c["btcpp"]) for c in RECORD["cases"]) > 2000


def test_joistbt_ticks_as_behaviortree_cpp_recorded(tmp_path):
    differ = []
    for i, case in enumerate(RECORD["cases"]):
        ours = btcpp_trace.joistbt_trace(case, tmp_path)
        if ours != case["btcpp"]:
            differ.append((i, ours, case["btcpp"]))
    assert differ == [], differ[:1]


@pytest.mark.parametrize("script, trace", [
    ({"a1": ["R", "F", "R", "F"]},  # a Retry re-runs a child that failed after RUNNING
     ["1 a1 start R", "2 a1 run F", "2 a1 start R", "3 a1 run F", "end 3 F"]),
    ({"a1": ["F"]},  # one that failed in the tick it started: next tick
     ["1 a1 start F", "2 a1 start F", "end 2 F"]),
])
def test_retry_as_behaviortree_cpp_retries(tmp_path, script, trace):
    case = {"mission": {"name": "t", "tree": {"retry": {"attempts": 2, "child": {
        "Act": {"name": "a1"}}}}}, "script": script}
    assert btcpp_trace.joistbt_trace(case, tmp_path) == trace

"""Property: for random valid trees, YAML -> XML -> YAML is the identity, and so is YAML ->
normal YAML -> YAML; every export keeps BT.CPP's rules (btcpp_rules.py)."""

from __future__ import annotations

import yaml
from btcpp_rules import rule_problems
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_leaves import make_registry

from joistbt.mission import check_file
from joistbt.mission.btcpp import mission_xml
from joistbt.mission.normal import mission_data, mission_yaml

NAMES = st.text("ABCdef_ <&>\"'.:", min_size=1, max_size=8).filter(str.strip)
CONDITIONS = st.one_of(
    st.just("IsSet"),
    st.builds(lambda v: {"Near": {"limit_m": v}}, st.floats(0.0, 3.0, allow_nan=False)),
    st.just({"Near": {"limit_m": "$reach"}}),
    st.builds(lambda v: {"check": {"variable": "phase", "equals": v}},
              st.sampled_from(["idle", "busy"])),
)
LEAVES = st.one_of(
    CONDITIONS,
    st.builds(lambda t, m: {"Count": {"ticks": t, "mode": m}}, st.integers(0, 1000),
              st.sampled_from(["up", "down", "$mode"])),
    st.builds(lambda s, n: {"Say": {"name": n, "text": s}},
              st.text("abc xyz<&", min_size=1, max_size=8).filter(str.strip), NAMES),
    st.builds(lambda ms: {"wait": {"msec": ms}}, st.integers(0, 5000)),
    st.builds(lambda v: {"set": {"variable": "phase", "value": v}},
              st.sampled_from(["idle", "busy"])),
    st.builds(lambda r, n: {"subtree": {"id": "part", "name": n, "r": r}},
              st.floats(0.0, 3.0, allow_nan=False), NAMES),
    st.just({"subtree": "part"}),
    st.just({"subtree": {"id": "part", "r": "$reach"}}),
)


def _composite(children):
    n = len(children)
    counts = st.integers(-n, n).filter(lambda c: c != 0)
    return st.one_of(
        st.builds(lambda m, k: {k: {"memory": m, "children": children}}, st.booleans(),
                  st.sampled_from(["sequence", "selector"])),
        st.builds(lambda s, f: {"parallel": {"success_count": s, "failure_count": f,
                                             "children": children}}, counts, counts),
    )


def _decorate(child):
    return st.one_of(
        st.just({"inverter": {"child": child}}),
        st.builds(lambda n: {"retry": {"attempts": n, "child": child}}, st.integers(1, 9)),
        st.builds(lambda n: {"repeat": {"count": n, "child": child}}, st.integers(1, 9)),
        st.builds(lambda d: {"timeout": {"msec": d, "child": child}}, st.integers(1, 10**6)),
        st.builds(lambda d: {"delay": {"msec": d, "child": child}}, st.integers(1, 10**6)),
        st.just({"oneshot": {"child": child}}),
        st.sampled_from(["failure_is_success", "success_is_failure", "success_is_running",
                         "failure_is_running"]).map(lambda k: {k: {"child": child}}),
        st.builds(lambda c, e: {"if_then_else": {"condition": c, "then": child, "else": e}},
                  CONDITIONS, LEAVES),
        st.builds(lambda c: {"if_then_else": {"condition": c, "then": child}}, CONDITIONS),
    )


TREES = st.recursive(
    LEAVES,
    lambda inner: st.one_of(st.lists(inner, min_size=1, max_size=3).flatmap(_composite),
                            inner.flatmap(_decorate)),
    max_leaves=12,
)


def unique_call_names(node, seen=None):
    """Named subtree calls get distinct names (BT.CPP needs one path per instance)."""
    seen = set() if seen is None else seen
    if isinstance(node, dict):
        call = node.get("subtree")
        if isinstance(call, dict) and "name" in call:
            while call["name"] in seen:
                call["name"] += "_"
            seen.add(call["name"])
        for value in node.values():
            unique_call_names(value, seen)
    elif isinstance(node, list):
        for item in node:
            unique_call_names(item, seen)
    return node


@settings(max_examples=100, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(TREES, st.floats(0.0, 3.0, allow_nan=False), st.sampled_from(["up", "down"]))
def test_random_trees_round_trip_through_xml(tmp_path, tree, reach, mode):
    doc = {"name": "random",
           "parameters": {"reach": {"type": "number", "default": reach, "maximum": 3.0},
                          "mode": {"type": "string", "default": mode,
                                   "choices": ["up", "down"], "doc": "a <choice> & more"}},
           "variables": {"phase": {"type": "string", "default": "idle"}},
           "subtrees": {"part": {"parameters": {"r": {"type": "number", "default": 1.5,
                                                      "maximum": 3.0}},
                                 "tree": {"sequence": {"memory": True, "children": [
                                     {"Near": {"limit_m": "$r"}}, "IsSet"]}}}},
           "tree": unique_call_names(tree)}
    registry = make_registry()
    first = tmp_path / "first.yaml"
    first.write_text(yaml.safe_dump(doc, sort_keys=False))
    mission = check_file(first, registry=registry)
    assert mission_data(mission) == doc  # the generator writes the canonical form
    xml = mission_xml(mission)
    assert rule_problems(xml) == []
    (tmp_path / "m.xml").write_text(xml)
    from_xml = check_file(tmp_path / "m.xml", registry=registry)
    assert mission_data(from_xml) == doc
    assert mission_xml(from_xml) == xml
    (tmp_path / "normal.yaml").write_text(mission_yaml(from_xml))
    again = check_file(tmp_path / "normal.yaml", registry=registry)
    assert mission_data(again) == doc

    def shape(b):
        detail = {k: getattr(b, k, None) for k in ("memory", "attempts", "count", "duration_s",
                                                   "success_count", "failure_count")}
        return (type(b).__name__, b.name, getattr(b, "params", None), detail,
                [shape(c) for c in b.children])

    assert shape(again.build()) == shape(mission.build())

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
MAYBE_NAME = st.one_of(st.none(), NAMES)


def named(node: dict, name: str | None) -> dict:
    """``node`` (one key) with ``name:`` in its body, when there is a name."""
    if name is None:
        return node
    (kind, body), = node.items()
    return {kind: {"name": name, **body}}


CONDITIONS = st.one_of(
    st.just("IsSet"),
    st.builds(lambda v: {"Near": {"limit_m": v}}, st.floats(0.0, 3.0, allow_nan=False)),
    st.just({"Near": {"limit_m": "$reach"}}),
    st.builds(lambda v, n: named({"check": {"variable": "phase", "equals": v}}, n),
              st.sampled_from(["idle", "busy", "$mode"]), MAYBE_NAME),
    st.builds(lambda v: {"check": {"variable": "level", "equals": v}},
              st.sampled_from([0.0, -1.5, 2.25, "$reach"])),
    st.builds(lambda v: {"check": {"variable": "flag", "equals": v}}, st.booleans()),
)
LEAVES = st.one_of(
    CONDITIONS,
    st.builds(lambda t, m: {"Count": {"ticks": t, "mode": m}},
              st.one_of(st.integers(0, 1000), st.just("$n")), st.sampled_from(["up", "down",
                                                                                "$mode"])),
    st.builds(lambda s, n: {"Say": {"name": n, "text": s}},
              st.text("abc xyz<&", min_size=1, max_size=8).filter(str.strip), NAMES),
    st.builds(lambda ms, n: named({"wait": {"msec": ms}}, n),
              st.one_of(st.integers(0, 5000), st.just("$t")), MAYBE_NAME),
    st.builds(lambda v, n: named({"set": {"variable": "phase", "value": v}}, n),
              st.sampled_from(["idle", "busy", "$mode"]), MAYBE_NAME),
    st.builds(lambda v: {"set": {"variable": "level", "value": v}},
              st.sampled_from([1.0, -0.5, "$reach"])),
    st.builds(lambda v: {"set": {"variable": "flag", "value": v}}, st.booleans()),
    st.builds(lambda r, n: {"subtree": {"id": "part", "name": n, "r": r}},
              st.floats(0.0, 3.0, allow_nan=False), NAMES),
    st.just({"subtree": "part"}),
    st.just({"subtree": {"id": "part", "r": "$reach"}}),
    st.builds(lambda q: {"subtree": {"id": "outer", "q": q}},
              st.one_of(st.floats(0.0, 3.0, allow_nan=False), st.just("$reach"))),
    st.just({"subtree": "plain"}),
)


def _composite(children):
    n = len(children)
    counts = st.integers(-n, n).filter(lambda c: c != 0)
    return st.one_of(
        st.builds(lambda m, k, name: named({k: {"memory": m, "children": children}}, name),
                  st.booleans(), st.sampled_from(["sequence", "selector"]), MAYBE_NAME),
        st.builds(lambda s, f, name: named({"parallel": {"success_count": s,
                                                         "failure_count": f,
                                                         "children": children}}, name),
                  counts, counts, MAYBE_NAME),
    )


def _decorate(child):
    return st.one_of(
        st.just({"inverter": {"child": child}}),
        st.builds(lambda n: {"retry": {"attempts": n, "child": child}},
                  st.one_of(st.integers(1, 9), st.just("$n"))),
        st.builds(lambda n: {"repeat": {"count": n, "child": child}},
                  st.one_of(st.integers(1, 9), st.just("$n"))),
        st.builds(lambda d: {"timeout": {"msec": d, "child": child}},
                  st.one_of(st.integers(1, 10**6), st.just("$t"))),
        st.builds(lambda d: {"delay": {"msec": d, "child": child}},
                  st.one_of(st.integers(1, 10**6), st.just("$t"))),
        st.just({"oneshot": {"child": child}}),
        st.sampled_from(["failure_is_success", "success_is_failure", "success_is_running",
                         "failure_is_running"]).map(lambda k: {k: {"child": child}}),
        st.builds(lambda c, e: {"if_then_else": {"condition": c, "then": child, "else": e}},
                  CONDITIONS, LEAVES),
        st.builds(lambda c: {"if_then_else": {"condition": c, "then": child}}, CONDITIONS),
    ).flatmap(lambda node: MAYBE_NAME.map(lambda name: named(node, name)))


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
@given(TREES, st.floats(0.0, 3.0, allow_nan=False), st.sampled_from(["up", "down"]),
       st.integers(1, 9), st.integers(1, 10**6))
def test_random_trees_round_trip_through_xml(tmp_path, tree, reach, mode, count, msec):
    doc = {"name": "random",
           "parameters": {"reach": {"type": "number", "default": reach, "maximum": 3.0},
                          "mode": {"type": "string", "default": mode,
                                   "choices": ["up", "down", "idle", "busy"],
                                   "doc": "a <choice> & more"},
                          "n": {"type": "integer", "default": count, "minimum": 1,
                                "maximum": 9},
                          "t": {"type": "integer", "default": msec, "minimum": 1}},
           "variables": {"phase": {"type": "string", "default": "idle"},
                         "level": {"type": "number", "default": 0.0},
                         "flag": {"type": "boolean", "default": False}},
           "subtrees": {"part": {"parameters": {"r": {"type": "number", "default": 1.5,
                                                      "maximum": 3.0}},
                                 "tree": {"sequence": {"memory": True, "children": [
                                     {"Near": {"limit_m": "$r"}}, "IsSet"]}}},
                        "outer": {"description": "calls part with its own parameter",
                                  "parameters": {"q": {"type": "number", "maximum": 3.0,
                                                       "doc": "reach (m)"}},
                                  "tree": {"subtree": {"id": "part", "r": "$q"}}},
                        "plain": {"selector": {"memory": False, "children": [
                            "IsSet", {"subtree": "part"}]}}},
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

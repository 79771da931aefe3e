"""Property: for random valid trees, load -> dump yaml -> load gives the same tree."""

from __future__ import annotations

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mission_leaves import make_registry

from joistbt.mission import check_file
from joistbt.mission.normal import mission_data, mission_yaml

LEAVES = st.one_of(
    st.just("IsSet"),
    st.builds(lambda v: {"Near": {"limit_m": v}}, st.floats(0.0, 3.0, allow_nan=False)),
    st.builds(lambda t, m: {"Count": {"ticks": t, "mode": m}}, st.integers(0, 1000),
              st.sampled_from(["up", "down"])),
    st.builds(lambda s, n: {"Say": {"text": s, "name": n}},
              st.text("abc xyz", min_size=1, max_size=8).filter(str.strip),
              st.text("ABCdef_", min_size=1, max_size=6)),
    st.just({"Near": {"limit_m": "$reach"}}),
)


def _composite(children):
    return st.one_of(
        st.builds(lambda m, k: {k: {"memory": m, "children": children}}, st.booleans(),
                  st.sampled_from(["sequence", "selector"])),
        st.builds(lambda p: {"parallel": {"policy": p, "children": children}},
                  st.sampled_from(["success_on_all", "success_on_one"])),
    )


def _decorate(child):
    return st.one_of(
        st.just({"inverter": {"child": child}}),
        st.builds(lambda n: {"retry": {"attempts": n, "child": child}}, st.integers(1, 9)),
        st.builds(lambda n: {"repeat": {"count": n, "child": child}}, st.integers(1, 9)),
        st.builds(lambda d: {"timeout": {"duration_s": d, "child": child}},
                  st.floats(0.01, 100.0, allow_nan=False)),
        st.builds(lambda p: {"oneshot": {"policy": p, "child": child}},
                  st.sampled_from(["on_completion", "on_successful_completion"])),
        st.just({"eternal_guard": {"condition": "IsSet", "child": child}}),
        st.sampled_from(["running_is_failure", "failure_is_success", "success_is_running"])
        .map(lambda k: {k: {"child": child}}),
    )


TREES = st.recursive(
    LEAVES | st.just({"subtree": "part"}),
    lambda inner: st.one_of(st.lists(inner, min_size=1, max_size=3).flatmap(_composite),
                            inner.flatmap(_decorate)),
    max_leaves=12,
)


@settings(max_examples=100, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(TREES, st.floats(0.0, 3.0, allow_nan=False))
def test_random_trees_round_trip(tmp_path, tree, reach):
    doc = {"name": "random", "parameters": {"reach": {"type": "number", "default": reach}},
           "subtrees": {"part": {"sequence": {"memory": True, "children": ["IsSet"]}}},
           "tree": tree}
    first = tmp_path / "first.yaml"
    first.write_text(yaml.safe_dump(doc, sort_keys=False))
    registry = make_registry()
    mission = check_file(first, registry=registry)
    assert mission_data(mission) == doc  # the generator writes the canonical form
    text = mission_yaml(mission)
    second = tmp_path / "second.yaml"
    second.write_text(text)
    again = check_file(second, registry=registry)
    assert mission_data(again) == mission_data(mission)
    assert mission_yaml(again) == text

    def shape(b):
        policy = getattr(b, "policy", None)
        detail = {k: getattr(b, k, None) for k in ("memory", "num_failures", "num_success",
                                                   "duration_s")}
        return (type(b).__name__, b.name, getattr(b, "params", None), detail,
                getattr(policy, "name", type(policy).__name__) if policy is not None else None,
                getattr(policy, "synchronise", None), [shape(c) for c in b.children])

    assert shape(again.build()) == shape(mission.build())

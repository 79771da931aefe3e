"""Loaded missions build into the py_trees trees they describe, and those trees behave so.

Each test declares its tree inline, ticks it in a bounded loop and asserts how often
leaves ran (the BehaviorTree.CPP test pattern).
"""

from __future__ import annotations

import py_trees
from mission_leaves import COUNTER, FLAG
from py_trees.common import Status

from joistbt.mission import nodes


class FakeContext:
    """A mission context with a settable clock, as leaves and timeouts receive it."""

    def __init__(self) -> None:
        self.t = 100.0

    def now(self) -> float:
        return self.t


def blackboard(key: str, value: object) -> None:
    py_trees.blackboard.Blackboard.set(key, value)


def count() -> int:
    return py_trees.blackboard.Blackboard.get(COUNTER.key) \
        if py_trees.blackboard.Blackboard.exists(COUNTER.key) else 0


def tick_until_done(tree: py_trees.trees.BehaviourTree, max_ticks: int = 50,
                    before_tick=None) -> tuple[Status, int]:
    for n in range(1, max_ticks + 1):
        if before_tick:
            before_tick(n)
        tree.tick()
        if tree.root.status != Status.RUNNING:
            return tree.root.status, n
    return tree.root.status, max_ticks


def make_tree(files, text: str, ctx=None, **overrides) -> py_trees.trees.BehaviourTree:
    tree = py_trees.trees.BehaviourTree(files.load("m.yaml", text, **overrides).build())
    tree.setup(context=ctx)
    return tree


def test_structure_memory_policy_and_names(files):
    mission = files.load("m.yaml", """
        name: demo
        tree:
          parallel:
            name: Root
            policy: success_on_all
            synchronise: true
            children:
              - sequence: {memory: true, children: [Count]}
              - selector: {name: Pick, memory: false, children: [IsSet, {Count: {name: c2}}]}
    """)
    root = mission.build()
    assert isinstance(root, py_trees.composites.Parallel)
    assert root.name == "Root"
    assert isinstance(root.policy, py_trees.common.ParallelPolicy.SuccessOnAll)
    assert root.policy.synchronise is True
    seq, sel = root.children
    assert (type(seq), seq.memory, seq.name) == (py_trees.composites.Sequence, True, "Sequence")
    assert (type(sel), sel.memory, sel.name) == (py_trees.composites.Selector, False, "Pick")
    assert [c.name for c in sel.children] == ["IsSet", "c2"]
    again = mission.build()
    assert again is not root and again.children[0] is not seq  # a fresh tree each call


def test_sequence_with_memory_resumes_at_the_running_child(files):
    tree = make_tree(files, """
        tree:
          sequence:
            memory: true
            children:
              - Count: {ticks: 2}
              - Count: {ticks: 1}
    """)
    status, ticks = tick_until_done(tree)
    # first Count: RUNNING, RUNNING, SUCCESS (3 updates); second: RUNNING, SUCCESS (2)
    assert (status, ticks, count()) == (Status.SUCCESS, 4, 5)


def test_selector_without_memory_rechecks_the_condition_every_tick(files):
    tree = make_tree(files, """
        tree:
          selector:
            memory: false
            children:
              - IsSet
              - Count: {ticks: 100}
    """)
    status, ticks = tick_until_done(tree, before_tick=lambda n: blackboard(FLAG.key, n >= 4))
    walker = tree.root.children[1]
    assert (status, ticks, count()) == (Status.SUCCESS, 4, 3)
    assert getattr(walker, "halted", False)  # the running action was halted, safely


def test_retry_repeat_and_oneshot(files):
    tree = make_tree(files, "tree: {retry: {attempts: 3, child: IsSet}}\n")
    assert tick_until_done(tree) == (Status.FAILURE, 3)

    tree = make_tree(files, "tree: {repeat: {count: 3, child: {Count: {ticks: 0}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 3)
    assert count() == 3

    tree = make_tree(files, "tree: {oneshot: {child: {Count: {ticks: 1}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 2)
    before = count()
    for _ in range(3):
        tree.tick()
        assert tree.root.status == Status.SUCCESS
    assert count() == before  # latched: the child did not run again


def test_status_conversions(files):
    cases = {
        "success_is_failure: {child: {Count: {ticks: 0}}}": Status.FAILURE,
        "failure_is_success: {child: IsSet}": Status.SUCCESS,
        "running_is_success: {child: {Count: {ticks: 5}}}": Status.SUCCESS,
        "running_is_failure: {child: {Count: {ticks: 5}}}": Status.FAILURE,
        "success_is_running: {child: {Count: {ticks: 0}}}": Status.RUNNING,
        "failure_is_running: {child: IsSet}": Status.RUNNING,
        "inverter: {child: IsSet}": Status.SUCCESS,
    }
    for body, expected in cases.items():
        tree = make_tree(files, f"tree:\n  {body}\n")
        tree.tick()
        assert tree.root.status == expected, body


def test_timeout_reads_the_context_clock(files):
    ctx = FakeContext()
    tree = make_tree(files, "tree: {timeout: {duration_s: 1.0, child: {Count: {ticks: 100}}}}\n",
                     ctx=ctx)
    assert isinstance(tree.root, nodes.Timeout)

    def advance(n: int) -> None:
        ctx.t = 100.0 + 0.25 * (n - 1)

    status, ticks = tick_until_done(tree, before_tick=advance)
    # started at t=100.00; still running at 100.75; timed out at 101.00 (the 5th tick)
    assert (status, ticks) == (Status.FAILURE, 5)
    assert tree.root.feedback_message == "timed out after 1 s"
    assert tree.root.decorated.halted is True


def test_timeout_without_context_uses_monotonic_time(files, monkeypatch):
    now = [50.0]
    monkeypatch.setattr(nodes.time, "monotonic", lambda: now[0])
    tree = make_tree(files, "tree: {timeout: {duration_s: 2.0, child: {Count: {ticks: 100}}}}\n")
    tree.tick()
    now[0] = 51.9
    tree.tick()
    assert tree.root.status == Status.RUNNING
    now[0] = 52.0
    tree.tick()
    assert tree.root.status == Status.FAILURE


def test_eternal_guard_halts_the_child_when_the_condition_fails(files):
    tree = make_tree(files, """
        tree:
          eternal_guard:
            name: WhileSet
            condition: IsSet
            child: {Count: {ticks: 100}}
    """)
    guard = tree.root
    assert isinstance(guard, nodes.EternalGuard) and guard.name == "WhileSet"
    status, ticks = tick_until_done(tree, before_tick=lambda n: blackboard(FLAG.key, n < 4))
    assert (status, ticks, count()) == (Status.FAILURE, 4, 3)
    assert guard.children[1].halted is True


def test_parallel_policies(files):
    tree = make_tree(files, """
        tree:
          parallel:
            policy: success_on_one
            children: [{Count: {ticks: 100}}, {Count: {ticks: 2}}]
    """)
    assert tick_until_done(tree) == (Status.SUCCESS, 3)
    both = "children: [{Count: {ticks: 4}}, {Count: {ticks: 1}}]"
    # unsynchronised, a finished child restarts on the next tick: both must finish together
    tree = make_tree(files, f"tree: {{parallel: {{policy: success_on_all, {both}}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 10)
    tree = make_tree(files, "tree: {parallel: {policy: success_on_all, synchronise: true, "
                     f"{both}}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 5)


def test_subtrees_expand_in_place_and_parameters_reach_leaves(files):
    files.write("lib/parts.yaml", """
        parameters:
          limit: {type: number, default: 0.5, minimum: 0.0, maximum: 2.0}
        subtrees:
          near_or_count:
            selector:
              memory: false
              children:
                - Near: {limit_m: $limit}
                - Count: {ticks: 1}
    """)
    text = """
        include: [lib/parts.yaml]
        parameters:
          limit: {type: number, default: 0.8, maximum: 1.0}
        tree:
          sequence:
            memory: true
            children:
              - subtree: near_or_count
              - subtree: near_or_count
    """
    mission = files.load("m.yaml", text)
    assert mission.parameters == {"limit": 0.8}  # the including file changed the default
    root = mission.build()
    first, second = root.children
    assert isinstance(first, nodes.Subtree) and first.name == "near_or_count (subtree)"
    assert first.children[0] is not second.children[0]  # each use is its own instance
    near = first.children[0].children[0]
    assert near.params == {"limit_m": 0.8}
    near = files.load("m.yaml", limit="0.25").build().children[0].children[0].children[0]
    assert near.params == {"limit_m": 0.25}
    tree = make_tree(files, text)
    # tick 1: Near fails, Count runs (count 1); tick 2: Near succeeds in both subtrees
    assert tick_until_done(tree) == (Status.SUCCESS, 2)
    assert count() == 1


def test_leaves_receive_the_context(files):
    ctx = FakeContext()
    tree = make_tree(files, "tree: {sequence: {memory: true, children: [Count, IsSet]}}\n",
                     ctx=ctx)
    assert [leaf.context for leaf in tree.root.children] == [ctx, ctx]

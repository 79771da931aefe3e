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
    """A fresh tree, with the counter at 0 (the flag is left as it is)."""
    if py_trees.blackboard.Blackboard.exists(COUNTER.key):
        py_trees.blackboard.Blackboard.unset(COUNTER.key)
    tree = py_trees.trees.BehaviourTree(files.load("m.yaml", text, **overrides).build())
    tree.setup(context=ctx)
    return tree


def test_structure_memory_policy_and_names(files):
    mission = files.load("m.yaml", """
        name: demo
        tree:
          parallel:
            name: Root
            success_count: -1
            failure_count: 2
            children:
              - sequence: {memory: true, children: [Count]}
              - selector: {name: Pick, memory: false, children: [IsSet, {Count: {name: c2}}]}
    """)
    root = mission.build()
    assert isinstance(root, nodes.Parallel)
    assert (root.name, root.success_count, root.failure_count) == ("Root", -1, 2)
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
    # a condition fails in the tick it started: one try per tick (BT.CPP's wake-up)
    tree = make_tree(files, "tree: {retry: {attempts: 3, child: IsSet}}\n")
    assert tick_until_done(tree) == (Status.FAILURE, 3)
    # an action that ran for a while and failed is tried again at once, in the same tick
    tree = make_tree(files, "tree: {retry: {attempts: 2, child: {success_is_failure: "
                     "{child: {Count: {ticks: 1}}}}}}\n")
    # try 1: ticks 1-2 (RUNNING, then SUCCESS->FAILURE); try 2 starts in tick 2, fails in 3
    assert tick_until_done(tree) == (Status.FAILURE, 3)
    assert count() == 4

    tree = make_tree(files, "tree: {repeat: {count: 3, child: {Count: {ticks: 0}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 3)
    assert count() == 3
    tree = make_tree(files, "tree: {repeat: {count: 2, child: {Count: {ticks: 1}}}}\n")
    # cycle 1 ends in tick 2 and cycle 2 starts in the same tick, ending in tick 3
    assert tick_until_done(tree) == (Status.SUCCESS, 3)

    tree = make_tree(files, "tree: {oneshot: {child: {Count: {ticks: 1}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 2)
    before = count()
    for _ in range(3):
        tree.tick()
        assert tree.root.status == Status.SUCCESS
    assert count() == before  # latched: the child did not run again


def test_retry_with_back_off_waits_between_attempts(files):
    ctx = FakeContext()
    tree = make_tree(files, "tree: {retry: {attempts: 2, backoff_msec: 500, child: IsSet}}\n",
                     ctx=ctx)
    ticks = []

    def advance(n: int) -> None:
        ctx.t = 100.0 + 0.25 * (n - 1)
        ticks.append(n)

    # attempt 1 fails at t=100 and waits until 100.5 (tick 3), where attempt 2 starts at
    # once (the wait had been running) and fails, then waits until 101.0 (tick 5)
    assert tick_until_done(tree, before_tick=advance) == (Status.FAILURE, 5)
    blackboard(FLAG.key, True)
    tree = make_tree(files, "tree: {retry: {attempts: 2, backoff_s: 0.5, child: IsSet}}\n",
                     ctx=ctx)
    assert tick_until_done(tree) == (Status.SUCCESS, 1)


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
    tree = make_tree(files, "tree: {timeout: {msec: 1000, child: {Count: {ticks: 100}}}}\n",
                     ctx=ctx)
    assert isinstance(tree.root, nodes.Timeout)

    def advance(n: int) -> None:
        ctx.t = 100.0 + 0.25 * (n - 1)

    status, ticks = tick_until_done(tree, before_tick=advance)
    # started at t=100.00; still running at 100.75; at 101.00 (the 5th tick) the child is
    # halted without being ticked again
    assert (status, ticks, count()) == (Status.FAILURE, 5, 4)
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


def test_delay_and_wait_count_from_their_first_tick(files):
    ctx = FakeContext()
    tree = make_tree(files, "tree: {delay: {msec: 500, child: {Count: {ticks: 1}}}}\n", ctx=ctx)
    seen = []
    for n in range(6):
        ctx.t = 100.0 + 0.25 * n
        tree.tick()
        seen.append((tree.root.status, count()))
    R, S = Status.RUNNING, Status.SUCCESS
    assert seen == [(R, 0), (R, 0), (R, 1), (S, 2), (R, 2), (R, 2)]  # then a new delay
    tree = make_tree(files, "tree: {wait: {duration_s: 0.5}}\n", ctx=ctx)
    statuses = []
    for n in range(4):
        ctx.t = 200.0 + 0.25 * n
        tree.tick()
        statuses.append(tree.root.status)
    assert statuses == [R, R, S, R]
    tree = make_tree(files, "tree: {wait: {msec: 0}}\n", ctx=ctx)
    assert tick_until_done(tree) == (S, 1)


def test_eternal_guard_halts_the_child_when_the_condition_fails(files):
    tree = make_tree(files, """
        tree:
          eternal_guard:
            name: WhileSet
            condition: IsSet
            child: {Count: {ticks: 100}}
    """)
    guard = tree.root
    assert isinstance(guard, py_trees.composites.Sequence) and guard.name == "WhileSet"
    assert guard.memory is False
    status, ticks = tick_until_done(tree, before_tick=lambda n: blackboard(FLAG.key, n < 4))
    assert (status, ticks, count()) == (Status.FAILURE, 4, 3)
    assert guard.children[1].halted is True


def test_if_then_else_asks_the_condition_once_per_branch(files):
    text = """
        tree:
          if_then_else:
            condition: IsSet
            then: {Count: {ticks: 2, name: Then}}
            else: {success_is_failure: {child: {Count: {ticks: 0, name: Else}}}}
    """
    tree = make_tree(files, text)
    assert tick_until_done(tree) == (Status.FAILURE, 1)
    blackboard(FLAG.key, True)
    tree = make_tree(files, text)
    # the then-branch runs to its end although the flag drops while it runs
    assert tick_until_done(tree, before_tick=lambda n: blackboard(FLAG.key, n < 2)) == \
        (Status.SUCCESS, 3)
    tree = make_tree(files, "tree: {if_then_else: {condition: IsSet, then: Count}}\n")
    blackboard(FLAG.key, False)
    assert tick_until_done(tree) == (Status.FAILURE, 1)


def test_parallel_counts_finished_children_once(files):
    tree = make_tree(files, """
        tree:
          parallel:
            policy: success_on_one
            children: [{Count: {ticks: 100}}, {Count: {ticks: 2}}]
    """)
    assert tick_until_done(tree) == (Status.SUCCESS, 3)
    assert tree.root.children[0].halted is True
    both = "children: [{Count: {ticks: 4}}, {Count: {ticks: 1}}]"
    # a child that has finished is not ticked again: 5 + 2 ticks of Count in all
    tree = make_tree(files, f"tree: {{parallel: {{policy: success_on_all, {both}}}}}\n")
    assert tick_until_done(tree) == (Status.SUCCESS, 5)
    assert count() == 7
    # failure_count 1 fails at the first failure, before later children are ticked
    tree = make_tree(files, "tree: {parallel: {success_count: -1, failure_count: 1, "
                     "children: [IsSet, {Count: {ticks: 3}}]}}\n")
    assert tick_until_done(tree) == (Status.FAILURE, 1)
    assert count() == 0
    # success can no longer be reached: FAILURE with the runner halted
    tree = make_tree(files, "tree: {parallel: {success_count: 2, failure_count: 2, "
                     "children: [{Count: {ticks: 5}}, IsSet]}}\n")
    assert tick_until_done(tree) == (Status.FAILURE, 1)
    assert tree.root.children[0].halted is True


def test_variables_are_set_and_checked(files):
    tree = make_tree(files, """
        variables:
          phase: {type: string, default: idle, choices: [idle, climbing]}
        tree:
          sequence:
            memory: true
            children:
              - check: {variable: phase, equals: idle}
              - set: {variable: phase, value: climbing}
              - inverter: {child: {check: {variable: phase, equals: idle}}}
              - check: {variable: phase, equals: climbing}
    """)
    assert tick_until_done(tree) == (Status.SUCCESS, 1)
    assert py_trees.blackboard.Blackboard.get("/variables/phase") == "climbing"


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

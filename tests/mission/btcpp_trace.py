"""Tick traces of random trees in joistbt, to compare with BehaviorTree.CPP's own.

Leaves are scripted: each instance returns a given sequence of statuses on its
successive activations (a condition's ticks; an action's start and running calls). A
trace is one line per leaf call or halt, ``tick name event status``, then ``end ticks
status`` -- the format ``btcpp_check/check_export --script`` prints for the same tree
exported to XML. Equal traces mean the same leaves were started, ticked and halted in
the same order, tick by tick.

    python tests/mission/btcpp_trace.py --checker PATH/check_export --count 400 --seed 1
compares that many random trees and prints how many traces agree; ``--record FILE``
writes the trees, scripts and BT.CPP's traces as the golden file the suite replays
(tests/mission/test_semantics.py).
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any, ClassVar

import py_trees
import yaml
from py_trees.common import Status

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parents[1])]  # this checkout's joistbt first

from joistbt.behaviours.base import Condition, StatefulAction  # noqa: E402
from joistbt.behaviours.registry import Registry  # noqa: E402
from joistbt.mission import load_mission  # noqa: E402
from joistbt.mission.btcpp import mission_xml  # noqa: E402

MAX_TICKS = 60
LETTER = {Status.SUCCESS: "S", Status.FAILURE: "F", Status.RUNNING: "R"}
STATUS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}


class Run:
    """The state scripted leaves share during one run: scripts, steps, the trace."""

    script: ClassVar[dict[str, list[str]]] = {}
    step: ClassVar[dict[str, int]] = {}
    tick = 0
    trace: ClassVar[list[str]] = []

    @classmethod
    def next(cls, name: str) -> str:
        seq = cls.script.get(name) or ["S"]
        i = cls.step.get(name, 0)
        cls.step[name] = i + 1
        return seq[min(i, len(seq) - 1)]

    @classmethod
    def log(cls, name: str, event: str, status: str) -> None:
        cls.trace.append(f"{cls.tick} {name} {event} {status}")


class Cond(Condition):
    """A scripted condition (a RUNNING in its script counts as FAILURE, as in BT.CPP's dummy)."""

    def update(self) -> Status:
        s = Run.next(self.name)
        s = "F" if s == "R" else s
        Run.log(self.name, "cond", s)
        return STATUS[s]

    def check(self) -> bool:  # never called: update() is the scripted answer
        raise AssertionError


class Act(StatefulAction):
    """A scripted action."""

    def on_start(self) -> Status:
        s = Run.next(self.name)
        Run.log(self.name, "start", s)
        return STATUS[s]

    def on_running(self) -> Status:
        s = Run.next(self.name)
        Run.log(self.name, "run", s)
        return STATUS[s]

    def on_halted(self) -> None:
        Run.log(self.name, "halt", "-")


def registry() -> Registry:
    reg = Registry()
    reg.add(Cond)
    reg.add(Act)
    return reg


class Generator:
    """Random trees of every node that exports, with unique leaf names."""

    DECORATORS = ("inverter", "retry", "repeat", "failure_is_success", "success_is_failure",
                  "success_is_running", "failure_is_running", "oneshot")

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng
        self.leaves: list[tuple[str, str]] = []
        self.subtrees: dict[str, Any] = {}

    def leaf(self, condition: bool | None = None) -> Any:
        kind = "Cond" if (condition if condition is not None else self.rng.random() < 0.4) \
            else "Act"
        name = f"{kind[0].lower()}{len(self.leaves) + 1}"
        self.leaves.append((name, kind))
        return {kind: {"name": name}}

    def node(self, depth: int) -> Any:
        r = self.rng.random()
        if depth <= 0 or r < 0.3:
            return self.leaf()
        n = self.rng.randint(1, 3)
        if r < 0.55:
            kind = self.rng.choice(("sequence", "selector"))
            return {kind: {"memory": self.rng.random() < 0.5,
                           "children": [self.node(depth - 1) for _ in range(n)]}}
        if r < 0.65:
            kids = [self.node(depth - 1) for _ in range(n + 1)]
            counts = [c for c in range(-len(kids), len(kids) + 1) if c != 0]
            return {"parallel": {"success_count": self.rng.choice(counts),
                                 "failure_count": self.rng.choice(counts),
                                 "children": kids}}
        if r < 0.68:
            name = f"s{len(self.subtrees) + 1}"
            self.subtrees[name] = None
            self.subtrees[name] = self.node(depth - 1)
            return {"subtree": name}
        if r < 0.75:
            body: dict[str, Any] = {"condition": self.leaf(condition=True),
                                    "then": self.node(depth - 1)}
            if self.rng.random() < 0.6:
                body["else"] = self.node(depth - 1)
            return {"if_then_else": body}
        kind = self.rng.choice(self.DECORATORS)
        body = {"child": self.node(depth - 1)}
        if kind == "retry":
            body["attempts"] = self.rng.randint(1, 3)
        elif kind == "repeat":
            body["count"] = self.rng.randint(1, 3)
        return {kind: body}

    def script(self) -> dict[str, list[str]]:
        out = {}
        for name, kind in self.leaves:
            letters = "SF" if kind == "Cond" else "SFRRR"
            out[name] = [self.rng.choice(letters) for _ in range(self.rng.randint(1, 6))]
        return out


def make_case(rng: random.Random) -> dict[str, Any]:
    gen = Generator(rng)
    tree = gen.node(rng.randint(1, 5))
    mission: dict[str, Any] = {"name": "trace", "tree": tree}
    if gen.subtrees:
        mission["subtrees"] = gen.subtrees
    return {"mission": mission, "script": gen.script()}


def joistbt_trace(case: dict[str, Any], folder: Path) -> list[str]:
    """The trace of joistbt's own run of a case."""
    path = folder / "trace.yaml"
    path.write_text(yaml.safe_dump(case["mission"]))
    mission = load_mission(path, registry=registry())
    py_trees.blackboard.Blackboard.clear()
    root = mission.build()
    Run.script, Run.step, Run.trace, Run.tick = case["script"], {}, [], 0
    status = Status.RUNNING
    ticks = 0
    while status == Status.RUNNING and ticks < MAX_TICKS:
        ticks += 1
        Run.tick = ticks
        root.tick_once()
        status = root.status
    Run.trace.append(f"end {ticks} {LETTER.get(status, 'R')}")
    root.stop(Status.INVALID)  # BT.CPP halts a tree it destroys
    return list(Run.trace)


def xml_of(case: dict[str, Any], folder: Path) -> str:
    path = folder / "trace.yaml"
    path.write_text(yaml.safe_dump(case["mission"]))
    return mission_xml(load_mission(path, registry=registry()))


def btcpp_trace(case: dict[str, Any], checker: str, folder: Path) -> list[str]:
    """The trace of BehaviorTree.CPP's run of the case's XML export."""
    (folder / "trace.xml").write_text(xml_of(case, folder))
    (folder / "script.txt").write_text("".join(f"{n} {' '.join(s)}\n"
                                               for n, s in case["script"].items()))
    out = subprocess.run([checker, str(folder / "trace.xml"), "--script",
                          str(folder / "script.txt")], capture_output=True, text=True,
                         timeout=30, check=False)
    return out.stdout.splitlines()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checker", required=True, help="the built check_export")
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--show", type=int, default=3, help="differences to print")
    parser.add_argument("--record", help="write the cases and BT.CPP's traces here (JSON)")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    same, differ, recorded = 0, [], []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i in range(args.count):
            case = make_case(rng)
            ours, theirs = joistbt_trace(case, folder), btcpp_trace(case, args.checker, folder)
            if ours == theirs:
                same += 1
            else:
                differ.append((i, case, ours, theirs))
            recorded.append({**case, "btcpp": theirs})
    print(f"{same} of {args.count} random trees tick the same in joistbt and BehaviorTree.CPP "
          f"(seed {args.seed}; {sum(len(r['btcpp']) for r in recorded)} trace lines)")
    for i, case, ours, theirs in differ[:args.show]:
        print(f"--- case {i}: {json.dumps(case)}")
        width = max(len(ours), len(theirs))
        pairs = list(zip(ours + [""] * (width - len(ours)), theirs + [""] * (width - len(theirs)),
                         strict=True))
        first = next(k for k, (a, b) in enumerate(pairs) if a != b)
        for a, b in pairs[max(0, first - 4):first + 6]:
            if a or b:
                print(f"{'  ' if a == b else '!!'} {a:30} | {b}")
    if args.record:
        version = subprocess.run([args.checker, "--version"], capture_output=True, text=True,
                                 check=False).stdout.strip()
        record = {"recorded_with": version, "seed": args.seed, "cases": recorded}
        Path(args.record).write_text(json.dumps(record, separators=(",", ":")) + "\n")
    return 0 if not differ else 1


if __name__ == "__main__":
    sys.exit(main())

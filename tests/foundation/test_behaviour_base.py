"""The leaf base classes: parameter checks and the StatefulAction state machine."""

import py_trees
import pytest
from py_trees.common import Status

from joistbt.behaviours.base import Condition, Param, StatefulAction


class Counter(StatefulAction):
    """Runs for ``ticks`` ticks, recording every hook call."""

    PARAMS = (Param("ticks", int, 2, minimum=1),)

    def __init__(self, name: str = "", **params):
        super().__init__(name, **params)
        self.calls: list[str] = []
        self.left = 0

    def on_start(self) -> Status:
        self.calls.append("start")
        self.left = self.params["ticks"]
        return Status.RUNNING

    def on_running(self) -> Status:
        self.calls.append("running")
        self.left -= 1
        return Status.SUCCESS if self.left <= 0 else Status.RUNNING

    def on_halted(self) -> None:
        self.calls.append("halted")


class Flag(Condition):
    PARAMS = (Param("value", bool, True),)

    def check(self) -> bool:
        return self.params["value"]


def test_stateful_action_runs_start_then_running_until_done():
    leaf = Counter(ticks=2)
    statuses = []
    for _ in range(3):
        leaf.tick_once()
        statuses.append(leaf.status)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]
    assert leaf.calls == ["start", "running", "running"]


def test_higher_priority_branch_halts_a_running_action():
    guard = Flag(name="guard", value=False)
    action = Counter(ticks=5)
    root = py_trees.composites.Selector("root", memory=False, children=[guard, action])
    root.tick_once()
    assert action.status == Status.RUNNING
    guard.params["value"] = True
    root.tick_once()
    assert root.status == Status.SUCCESS
    assert action.status == Status.INVALID
    assert action.calls == ["start", "halted"]


def test_finished_action_is_not_halted_when_reset():
    action = Counter(ticks=1)
    action.tick_once()
    action.tick_once()
    action.stop(Status.INVALID)
    assert action.calls == ["start", "running"]


def test_stateful_action_hooks_are_closed():
    with pytest.raises(TypeError, match="must not override update"):
        type("Bad", (StatefulAction,), {"update": lambda self: Status.SUCCESS})


@pytest.mark.parametrize(("value", "message"), [
    (0, "expected a value >= 1, found 0"),
    (1.5, "expected integer, found the number 1.5"),
    (True, "expected integer, found the boolean true"),
])
def test_param_checks_name_what_was_expected_and_found(value, message):
    with pytest.raises(ValueError, match=message):
        Counter(ticks=value)


def test_unknown_parameter_is_named():
    with pytest.raises(ValueError, match="unknown parameter"):
        Counter(tick=3)

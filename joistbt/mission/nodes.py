"""The tree nodes joistbt runs where py_trees' own would mean something else than BT.CPP's.

Each class here follows the tick algorithm of the BehaviorTree.CPP 4.x node it exports
to, line for line (``Parallel`` is BT.CPP's ``ParallelNode``, ``Retry`` its
``RetryNode``, ...), so a mission means the same in joistbt and in BT.CPP. BT.CPP's
"wake-up" (a retry or repeat whose child finished in the tick it started returns
RUNNING and is ticked again) is a RUNNING here too: joistbt ticks the tree once per
control period, as ``Tree::tickExactlyOnce()`` does.

Time-based nodes read the clock of the tree's context (``context.now()`` from
``tree.setup(context=...)``): simulated time in the simulator, the monotonic clock on
the robot (and without a context). BT.CPP's read the wall clock through a timer thread.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Access, Status

VARIABLE_PREFIX = "/variables/"


def _clock_of(context: Any) -> Callable[[], float] | None:
    for owner in (context, getattr(context, "backend", None)):
        now = getattr(owner, "now", None)
        if callable(now):
            return now
    return None


class _OwnTick:
    """A decorator whose ``tick`` does all the work (py_trees wants an ``update`` too)."""

    def update(self) -> Status:
        return self.status  # type: ignore[attr-defined]


def _reset(node: Behaviour) -> None:
    """BT.CPP's resetChild: halt it when RUNNING, else forget its status."""
    if node.status != Status.INVALID:
        node.stop(Status.INVALID)


class _Clocked:
    """Takes the mission context's clock at setup."""

    clock: Callable[[], float] = staticmethod(time.monotonic)

    def setup(self, **kwargs: Any) -> None:
        self.clock = _clock_of(kwargs.get("context")) or time.monotonic


class Parallel(py_trees.composites.Parallel):
    """BT.CPP's ``Parallel``: a finished child is not ticked again until the parallel finishes.

    SUCCESS once ``success_count`` children have succeeded (-1: all), FAILURE once
    ``failure_count`` have failed or success can no longer be reached, checked after
    each child in order; then every child still RUNNING is halted.
    """

    def __init__(self, name: str, success_count: int, failure_count: int,
                 children: list[Behaviour]) -> None:
        # py_trees' policy is unused (tick below is BT.CPP's); it is what dumps show
        policy = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
        super().__init__(name, policy, children)
        self.success_count = success_count
        self.failure_count = failure_count
        self.completed: set[int] = set()
        self.successes = 0
        self.failures = 0

    def _threshold(self, value: int) -> int:
        n = len(self.children)
        return max(n + value + 1, 0) if value < 0 else value

    def _clear(self) -> None:
        self.completed.clear()
        self.successes = self.failures = 0

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self._clear()
            for child in self.children:
                _reset(child)
            self.initialise()
        need_success = self._threshold(self.success_count)
        need_failure = self._threshold(self.failure_count)
        result = Status.RUNNING
        for i, child in enumerate(self.children):
            if i not in self.completed:
                self.current_child = child
                yield from child.tick()
                if child.status == Status.SUCCESS:
                    self.completed.add(i)
                    self.successes += 1
                elif child.status == Status.FAILURE:
                    self.completed.add(i)
                    self.failures += 1
            if self.successes >= need_success:
                result = Status.SUCCESS
                break
            if len(self.children) - self.failures < need_success \
                    or self.failures == need_failure:
                result = Status.FAILURE
                break
        if result == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self._clear()
            self.stop(result)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        for child in self.children:
            if child.status == Status.RUNNING:
                child.stop(Status.INVALID)
        if new_status == Status.INVALID:
            self._clear()
        py_trees.composites.Composite.stop(self, new_status)


class IfThenElse(py_trees.composites.Selector):
    """BT.CPP's ``IfThenElse``: the condition (first child) picks the second or third child.

    The condition is ticked until it is not RUNNING; the branch it picks is then ticked
    until it completes, without the condition being asked again. With no third child a
    failed condition fails.
    """

    def __init__(self, name: str, children: list[Behaviour]) -> None:
        super().__init__(name, memory=True, children=children)  # a selector in dumps
        self.branch = 0

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.branch = 0
            self.initialise()
        result: Status | None = None
        if self.branch == 0:
            condition = self.children[0]
            self.current_child = condition
            yield from condition.tick()
            if condition.status == Status.RUNNING:
                result = Status.RUNNING
            elif condition.status == Status.SUCCESS:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                result = Status.FAILURE
        if result is None:
            child = self.children[self.branch]
            self.current_child = child
            yield from child.tick()
            result = child.status
            if result != Status.RUNNING:
                for c in self.children:
                    _reset(c)
                self.branch = 0
        if result == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self.stop(result)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status == Status.INVALID:
            self.branch = 0
        py_trees.composites.Composite.stop(self, new_status)


class _Looping(_OwnTick, py_trees.decorators.Decorator):
    """Shared by Retry and Repeat: a decorator that may tick its child again in one tick."""

    def __init__(self, name: str, child: Behaviour) -> None:
        super().__init__(name=name, child=child)
        self.done = 0

    def loop(self, limit: int, ends: Status) -> Iterator[Behaviour]:
        """Tick the child until it returns ``ends`` (that result, at once) or has returned the
        other result ``limit`` times (-1: never; then the other result). A child that
        returned the other result in the tick it started runs again on the next tick; one
        that had been running is started again at once, in the same tick."""
        if self.status != Status.RUNNING:
            self.done = 0
        child = self.decorated
        result = Status.FAILURE if ends == Status.SUCCESS else Status.SUCCESS
        while limit == -1 or self.done < limit:
            started_now = child.status != Status.RUNNING
            yield from child.tick()
            if child.status == ends:
                self.done = 0
                _reset(child)
                result = ends
                break
            if child.status == Status.RUNNING:
                result = Status.RUNNING
                break
            self.done += 1
            _reset(child)
            if started_now and (limit == -1 or self.done < limit):
                result = Status.RUNNING
                break
        else:
            self.done = 0
        yield from self.finish(result)

    def finish(self, result: Status) -> Iterator[Behaviour]:
        if result == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self.stop(result)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status == Status.INVALID:
            self.done = 0
        super().stop(new_status)


class Retry(_Looping):
    """BT.CPP's ``RetryUntilSuccessful``: up to ``attempts`` tries (-1: until it succeeds).

    A child that failed in the tick it started is tried again on the next tick; one that
    failed after running for a while is started again at once, in the same tick.
    """

    def __init__(self, name: str, child: Behaviour, attempts: int) -> None:
        super().__init__(name, child)
        self.attempts = attempts

    def tick(self) -> Iterator[Behaviour]:
        yield from self.loop(self.attempts, ends=Status.SUCCESS)


class Repeat(_Looping):
    """BT.CPP's ``Repeat``: SUCCESS after ``count`` successes of the child; a failure fails.

    A child that succeeded in the tick it started runs again on the next tick; one that
    succeeded after running for a while is started again at once.
    """

    def __init__(self, name: str, child: Behaviour, count: int) -> None:
        super().__init__(name, child)
        self.count = count

    def tick(self) -> Iterator[Behaviour]:
        yield from self.loop(self.count, ends=Status.FAILURE)


class Timeout(_OwnTick, _Clocked, py_trees.decorators.Decorator):
    """BT.CPP's ``Timeout``: FAILURE, with the child halted, once it has run ``msec``.

    The time counts from the first tick; at the first tick on or after the deadline a
    child still RUNNING is halted and the timeout fails without ticking it.
    """

    def __init__(self, name: str, child: Behaviour, msec: int) -> None:
        super().__init__(name=name, child=child)
        self.duration_s = msec / 1000.0
        self.started = False
        self.deadline = 0.0

    def tick(self) -> Iterator[Behaviour]:
        child = self.decorated
        if not self.started:
            self.started = True
            self.deadline = self.clock() + self.duration_s
        if child.status == Status.RUNNING and self.clock() >= self.deadline:
            self.feedback_message = f"timed out after {self.duration_s:g} s"
            child.stop(Status.INVALID)
            self.started = False
            self.stop(Status.FAILURE)
            yield self
            return
        yield from child.tick()
        result = child.status
        if result == Status.RUNNING:
            self.feedback_message = f"{self.deadline - self.clock():.1f} s left"
            self.status = Status.RUNNING
        else:
            self.feedback_message = "child finished before the timeout"
            self.started = False
            _reset(child)
            self.stop(result)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status == Status.INVALID:
            self.started = False
        super().stop(new_status)


class Delay(_OwnTick, _Clocked, py_trees.decorators.Decorator):
    """BT.CPP's ``Delay``: RUNNING for ``msec`` from the first tick, then the child's status."""

    def __init__(self, name: str, child: Behaviour, msec: int) -> None:
        super().__init__(name=name, child=child)
        self.duration_s = msec / 1000.0
        self.started = False
        self.complete = False
        self.deadline = 0.0

    def tick(self) -> Iterator[Behaviour]:
        if not self.started:
            self.started, self.complete = True, False
            self.deadline = self.clock() + self.duration_s
        if not self.complete and self.clock() >= self.deadline:
            self.complete = True
        if not self.complete:
            self.status = Status.RUNNING
            yield self
            return
        child = self.decorated
        yield from child.tick()
        if child.status == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            result = child.status
            self.started = False
            _reset(child)
            self.stop(result)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status == Status.INVALID:
            self.started = False
        super().stop(new_status)


class RunOnce(_OwnTick, py_trees.decorators.Decorator):
    """BT.CPP's ``RunOnce`` (``then_skip="false"``): the first result, on every later tick."""

    def __init__(self, name: str, child: Behaviour) -> None:
        super().__init__(name=name, child=child)
        self.latched: Status | None = None

    def tick(self) -> Iterator[Behaviour]:
        if self.latched is not None:
            self.status = self.latched
            yield self
            return
        child = self.decorated
        yield from child.tick()
        result = child.status
        if result == Status.RUNNING:
            self.status = Status.RUNNING
        else:
            self.latched = result
            _reset(child)
            self.stop(result)
        yield self


class Wait(_Clocked, Behaviour):
    """BT.CPP's ``Sleep``: RUNNING until ``msec`` have passed since it started, then SUCCESS."""

    def __init__(self, name: str, msec: int) -> None:
        super().__init__(name=name)
        self.duration_s = msec / 1000.0
        self.first = True
        self.deadline = 0.0

    def initialise(self) -> None:
        self.first = True
        self.deadline = self.clock() + self.duration_s

    def update(self) -> Status:
        if self.duration_s <= 0.0:
            return Status.SUCCESS
        if self.first:
            self.first = False
            return Status.RUNNING
        return Status.SUCCESS if self.clock() >= self.deadline else Status.RUNNING


class SetVariable(Behaviour):
    """Writes a mission variable (``/variables/<name>`` on the blackboard); SUCCESS."""

    def __init__(self, name: str, variable: str, value: Any) -> None:
        super().__init__(name=name)
        self.key = VARIABLE_PREFIX + variable
        self.value = value
        self.client = self.attach_blackboard_client(name=name)
        self.client.register_key(key=self.key, access=Access.WRITE)

    def update(self) -> Status:
        self.client.set(self.key, self.value, overwrite=True)
        return Status.SUCCESS


class CheckVariable(Behaviour):
    """SUCCESS when a mission variable equals ``equals`` (unset: its declared default)."""

    def __init__(self, name: str, variable: str, equals: Any, default: Any) -> None:
        super().__init__(name=name)
        self.key = VARIABLE_PREFIX + variable
        self.equals = equals
        self.default = default
        self.client = self.attach_blackboard_client(name=name)
        self.client.register_key(key=self.key, access=Access.READ)

    def update(self) -> Status:
        value = self.client.get(self.key) if self.client.exists(self.key) else self.default
        self.feedback_message = f"{self.key} = {value!r}"
        return Status.SUCCESS if value == self.equals else Status.FAILURE


class Subtree(py_trees.decorators.Decorator):
    """A named subtree: returns exactly its child's status."""

    def update(self) -> Status:
        return self.decorated.status

"""The few tree nodes py_trees lacks in the form a mission needs.

- ``Timeout``: py_trees' Timeout reads wall time, but a mission runs on the backend's
  clock (simulated time runs faster or slower than the wall); this one reads
  ``context.now()`` from ``tree.setup(context=...)`` and falls back to
  ``time.monotonic`` when no context is given.
- ``EternalGuard``: the condition is a node of the tree (visible in dumps, set up with
  the rest), ticked before every tick of the child; the memoryless sequence that the
  py_trees docs give as this pattern's equivalent.
- ``Subtree``: a named, transparent wrapper, so dumps show where a subtree starts.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import py_trees
from py_trees.common import Status


def _clock_of(context: Any) -> Callable[[], float] | None:
    for owner in (context, getattr(context, "backend", None)):
        now = getattr(owner, "now", None)
        if callable(now):
            return now
    return None


class Timeout(py_trees.decorators.Decorator):
    """FAILURE, with the child halted, when the child is still RUNNING after ``duration_s``."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration_s: float) -> None:
        super().__init__(name=name, child=child)
        self.duration_s = float(duration_s)
        self.clock: Callable[[], float] = time.monotonic
        self.finish_time = 0.0

    def setup(self, **kwargs: Any) -> None:
        """Use the mission context's clock (``context.now()``) when there is one."""
        self.clock = _clock_of(kwargs.get("context")) or time.monotonic

    def initialise(self) -> None:
        self.finish_time = self.clock() + self.duration_s
        self.feedback_message = ""

    def update(self) -> Status:
        now = self.clock()
        if self.decorated.status == Status.RUNNING and now >= self.finish_time:
            self.feedback_message = f"timed out after {self.duration_s:g} s"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        if self.decorated.status == Status.RUNNING:
            self.feedback_message = f"{self.finish_time - now:.1f} s left"
        else:
            self.feedback_message = "child finished before the timeout"
        return self.decorated.status


class EternalGuard(py_trees.composites.Sequence):
    """Ticks ``condition`` before every tick of ``child``; a FAILURE halts the child."""

    def __init__(self, name: str, condition: py_trees.behaviour.Behaviour,
                 child: py_trees.behaviour.Behaviour) -> None:
        super().__init__(name=name, memory=False, children=[condition, child])


class Subtree(py_trees.decorators.Decorator):
    """A named subtree: returns exactly its child's status."""

    def update(self) -> Status:
        return self.decorated.status

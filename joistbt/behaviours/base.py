"""Base classes for joistbt's leaves: typed parameters, declared blackboard keys, and
the two shapes a leaf takes.

- ``Condition``: answers a question about the blackboard in one tick (SUCCESS or
  FAILURE, never RUNNING) and never moves the robot. Perception stages are these.
- ``StatefulAction``: BehaviorTree.CPP's StatefulActionNode. A long-running move is
  three hooks, ``on_start``, ``on_running`` and ``on_halted``; py_trees' ``initialise``,
  ``update`` and ``terminate`` are closed to subclasses so nobody breaks the state
  machine. ``on_halted`` runs when a higher-priority branch takes over, the tree is
  stopped, or the mission is interrupted; it must leave the robot safe.

Every leaf declares ``PARAMS`` (``Param`` specs that feed the mission loader, the JSON
Schema and the docs), and ``READS`` / ``WRITES`` (``Key`` specs of blackboard entries).
The mission context (``joistbt.behaviours.interfaces.LeafContext``: the clock, the motion
runner, the planner, perception) reaches a leaf through ``tree.setup(context=...)``, as
py_trees passes setup keywords down the tree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, cast

import py_trees
from py_trees.common import Access, Status

from joistbt.errors import number_text

if TYPE_CHECKING:
    from joistbt.behaviours.interfaces import LeafContext

REQUIRED: Any = object()
"""The default of a parameter a mission must give."""

_TYPE_NAMES = {float: "number", int: "integer", bool: "boolean", str: "string"}


@dataclass(frozen=True)
class Param:
    """One typed, documented leaf parameter; units are in the name (``distance_m``, ``yaw_deg``)."""

    name: str
    type: type
    default: Any = REQUIRED
    doc: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def type_name(self) -> str:
        return _TYPE_NAMES.get(self.type, self.type.__name__)

    def check(self, value: Any) -> str | None:
        """Why ``value`` is not acceptable (expected ..., found ...), or None when it is."""
        ok_type = (isinstance(value, self.type) and not (self.type is not bool
                                                          and isinstance(value, bool)))
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            ok_type = True
        if not ok_type:
            return f"expected {self.type_name}, found {describe(value)}"
        if self.type is float and not _finite(value):
            return f"expected a finite number, found {number_text(value)}"
        if self.choices is not None and value not in self.choices:
            found = f"'{value}'" if len(value) <= 40 else f"a string of {len(value)} characters"
            return f"expected one of {', '.join(self.choices)}, found {found}"
        if self.minimum is not None and value < self.minimum:
            return f"expected a value >= {self.minimum}, found {number_text(value)}"
        if self.maximum is not None and value > self.maximum:
            return f"expected a value <= {self.maximum}, found {number_text(value)}"
        return None


def _finite(value: float | int) -> bool:
    """A float that is not NaN or infinite, or an integer a float can hold (an integer of
    400 digits is none: converting it raises OverflowError)."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


@dataclass(frozen=True)
class Key:
    """A blackboard entry a leaf reads or writes (absolute key, e.g. ``/perception/joist``)."""

    key: str
    doc: str = ""


def describe(value: Any) -> str:
    """A value as an error message shows it."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, (int, float)):
        shown = number_text(value)
        return shown if shown.startswith("an integer of") else f"the number {shown}"
    if isinstance(value, str):
        return f"the string '{value}'" if len(value) <= 40 else \
            f"a string of {len(value)} characters"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return f"a {type(value).__name__}"


class Leaf(py_trees.behaviour.Behaviour):
    """Common base of registered leaves: parameters, blackboard keys, mission context."""

    PARAMS: ClassVar[tuple[Param, ...]] = ()
    READS: ClassVar[tuple[Key, ...]] = ()
    WRITES: ClassVar[tuple[Key, ...]] = ()

    def __init__(self, name: str = "", **params: Any) -> None:
        super().__init__(name=name or type(self).__name__)
        self.params: dict[str, Any] = self.resolve_params(params)
        # set by setup(context=...); None until then
        self.context: LeafContext = cast("LeafContext", None)
        self.blackboard = self.attach_blackboard_client(name=self.name)
        for key in self.READS:
            self.blackboard.register_key(key=key.key, access=Access.READ)
        for key in self.WRITES:
            self.blackboard.register_key(key=key.key, access=Access.WRITE)

    @classmethod
    def resolve_params(cls, given: Mapping[str, Any]) -> dict[str, Any]:
        """Defaults filled in and every value checked; a bad one is a ValueError naming it.

        The mission loader checks the same specs first with file positions, so a
        mission never reaches this error; code that builds trees by hand might.
        """
        specs = {p.name: p for p in cls.PARAMS}
        unknown = sorted(set(given) - set(specs))
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown parameter(s) {', '.join(unknown)} "
                             f"(expected: {', '.join(specs) or 'none'})")
        out: dict[str, Any] = {}
        for spec in cls.PARAMS:
            if spec.name in given:
                problem = spec.check(given[spec.name])
                if problem:
                    raise ValueError(f"{cls.__name__}.{spec.name}: {problem}")
                out[spec.name] = float(given[spec.name]) if spec.type is float \
                    else given[spec.name]
            elif spec.required:
                raise ValueError(f"{cls.__name__}: missing parameter {spec.name}")
            else:
                out[spec.name] = spec.default
        return out

    def setup(self, **kwargs: Any) -> None:
        """Take the mission context (``tree.setup(context=...)``); leaves need nothing else."""
        self.context = cast("LeafContext", kwargs.get("context"))

    def read(self, key: Key, default: Any = None) -> Any:
        """A declared key's value, or ``default`` when nobody has written it yet."""
        return self.blackboard.get(key.key) if self.blackboard.exists(key.key) else default

    def write(self, key: Key, value: Any) -> None:
        self.blackboard.set(key.key, value, overwrite=True)


class Condition(Leaf):
    """A question answered in one tick; subclasses implement ``check`` and never move the robot."""

    def check(self) -> bool:
        """True for SUCCESS; set ``self.feedback_message`` to say why, for dumps and logs."""
        raise NotImplementedError

    def update(self) -> Status:
        return Status.SUCCESS if self.check() else Status.FAILURE


_CLOSED = ("initialise", "update", "terminate")


class StatefulAction(Leaf):
    """A long-running action as three hooks (BehaviorTree.CPP's StatefulActionNode).

    - ``on_start``: called on the first tick; start the move, return RUNNING (or
      SUCCESS/FAILURE at once).
    - ``on_running``: called on every later tick while RUNNING; report progress.
    - ``on_halted``: called when interrupted while RUNNING; stop the robot safely.
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        for hook in _CLOSED:
            if hook in cls.__dict__:
                raise TypeError(f"{cls.__name__} must not override {hook}(); implement "
                                "on_start / on_running / on_halted instead")

    def on_start(self) -> Status:
        raise NotImplementedError

    def on_running(self) -> Status:
        raise NotImplementedError

    def on_halted(self) -> None:
        raise NotImplementedError

    def initialise(self) -> None:
        self._started = False

    def update(self) -> Status:
        if not self._started:
            self._started = True
            return self.on_start()
        return self.on_running()

    def terminate(self, new_status: Status) -> None:
        # py_trees calls terminate before it stores the new status: RUNNING -> INVALID is a halt.
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.on_halted()

"""Small leaves registered on a private Registry, so loader tests do not depend on the catalogue."""

from __future__ import annotations

from py_trees.common import Status

from joistbt.behaviours.base import Condition, Key, Param, StatefulAction
from joistbt.behaviours.registry import Registry

COUNTER = Key("/test/count", "ticks counted by Count")
FLAG = Key("/test/flag", "what IsSet reads")


class IsSet(Condition):
    """Succeeds when /test/flag is true."""

    READS = (FLAG,)

    def check(self) -> bool:
        return bool(self.read(FLAG, False))


class Near(Condition):
    """Succeeds when /test/count >= limit_m (stands in for a distance check)."""

    PARAMS = (Param("limit_m", float, 0.55, "distance threshold", minimum=0.0, maximum=3.0),)
    READS = (COUNTER,)

    def check(self) -> bool:
        return self.read(COUNTER, 0) >= self.params["limit_m"]


class Count(StatefulAction):
    """RUNNING for `ticks` ticks, then SUCCESS; adds one to /test/count each tick."""

    PARAMS = (Param("ticks", int, 1, "ticks before SUCCESS", minimum=0, maximum=1000),
              Param("mode", str, "up", "direction", choices=("up", "down")))
    WRITES = (COUNTER,)

    def on_start(self) -> Status:
        self.left = self.params["ticks"]
        return self.on_running()

    def on_running(self) -> Status:
        self.write(COUNTER, self.read(COUNTER, 0) + 1)
        if self.left <= 0:
            return Status.SUCCESS
        self.left -= 1
        return Status.RUNNING

    def on_halted(self) -> None:
        self.halted = True


class Say(StatefulAction):
    """SUCCESS at once; needs a required `text`."""

    PARAMS = (Param("text", str, doc="what to say"),)

    def on_start(self) -> Status:
        return Status.SUCCESS

    def on_running(self) -> Status:
        return Status.SUCCESS

    def on_halted(self) -> None:
        pass


def make_registry() -> Registry:
    reg = Registry()
    for cls in (IsSet, Near, Count, Say):
        reg.add(cls)
    return reg

"""The behaviour registry: the only place a mission file's leaf names are looked up.

Leaves come from joistbt's own ``joistbt.behaviours`` modules and from the
``joistbt.behaviours`` entry-point group, so a third party adds leaves without
touching joistbt and a mission file can never name an import path.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterator
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import TypeVar

from joistbt.behaviours.base import Condition, Key, Leaf, Param, StatefulAction
from joistbt.errors import JoistbtError, did_you_mean

ENTRY_POINT_GROUP = "joistbt.behaviours"

L = TypeVar("L", bound=type[Leaf])


@dataclass(frozen=True)
class BehaviourSpec:
    """What a mission file, the schema and the docs know of a leaf."""

    name: str
    cls: type[Leaf]
    params: tuple[Param, ...]
    reads: tuple[Key, ...]
    writes: tuple[Key, ...]
    kind: str  # "condition" or "action"
    doc: str

    def param(self, name: str) -> Param | None:
        return next((p for p in self.params if p.name == name), None)


class Registry:
    """Leaf classes by name."""

    def __init__(self) -> None:
        self._specs: dict[str, BehaviourSpec] = {}

    def add(self, cls: type[Leaf], name: str | None = None) -> type[Leaf]:
        name = name or cls.__name__
        existing = self._specs.get(name)
        if existing is not None and existing.cls is not cls:
            raise ValueError(f"behaviour name '{name}' is taken by {existing.cls.__module__}."
                             f"{existing.cls.__name__}")
        kind = ("condition" if issubclass(cls, Condition)
                else "action" if issubclass(cls, StatefulAction) else "leaf")
        doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
        self._specs[name] = BehaviourSpec(name, cls, tuple(cls.PARAMS), tuple(cls.READS),
                                          tuple(cls.WRITES), kind, doc)
        return cls

    def get(self, name: str) -> BehaviourSpec:
        try:
            return self._specs[name]
        except KeyError:
            raise JoistbtError(f"unknown behaviour '{name}'"
                               f"{did_you_mean(name, self._specs)}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def __iter__(self) -> Iterator[BehaviourSpec]:
        return iter(sorted(self._specs.values(), key=lambda s: s.name))

    def names(self) -> list[str]:
        return sorted(self._specs)


_DEFAULT = Registry()
_loaded = False


def register(cls: L) -> L:
    """Class decorator: add a leaf to the default registry under its class name."""
    _DEFAULT.add(cls)
    return cls


def default_registry() -> Registry:
    """The registry with joistbt's own leaves and every installed plug-in's."""
    global _loaded
    if not _loaded:
        _loaded = True
        import joistbt.behaviours as package

        for info in pkgutil.iter_modules(package.__path__):
            if not info.name.startswith("_") and info.name not in ("base", "registry"):
                importlib.import_module(f"{package.__name__}.{info.name}")
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            loaded = ep.load()  # a module (its @register decorators ran) or a leaf class
            if isinstance(loaded, type) and issubclass(loaded, Leaf):
                _DEFAULT.add(loaded, ep.name)
    return _DEFAULT

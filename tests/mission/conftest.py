"""Fixtures for mission-file tests: a private registry of small leaves and a file writer."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import py_trees
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from mission_leaves import make_registry

from joistbt.errors import SourceError
from joistbt.mission import load_mission
from joistbt.mission.loader import allow_includes_from


@pytest.fixture(autouse=True)
def _clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()
    allow_includes_from([])  # what a `--allow-include` of a CLI call left for its process


@pytest.fixture
def registry():
    return make_registry()


class Files:
    """Writes dedented YAML files under a temporary directory and loads them."""

    def __init__(self, root: Path, registry) -> None:
        self.root = root
        self.registry = registry

    def write(self, name: str, text: str | bytes) -> Path:
        path = self.root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    def load(self, name: str, text: str | bytes | None = None, **overrides):
        path = self.write(name, text) if text is not None else self.root / name
        return load_mission(path, overrides, registry=self.registry)

    def problems(self, name: str, text: str | bytes | None = None, **overrides) -> list[str]:
        """Every message of the SourceError a load must raise, with the path shortened to NAME."""
        with pytest.raises(SourceError) as info:
            self.load(name, text, **overrides)
        return [str(p).replace(str(self.root) + "/", "") for p in info.value.problems]


@pytest.fixture
def files(tmp_path, registry):
    return Files(tmp_path, registry)

"""The ``hostile`` fixture: a folder holding a valid mission, and the CLI run in it."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from hostile_harness import MISSION, Outcome, run_cli


@pytest.fixture
def hostile(tmp_path: Path) -> Callable[..., Outcome]:
    """``hostile("run", ...)`` in a folder holding ``walk.yaml`` (MISSION)."""
    (tmp_path / "walk.yaml").write_text(MISSION)
    return lambda *argv: run_cli(argv, tmp_path)

"""Shared helpers for the simulator tests: small worlds written inline."""

from __future__ import annotations

import pytest

from joistbt.world import World, parse_world

QUIET = """
noise: {depth_std_at_1m: 0.0, dropout: 0.0, reflections: 0.0, bias: 0.0}
"""


def quiet_world(body: str = "joists: []", name: str = "test") -> World:
    """A world with noise off, from YAML text."""
    return parse_world(f"name: {name}\n{body}\n{QUIET}", f"<{name}>")


@pytest.fixture
def quiet():
    """``quiet(body_yaml)`` builds a noise-free world."""
    return quiet_world

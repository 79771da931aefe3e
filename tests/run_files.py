"""What several CLI tests write and read: a short walking mission, and a strict JSON reader
that refuses NaN and Infinity (the result file must be strict JSON)."""

from __future__ import annotations

import json
from typing import Any

WALK_MISSION = """\
name: walk
tree:
  sequence:
    memory: false
    children:
      - UpdatePerception
      - WalkStraight: {distance_m: 3.0}
"""


def strict_json(text: str) -> Any:
    """``json.loads`` that raises on NaN, Infinity and -Infinity."""
    def refuse(name: str) -> None:
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)

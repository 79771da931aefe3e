"""Shared helpers for the simulated mission runs: one place that runs a mission and
returns its result JSON. The fault variant and Test 7's crop are the library's
(``joistbt.experiments.paper_tests``), so the tests run what the results page runs."""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pytest

from joistbt.experiments.paper_tests import detector_for
from joistbt.experiments.run_cache import cached, run_key
from joistbt.runtime.session import RunSettings, run_mission
from joistbt.world import World

ROOT = Path(__file__).resolve().parents[2]
CROSS_JOIST = ROOT / "joistbt" / "missions" / "cross_joist.yaml"
TRAVERSE = ROOT / "joistbt" / "missions" / "traverse_attic.yaml"

CLIMB_TESTS = ("paper-test-1", "paper-test-2", "paper-test-4", "paper-test-5", "paper-test-6")
SIDESTEP_TESTS = ("paper-test-3", "paper-test-7")
# world -> what the robot must do with each joist, in order of the world file. The attics
# with joists 1.6 m apart (attic-three, attic-low-high, attic-high-low: a yawed climb, a high
# joist first or last) ask nothing of the robot that attic-mixed does not.
ATTICS = {
    "attic-600-four": ("climb", "climb", "climb", "climb"),
    "attic-mixed": ("climb", "climb", "around", "climb", "climb"),
}


# Runs that do not yet do what the report's robot did, with what each measurably does instead
# (deterministic: the same world and seed give the same run). Strict: one that starts to pass
# fails the suite until it is taken off this list.
KNOWN_FAILURES: dict[str, str] = {}


def cases(kind: str, worlds: Iterable[str]) -> list[Any]:
    """pytest parameters for ``worlds``, the known failures of ``kind`` marked strict xfail."""
    out = []
    for w in worlds:
        reason = KNOWN_FAILURES.get(f"{kind}:{w}")
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        out.append(pytest.param(w, marks=marks, id=w))
    return out


def run(world: str | World, mission: Path = CROSS_JOIST, tag: str = "", **kw) -> dict:
    """Run a mission; with JOISTBT_RESULTS_DIR set, its result JSON is kept there as
    ``<world><tag>.json`` (the contract's result file, to look at a failing run). A run with
    no extra settings is shared through the suite's run cache (tests/conftest.py)."""
    name = world if isinstance(world, str) else world.name
    keep = os.environ.get("JOISTBT_RESULTS_DIR")
    settings = RunSettings(mission=mission, world=world, detector=detector_for(name),
                           record_gif=False,
                           result_path=Path(keep) / f"{name}{tag}.json" if keep else None, **kw)
    cache = os.environ.get("JOISTBT_TEST_RUN_CACHE")
    if kw or keep or not cache:
        return run_mission(settings).result
    key = run_key(mission, world, settings.seed, settings.detector, settings.time_limit_s)
    return cached(Path(cache), key, lambda: run_mission(settings).result)


def describe(result: dict) -> str:
    """The result's gist for assertion messages."""
    keys = ("status", "outcome", "reason", "sim_time_s", "wall_time_s", "joists", "fell",
            "final_pose", "outcomes")
    return ", ".join(f"{k}={result.get(k)!r}" for k in keys)


def assert_climbed(r: dict) -> None:
    why = describe(r)
    assert r["status"] == "SUCCESS" and r["outcome"] == "climbed", why
    joist = r["joists"][0]
    assert joist["crossed"], why
    assert not joist["touched_by_body"], why
    assert r["fell"] is False, why


def assert_sidestepped(r: dict) -> None:
    why = describe(r)
    assert r["status"] == "SUCCESS" and r["outcome"] == "sidestepped", why
    joist = r["joists"][0]
    assert not joist["crossed"] and not joist["touched_by_body"], why
    assert r["fell"] is False, why
    assert abs(r["final_pose"]["y"]) >= 0.3, why  # the world starts the robot at y = 0


def assert_estimates_match_truth(r: dict, height: float) -> None:
    """The estimates the decision rests on (walking up to the approach distance, 0.80 m from
    base_footprint): height within 2 cm, distance within 5 cm of the truth at that moment.
    (Beyond 1 m heights read low, see docs/results.md: only the decision range is held.)"""
    est = []
    for e in r["estimates"]:
        if e.get("truth") and e["truth"]["distance"] <= 1.0:
            est.append(e)
        if e["distance"] <= 0.80:
            break
    assert est, describe(r)
    for e in est:
        assert abs(e["height"] - height) <= 0.02, e
        assert abs(e["distance"] - e["truth"]["distance"]) <= 0.05, e

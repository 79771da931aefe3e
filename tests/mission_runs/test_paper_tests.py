"""The report's seven tests (Table 2.5) as simulated runs of trees/cross_joist.yaml, judged by
the simulator's ground truth: Tests 1, 2, 4, 5, 6 climbed, Tests 3 and 7 sidestepped."""

from __future__ import annotations

import pytest
from mission_helpers import CLIMB_TESTS, SIDESTEP_TESTS, describe, faulty, run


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


@pytest.mark.parametrize("world", CLIMB_TESTS)
def test_paper_test_climbs(world):
    r = run(world)
    assert_climbed(r)
    assert_estimates_match_truth(r, 0.10)


@pytest.mark.parametrize("world", SIDESTEP_TESTS)
def test_paper_test_sidesteps(world):
    r = run(world)
    assert_sidestepped(r)
    assert_estimates_match_truth(r, 0.18)
    # the first estimate came before the robot moved into the approach distance
    assert r["estimates"][0]["distance"] > 0.80


@pytest.mark.parametrize("world", CLIMB_TESTS)
def test_paper_test_climbs_with_faults(world):
    r = run(faulty(world), tag="-faults")
    assert r["perception"]["frames"] > 0
    assert_climbed(r)


@pytest.mark.parametrize("world", SIDESTEP_TESTS)
def test_paper_test_sidesteps_with_faults(world):
    assert_sidestepped(run(faulty(world), tag="-faults"))

"""The report's seven tests (Table 2.5) as simulated runs of the shipped cross_joist, judged by
the simulator's ground truth: Tests 1, 2, 4, 5, 6 climbed, Tests 3 and 7 sidestepped."""

from __future__ import annotations

import pytest
from mission_helpers import (
    CLIMB_TESTS,
    SIDESTEP_TESTS,
    assert_climbed,
    assert_estimates_match_truth,
    assert_sidestepped,
    cases,
    run,
)


@pytest.mark.parametrize("world", cases("climb", CLIMB_TESTS))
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

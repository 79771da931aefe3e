"""The report's seven tests with faults on: 30 % of frames dropped, 2 s perception
latency (the report's grid map delay), 2 % odometry drift. The mission must still do what
the report's robot did, judged by ground truth (never touching the joist with the body)."""

from __future__ import annotations

import pytest
from mission_helpers import (
    CLIMB_TESTS,
    SIDESTEP_TESTS,
    assert_climbed,
    assert_sidestepped,
    cases,
    run,
)

from joistbt.experiments.paper_tests import faulty_world


@pytest.mark.parametrize("world", cases("faults", CLIMB_TESTS))
def test_paper_test_climbs_with_faults(world):
    r = run(faulty_world(world), tag="-faults")
    assert r["perception"]["frames"] > 0
    assert_climbed(r)


@pytest.mark.parametrize("world", SIDESTEP_TESTS)
def test_paper_test_sidesteps_with_faults(world):
    assert_sidestepped(run(faulty_world(world), tag="-faults"))

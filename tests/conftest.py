"""Suite-wide set-up: one folder of finished mission runs shared by every pytest worker.

A mission run is deterministic, so the tests and the quick experiment that need the same
run (same mission, world, seed, settings and code: ``joistbt.experiments.run_cache``) make
it once; a worker that asks for a run another is making waits for it.

A suite started in the background (``make test &``, nohup, some CI runners) inherits an
ignored SIGINT (nohup: SIGHUP), which its children would inherit too, and the tests that
stop a run with it would see nothing happen: the suite restores both, so children start
with the default.
"""

from __future__ import annotations

import os
import signal

import pytest

RUN_CACHE_ENV = "JOISTBT_TEST_RUN_CACHE"

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
if signal.getsignal(signal.SIGHUP) is signal.SIG_IGN:  # started under nohup
    signal.signal(signal.SIGHUP, signal.SIG_DFL)


@pytest.fixture(scope="session", autouse=True)
def shared_run_cache(tmp_path_factory: pytest.TempPathFactory):
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    os.environ[RUN_CACHE_ENV] = str(shared / "mission-runs")
    yield shared / "mission-runs"


# Modules whose tests are whole simulated runs (20-140 s each, no shared fixtures): each
# test is scheduled on its own, the longest first, so the two workers finish together.
# Every other module stays whole on one worker, its module fixtures made once. make test
# runs ``--dist loadgroup --no-loadscope-reorder``, so xdist keeps this order.
MISSION_MODULES = ("tests/mission_runs/test_attic_and_safety.py", "tests/hardware/test_cosim.py",
                   "tests/mission_runs/test_paper_tests.py",
                   "tests/mission_runs/test_paper_faults.py", "tests/sim/test_climb.py")
LONGEST_FIRST = ("[attic-three]", "[paper-test-1-climbed]", "[attic-high-low]",
                 "[attic-low-high]")  # the slowest runs, slowest first (make test --durations)


def _mission_rank(item: pytest.Item) -> int:
    for rank, tail in enumerate(LONGEST_FIRST):
        if item.nodeid.endswith(tail):
            return rank
    return len(LONGEST_FIRST)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    def is_mission(item: pytest.Item) -> bool:
        return item.nodeid.split("::")[0] in MISSION_MODULES

    for item in items:
        if not is_mission(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
    items.sort(key=lambda it: (not is_mission(it), _mission_rank(it) if is_mission(it) else 0))

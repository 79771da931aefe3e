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


# Modules whose tests are whole simulated runs (no shared fixtures): each test is a work
# unit of its own. Every other module is one unit, kept whole on one worker so its module
# fixtures are made once. make test runs ``--dist loadgroup --no-loadscope-reorder``, so
# xdist hands the units out in the order below.
MISSION_MODULES = ("tests/mission_runs/test_attic_and_safety.py", "tests/hardware/test_cosim.py",
                   "tests/mission_runs/test_paper_tests.py",
                   "tests/mission_runs/test_paper_faults.py", "tests/sim/test_climb.py")

_ATTIC = "tests/mission_runs/test_attic_and_safety.py::test_attic_traverse_reaches_the_goal"
_COSIM = ("tests/hardware/test_cosim.py::"
          "test_the_real_robots_code_path_ends_the_paper_test_as_the_simulator_does")
_CLIMBS = "tests/mission_runs/test_paper_tests.py::test_paper_test_climbs"
_SIDESTEPS = "tests/mission_runs/test_paper_tests.py::test_paper_test_sidesteps"
_F_CLIMBS = "tests/mission_runs/test_paper_faults.py::test_paper_test_climbs_with_faults"
_F_SIDESTEPS = "tests/mission_runs/test_paper_faults.py::test_paper_test_sidesteps_with_faults"

# What the long units cost, in seconds of one core: CPU time (the process and the
# subprocesses it waited for) of each test in a -n 1 run of its folder, rounded. Units are
# handed out longest first, so the last to start are short and the two workers end
# together; units not listed take a few seconds at most and follow in collection order.
# The wheel's module comes first: its quick experiment makes the runs of the run cache
# (paper-test-1, -7, -7 with faults, the first random world) that the paper tests, the
# experiments module and the Ray test then read, so none of them waits for another.
UNIT_SECONDS: dict[str, float] = {
    "tests/install/test_wheel.py": 175,  # its mission runs counted: it makes them
    f"{_COSIM}[paper-test-1-climbed]": 90,  # two processes: it shares the cores least well
    f"{_ATTIC}[attic-three]": 76,
    f"{_ATTIC}[attic-high-low]": 53,
    f"{_CLIMBS}[paper-test-5]": 48,
    f"{_F_CLIMBS}[paper-test-2]": 45,
    f"{_CLIMBS}[paper-test-4]": 45,
    f"{_ATTIC}[attic-low-high]": 45,
    f"{_CLIMBS}[paper-test-6]": 41,
    f"{_CLIMBS}[paper-test-2]": 38,
    f"{_F_CLIMBS}[paper-test-4]": 34,
    f"{_F_CLIMBS}[paper-test-1]": 33,
    f"{_F_CLIMBS}[paper-test-5]": 32,
    "tests/experiments/test_ray.py": 50,  # wall: its mission runs in Ray workers
    f"{_COSIM}[paper-test-3-sidestepped]": 30,
    "tests/locomotion/test_climb.py": 28,
    f"{_F_CLIMBS}[paper-test-6]": 27,
    "tests/records/test_recording_entities.py": 20,
    "tests/sim/test_climb.py::test_scripted_climb_over_a_60_deg_joist_turns_square_first": 20,
    "tests/hardware/test_cli_bus.py": 19,
    "tests/records/test_recording_signals.py": 18,
    "tests/experiments/test_perception_experiments.py": 17,
    "tests/docs/test_commands.py": 14,
    "tests/perception/test_lines.py": 13,
    "tests/sim/test_backend.py": 11,
    "tests/hardware/test_signals.py": 11,
    f"{_SIDESTEPS}[paper-test-3]": 10,
    f"{_F_SIDESTEPS}[paper-test-3]": 9,
    "tests/mission/test_property.py": 9,
    # read from the run cache once the wheel's quick experiment made them
    f"{_CLIMBS}[paper-test-1]": 1,
    f"{_SIDESTEPS}[paper-test-7]": 1,
    f"{_F_SIDESTEPS}[paper-test-7]": 1,
    "tests/experiments/test_mission_experiments.py": 1,
}


def _unit(item: pytest.Item) -> str:
    module = item.nodeid.split("::")[0]
    return item.nodeid if module in MISSION_MODULES else module


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.nodeid.split("::")[0] not in MISSION_MODULES:
            item.add_marker(pytest.mark.xdist_group(_unit(item)))
    # stable: a module's tests keep their order, the unlisted units their collection order
    items.sort(key=lambda it: -UNIT_SECONDS.get(_unit(it), 0.0))

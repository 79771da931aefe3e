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
import warnings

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
# subprocesses it waited for) of each in a -n 1 run of its folder, rounded, or the wall time
# of those that wait (on a Ray cluster, on the wall clock). Units are handed out longest
# first, so the last to start are short and the two workers end together; units not listed
# take a few seconds at most and follow in collection order. A stale entry only moves a unit
# in the order (the whole suite warns of names it does not collect). The wheel's module
# comes first: its default run and quick experiment make the run cache's paper-test-1, -7,
# -7 with faults and first random world, which the paper tests, the experiments module and
# the Ray test then read instead of waiting for them.
UNIT_SECONDS: dict[str, float] = {
    "tests/install/test_wheel.py": 195,  # its mission runs counted: it makes them
    f"{_ATTIC}[attic-mixed]": 190,  # estimated from its simulated time (349 s)
    f"{_ATTIC}[attic-600-four]": 160,  # estimated from its simulated time (295 s)
    f"{_COSIM}[paper-test-1-climbed]": 88,
    "tests/experiments/test_ray.py": 50,  # wall: its mission runs in Ray's workers
    f"{_CLIMBS}[paper-test-5]": 39,
    f"{_F_CLIMBS}[paper-test-4]": 39,
    f"{_F_CLIMBS}[paper-test-5]": 38,
    f"{_CLIMBS}[paper-test-4]": 36,
    f"{_F_CLIMBS}[paper-test-6]": 35,
    f"{_F_CLIMBS}[paper-test-2]": 34,
    f"{_CLIMBS}[paper-test-6]": 34,
    f"{_CLIMBS}[paper-test-2]": 32,
    f"{_F_CLIMBS}[paper-test-1]": 31,
    f"{_COSIM}[paper-test-3-sidestepped]": 29,
    "tests/locomotion/test_climb.py": 25,
    "tests/hardware/test_cli_bus.py": 23,
    "tests/mission_runs/test_attic_and_safety.py::"
    "test_joists_04_m_on_centre_are_refused_before_any_climbing_move": 15,
    "tests/sim/test_backend.py": 22,  # wall: it waits on the wall clock
    "tests/records/test_recording_entities.py": 22,
    "tests/sim/test_climb.py::test_scripted_climb_over_a_60_deg_joist_turns_square_first": 20,
    "tests/records/test_recording_signals.py": 20,
    "tests/sim/test_joist_results_run.py": 20,
    "tests/docs/test_commands.py": 18,
    "tests/experiments/test_perception_experiments.py": 18,
    "tests/perception/test_lines.py": 16,
    "tests/sim/test_signals.py": 16,  # wall: it waits on the wall clock
    "tests/hardware/test_signals.py": 11,
    "tests/mission/test_property.py": 10,
    f"{_F_SIDESTEPS}[paper-test-3]": 10,
    "tests/sim/test_world_layout.py": 10,
    "tests/experiments/test_attics.py": 8,
    f"{_SIDESTEPS}[paper-test-3]": 8,
    # read from the run cache once the wheel's default run and quick experiment made them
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
    if config.args_source == pytest.Config.ArgsSource.TESTPATHS:  # the whole suite
        stale = sorted(set(UNIT_SECONDS) - {_unit(it) for it in items})
        if stale:  # a renamed test or module loses its place in the order, nothing else
            warnings.warn(pytest.PytestWarning(
                f"tests/conftest.py UNIT_SECONDS names no collected unit: {', '.join(stale)}"),
                stacklevel=1)
